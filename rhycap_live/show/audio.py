"""The run's drum sound: which hits sound (a play's beat tracks, a recording's note-ons), and
playing them through pyglet's audio in the window, on the grid, where a sound device exists.

Times in seconds of run time; samples float32 at ``RATE`` Hz.
"""

from __future__ import annotations

from ..app import Show
from ..core.conductor import HitRecord
from .soundtrack import Sound, hit_sounds, play_sounds

RATE = 48000


def sounds_of(show: Show) -> list[Sound]:
    """What the run sounds: a replay's recorded note-ons through the GM kit, else the beat
    tracks of its plays at the run's tempo."""
    if show.recording is not None:
        hits = [
            HitRecord(e.t, e.port, e.channel, e.note, e.velocity, None, None)
            for e in show.recording.events
            if e.type == "note_on"
        ]
        return hit_sounds(hits)
    return play_sounds(show.plays, show.settings)
