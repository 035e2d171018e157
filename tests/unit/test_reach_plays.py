"""Issue 12: the bundled plays never ask a limb for more than it reaches, at any run-time
exaggeration and timing; a script that really asks too much is still flagged."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pytest

from rhycap_live.cli import _report
from rhycap_live.core.accent import JAW
from rhycap_live.core.commands import AccentCommand, PlaySettings, play_commands, play_seconds
from rhycap_live.core.director import Director, LionStart
from rhycap_live.formats.play import load_play, parse_play
from rhycap_live.run.loop import RunSummary

PLAY_FILES = sorted((Path(__file__).resolve().parents[2] / "plays").glob("*.toml"))
LEVELS = (0.0, 0.5, 1.0)
FPS = 30
PUSH_AND_SHAKE = "2198 - - - - - - - 4198 - - - - - - -"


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
    """A full push-up and a full shake, two beats each, under a flood of full-size snare
    accents, 50 a second (each pushes the lion head out 4 cm; eight stack at once): the
    head is pushed past the reach of the head dancer's arms. The run counts those frames
    (every frame at 60 fps) and the command line prints its note."""
    play = parse_play(f'tempo = 120\n[action]\ngesture = "{PUSH_AND_SHAKE}"\n', "push.toml")
    director = Director([LionStart(0.0, 0.0)])
    director.schedule(play_commands(play, 0.0, [0], PlaySettings(ex=1.0)))
    director.schedule([AccentCommand(0.02 * i, 0, JAW, 1.0, 0.25) for i in range(200)])
    summary = RunSummary()
    for k in range(int(4.5 * 60)):
        summary.add(director.advance(k / 60), ())
    assert summary.clamped_frames > 0
    _report(summary)
    out = capsys.readouterr().out
    assert f"note: {summary.clamped_frames} frames had a limb target out of reach" in out


def test_the_same_push_up_under_a_drummers_accents_is_within_reach() -> None:
    """The same gestures under full-size snare accents on every sixteenth (8 a second) ask
    nothing the arms cannot do."""
    play = parse_play(f'tempo = 120\n[action]\ngesture = "{PUSH_AND_SHAKE}"\n', "push.toml")
    director = Director([LionStart(0.0, 0.0)])
    director.schedule(play_commands(play, 0.0, [0], PlaySettings(ex=1.0)))
    director.schedule([AccentCommand(0.125 * i, 0, JAW, 1.0, 0.25) for i in range(32)])
    for k in range(int(4.5 * 60)):
        assert not director.advance(k / 60).poses.clamped.any()


STAGES = Path(__file__).resolve().parents[2] / "plays" / "stages"


@pytest.mark.parametrize("stage_name", ["courtyard", "temple", "troupe"])
def test_no_bundled_play_clamps_a_limb_on_a_bundled_stage(stage_name: str) -> None:
    """Every bundled play on the bundled stages the lions walk (the maze walls its goal
    off), as ``rhycap-live play --stage`` runs it, sampled at 30 fps: no limb clamped. On
    the troupe stage a head dancer's stance swayed back into his tail dancer, whose elbow
    folded shut and whose hand turned past its wrist (21 frames at 60 fps)."""
    from rhycap_live.app import build_director, goal_commands
    from rhycap_live.core.commands import beats_to_seconds, script_commands
    from rhycap_live.formats.stage import load_stage

    stage = load_stage(STAGES / f"{stage_name}.toml")
    bad = []
    for path in PLAY_FILES:
        play = load_play(path)
        settings = PlaySettings()
        director = build_director(stage)
        commands, total = script_commands([play], range(director.lions), settings)
        director.schedule(commands)
        director.schedule(goal_commands(stage, partial(beats_to_seconds, [play], settings)))
        for k in range(int(np.ceil(total * FPS)) + 1):
            clamped = director.advance(k / FPS).poses.clamped
            if clamped.any():
                bad.append(f"{path.stem} t={k / FPS:.3f}: dancers {np.flatnonzero(clamped.any(1))}")
    assert not bad, "\n".join(bad[:20])
