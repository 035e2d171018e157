"""``--osc-out HOST:PORT`` parsing (the messages themselves are checked by liblo's oscdump:
tests/integration/test_osc_out.py)."""

from __future__ import annotations

import time

import pytest

from rhycap_live.formats.errors import UserInputError
from rhycap_live.osc.out import Target, action_name, parse_target, run_unix_time
from rhycap_live.run.clock import WallClock


def test_a_target_is_host_and_port() -> None:
    assert parse_target("127.0.0.1:9000") == Target("127.0.0.1", 9000)
    assert parse_target("desk.local:7000").text == "desk.local:7000"


@pytest.mark.parametrize("text", ["nowhere", ":9000", "host:", "host:0", "host:70000", "h:x"])
def test_a_bad_target_names_itself_and_the_form(text: str) -> None:
    with pytest.raises(UserInputError, match="expected HOST:PORT") as err:
        parse_target(text)
    assert repr(text) in str(err.value)


def test_actions_are_named_by_their_form() -> None:
    assert action_name("stance", "3134") == "cat stance"
    assert action_name("gesture", "1124") == "aim"
    assert action_name("stance", "") == ""


def test_osc_out_tags_on_the_windows_clock_when_the_run_has_none() -> None:
    """A windowed ``play`` has no clock of its own: the window brings one, started with the
    first frame, and the OSC bundles are tagged on it (opened after it)."""
    import time

    from rhycap_live.app import SHOW_FLOOR, RunOptions, Show, assemble
    from rhycap_live.core.director import Director, default_starts
    from rhycap_live.core.mapping import Mapping
    from rhycap_live.osc.out import OscOut
    from rhycap_live.run.clock import WallClock
    from rhycap_live.run.source import Source, conductor_for

    director = Director(default_starts(1))
    conductor = conductor_for(director, Mapping("keyboard"), 100.0, "play")
    show = Show(director, SHOW_FLOOR, conductor)
    window_clock = WallClock()

    class Window:
        clock = window_clock

    options = RunOptions(osc_out=(Target("127.0.0.1", 9),))
    run = assemble(show, Source(conductor), options, {}, lambda _: Window(), seconds=1.0)
    opened = [make() for make in run.sinks]
    osc = next(s for s in opened if isinstance(s, OscOut))
    window_clock.start()
    time.sleep(0.05)
    assert osc.unix_time(0.0) == pytest.approx(time.time() - 0.05, abs=0.01)
    osc.close(False)


def test_time_tags_count_on_the_wall_clocks_own_time() -> None:
    """A show on another clock than ``time.monotonic`` (``--link``: Link's) tags its
    bundles from that clock."""
    clock = WallClock(lambda: time.monotonic() + 5000.0, started=True)
    unix = run_unix_time(clock)
    assert unix(clock.now()) == pytest.approx(time.time(), abs=0.01)
