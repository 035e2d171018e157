"""The run's drum sound: which hits sound (a play's beat tracks, a recording's note-ons), and
playing them through pyglet's audio in the window, on the grid, where a sound device exists.

Times in seconds of run time; samples float32 at ``RATE`` Hz.
"""

from __future__ import annotations

from ..app import Show
from ..core.conductor import HitRecord
from .soundtrack import Sound, hit_sounds, pcm16, play_sounds

RATE = 48000


def sounds_of(show: Show) -> list[Sound]:
    """What the run sounds: a replay's recorded note-ons through the GM kit, else the beat
    tracks of its plays at the run's tempo. A live show sounds nothing here (the kit has its
    own sound; a ``--play``'s tracks follow the clock and sound through ``--drums-out``)."""
    if show.clock is not None:
        return []
    if show.recording is not None:
        hits = [
            HitRecord(e.t, e.port, e.channel, e.note, e.velocity, None, None)
            for e in show.recording.events
            if e.type == "note_on"
        ]
        return hit_sounds(hits)
    return play_sounds(show.plays, show.settings)


class WindowAudio:
    """Sounds the run's hits through pyglet's audio as the window's frames pass them.

    ``enabled`` is False (and ``reason`` says why) where pyglet finds no sound device (it
    falls back to its silent driver): the show goes on without sound. Each distinct hit is
    synthesised once and kept as a static source.
    """

    def __init__(self, sounds: list[Sound], lead_s: float = 0.0) -> None:
        #: How much sooner than its frame a sound starts, seconds (``--audio-offset`` less
        #: ``--av-offset``: a sound card that lags more than the display; negative: later).
        self.lead_s = lead_s
        self.sounds = sorted(sounds, key=lambda s: s.t)
        self.cursor = 0
        self.enabled = False
        self.reason = ""
        self._sources: dict[tuple[str, float, float], object] = {}
        self._players: list[object] = []
        try:
            import pyglet.media

            driver = pyglet.media.get_audio_driver()  # type: ignore[no-untyped-call]
        except Exception as err:  # a broken audio stack is no reason to stop the show
            self.reason = f"no sound: {err}"
            return
        if driver is None or type(driver).__name__ == "SilentDriver":
            self.reason = "no sound device: the drum tracks are silent"
            return
        self.enabled = bool(self.sounds)

    def play_until(self, t: float) -> None:
        """Start every sound due by ``t`` seconds of run time, ``lead_s`` ahead (those long
        past are skipped)."""
        t += self.lead_s
        while self.cursor < len(self.sounds) and self.sounds[self.cursor].t <= t:
            sound = self.sounds[self.cursor]
            self.cursor += 1
            if self.enabled and t - sound.t < 0.1:
                self._players.append(self._source(sound).play())  # type: ignore[attr-defined]
        if len(self._players) > 64:
            self._players = self._players[-32:]

    def _source(self, sound: Sound) -> object:
        from pyglet.media.codecs.base import AudioFormat, StaticMemorySource

        from .sounds import render

        key = (sound.instrument, round(sound.velocity, 3), round(sound.length_s, 3))
        source = self._sources.get(key)
        if source is None:
            samples = render(sound.instrument, key[1], key[2], RATE)
            source = StaticMemorySource(pcm16(samples).tobytes(), AudioFormat(1, 16, RATE))
            self._sources[key] = source
        return source
