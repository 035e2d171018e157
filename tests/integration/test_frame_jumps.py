"""No joint jumps between two frames on the bundled plays, at 30, 60 and 120 fps (issue 12).

What "a jump" means here (``core.smoothness.frame_jumps``): a joint may move between two
consecutive frames ``dt`` apart by at most ``1.5 * v * dt + 0.5 mm``, ``v`` the action's own
peak speed of that joint: the largest speed of the joint over the smooth interior of the
dancer's actions running then (the frame pairs that lie wholly inside an action; at an
action switch both actions count; between actions the dancer holds still and only the
0.5 mm floor is allowed, which covers the trace's 10 µm rounding many times over).

Why the speed is measured on the 120 fps run: the engine's pose at ``t`` is a function of
``t`` alone (commands start at their own times, not at frames), so the actions are the same
at every frame rate, and 120 fps samples their speed finely. At 30 fps the action phase of a
quick step lasts two frames, which see only the edge of its speed peak: against the 30 fps
run's own interior the worst step is 3.3 times the speed's (the tail dancer of
``lion_awakes`` steps 0.19 m in 40 ms), a sampling effect, not a jump; against the 120 fps
speeds no step of any run exceeds 1.0 times (plus the floor). A jump in position stays as
large at every frame rate while the steps of the motion shrink with ``dt``, so the 120 fps
check is the sharpest; the margin 1.5 leaves room for 120 fps to miss a peak by a little
and for the pairs at an action's ends.

A pair that straddles an action's end is never part of its interior: a jump at a hand-over
(an interrupted action, a stance change, a replan, a pelvis correction) counts against the
speed of the actions on both sides and shows.
"""

from __future__ import annotations

import numpy as np
import pytest
from play_runs import FPS, PLAYS, play_run

from rhycap_live.core import smoothness
from rhycap_live.formats.trace_reader import RunTrace

pytestmark = pytest.mark.integration

FINEST = max(FPS)


def _spans(run: RunTrace) -> tuple[list[int], list[float], list[float]]:
    return (
        [a.dancer for a in run.actions],
        [a.t_start for a in run.actions],
        [a.t_end for a in run.actions],
    )


@pytest.mark.parametrize("fps", FPS)
@pytest.mark.parametrize("name", PLAYS)
def test_no_joint_jumps_between_frames(name: str, fps: float) -> None:
    fine, run = play_run(name, FINEST), play_run(name, fps)
    spans = _spans(run)
    assert spans == _spans(fine)  # the same actions at every frame rate
    assert len(run.actions) > 10
    d = smoothness.derivatives(fine.times, fine.joints)
    peaks = smoothness.interior_peak_speeds(d, fine.times, *spans)
    assert peaks.max() > 1.0  # the plays do move (m/s)
    jumps = smoothness.frame_jumps(run.times, run.joints, *spans, peaks)
    names = run.joint_names
    found = [
        f"t {run.times[k]:.4f} dancer {dd} {names[j]}: {s * 1e3:.1f} mm, allowed {b * 1e3:.1f} mm"
        for k, dd, j, s, b in zip(
            jumps.pair, jumps.dancer, jumps.joint, jumps.step, jumps.bound, strict=True
        )
    ]
    assert not found, "\n".join(found[:20])


def test_a_jump_is_found() -> None:
    """The check sees a jump on a real run: the 60 fps run with one dancer's wrist thrown
    0.5 m in one frame in the middle of it (the unit tests of ``core.smoothness`` check
    the bound itself on made-up motion)."""
    fine, run = play_run(PLAYS[0], FINEST), play_run(PLAYS[0], 60.0)
    spans = _spans(run)
    d = smoothness.derivatives(fine.times, fine.joints)
    peaks = smoothness.interior_peak_speeds(d, fine.times, *spans)
    assert not smoothness.frame_jumps(run.times, run.joints, *spans, peaks).pair.size
    wrist, k = run.joint_names.index("l_wrist"), run.times.size // 2
    joints = run.joints.copy()
    joints[k:, 0, wrist, 0] += 0.5
    jumps = smoothness.frame_jumps(run.times, joints, *spans, peaks)
    assert list(zip(jumps.pair, jumps.dancer, jumps.joint, strict=True)) == [(k - 1, 0, wrist)]
    assert np.all(jumps.step > jumps.bound)
