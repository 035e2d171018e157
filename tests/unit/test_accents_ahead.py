"""Solving a frame's accents in the wait before it (``Director.accents_ahead``, with the
hits the live loop has polled so far): the frame takes those poses when the accents it
finds due are the ones guessed, solves them itself when they are not, and the frames are
the same bit for bit either way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_director_ahead import FPS, assert_same, troupe
from test_run_live import live_run

from rhycap_live.app import RunOptions
from rhycap_live.core.commands import AccentCommand
from rhycap_live.core.director import Director, Frame

#: Frame -> the accents its hits bring: one lion, two lions at once, a lion twice.
HITS = {
    20: [AccentCommand(19.5 / FPS, 0, 0, 0.8, 0.1)],
    31: [
        AccentCommand(30.2 / FPS, 1, 1, 0.5, 0.1, -1.0),
        AccentCommand(30.7 / FPS, 3, 2, 1.0, 0.1),
    ],
    45: [AccentCommand(44.1 / FPS, 2, 3, 0.9, 0.1), AccentCommand(44.6 / FPS, 2, 0, 0.4, 0.1)],
    46: [AccentCommand(45.3 / FPS, 0, 2, 0.7, 0.1)],
}


def run(guess: str) -> tuple[list[Frame], Director]:
    """60 frames with ``HITS`` scheduled in their frame (after its prepare, as the live
    loop's poll does); before that, in the wait, the director is told nothing ("none"),
    the hits as they come ("right"), a hit short ("short"), or a hit sized wrong ("wrong")."""
    director = troupe()
    frames = []
    for k in range(60):
        t = k / FPS
        director.prepare(t)
        hits = HITS.get(k, [])
        if guess == "right":
            director.accents_ahead(hits)
        elif guess == "short":
            director.accents_ahead(hits[:-1])
        elif guess == "wrong" and hits:
            last = hits[-1]
            director.accents_ahead([*hits[:-1], AccentCommand(last.t, last.lion, 0, 0.1, 0.1)])
        director.schedule(hits)
        frames.append(director.advance(t))
    return frames, director


def test_accents_solved_ahead_give_the_frames_the_frame_would_solve() -> None:
    plain, director = run("none")
    assert director.accents_taken_ahead == 0
    for guess, taken in (("right", len(HITS)), ("short", 0), ("wrong", 0)):
        frames, director = run(guess)
        assert_same(frames, plain)
        assert director.accents_taken_ahead == taken
    # the accents do show: those frames differ from a run without hits
    quiet = troupe()
    for k in range(21):
        q = quiet.advance(k / FPS)
    assert not np.array_equal(q.poses.positions, plain[20].poses.positions)


def test_an_accent_scheduled_before_the_guess_counts_in_it() -> None:
    """Accents scheduled with the frame's prepare (hits polled in the frame before, due
    now) are in the guess too, ranked before the coming ones as ``advance`` takes them."""
    director = troupe()
    early = AccentCommand(9.9 / FPS, 1, 2, 0.6, 0.1)
    coming = AccentCommand(9.9 / FPS, 1, 0, 0.9, 0.1)  # the same instant: order matters
    for k in range(10):
        director.advance(k / FPS)
    director.schedule([early])
    director.prepare(10 / FPS)
    director.accents_ahead([coming])
    director.schedule([coming])
    ahead = director.advance(10 / FPS)
    assert director.accents_taken_ahead == 1
    other = troupe()
    for k in range(10):
        other.advance(k / FPS)
    other.schedule([early])
    other.prepare(10 / FPS)
    other.schedule([coming])
    assert_same([ahead], [other.advance(10 / FPS)])


def test_the_live_loop_solves_accents_in_the_wait_and_the_trace_bytes_stay(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``live`` on a fake port and a stepped wall clock: the loop polls the port while it
    waits and solves the accents of what came; the trace is the same, byte for byte, as
    when it does not."""
    taken: list[int] = []
    advance = Director.advance

    def counted(self: Director, t: float) -> Frame:
        frame = advance(self, t)
        taken[:] = [self.accents_taken_ahead]
        return frame

    monkeypatch.setattr(Director, "advance", counted)
    ahead = tmp_path / "ahead.jsonl"
    live_run(RunOptions(seconds=4.0, trace=ahead))
    assert taken[0] >= 6  # most of the 12 hits came in a wait
    monkeypatch.setattr(Director, "accents_ahead", lambda self, coming, wait=0.0: None)
    plain = tmp_path / "plain.jsonl"
    live_run(RunOptions(seconds=4.0, trace=plain))
    assert taken[0] == 0
    assert ahead.read_bytes() == plain.read_bytes()
