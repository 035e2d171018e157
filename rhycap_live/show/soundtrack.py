"""The drum sound of a show: when each instrument sounds, and the stereo mix of it all.

Units: time in seconds from the start of the run, audio as samples at ``rate`` Hz,
amplitude in -1..1, velocity 0..1. A mixed track has shape ``(S, 2)`` (left, right), float32.

- ``play_sounds``: the beat tracks of a listing of plays, timed exactly as
  ``core.commands.script_commands`` times their actions; velocities and lengths come from
  ``core.drum_notes.hit_sound``, so the MIDI drums-out and the audio agree.
- ``hit_sounds``: a recorded or live kit's note-ons (General MIDI drum notes) on our four
  instruments.
- ``mix``: the sounds rendered (``show.sounds``), panned a little apart and summed with
  sample-exact onsets, then a look-ahead peak limiter keeps the track within
  ``LIMIT`` (it never clips).
- ``pcm16``: 16-bit PCM samples for a sound device.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.commands import PlaySettings, play_seconds
from ..core.conductor import HitRecord
from ..core.drum_notes import hit_sound
from ..core.rhythm import sixteenth_seconds
from ..core.script import BEAT_TRACKS, Play
from .sounds import INSTRUMENTS, LOUDNESS_EXPONENT, render

#: Pan of each instrument, -1 (left) .. 1 (right), constant power.
PAN: dict[str, float] = {"drum": 0.0, "strike": 0.2, "gong": -0.3, "cymbal": 0.35}
#: The mix's peak never goes above this.
LIMIT = 0.95
#: The limiter measures peaks in blocks of this many samples...
LIMIT_BLOCK = 64
#: ...and reaches its gain this many blocks ahead of a peak and lets go as slowly.
LIMIT_BLOCKS = 8
#: A mix renders each instrument at this many velocity levels (brightness steps)...
VELOCITY_LEVELS = 24
#: ...and lengths rounded to this, seconds.
LENGTH_STEP_S = 1e-3


@dataclass(frozen=True)
class Sound:
    """One hit of ``instrument`` (one of ``sounds.INSTRUMENTS``) at ``t`` seconds, with
    ``velocity`` 0..1, held ``length_s`` seconds."""

    t: float
    instrument: str
    velocity: float
    length_s: float


@dataclass(frozen=True)
class KitSound:
    """How a kit's drum note sounds: the instrument, a velocity factor and the hold, s."""

    instrument: str
    gain: float
    length_s: float


_DRUM = KitSound("drum", 1.0, 0.6)
_STRIKE = KitSound("strike", 1.0, 0.15)
_SNARE = KitSound("strike", 0.9, 0.15)
#: General MIDI drum notes (GM Level 1 Percussion Key Map) on our instruments: kick and toms
#: the drum; snare, clap and side stick the rim; a china is the gong (as ``[drums_out]``
#: sends the gong track to 52); crashes and the splash the hand cymbals; hi-hats and rides
#: the cymbals too, quieter and shorter. Other notes (cowbell, bongos...) make no sound.
GM_KIT: dict[int, KitSound] = {
    35: _DRUM,
    36: _DRUM,  # kick
    41: _DRUM,
    43: _DRUM,
    45: _DRUM,
    47: _DRUM,
    48: _DRUM,
    50: _DRUM,  # toms
    37: _STRIKE,  # side stick
    38: _SNARE,
    40: _SNARE,  # snares
    39: KitSound("strike", 0.8, 0.1),  # hand clap
    52: KitSound("gong", 1.0, 3.0),  # Chinese cymbal
    49: KitSound("cymbal", 1.0, 1.2),
    57: KitSound("cymbal", 1.0, 1.2),  # crashes
    55: KitSound("cymbal", 0.85, 0.5),  # splash
    42: KitSound("cymbal", 0.45, 0.05),  # closed hi-hat
    44: KitSound("cymbal", 0.35, 0.04),  # pedal hi-hat
    46: KitSound("cymbal", 0.55, 0.4),  # open hi-hat
    51: KitSound("cymbal", 0.5, 0.5),
    59: KitSound("cymbal", 0.5, 0.5),  # rides
    53: KitSound("cymbal", 0.55, 0.3),  # ride bell
}


def play_sounds(plays: Sequence[Play], settings: PlaySettings) -> list[Sound]:
    """The beat-track hits of ``plays`` played one after another, sorted by time.

    Each play starts where ``script_commands`` starts it (the sum of the earlier plays'
    lengths) and counts at ``settings.tempo_bpm or play.tempo_bpm``; a hit at column ``c``
    sounds at ``start + c * sixteenth``. A ``B`` hit is full and held its sustain, an ``M``
    hit quieter and short (``core.drum_notes.hit_sound``).
    """
    out: list[Sound] = []
    start = 0.0
    for play in plays:
        step = sixteenth_seconds(settings.tempo_bpm or play.tempo_bpm)
        for track in BEAT_TRACKS:
            for hit in play.beats.get(track, ()):
                velocity, length = hit_sound(hit, step)
                out.append(Sound(start + hit.column * step, track, velocity / 127.0, length))
        start += play_seconds(play, settings)
    out.sort(key=lambda s: s.t)
    return out


def hit_sounds(hits: Iterable[HitRecord], kit: Mapping[int, KitSound] | None = None) -> list[Sound]:
    """Sounds of a kit's note-ons (``HitRecord``: ``t`` seconds, General MIDI ``note``,
    ``velocity`` 1-127) through ``kit`` (default ``GM_KIT``), sorted by time; notes the kit
    does not know and velocity 0 make no sound."""
    table = GM_KIT if kit is None else kit
    out: list[Sound] = []
    for hit in hits:
        sound = table.get(hit.note)
        if sound is None or hit.velocity <= 0:
            continue
        velocity = min(hit.velocity, 127) / 127.0 * sound.gain
        out.append(Sound(hit.t, sound.instrument, velocity, sound.length_s))
    out.sort(key=lambda s: s.t)
    return out


def samples_for(seconds: float, rate: int) -> int:
    """``ceil(seconds * rate)`` samples (a product a rounding error above a whole number of
    samples does not add one)."""
    return max(0, math.ceil(round(seconds * rate, 6)))


def mix(sounds: Sequence[Sound], seconds: float, rate: int = 48000) -> NDArray[np.float32]:
    """The stereo track ``(ceil(seconds * rate), 2)`` float32 of ``sounds``.

    A sound at ``t`` starts at sample ``round(t * rate)``; what falls outside the track is
    cut. Each instrument is panned by ``PAN`` (constant power); the sum goes through a
    look-ahead peak limiter (gain below 1 only around peaks above ``LIMIT``), so the result
    stays within -``LIMIT``..``LIMIT``.

    Renders are cached for the call: one per instrument, velocity level (``VELOCITY_LEVELS``
    of them: the brightness steps, while the loudness follows each hit's own velocity) and
    length (rounded to ``LENGTH_STEP_S``), so a long live session with every velocity costs
    a few dozen renders and one add per hit.
    """
    n = samples_for(seconds, rate)
    planar = np.zeros((2, n), dtype=np.float32)  # (left, right) rows: fast contiguous adds
    cache: dict[tuple[str, int, int], NDArray[np.float32]] = {}
    for sound in sounds:
        if sound.instrument not in INSTRUMENTS:
            raise ValueError(f"unknown instrument {sound.instrument!r} at t={sound.t:.3f} s")
        velocity = min(sound.velocity, 1.0)
        if not velocity > 0.0:
            continue
        level = max(1, round(velocity * VELOCITY_LEVELS))
        steps = max(0, round(sound.length_s / LENGTH_STEP_S))
        key = (sound.instrument, level, steps)
        mono = cache.get(key)
        if mono is None:
            level_v, length = level / VELOCITY_LEVELS, steps * LENGTH_STEP_S
            mono = cache[key] = render(sound.instrument, level_v, length, rate)
        start = round(sound.t * rate)
        lo, hi = max(start, 0), min(start + mono.shape[0], n)
        if lo >= hi:
            continue
        scale = (velocity * VELOCITY_LEVELS / level) ** LOUDNESS_EXPONENT
        segment = mono[lo - start : hi - start]
        for channel, gain in enumerate(_pan(sound.instrument)):
            planar[channel, lo:hi] += segment * np.float32(gain * scale)
    _limit_planar(planar, LIMIT)
    return np.ascontiguousarray(planar.T)


def _pan(instrument: str) -> tuple[float, float]:
    """Left and right gains of ``instrument`` (constant power)."""
    angle = (PAN.get(instrument, 0.0) + 1.0) * math.pi / 4.0
    return math.cos(angle), math.sin(angle)


def limit(track: NDArray[np.float32], ceiling: float = LIMIT) -> NDArray[np.float32]:
    """A copy of ``track`` ``(S, C)`` under a smooth gain that keeps every sample within
    ``ceiling`` (a track already within it comes back unchanged).

    Peaks are taken per ``LIMIT_BLOCK`` samples (all channels together); each block's gain
    is the lowest any block within ``LIMIT_BLOCKS + 1`` blocks either side needs, averaged
    over ``LIMIT_BLOCKS`` blocks either side and interpolated between block centres: the
    gain falls before a peak and comes back after it, and is never above what a sample
    needs.
    """
    planar = np.array(np.asarray(track, dtype=np.float32).T, order="C")
    _limit_planar(planar, ceiling)
    return np.ascontiguousarray(planar.T)


def _limit_planar(planar: NDArray[np.float32], ceiling: float) -> None:
    """``limit`` in place on a ``(C, S)`` track."""
    n = planar.shape[1]
    if n == 0 or max(float(planar.max()), -float(planar.min())) <= ceiling:
        return
    blocks = -(-n // LIMIT_BLOCK)
    peaks = np.zeros(blocks * LIMIT_BLOCK, dtype=np.float32)
    peaks[:n] = np.max(np.abs(planar), axis=0)
    need = np.minimum(1.0, ceiling / np.maximum(peaks.reshape(blocks, -1).max(axis=1), 1e-12))
    r = LIMIT_BLOCKS
    wide = np.pad(need, r + 1, constant_values=1.0)
    lowest = np.lib.stride_tricks.sliding_window_view(wide, 2 * r + 3).min(axis=1)
    # edge padding: an average over the track's ends never rises above what they need
    sums = np.concatenate(([0.0], np.cumsum(np.pad(lowest, r, mode="edge"))))
    smooth = (sums[2 * r + 1 :] - sums[: -(2 * r + 1)]) / (2 * r + 1)
    centres = (np.arange(blocks) + 0.5) * LIMIT_BLOCK
    gain = np.interp(np.arange(n), centres, smooth).astype(np.float32)
    planar *= gain
    # the gain is built to suffice; the clip only guards against rounding
    np.clip(planar, -ceiling, ceiling, out=planar)


def pcm16(samples: NDArray[np.float32]) -> NDArray[np.int16]:
    """``samples`` (-1..1, clipped beyond) as little-endian 16-bit PCM of the same shape
    (what a sound device plays)."""
    data = np.asarray(samples, dtype=np.float32)
    return np.round(np.clip(data, -1.0, 1.0) * 32767.0).astype("<i2")
