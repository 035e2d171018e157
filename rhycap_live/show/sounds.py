"""Our own synthesised lion-dance instruments: the drum, its rim, the gong and the cymbals.

Units: time in seconds, audio as samples at ``rate`` Hz (mono arrays of shape ``(N,)``,
float32), amplitude in -1..1, frequencies in Hz, velocity 0..1.

Each instrument is a sum of decaying partials and of noise shaped in the frequency domain
(one FFT per noise band), so a hit costs a few vectorised numpy calls:

- ``drum``: the big lion-dance drum: a low membrane (circular-membrane mode ratios) whose
  pitch drops just after the hit, a woody body resonance of the barrel and a short noise
  attack of the stick;
- ``strike``: a stroke on the drum's rim or wooden edge: a bright, short wooden click with a
  little of the skin;
- ``gong``: the lion-dance gong: inharmonic partials with long decays (the low ones
  longest), each a slightly detuned pair so the tone shimmers, the upper ones blooming a few
  tens of milliseconds after the mallet;
- ``cymbal``: the paired hand cymbals: bright noise with metallic partials, a medium decay.

``velocity`` scales the loudness (peak ``gain * velocity ** 1.5``) and the brightness (how
much of the upper partials and noise sounds). ``length_s`` is how long the hit is held in the
play: after it the sound is damped (a hand on the skin, the cymbals pressed together) within
the instrument's release time, so a muted or short hit stops short. Everything is
deterministic: the noise is seeded, the same arguments give the same samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

INSTRUMENTS: tuple[str, ...] = ("drum", "strike", "gong", "cymbal")
#: Loudness curve: the peak of a hit is ``gain * velocity ** LOUDNESS_EXPONENT``.
LOUDNESS_EXPONENT = 1.5
#: A damped sound is cut this many release times after ``length_s`` (e^-7: below -60 dB).
RELEASE_SPAN = 7.0
#: Every sound rises from zero over this long (no step at the onset), seconds.
ATTACK_S = 0.0005
#: A damped sound's last samples fade linearly to zero over this long (no click), seconds.
FADE_S = 0.004
#: A sound that rings to its natural length fades out over this share of it.
NATURAL_FADE = 0.25


def render(
    instrument: str, velocity: float, length_s: float, rate: int = 48000
) -> NDArray[np.float32]:
    """One hit of ``instrument`` at ``velocity`` (0..1), held ``length_s`` seconds.

    Returns a mono ``(N,)`` float32 array of samples at ``rate`` Hz in -1..1; sample 0 is the
    onset. ``N`` covers the natural ring of the instrument, or ``length_s`` plus the damped
    release when that is shorter. Velocity is clipped to 0..1 and a negative length counts
    as 0. Raises ``ValueError`` for an unknown instrument, a rate that is not positive or a
    velocity or length that is not finite.
    """
    voice = _VOICES.get(instrument)
    if voice is None:
        raise ValueError(f"unknown instrument {instrument!r} (expected one of {INSTRUMENTS})")
    if rate <= 0:
        raise ValueError(f"rate must be positive, not {rate}")
    if not (math.isfinite(velocity) and math.isfinite(length_s)):
        raise ValueError(f"velocity and length must be finite, not {velocity}, {length_s}")
    v = min(max(float(velocity), 0.0), 1.0)
    hold = min(max(float(length_s), 0.0), voice.natural_s)
    n_natural = max(1, round(voice.natural_s * rate))
    n = min(n_natural, max(1, round((hold + RELEASE_SPAN * voice.release_s) * rate)))
    if v == 0.0:
        return np.zeros(n, dtype=np.float32)
    # the whole natural ring, so a short hit is exactly the start of a long one, damped
    t = np.arange(n_natural, dtype=np.float64) / rate
    raw = voice.synth(t, v, rate)
    ramp = min(n_natural, max(1, round(ATTACK_S * rate)))
    raw[:ramp] *= 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, ramp + 2)[1:-1])
    fade = min(n_natural, max(1, round(NATURAL_FADE * voice.natural_s * rate)))
    raw[n_natural - fade :] *= 0.5 + 0.5 * np.cos(np.linspace(0.0, np.pi, fade))
    peak = float(np.max(np.abs(raw)))
    if peak <= 0.0:
        return np.zeros(n, dtype=np.float32)
    sound = raw[:n] * (voice.gain * v**LOUDNESS_EXPONENT / peak)
    if n < n_natural:  # damped: a hand on the skin after the hold, and a last short fade
        sound *= np.exp(-np.maximum(t[:n] - hold, 0.0) / voice.release_s)
        tail = min(n, max(1, round(FADE_S * rate)))
        sound[n - tail :] *= np.linspace(1.0, 0.0, tail)
    out: NDArray[np.float32] = sound.astype(np.float32)
    return out


# ---------------------------------------------------------------- building blocks


def _cutoff(velocity: float, lo: float, hi: float) -> float:
    """A brightness cutoff in Hz: ``lo`` for the softest hit, ``hi`` for the hardest."""
    return float(lo * (hi / lo) ** velocity)


def _lowpass(freqs: Array, cutoff: float, order: int = 1) -> Array:
    """Magnitude of a Butterworth-like low-pass of ``order`` at ``cutoff`` Hz."""
    return 1.0 / np.sqrt(1.0 + (freqs / cutoff) ** (2 * order))


def _band(freqs: Array, lo: float, hi: float, order: int = 2) -> Array:
    """Magnitude of a band-pass from ``lo`` to ``hi`` Hz (high-pass times low-pass)."""
    f = np.maximum(freqs, 1e-6)
    return 1.0 / np.sqrt(1.0 + (lo / f) ** (2 * order)) * _lowpass(f, hi, order)


def _noise(n: int, rate: int, seed: int, gain: Callable[[Array], Array]) -> Array:
    """``(n,)`` seeded white noise shaped by the magnitude response ``gain(freqs_hz)``,
    scaled to unit RMS."""
    white = np.random.default_rng(seed).standard_normal(n)
    spectrum = np.fft.rfft(white)
    spectrum *= gain(np.fft.rfftfreq(n, 1.0 / rate).astype(np.float64))
    shaped: Array = np.fft.irfft(spectrum, n).astype(np.float64)
    rms = float(np.sqrt(np.mean(shaped**2)))
    return shaped / rms if rms > 0.0 else shaped


def _burst(t: Array, rate: int, seed: int, gain: Callable[[Array], Array], tau: float) -> Array:
    """Shaped noise (as ``_noise``) under ``exp(-t / tau)`` at the times ``t`` ``(N,)``;
    only its first ``BURST_SPAN`` time constants are computed, silence after."""
    out = np.zeros_like(t)
    m = min(t.size, max(1, round(BURST_SPAN * tau * rate)))
    out[:m] = _noise(m, rate, seed, gain) * np.exp(-t[:m] / tau)
    return out


#: A noise burst is computed for this many time constants (e^-16: far below hearing).
BURST_SPAN = 16.0
#: Partials are summed in blocks of this many samples (see ``_partials``).
PARTIAL_BLOCK = 1024


def _partials(n: int, rate: int, freqs: Array, amps: Array, taus: Array, phases: Array) -> Array:
    """``(n,)`` samples of the sum of ``amps * exp(-t / taus) * sin(2 pi freqs t + phases)``
    over the partials (arrays ``(P,)``; Hz, seconds, radians) at ``t = arange(n) / rate``;
    partials above 0.45 ``rate`` are left out.

    ``exp(s t)`` with ``s = -1 / tau + 2 pi i f`` factors into ``exp(s t_block) *
    exp(s t_within)``, so the whole sum is a matrix product ``(blocks, P) @ (P,
    PARTIAL_BLOCK)`` and only ``P * (blocks + PARTIAL_BLOCK)`` exponentials.
    """
    keep = freqs < 0.45 * rate
    s = -1.0 / taus[keep] + 2j * np.pi * freqs[keep]
    blocks = -(-n // PARTIAL_BLOCK)
    starts = np.arange(blocks)[:, None] * (PARTIAL_BLOCK / rate)
    within = np.arange(PARTIAL_BLOCK)[None, :] / rate
    left = amps[keep] * np.exp(1j * phases[keep]) * np.exp(starts * s)  # (blocks, P)
    right = np.exp(s[:, None] * within)  # (P, PARTIAL_BLOCK)
    # Im(L R) = [Re L, Im L] @ [Im R; Re R], a real product; einsum's own loop, not a
    # threaded BLAS (whose threads cost more than this small product on a busy machine)
    real_left = np.concatenate((left.real, left.imag), axis=1)
    real_right = np.concatenate((right.imag, right.real), axis=0)
    total: Array = np.einsum("bp,pk->bk", real_left, real_right).reshape(-1)[:n]
    return total


# ---------------------------------------------------------------- the instruments

# Drum: a big barrel drum tuned low. Mode ratios of an ideal circular membrane (Bessel zeros
# relative to the (0,1) mode), their amplitudes and decays.
DRUM_HZ = 86.0
DRUM_RATIOS = np.array([1.0, 1.594, 2.136, 2.296, 2.653, 2.918])
DRUM_AMPS = np.array([1.0, 0.55, 0.32, 0.26, 0.16, 0.12])
DRUM_TAUS = np.array([0.34, 0.17, 0.11, 0.095, 0.08, 0.07])
#: The pitch starts this fraction higher on the hardest hit and falls back within DRUM_DROP_S.
DRUM_DROP = 0.55
DRUM_DROP_S = 0.045


def _drum(t: Array, v: float, rate: int) -> Array:
    # pitch glide f(t) = f0 (1 + d exp(-t / tau)): the phase is its integral
    d = DRUM_DROP * (0.3 + 0.7 * v)
    glide = t + d * DRUM_DROP_S * (1.0 - np.exp(-t / DRUM_DROP_S))
    freqs = DRUM_HZ * DRUM_RATIOS
    amps = DRUM_AMPS * _lowpass(freqs, _cutoff(v, 110.0, 420.0))
    membrane: Array = np.sum(
        amps[:, None]
        * np.exp(-t / DRUM_TAUS[:, None])
        * np.sin(2.0 * np.pi * freqs[:, None] * glide),
        axis=0,
    )
    body = _burst(t, rate, 11, lambda f: _band(f, 120.0, 260.0, 2), 0.07)
    stick_hz = _cutoff(v, 1800.0, 7000.0)
    attack = _burst(t, rate, 12, lambda f: _band(f, 700.0, stick_hz, 1), 0.004)
    return membrane + 0.22 * body + (0.1 + 0.3 * v) * attack


STRIKE_HZ = np.array([620.0, 1130.0, 1870.0, 2740.0, 3920.0])
STRIKE_AMPS = np.array([1.0, 0.8, 0.6, 0.45, 0.3])
STRIKE_TAUS = np.array([0.03, 0.022, 0.016, 0.012, 0.009])
STRIKE_PHASES = np.array([0.3, 1.9, 4.1, 2.6, 5.3])


def _strike(t: Array, v: float, rate: int) -> Array:
    amps = STRIKE_AMPS * _lowpass(STRIKE_HZ, _cutoff(v, 1200.0, 6000.0))
    wood = _partials(t.size, rate, STRIKE_HZ, amps, STRIKE_TAUS, STRIKE_PHASES)
    click_hz = _cutoff(v, 3000.0, 12000.0)
    click = _burst(t, rate, 21, lambda f: _band(f, 1500.0, click_hz, 1), 0.0015)
    skin = 0.15 * np.exp(-t / 0.06) * np.sin(2.0 * np.pi * DRUM_HZ * 1.1 * t)
    return wood + (0.5 + 0.6 * v) * click + skin


GONG_HZ = 205.0
GONG_RATIOS = np.array([1.0, 1.47, 1.93, 2.36, 2.81, 3.28, 3.93, 4.57, 5.21, 6.02, 7.13, 8.41])
#: Each partial sounds with a twin this many Hz above it (the beating is the shimmer).
GONG_BEAT_HZ = np.array([0.7, 1.1, 1.6, 0.9, 2.3, 1.4, 2.9, 1.8, 3.4, 2.2, 3.9, 2.6])
GONG_PHASES = np.array([0.0, 2.1, 4.4, 1.2, 3.3, 5.6, 0.8, 2.9, 5.0, 1.7, 3.8, 0.4])
#: Partials from this index on bloom (rise over GONG_BLOOM_S) after the mallet.
GONG_BLOOM_FROM = 4
GONG_BLOOM_S = 0.05


def _gong(t: Array, v: float, rate: int) -> Array:
    k = np.arange(GONG_RATIOS.size, dtype=np.float64)
    freqs = GONG_HZ * GONG_RATIOS
    amps = 1.0 / (1.0 + 0.3 * k) * _lowpass(freqs, _cutoff(v, 500.0, 3500.0))
    taus = 1.7 / (1.0 + 0.42 * k)
    tone = _partials(t.size, rate, freqs, amps, taus, GONG_PHASES)
    twins = _partials(t.size, rate, freqs + GONG_BEAT_HZ, 0.6 * amps, taus, GONG_PHASES + 1.0)
    bloom_freqs, bloom_amps = freqs[GONG_BLOOM_FROM:], amps[GONG_BLOOM_FROM:]
    bloom_taus, bloom_phases = taus[GONG_BLOOM_FROM:], GONG_PHASES[: bloom_freqs.size]
    bloom = _partials(t.size, rate, bloom_freqs * 1.003, 0.8 * bloom_amps, bloom_taus, bloom_phases)
    bloom *= 1.0 - np.exp(-t / GONG_BLOOM_S)
    mallet_hz = _cutoff(v, 1200.0, 4500.0)
    mallet = _burst(t, rate, 31, lambda f: _band(f, 150.0, mallet_hz, 1), 0.02)
    return tone + twins + bloom + (0.08 + 0.12 * v) * mallet


CYMBAL_HZ = np.array(
    [430.0, 748.0, 1131.0, 1617.0, 2293.0, 2977.0, 3712.0, 4488.0, 5351.0, 6237.0, 7149.0, 8203.0]
)
CYMBAL_TAUS = np.array([0.6, 0.55, 0.5, 0.45, 0.42, 0.38, 0.35, 0.32, 0.3, 0.27, 0.25, 0.22])
CYMBAL_PHASES = np.array([1.3, 4.0, 0.2, 2.7, 5.9, 3.1, 0.9, 4.6, 2.2, 5.1, 1.6, 3.6])


def _cymbal(t: Array, v: float, rate: int) -> Array:
    n = t.size
    bright = _cutoff(v, 5000.0, 16000.0)
    amps = 0.5 * _lowpass(CYMBAL_HZ, _cutoff(v, 2500.0, 9000.0))
    metal = _partials(t.size, rate, CYMBAL_HZ, amps, CYMBAL_TAUS, CYMBAL_PHASES)
    wash = _noise(n, rate, 41, lambda f: _band(f, 2500.0, bright, 2))
    clash = _burst(t, rate, 42, lambda f: _band(f, 800.0, bright, 1), 0.008)
    envelope = 0.8 * np.exp(-t / 0.35) + np.exp(-t / 0.03)
    return metal + 0.9 * wash * envelope + (0.3 + 0.5 * v) * clash


@dataclass(frozen=True)
class _Voice:
    """How an instrument sounds: its synthesis, natural length and release (seconds), and
    the peak of its hardest hit."""

    synth: Callable[[Array, float, int], Array]
    natural_s: float
    release_s: float
    gain: float


_VOICES: dict[str, _Voice] = {
    "drum": _Voice(_drum, natural_s=2.0, release_s=0.05, gain=0.9),
    "strike": _Voice(_strike, natural_s=0.3, release_s=0.02, gain=0.6),
    "gong": _Voice(_gong, natural_s=5.0, release_s=0.15, gain=0.7),
    "cymbal": _Voice(_cymbal, natural_s=2.5, release_s=0.08, gain=0.5),
}
