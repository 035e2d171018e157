"""Our synthesised instruments (``rhycap_live.show.sounds``): level, pitch, colour, decay."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.show.sounds import INSTRUMENTS, RELEASE_SPAN, render

RATE = 48000
LONG = 10.0  # held longer than any instrument rings: its natural sound


@functools.cache
def natural(instrument: str, velocity: float) -> NDArray[np.float32]:
    """A hit left to ring (rendered once per test session; the tests only read it)."""
    return render(instrument, velocity, LONG, RATE)


def centroid(x: NDArray[np.float32], rate: int = RATE) -> float:
    """Spectral centroid, Hz (power-weighted mean frequency)."""
    power = np.abs(np.fft.rfft(x.astype(np.float64))) ** 2
    freqs = np.fft.rfftfreq(x.size, 1.0 / rate)
    return float(np.sum(power * freqs) / np.sum(power))


def rms(x: NDArray[np.float32]) -> float:
    return float(np.sqrt(np.mean(x.astype(np.float64) ** 2)))


def ring_seconds(x: NDArray[np.float32], db: float = 40.0, rate: int = RATE) -> float:
    """How long the sound stays within ``db`` of its peak (10 ms peak envelope), seconds."""
    hop = rate // 100
    frames = np.abs(x[: x.size // hop * hop]).reshape(-1, hop).max(axis=1)
    loud = np.nonzero(frames >= frames.max() * 10 ** (-db / 20))[0]
    return float((loud[-1] + 1) * hop / rate)


def peak_hz(x: NDArray[np.float32], lo: float, hi: float, rate: int = RATE) -> float:
    """Frequency of the strongest component between ``lo`` and ``hi`` Hz (Hann window,
    zero-padded to 1 Hz bins)."""
    n = max(rate, x.size)
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size), n))
    freqs = np.fft.rfftfreq(n, 1.0 / rate)
    band = (freqs >= lo) & (freqs <= hi)
    return float(freqs[band][np.argmax(spectrum[band])])


@pytest.mark.parametrize("instrument", INSTRUMENTS)
def test_every_instrument_sounds_and_stays_in_range(instrument: str) -> None:
    for velocity in (0.05, 0.35, 1.0):
        for length in (0.0, 0.08, LONG):
            x = (
                natural(instrument, velocity)
                if length == LONG
                else render(instrument, velocity, length, RATE)
            )
            assert x.dtype == np.float32 and x.ndim == 1
            assert np.all(np.isfinite(x))
            assert np.max(np.abs(x)) <= 1.0
            assert rms(x) > 1e-5, (instrument, velocity, length)
    hard = natural(instrument, 1.0)
    assert np.max(np.abs(hard)) > 0.3  # a full hit is loud, not a whisper
    assert abs(hard[0]) < 0.05 and abs(hard[-1]) < 1e-3  # no click at either end


@pytest.mark.parametrize("instrument", INSTRUMENTS)
def test_renders_are_deterministic(instrument: str) -> None:
    a = render(instrument, 0.7, 0.4, RATE)
    b = render(instrument, 0.7, 0.4, RATE)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(render(instrument, 0.6, 0.4, RATE)[: a.size], a)


@pytest.mark.parametrize("instrument", INSTRUMENTS)
def test_harder_hits_are_louder_and_brighter(instrument: str) -> None:
    hits = [natural(instrument, v) for v in (0.1, 0.3, 0.6, 1.0)]
    levels = [rms(x) for x in hits]
    peaks = [float(np.max(np.abs(x))) for x in hits]
    colours = [centroid(x) for x in hits]
    assert levels == sorted(levels) and levels[-1] > 10 * levels[0]
    assert peaks == sorted(peaks)
    assert colours == sorted(colours) and colours[-1] > 1.1 * colours[0]


def test_velocity_zero_is_silence() -> None:
    for instrument in INSTRUMENTS:
        assert not np.any(render(instrument, 0.0, 0.5, RATE))


def test_energy_sits_where_each_instrument_does() -> None:
    c = {name: centroid(natural(name, 0.9)) for name in INSTRUMENTS}
    assert c["drum"] < 250.0  # the big drum is low
    assert c["cymbal"] > 3000.0  # the hand cymbals are bright
    assert c["drum"] * 10 < c["cymbal"]
    assert c["drum"] < c["gong"] < c["strike"] < c["cymbal"]


def test_the_drum_pitch_drops_after_the_hit() -> None:
    x = natural("drum", 1.0)
    ms = RATE // 1000
    early = peak_hz(x[5 * ms : 45 * ms], 50.0, 300.0)
    late = peak_hz(x[150 * ms : 600 * ms], 50.0, 300.0)
    assert 70.0 < late < 110.0  # the drum's own pitch
    assert early > 1.15 * late


def test_the_gong_rings_long_and_the_strike_is_short() -> None:
    ring = {name: ring_seconds(natural(name, 0.9)) for name in INSTRUMENTS}
    assert ring["strike"] < 0.2
    assert ring["gong"] > 2.5
    assert ring["gong"] > 10 * ring["strike"]
    assert ring["strike"] < ring["cymbal"] < ring["gong"]
    assert ring["drum"] < ring["gong"]


def test_gong_partials_are_inharmonic_and_shimmer() -> None:
    x = natural("gong", 1.0).astype(np.float64)
    spectrum = np.abs(np.fft.rfft(x, 8 * x.size))
    freqs = np.fft.rfftfreq(8 * x.size, 1.0 / RATE)
    band = (freqs > 100.0) & (freqs < 2000.0)
    s, f = spectrum[band], freqs[band]
    local = (s[1:-1] > s[:-2]) & (s[1:-1] > s[2:]) & (s[1:-1] > 0.15 * s.max())
    partials = f[1:-1][local]
    ratios = partials / partials.min()
    off_integer = np.abs(ratios - np.round(ratios)) > 0.1
    assert partials.size >= 4 and np.mean(off_integer) > 0.5, partials
    # the fundamental beats against its twin: its envelope swells and fades, not a plain decay
    n = x.size
    spec = np.fft.fft(x)
    hz = np.fft.fftfreq(n, 1.0 / RATE)
    spec[(hz < 195.0) | (hz > 215.0)] = 0.0  # only the positive band: an analytic signal
    envelope = np.abs(np.fft.ifft(spec))[RATE // 2 : 3 * RATE]
    t = np.arange(envelope.size) / RATE
    fit = np.polyfit(t, np.log(envelope), 1)
    wobble = np.log(envelope) - np.polyval(fit, t)
    assert np.std(wobble) > 0.1


@pytest.mark.parametrize(("instrument", "release"), [("drum", 0.05), ("cymbal", 0.08)])
def test_a_short_hit_is_damped_after_its_length(instrument: str, release: float) -> None:
    held = natural(instrument, 0.8)
    short = render(instrument, 0.8, 0.08, RATE)
    assert short.size <= round((0.08 + RELEASE_SPAN * release) * RATE) < held.size
    np.testing.assert_allclose(short[: RATE // 100], held[: RATE // 100], rtol=1e-5, atol=1e-6)
    tail = slice(int((0.08 + 3 * release) * RATE), short.size)  # e^-3 and less
    assert rms(short[tail]) < 0.05 * rms(held[tail])


def test_a_muted_gong_stops_within_its_release() -> None:
    x = render("gong", 0.9, 0.1, RATE)
    assert ring_seconds(x) < 0.9
    assert ring_seconds(natural("gong", 0.9)) > 2.5


def test_other_rates() -> None:
    a, b = render("drum", 1.0, LONG, 48000), render("drum", 1.0, LONG, 22050)
    assert abs(a.size / 48000 - b.size / 22050) < 1e-3
    assert abs(centroid(a, 48000) - centroid(b, 22050)) < 0.1 * centroid(a, 48000)
    cymbal = render("cymbal", 1.0, LONG, 8000)  # partials above Nyquist are left out
    assert np.all(np.isfinite(cymbal)) and np.max(np.abs(cymbal)) <= 1.0


def test_unknown_instrument_and_bad_rate() -> None:
    with pytest.raises(ValueError, match="unknown instrument 'tuba'"):
        render("tuba", 1.0, 0.1, RATE)
    with pytest.raises(ValueError, match="rate"):
        render("drum", 1.0, 0.1, 0)
    with pytest.raises(ValueError, match="finite"):
        render("drum", float("nan"), 0.1, RATE)
    assert render("drum", 2.0, -1.0, RATE).size == render("drum", 1.0, 0.0, RATE).size
