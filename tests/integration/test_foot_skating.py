"""No foot skating on the bundled plays, at 30, 60 and 120 fps (issue 12).

Each play is run alone, headless, with a trace, and scored as ``rhycap-live score`` scores it
(``docs/score.md``: an ankle within 1 cm of its lowest height on both frames of a pair is
planted; its horizontal speed over the pair is the skating).

The tolerances: a planted foot that does not move gives exactly the same rounded numbers in
every frame (the trace rounds positions to 10 µm), so 0. Rounding alone could make at most
``sqrt(2) * 10 µm`` a frame, 1.7 mm/s at 120 fps; the worst allowed, 0.05 m/s, is thirty
times that and six times below the smallest slide the score found (0.3 m/s, in a Groove
replay); the mean allowed, 1 mm/s, is the bench's target (``bench.score``). The triangle
step's sweep that slid the foot along the floor made 5.8 to 17.7 m/s on three of these plays.

A Groove session replayed through the default mapping (skipped where the data is absent)
checks the same of a drummer's steps: ``91_neworleans-funk_93`` skated most on the old code
(16.5 mm/s mean, 17.8 m/s worst), all of it in triangle steps. Three other sessions keep
slides of 0.28 to 0.74 m/s where the tail's free leg is out of reach and the IK pulls its
ankle off the floor (limb reach, not this step), so they are not asserted here.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from play_runs import FPS, PLAYS, play_run

from rhycap_live.app import RunOptions, replay
from rhycap_live.bench.score import TARGET_SKATE_MPS
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.smf import load_midi
from rhycap_live.scoring import score_run, score_trace

pytestmark = pytest.mark.integration

WORST_SKATE_MPS = 0.05
GROOVE = Path(__file__).resolve().parents[3] / "shared" / "data" / "groove"
FUNK = GROOVE / "drummer7" / "session3" / "91_neworleans-funk_93_beat_4-4.mid"


@pytest.mark.parametrize("fps", FPS)
@pytest.mark.parametrize("name", PLAYS)
def test_a_planted_foot_does_not_slide(name: str, fps: float) -> None:
    score = score_run(play_run(name, fps))
    assert score.planted_share > 0.5  # the feet are on the floor most of the time
    assert score.foot_skate_mean_mps < TARGET_SKATE_MPS, score.lines()
    assert score.foot_skate_max_mps < WORST_SKATE_MPS, score.lines()


def test_a_drummers_triangle_steps_do_not_slide(tmp_path: Path) -> None:
    if not FUNK.exists():
        pytest.skip(f"the Groove MIDI excerpt is not beside the checkout ({GROOVE})")
    trace = tmp_path / "funk.jsonl"
    replay(load_midi(FUNK), default_mapping(), RunOptions(fps=60.0, trace=trace))
    score = score_trace(trace)
    assert score.planted_share > 0.5
    assert score.foot_skate_mean_mps < TARGET_SKATE_MPS, score.lines()
    assert score.foot_skate_max_mps < WORST_SKATE_MPS, score.lines()
