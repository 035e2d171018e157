"""The drum soundtrack (``rhycap_live.show.soundtrack``): timing, kit mapping, mix, WAV."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

from rhycap_live.core.commands import PlaySettings, play_commands, play_seconds, script_commands
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.drum_notes import HIT_VELOCITY, MUTED_LENGTH, MUTED_VELOCITY
from rhycap_live.core.rhythm import sixteenth_seconds
from rhycap_live.core.script import BEAT_TRACKS, Play
from rhycap_live.formats.play import load_play
from rhycap_live.show import soundtrack
from rhycap_live.show.sounds import render
from rhycap_live.show.soundtrack import (
    LIMIT,
    PAN,
    Sound,
    hit_sounds,
    limit,
    mix,
    pcm16,
    play_sounds,
    samples_for,
)

PLAYS = Path(__file__).resolve().parents[2] / "plays"
RATE = 48000


@pytest.fixture(scope="module")
def sneaking() -> Play:
    return load_play(PLAYS / "sneaking_lion.toml")


@pytest.fixture(scope="module")
def awakes() -> Play:
    return load_play(PLAYS / "lion_awakes.toml")


def onsets(track: NDArray[np.float32], rate: int, floor: float, ratio: float = 3.0) -> list[float]:
    """Onset times (s) found in the audio alone: a 1 ms peak ``ratio`` times above every
    peak of the 12 ms before the previous millisecond, with the sound reaching ``floor`` of
    the track's peak within 20 ms; one onset per 50 ms, placed on the first sample of the
    rise (where the signal first goes 1.5 times above the level before)."""
    mono = track.mean(axis=1) if track.ndim == 2 else track
    hop = rate // 1000
    frames = np.abs(mono[: mono.size // hop * hop]).reshape(-1, hop).max(axis=1)
    n, look, rise = frames.size, 12, 20
    padded = np.concatenate((np.zeros(look + 1), frames))
    before = sliding_window_view(padded, look)[:n].max(axis=1)  # frames k-1-look .. k-2
    after = sliding_window_view(np.concatenate((frames, np.zeros(rise))), rise)[:n].max(axis=1)
    top = frames.max()
    found = (frames > ratio * before) & (frames > 0.02 * top) & (after > floor * top)
    out: list[float] = []
    for k in np.nonzero(found)[0]:
        if out and k / 1000.0 - out[-1] < 0.05:
            continue
        lo = max(0, (k - 1) * hop)
        rising = np.abs(mono[lo : (k + 1) * hop])
        level = max(1.5 * before[k], 0.1 * frames[k])
        out.append((lo + int(np.argmax(rising > level))) / rate)
    return out


def nearest(t: float, times: list[float]) -> float:
    return min(abs(t - x) for x in times)


# -- when things sound ---------------------------------------------------------------------


def test_play_sounds_sit_on_the_beat_columns(sneaking: Play) -> None:
    sounds = play_sounds([sneaking], PlaySettings())
    step = sixteenth_seconds(92.0)
    assert [s.t for s in sounds] == sorted(s.t for s in sounds)
    assert {s.instrument for s in sounds} == set(BEAT_TRACKS)
    for track in BEAT_TRACKS:
        mine = [s for s in sounds if s.instrument == track]
        hits = sneaking.beats[track]
        assert [s.t for s in mine] == pytest.approx([h.column * step for h in hits], abs=1e-12)
        for sound, hit in zip(mine, hits, strict=True):
            if hit.muted:
                assert sound.velocity == pytest.approx(MUTED_VELOCITY / 127)
                assert sound.length_s == pytest.approx(MUTED_LENGTH * step)
            else:
                assert sound.velocity == pytest.approx(HIT_VELOCITY / 127)
                assert sound.length_s == pytest.approx(hit.length * step)
    muted = [s for s in sounds if s.velocity < 0.5]
    assert muted and all(s.instrument == "drum" for s in muted)  # the play's M strokes


@pytest.mark.parametrize("tempo", [None, 120.0])
def test_a_second_play_starts_where_script_commands_starts_it(
    sneaking: Play, awakes: Play, tempo: float | None
) -> None:
    settings = PlaySettings(tempo_bpm=tempo)
    commands, total = script_commands([sneaking, awakes], [0], settings)
    first = len(play_commands(sneaking, 0.0, [0], settings))
    step = sixteenth_seconds(tempo or awakes.tempo_bpm)
    start = commands[first].t - awakes.stance[0].column * step  # where the director has it
    assert start == pytest.approx(play_seconds(sneaking, settings), abs=1e-12)
    sounds = play_sounds([sneaking, awakes], settings)
    second = [s for s in sounds if s.t >= start - 1e-9]
    expected = sorted(start + h.column * step for hits in awakes.beats.values() for h in hits)
    assert [s.t for s in second] == pytest.approx(expected, abs=1e-9)
    assert len(sounds) - len(second) == sum(len(h) for h in sneaking.beats.values())
    assert max(s.t for s in sounds) < total


def test_kit_hits_map_onto_our_instruments() -> None:
    def hit(t: float, note: int, velocity: int) -> HitRecord:
        return HitRecord(t, "kit", 10, note, velocity, None, None)

    hits = [hit(0.5, 38, 127), hit(0.1, 36, 127), hit(0.2, 45, 64), hit(0.3, 37, 100),
            hit(0.4, 52, 127), hit(0.6, 49, 127), hit(0.7, 42, 127), hit(0.8, 51, 127),
            hit(0.9, 56, 127), hit(1.0, 36, 0)]  # fmt: skip
    sounds = hit_sounds(hits)
    assert [s.t for s in sounds] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    by_t = {s.t: s for s in sounds}
    assert [by_t[t].instrument for t in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)] == [
        "drum", "drum", "strike", "gong", "strike", "cymbal", "cymbal", "cymbal",
    ]  # fmt: skip
    assert by_t[0.1].velocity == pytest.approx(1.0)
    assert by_t[0.2].velocity == pytest.approx(64 / 127)
    crash, hat, ride = by_t[0.6], by_t[0.7], by_t[0.8]
    assert hat.velocity < crash.velocity and hat.length_s < crash.length_s
    assert ride.velocity < crash.velocity
    assert 0.9 not in by_t and 1.0 not in by_t  # a cowbell and a velocity-0 note are silent


# -- the mix -------------------------------------------------------------------------------


def test_samples_for_is_the_ceiling() -> None:
    assert samples_for(2.0, 48000) == 96000
    assert samples_for(1.0 / 3.0, 48000) == 16000
    assert samples_for(1e-7, 48000) == 1
    assert samples_for(0.0, 48000) == 0
    assert samples_for(10.5 / 48000, 48000) == 11


def test_a_sound_starts_on_its_exact_sample() -> None:
    t = 0.50030625  # 24014.7 samples: round, not truncate
    track = mix([Sound(t, "strike", 0.75, 0.1)], 1.0, RATE)  # 0.75: on a velocity level
    assert track.shape == (RATE, 2) and track.dtype == np.float32
    start = round(t * RATE)
    mono = render("strike", 0.75, 0.1, RATE)
    angle = (PAN["strike"] + 1.0) * math.pi / 4.0
    assert not np.any(track[:start])
    np.testing.assert_allclose(
        track[start : start + mono.size, 0], mono * math.cos(angle), atol=1e-7
    )
    np.testing.assert_allclose(
        track[start : start + mono.size, 1], mono * math.sin(angle), atol=1e-7
    )
    assert not np.any(track[start + mono.size :])


def test_sounds_outside_the_track_are_cut() -> None:
    track = mix([Sound(-0.01, "drum", 1.0, 0.5), Sound(0.99, "gong", 1.0, 3.0)], 1.0, RATE)
    assert track.shape == (RATE, 2)
    drum = render("drum", 1.0, 0.5, RATE)
    assert np.abs(track[0, 0] - drum[480] * math.cos(math.pi / 4)) < 1e-6
    assert np.any(track[-100:])
    assert not mix([Sound(2.0, "drum", 1.0, 0.5)], 1.0, RATE).any()


def test_instruments_are_panned_apart() -> None:
    def balance(instrument: str) -> float:
        track = mix([Sound(0.0, instrument, 1.0, 0.5)], 0.6, RATE).astype(np.float64)
        left, right = np.sum(track[:, 0] ** 2), np.sum(track[:, 1] ** 2)
        return float((right - left) / (right + left))

    assert abs(balance("drum")) < 1e-6  # in the middle
    assert balance("gong") < -0.2 and balance("cymbal") > 0.2
    assert balance("gong") < balance("strike") < balance("cymbal")


def test_drum_onsets_from_the_audio_fall_on_the_b_columns(sneaking: Play) -> None:
    step = sixteenth_seconds(sneaking.tempo_bpm)
    drums = [s for s in play_sounds([sneaking], PlaySettings()) if s.instrument == "drum"]
    track = mix(drums, play_seconds(sneaking, PlaySettings()) + 1.0, RATE)
    b_times = [h.column * step for h in sneaking.beats["drum"] if not h.muted]
    found = onsets(track, RATE, floor=0.5)
    assert len(found) == len(b_times)  # the quiet M strokes are not strong onsets
    assert np.max(np.abs(np.array(found) - b_times)) < 0.002
    # at a lower floor the M strokes are there too (those not masked by a B still held)
    soft = onsets(track, RATE, floor=0.05)
    hits = sneaking.beats["drum"]
    clear = [h.column * step for prev, h in itertools.pairwise(hits)
             if h.muted and h.column >= prev.column + prev.length + 1]  # fmt: skip
    assert len(clear) >= 5 and all(nearest(t, soft) < 0.002 for t in clear)
    assert len(soft) <= len(hits)


def test_the_whole_mix_has_its_onsets_on_the_grid(sneaking: Play) -> None:
    step = sixteenth_seconds(sneaking.tempo_bpm)
    track = mix(play_sounds([sneaking], PlaySettings()), play_seconds(sneaking, PlaySettings()))
    assert np.max(np.abs(track)) <= LIMIT
    found = onsets(track, RATE, floor=0.3, ratio=2.0)
    b_times = [h.column * step for h in sneaking.beats["drum"] if not h.muted]
    every_hit = [h.column * step for hits in sneaking.beats.values() for h in hits]
    assert all(nearest(t, found) < 0.002 for t in b_times)
    assert all(nearest(t, every_hit) < 0.002 for t in found)


def test_many_overlapping_hits_never_clip() -> None:
    pile = [Sound(0.5 + 0.0001 * i, name, 1.0, 3.0) for i in range(15) for name in BEAT_TRACKS]
    alone = Sound(7.0, "drum", 0.5, 0.5)
    track = mix([*pile, alone], 8.0, RATE)
    raw = mix([Sound(0.5, "drum", 1.0, 3.0)], 8.0, RATE)
    assert np.max(np.abs(track)) <= LIMIT
    assert np.max(np.abs(track)) > 0.9 * LIMIT  # limited, not silenced
    near = np.abs(track) > LIMIT - 1e-4
    assert np.mean(near) < 1e-4  # a few peaks touch the ceiling: no flat-topped clipping
    # far from the pile the limiter lets go: the lone hit is as it is mixed alone
    np.testing.assert_array_equal(track[: RATE // 4], 0.0)
    by_itself = mix([alone], 8.0, RATE)
    np.testing.assert_allclose(track[7 * RATE :], by_itself[7 * RATE :], atol=1e-6)
    assert np.max(np.abs(raw)) < LIMIT  # one hit alone is never touched
    np.testing.assert_array_equal(raw, mix([Sound(0.5, "drum", 1.0, 3.0)], 8.0, RATE))


def test_the_limiter_gain_is_smooth() -> None:
    t = np.arange(RATE) / RATE
    tone = np.where(t > 0.5, 3.0, 0.3) * np.sin(2 * np.pi * 220 * t)
    track = np.stack([tone, tone], axis=1).astype(np.float32)
    out = limit(track)
    assert np.max(np.abs(out)) <= LIMIT
    np.testing.assert_allclose(out[: RATE // 4], track[: RATE // 4])  # quiet part untouched
    gain = np.abs(out[:, 0]) / np.maximum(np.abs(track[:, 0]), 1e-9)
    steady = gain[int(0.6 * RATE) :][np.abs(track[int(0.6 * RATE) :, 0]) > 0.5]
    assert np.ptp(steady) < 0.02 and steady.mean() == pytest.approx(LIMIT / 3.0, rel=0.02)
    np.testing.assert_array_equal(limit(track[:100]), track[:100])


def counted(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, float, float]]:
    """The renders ``mix`` asks for from now on."""
    calls: list[tuple[str, float, float]] = []

    def counting(
        instrument: str, velocity: float, length_s: float, rate: int
    ) -> NDArray[np.float32]:
        calls.append((instrument, velocity, length_s))
        return render(instrument, velocity, length_s, rate)

    monkeypatch.setattr(soundtrack, "render", counting)
    return calls


def test_renders_are_cached_across_a_long_session(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = counted(monkeypatch)
    kinds = [("drum", 0.123, 0.321), ("strike", 0.456, 0.0543), ("cymbal", 0.789, 0.21)]
    session = [Sound(0.05 * i, *kinds[i % 3]) for i in range(1200)]  # a minute of hits
    track = mix(session, 61.0, RATE)
    assert len(calls) == 3
    assert np.any(track[-RATE:])


def test_every_velocity_of_a_live_kit_is_heard(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = counted(monkeypatch)
    hits = [HitRecord(0.4 * (k - 1), "kit", 10, 38, k, None, None) for k in range(1, 128)]
    track = mix(hit_sounds(hits), 0.4 * 128, RATE)
    assert len(calls) <= soundtrack.VELOCITY_LEVELS  # a few renders for 127 velocities
    hop = int(0.4 * RATE)
    peaks = np.abs(track[: 127 * hop]).reshape(127, hop, 2).max(axis=(1, 2))
    assert np.all(np.diff(peaks) > 0)  # and each velocity is louder than the one below
    expected = (np.arange(1, 128) / 127.0) ** 1.5
    np.testing.assert_allclose(peaks / peaks[-1], expected / expected[-1], rtol=0.02)


def test_unknown_instruments_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown instrument 'tuba'"):
        mix([Sound(0.0, "tuba", 1.0, 0.1)], 1.0, RATE)


# -- PCM -----------------------------------------------------------------------------------


def test_pcm16_rounds_and_clips_to_16_bits() -> None:
    samples = np.array([[0.0, 0.5], [-0.5, 1.0], [1.5, -2.0], [0.25, -0.25]], dtype=np.float32)
    data = pcm16(samples)
    assert data.dtype == np.dtype("<i2") and data.shape == (4, 2)
    expected = [[0, 16384], [-16384, 32767], [32767, -32767], [8192, -8192]]
    np.testing.assert_array_equal(data, expected)
    np.testing.assert_array_equal(pcm16(samples[:, 0]), [0, -16384, 32767, 8192])
