"""One action per dancer and kind at a time: a step in progress is never cut."""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.core.commands import ActionCommand
from rhycap_live.core.director import Director, default_starts
from rhycap_live.core.script import ActionCode

STEP = ActionCode(1, 1, 5, 4)


def command(t: float, source: str, code: ActionCode = STEP) -> ActionCommand:
    return ActionCommand(t, 0, "stance", code, 100.0, 0.5, 0.5, source)


def test_a_command_during_a_step_gives_way() -> None:
    d = Director(default_starts(1))
    d.schedule([command(0.0, "play"), command(0.3, "midi"), command(0.6, "midi")])
    started = [a for k in range(40) for a in d.advance(k / 60).actions if a.dancer == 0]
    assert [a.t_start for a in started] == [0.0, 0.6]  # 0.3 came while the first step ran
    assert [c.t for c in d.skipped] == [0.3]
    assert d.busy_until(0, "stance") == 0.6 + 0.6


def test_a_pad_wins_over_a_play_at_the_same_instant() -> None:
    d = Director(default_starts(1))
    d.schedule([command(0.0, "play", ActionCode(2, 1, 5, 4)), command(0.0, "midi")])
    (head,) = [a for a in d.advance(0.0).actions if a.dancer == 0]
    assert head.source == "midi" and head.code == STEP.text
    assert [c.source for c in d.skipped] == ["play"]


def test_a_frame_in_two_parts_takes_late_actions_next_frame_and_late_accents_now() -> None:
    """``prepare(t)`` starts what was scheduled before it; an action scheduled after it (a
    hit the frame polls) starts in the next frame, keyed from its own time; an accent
    scheduled after it is layered on this frame. Unprepared, ``advance`` is both parts."""
    from rhycap_live.core.commands import AccentCommand

    hit = 0.51
    accent = AccentCommand(hit, 0, 0, 1.0, 0.1)
    late = Director(default_starts(1))
    plain = Director(default_starts(1))
    for k in range(30):
        late.advance(k / 60)
        plain.advance(k / 60)
    late.prepare(31 / 60)
    late.schedule([command(hit, "midi"), accent])  # polled after the frame was prepared
    plain.schedule([accent])
    now, same = late.advance(31 / 60), plain.advance(31 / 60)
    assert now.actions == () and late.busy_until(0, "stance") == float("-inf")
    np.testing.assert_array_equal(now.poses.positions, same.poses.positions)
    assert not np.array_equal(now.poses.positions, Director(default_starts(1)).advance(
        31 / 60).poses.positions)  # the accent shows  # fmt: skip
    following = late.advance(32 / 60)
    assert {(a.dancer, a.t_start) for a in following.actions} == {(0, hit), (1, hit)}
    # ... the very step one scheduled in time for its frame makes, from then on
    ahead = Director(default_starts(1))
    ahead.schedule([command(hit, "midi"), accent])
    frames = [ahead.advance(k / 60) for k in range(40)]
    later = [following, *(late.advance(k / 60) for k in range(33, 40))]
    for frame in later:
        k = round(frame.t * 60)
        np.testing.assert_array_equal(frame.poses.positions, frames[k].poses.positions)
    late.prepare(40 / 60)
    late.prepare(40 / 60)  # once per frame: again is a no-op
    with pytest.raises(ValueError, match="prepared"):
        late.prepare(41 / 60)
