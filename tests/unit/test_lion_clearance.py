"""The whole lion keeps its clearance on a stage, frame by frame: both dancers' pelvises and
the cloth between them keep the dancer radius (less 2 cm) from every obstacle, the stage
edge and every other lion's dancers; the costume and the lion head never enter a prop; a
gap narrower than the lion is reported, not squeezed through (issue 12, part 1).

Each stage is danced with the procession play (repeated) at 30 fps through the director
the CLI builds (``app.build_director``), and the lion's mesh is skinned on the CPU as the
window's shader skins it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from rhycap_live.app import build_director, goal_commands
from rhycap_live.core.body import adult
from rhycap_live.core.clearance import lion_gaps, pelvis_room, spine_room
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.navigation import PlanRecord
from rhycap_live.core.stage import Box, Circle, LionSpec, Stage
from rhycap_live.formats.play import load_play
from rhycap_live.formats.stage import load_stage
from rhycap_live.scene.footprint import CLOTH, DANCERS, HEAD, lion_parts, lion_vertices, prop_depth

REPO = Path(__file__).resolve().parents[2]
BODY = adult()
R = BODY.radius
#: What the issue allows a pelvis (and the cloth's line) to come inside the dancer radius.
SLACK = 0.02
FPS = 30


@dataclass
class Danced:
    """A stage danced: every frame's pelvises ``(F, D, 2)``, the lions' worst prop depth per
    part ``(3,)`` (dancers, lion head, costume), and the plans made."""

    pelvis: np.ndarray
    depth: np.ndarray
    plans: list[PlanRecord]


def dance(stage: Stage, seconds: float) -> Danced:
    play = load_play(REPO / "plays" / "procession.toml")
    director = build_director(stage)
    commands, _ = script_commands([play] * 12, range(director.lions), PlaySettings())
    director.schedule(commands)
    director.schedule(goal_commands(stage, lambda beat: beat * 60.0 / play.tempo_bpm))
    parts = lion_parts(BODY)
    pelvis, plans = [], []
    depth = np.zeros(3)
    for k in range(int(seconds * FPS) + 1):
        frame = director.advance(k / FPS)
        pelvis.append(frame.poses.positions[:, 0][:, [0, 2]])
        plans.extend(frame.plans)
        inside = prop_depth(stage, lion_vertices(parts, frame.poses, frame.t))  # (L, V)
        for part in (DANCERS, HEAD, CLOTH):
            depth[part] = max(depth[part], float(inside[:, parts.part == part].max()))
    return Danced(np.array(pelvis), depth, plans)


def assert_clear(run: Danced, stage: Stage) -> None:
    room = pelvis_room(run.pelvis, stage.clearance)
    worst = np.unravel_index(int(np.argmin(room)), room.shape)
    assert room.min() >= R - SLACK, f"dancer {worst[1]} at frame {worst[0]}: {room.min():.3f} m"
    assert spine_room(run.pelvis, stage.clearance).min() >= R - SLACK
    gaps = lion_gaps(run.pelvis)
    assert gaps.min() >= R - SLACK, f"{gaps.min():.3f} m between two lions' dancers"
    assert run.depth[CLOTH] == 0.0, f"the costume {run.depth[CLOTH] * 100:.1f} cm into a prop"
    assert run.depth[HEAD] == 0.0, f"the lion head {run.depth[HEAD] * 100:.1f} cm into a prop"
    assert run.depth[DANCERS] <= SLACK, f"a foot {run.depth[DANCERS] * 100:.1f} cm into a prop"


def walled(*obstacles: Box | Circle, start=(0.0, -3.5, 0.0), goal=(0.0, 3.6)) -> Stage:
    return Stage((-4.0, -5.0, 4.0, 5.0), 0.05, obstacles, (LionSpec(start, goal),))


#: The issue's stage: a 1 m disc in the way of a lion walking north.
DISC = walled(Circle(0.0, 0.0, 1.0), start=(0.3, -3.5, 0.0))
#: A wall from the west edge to x = 1.5 between the start and the goal, both on its west
#: side: the lion rounds its east end in a hairpin (two tight corners).
HAIRPIN = walled(Box(-4.0, -0.4, 1.5, 0.4), start=(-2.0, -3.5, 0.0), goal=(-2.0, 3.6))
#: A corridor 1.8 m wide and 3 m long: the lion (1.5 m) walks through it.
CORRIDOR = walled(Box(-4.0, -1.5, -0.9, 1.5), Box(0.9, -1.5, 4.0, 1.5))
#: A gap 1.2 m wide: one dancer (0.9 m) would squeeze through, the lion (1.5 m) cannot.
GAP = walled(Box(-4.0, -0.3, -0.6, 0.3), Box(0.6, -0.3, 4.0, 0.3))


@pytest.mark.parametrize(
    ("stage", "seconds"),
    [(DISC, 25.0), (HAIRPIN, 40.0), (CORRIDOR, 25.0)],
    ids=["disc", "hairpin", "corridor"],
)
def test_the_lion_rounds_obstacles_with_room_to_spare(stage: Stage, seconds: float) -> None:
    run = dance(stage, seconds)
    assert_clear(run, stage)
    goal = np.array(stage.lions[0].goal)
    assert np.linalg.norm(run.pelvis[-1, 0] - goal) < 0.5, "the lion got to the goal"


@pytest.mark.parametrize("name", ["courtyard", "temple", "troupe"])
def test_the_bundled_stages_keep_the_whole_lion_clear(name: str) -> None:
    stage = load_stage(REPO / "plays" / "stages" / f"{name}.toml")
    run = dance(stage, 40.0)
    assert_clear(run, stage)


def test_a_gap_narrower_than_the_lion_is_reported_not_squeezed_through() -> None:
    run = dance(GAP, 12.0)
    reasons = [p.reason for p in run.plans]
    assert reasons and all(r is not None and "the lion cannot fit" in r for r in reasons)
    assert "1.5 m the lion needs" in reasons[0], reasons[0]
    # the lion never stepped into the gap: every pelvis stayed south of the wall
    assert run.pelvis[:, :, 1].max() < -0.3 - R + SLACK
    assert_clear(run, GAP)


def test_a_goal_walled_off_for_a_dancer_too_says_so() -> None:
    """Where not even one dancer would pass, the reason is the wall, not the lion's size."""
    closed = walled(Box(-4.0, -0.3, 4.0, 0.3))
    run = dance(closed, 2.0)
    assert [p.reason for p in run.plans] == ["no path: the goal is walled off from the start"]
