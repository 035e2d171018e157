"""`rhycap-live play --stage/--goal` end to end: stage header, plan lines, refusals, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_cli_play import PLAYS, read_lines, run_cli

pytestmark = pytest.mark.integration

STAGES = PLAYS / "stages"
WALK = PLAYS / "procession.toml"


def test_stage_header_and_plans(tmp_path: Path) -> None:
    trace = tmp_path / "court.jsonl"
    result = run_cli("play", WALK, "--headless", "--stage", STAGES / "courtyard.toml",
                     "--trace", trace, "--seconds", "12")  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = read_lines(trace)
    stage = lines[0]["stage"]
    assert stage["radius"] == pytest.approx(0.45)
    assert {next(iter(o)) for o in stage["obstacles"]} == {"circle", "box", "polygon"}
    assert len(stage["bounds"]) == 4 and stage["lions"][0]["goal"] is not None
    plans = [line for line in lines if line["type"] == "plan"]
    assert plans[0]["t"] == 0 and plans[0]["lion"] == 0 and plans[0]["path"]
    # the goal keys fire: later plans go to other goals
    assert len({tuple(p["goal"]) for p in plans}) >= 2
    # plan lines come before the frame of their time
    t_frame = -1.0
    for line in lines[1:]:
        if line["type"] == "frame":
            t_frame = line["t"]
        elif line["type"] == "plan":
            assert line["t"] > t_frame - 1e-9


def test_stage_trace_is_byte_identical(tmp_path: Path) -> None:
    traces = [tmp_path / "a.jsonl", tmp_path / "b.jsonl"]
    for trace in traces:
        result = run_cli("play", WALK, "--headless", "--stage", STAGES / "troupe.toml",
                         "--trace", trace, "--seconds", "10")  # fmt: skip
        assert result.returncode == 0, result.stderr
    assert traces[0].read_bytes() == traces[1].read_bytes()


def test_walled_off_goal_is_reported(tmp_path: Path) -> None:
    trace = tmp_path / "maze.jsonl"
    result = run_cli("play", WALK, "--headless", "--stage", STAGES / "maze.toml",
                     "--trace", trace, "--seconds", "4")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "planner: t=0.00s lion 0: no path" in result.stdout
    plan = next(line for line in read_lines(trace) if line["type"] == "plan")
    assert plan["path"] is None and "walled off" in plan["reason"]


def test_a_gap_narrower_than_the_lion_is_reported(tmp_path: Path) -> None:
    """A wall with a 1.2 m gap: a dancer (0.9 m) would squeeze through, the lion (1.5 m)
    cannot. The plan line says why; the header gives the room the planner keeps."""
    stage = tmp_path / "gap.toml"
    stage.write_text(
        "bounds = [-4.0, -5.0, 4.0, 5.0]\ncell = 0.05\n"
        "[[obstacle]]\nbox = [-4.0, -0.3, -0.6, 0.3]\n"
        "[[obstacle]]\nbox = [0.6, -0.3, 4.0, 0.3]\n"
        "[[lion]]\nstart = [0.0, -3.5, 0.0]\ngoal = [0.0, 3.6]\n"
    )
    trace = tmp_path / "gap.jsonl"
    result = run_cli("play", WALK, "--headless", "--stage", stage, "--trace", trace,
                     "--seconds", "3")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "planner: t=0.00s lion 0: no path: the lion cannot fit" in result.stdout
    lines = read_lines(trace)
    assert lines[0]["stage"]["clearance"] == pytest.approx(0.75)
    plan = next(line for line in lines if line["type"] == "plan")
    assert plan["path"] is None
    assert "narrower than the 1.5 m the lion needs" in plan["reason"], plan["reason"]


def test_goal_option_on_an_open_stage(tmp_path: Path) -> None:
    trace = tmp_path / "goal.jsonl"
    result = run_cli("play", WALK, "--headless", "--goal", "1.5,3", "--trace", trace)
    assert result.returncode == 0, result.stderr
    lines = read_lines(trace)
    assert lines[0]["stage"]["lions"][0]["goal"] == [1.5, 3.0]
    frames = [line for line in lines if line["type"] == "frame"]
    head = np.array([f["joints"][0][0] for f in frames])[:, [0, 2]]
    assert np.linalg.norm(head - [1.5, 3.0], axis=1).min() < 0.5


def test_goal_inside_an_obstacle_is_refused_not_moved(tmp_path: Path) -> None:
    stage = tmp_path / "rock.toml"
    stage.write_text("bounds = [-4, -4, 4, 4]\n[[obstacle]]\ncircle = [0, 2, 1]\n"
                     "[[lion]]\nstart = [0, -2, 0]\ngoal = [0, 2]\n")  # fmt: skip
    trace = tmp_path / "rock.jsonl"
    result = run_cli("play", WALK, "--headless", "--stage", stage, "--trace", trace,
                     "--seconds", "2")  # fmt: skip
    assert result.returncode == 0, result.stderr
    plan = next(line for line in read_lines(trace) if line["type"] == "plan")
    assert plan["goal"] == [0, 2] and plan["path"] is None
    assert "obstacle" in plan["reason"]


@pytest.mark.parametrize(
    ("stage_text", "args", "expected"),
    [
        ("bounds = [-4, -4, 4, 4]\n[[lion]]\nstart = [0, 9, 0]\n", [], "1.start"),
        ("bounds = [-4, -4, 4, 4]\nwalls = 3\n", [], "unknown key"),
        ("bounds = [-4, -4, 4]\n", [], "bounds"),
        (None, ["--goal", "3"], "--goal"),
        (None, ["--stage", "nowhere.toml"], "nowhere.toml"),
    ],
)
def test_bad_stage_input_is_one_line_exit_2(
    tmp_path: Path, stage_text: str | None, args: list[str], expected: str
) -> None:
    extra = list(args)
    if stage_text is not None:
        stage = tmp_path / "bad.toml"
        stage.write_text(stage_text)
        extra += ["--stage", str(stage)]
    result = run_cli("play", WALK, "--headless", *extra)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith("rhycap-live: error: ") and expected in lines[0]


def test_play_with_its_own_stage_table(tmp_path: Path) -> None:
    play = tmp_path / "staged.toml"
    play.write_text(WALK.read_text() + "\n[stage]\nbounds = [-5, -5, 5, 5]\n"
                    "[[stage.lion]]\nstart = [0, -3, 0]\ngoal = [2, 3]\n")  # fmt: skip
    trace = tmp_path / "staged.jsonl"
    result = run_cli("play", play, "--headless", "--trace", trace, "--seconds", "2")
    assert result.returncode == 0, result.stderr
    header = json.loads(trace.read_text().splitlines()[0])
    assert header["stage"]["lions"][0]["goal"] == [2, 3]
