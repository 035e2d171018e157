"""The render progress line (``rhycap_live.show.progress``): TTY redraws and short logs."""

from __future__ import annotations

import io
import re

import pytest

from rhycap_live.show.progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    """A clock the test moves by hand, seconds."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def run(stream: io.StringIO, total: int, dt: float, label: str = "video out.mp4") -> Clock:
    """``total`` frames, one every ``dt`` seconds."""
    clock = Clock()
    with Progress(total, label, stream, clock=clock) as progress:
        for done in range(1, total + 1):
            clock.now += dt
            progress.update(done)
    return clock


def test_a_terminal_gets_one_line_redrawn_in_place() -> None:
    out = Terminal()
    run(out, 100, 0.05)  # 20 frames a second for 5 s
    text = out.getvalue()
    assert text.endswith("\n") and text.count("\n") == 1
    draws = text.rstrip("\n").split("\r")[1:]
    assert all(d.startswith("video out.mp4 [") for d in draws)
    assert len(draws) > 20
    for draw in draws[:-1]:
        match = re.fullmatch(
            r"video out.mp4 \[([#-]{24})\] +(\d+)/100 +(\d+)% +20\.0 fps ETA 0:(\d\d) *", draw
        )
        assert match, draw
        done = int(match[2])
        assert int(match[3]) == done and match[1].count("#") == done * 24 // 100
        assert abs(int(match[4]) - (100 - done) / 20.0) <= 0.5 + 1e-9  # whole seconds left
    assert draws[-1].rstrip().endswith("100/100 100%  20.0 fps done")
    assert "[" + "#" * 24 + "]" in draws[-1]


def test_terminal_redraws_are_throttled() -> None:
    out = Terminal()
    run(out, 1000, 0.001)  # 1000 frames a second for 1 s
    assert 9 <= out.getvalue().count("\r") <= 12  # about ten a second, not a thousand


def test_a_shorter_line_wipes_the_longer_one() -> None:
    out = Terminal()
    clock = Clock()
    progress = Progress(10, "x", out, clock=clock)
    clock.now += 0.001
    progress.update(1)  # a slow start: a long ETA
    clock.now += 1.0
    progress.update(9)
    first, second = out.getvalue().split("\r")[1:]
    assert len(second) >= len(first)
    progress.close()
    progress.close()  # closing twice is harmless
    assert out.getvalue().count("\n") == 1


def test_a_log_gets_a_plain_line_every_tenth() -> None:
    out = io.StringIO()
    run(out, 480, 0.02, label="render")
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 10
    assert lines[0] == "render:  48/480  10%  50.0 fps ETA 0:09"
    assert lines[-1] == "render: 480/480 100%  50.0 fps done"


def test_a_log_is_short_even_for_a_long_render() -> None:
    out = io.StringIO()
    run(out, 20000, 0.001)
    assert len(out.getvalue().splitlines()) == 10


def test_an_unfinished_render_logs_where_it_stopped() -> None:
    out = io.StringIO()
    clock = Clock()
    with pytest.raises(KeyboardInterrupt), Progress(200, "r", out, clock=clock) as progress:
        for done in range(1, 71):
            clock.now += 0.1
            progress.update(done)
        raise KeyboardInterrupt
    lines = out.getvalue().splitlines()
    assert len(lines) == 4  # 10%, 20%, 30% and the stop
    assert lines[-1].startswith("r:  70/200  35%") and "ETA 0:13" in lines[-1]


def test_update_clamps_and_never_goes_back() -> None:
    out = io.StringIO()
    clock = Clock()
    progress = Progress(10, "r", out, clock=clock)
    progress.update(50)
    assert progress.done == 10
    progress.update(3)
    assert progress.done == 10
    progress.close()
    progress.update(5)  # after close: ignored
    assert out.getvalue().splitlines()[-1].startswith("r: 10/10 100%")


def test_nothing_to_do() -> None:
    out = Terminal()
    with Progress(0, "r", out, clock=Clock()):
        pass
    assert "0/0 100%" in out.getvalue() and out.getvalue().endswith("\n")
    log = io.StringIO()
    with Progress(0, "r", log, clock=Clock()):
        pass
    assert log.getvalue().count("\n") == 1


def test_stderr_is_the_default(capsys: pytest.CaptureFixture[str]) -> None:
    with Progress(4, "r") as progress:
        progress.update(4)
    assert "r: 4/4 100%" in capsys.readouterr().err
