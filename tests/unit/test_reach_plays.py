"""Issue 12: the bundled plays never ask a limb for more than it reaches, at any run-time
exaggeration and timing; a script that really asks too much is still flagged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rhycap_live.app import RunOptions, replay
from rhycap_live.cli import _report
from rhycap_live.core.commands import PlaySettings, play_commands, play_seconds
from rhycap_live.core.director import Director, LionStart
from rhycap_live.core.events import MidiEvent
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.play import load_play
from rhycap_live.formats.smf import Recording

PLAY_FILES = sorted((Path(__file__).resolve().parents[2] / "plays").glob("*.toml"))
LEVELS = (0.0, 0.5, 1.0)
FPS = 30


def test_no_bundled_play_clamps_a_limb_at_any_exaggeration_or_timing() -> None:
    """Every bundled play under every (exaggeration, timing) of 0, 0.5 and 1: one lion each
    (lions off a stage never meet, and a lion of a troupe moves bit for bit as alone), all
    solved in one troupe, sampled at 30 fps (the clamps this issue found lasted 2 to 20
    frames at 60 fps); no limb of any dancer is clamped."""
    plays = [load_play(path) for path in PLAY_FILES]
    runs = [
        (play, PlaySettings(ex=ex, timing=tm)) for play in plays for ex in LEVELS for tm in LEVELS
    ]
    director = Director([LionStart(0.0, 0.0)] * len(runs))
    commands = [c for k, (play, s) in enumerate(runs) for c in play_commands(play, 0.0, [k], s)]
    director.schedule(commands)
    total = max(play_seconds(play, s) for play, s in runs)
    clamped = np.zeros((len(runs), 2, 4), dtype=np.int_)
    for k in range(int(np.ceil(total * FPS)) + 1):
        poses = director.advance(k / FPS).poses
        clamped += poses.clamped.reshape(len(runs), 2, 4)
    bad = [
        f"{PLAY_FILES[i // 9].stem} ex={runs[i][1].ex} timing={runs[i][1].timing}: {clamped[i]}"
        for i in np.flatnonzero(clamped.sum(axis=(1, 2)))
    ]
    assert not bad, "\n".join(bad)


def test_a_drummer_who_really_asks_too_much_still_gets_the_note(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A roll of full-force rim shots (push up, at full exaggeration and full accent), 40
    a second for 4 s: the head dancer's wrists are asked past their range, the run counts
    the frames and the command line prints its note."""
    rate, seconds = 40, 4.0
    events = []
    for i in range(int(rate * seconds)):
        t = i / rate
        events.append(MidiEvent(t, "roll", "note_on", 10, 40, 127))
        events.append(MidiEvent(t + 0.5 / rate, "roll", "note_off", 10, 40, 0))
    roll = Recording(tuple(events), ((0.0, 120.0),), seconds, "roll.mid")
    summary = replay(roll, default_mapping(), RunOptions(settings=PlaySettings(accent=1.0)))
    assert summary.clamped_frames > 0
    _report(summary)
    assert f"note: {summary.clamped_frames} frames had a limb target out of reach" in (
        capsys.readouterr().out
    )
