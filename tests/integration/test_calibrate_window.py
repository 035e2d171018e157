"""The offsets in a real window (pyglet over EGL on Mesa, hidden): with ``--av-offset`` the
show's window draws each frame that much before its time and the trace stays byte for byte
the headless one; the calibration's window flashes white on each beat of its flash phase
and is dark, with what to do, between. Clocks are stepped by hand."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from manual_time import ManualTime

from rhycap_live.app import RunOptions, Show, replay
from rhycap_live.core.calibration import schedule
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.director import Frame
from rhycap_live.formats.bundled import SESSION, bundled_file
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.smf import load_midi
from rhycap_live.run.clock import WallClock

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("headless_gl")]

SECONDS = 3.0


def replay_trace(tmp_path: Path, name: str, ahead: float | None) -> tuple[Path, list]:
    """The bundled session replayed (in a hidden window when ``ahead`` is given, drawing
    that many seconds ahead); the trace and, per draw, (wall time, time of the frame)."""
    from rhycap_live.show.window import ShowWindow

    drawn: list[tuple[float, float]] = []

    class Noting(ShowWindow):
        def present(self, now: float) -> bool:
            did = super().present(now)
            if did and self.drawn_t is not None:
                drawn.append((self.clock.now(), self.drawn_t))
            return did

    def factory(show: Show) -> Noting:
        manual = ManualTime(100.0)
        return Noting(show, (320, 180), clock=WallClock(manual, manual.sleep), visible=False)

    trace = tmp_path / f"{name}.jsonl"
    options = RunOptions(seconds=SECONDS, trace=trace, av_offset_s=ahead or 0.0)
    recording = load_midi(bundled_file(SESSION, "courtyard_jam"))
    replay(recording, default_mapping(), options, None if ahead is None else factory)
    return trace, drawn


@pytest.mark.parametrize("ahead", [0.1, -0.05])
def test_a_window_draws_its_offset_ahead_and_the_trace_is_the_headless_one(
    tmp_path: Path, ahead: float
) -> None:
    headless, _ = replay_trace(tmp_path, "headless", None)
    windowed, drawn = replay_trace(tmp_path, "window", ahead)
    assert windowed.read_bytes() == headless.read_bytes()
    assert len(drawn) > 10
    # the newest frame made by then: its offset ahead of the wall clock, within a frame
    for wall, t in drawn:
        if 0.0 < wall + ahead < SECONDS:
            assert wall + ahead - 1 / 60 - 1e-6 <= t <= wall + ahead + 1e-6


@pytest.mark.parametrize(("lead", "started"), [(0.05, 2), (0.0, 1), (-0.05, 0)])
def test_the_window_sounds_its_hits_the_audio_offset_ahead_of_its_frames(
    lead: float, started: int
) -> None:
    from rhycap_live.show.audio import WindowAudio
    from rhycap_live.show.soundtrack import Sound

    audio = WindowAudio([Sound(t, "strike", 1.0, 0.03) for t in (0.98, 1.04, 1.2)], lead)
    audio.play_until(1.0)
    assert audio.cursor == started


def mean_colour(image: np.ndarray) -> float:
    return float(image[: image.shape[0] // 2].mean())  # above the words


def test_the_calibration_window_flashes_white_on_each_beat(tmp_path: Path) -> None:
    from rhycap_live.show.calibrate_view import FLASH_S, CalibrateView

    phases = schedule(120.0, 4, 1)
    flash, click = phases
    view = CalibrateView(phases, (320, 180), visible=False)
    shots: dict[str, np.ndarray] = {}
    try:
        steps: Sequence[float] = np.arange(0.0, click.times[0], 0.001)
        for now in steps:
            assert view.show(float(now))
            if abs(now - (flash.times[2] + 0.01)) < 5e-4:
                shots["flash"] = view.screenshot(tmp_path / "flash.png")
            if abs(now - (flash.times[2] + FLASH_S + 0.05)) < 5e-4:
                shots["between"] = view.screenshot(tmp_path / "between.png")
    finally:
        view.close()
    assert view.flash_draws == pytest.approx(list(flash.times), abs=1.1e-3)
    assert mean_colour(shots["flash"]) > 250
    assert mean_colour(shots["between"]) < 30
    words = shots["between"][shots["between"].shape[0] // 2 :]
    assert words.max() > 200  # the words: "Hit the pad with each flash: 2 of 4"
    assert view.state(flash.times[2] + 0.2) == (False, "Hit the pad with each flash: 2 of 4")
    assert view.state(click.times[0]) == (False, "Hit the pad with each click: count-in 1 of 1")


def test_a_live_show_draws_its_offset_ahead_and_its_hits_keep_their_times(
    jack: dict[str, str], tmp_path: Path
) -> None:
    """``live`` in the window over a real virtual port with ``--av-offset 80``: every kick
    reaches the trace, none stamped before it was sent (not moved by the offset), and no
    draw shows a frame more than 80 ms ahead of the wall clock. The kicks start once the
    window is open (opening it can take seconds on a busy machine) and the window closes
    once the frames are half a second past the last."""
    import json
    import threading
    import time

    from jack_sender import open_sender

    from rhycap_live.live.show import LiveOptions, run_live
    from rhycap_live.show.window import ShowWindow

    ahead = 0.08
    drawn: list[tuple[float, float]] = []
    origin: list[float] = []
    opened, done = threading.Event(), threading.Event()
    sent: list[float] = []

    class Noting(ShowWindow):
        def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
            super().observe(frame, hits)
            if done.is_set() and frame.t > sent[-1] - origin[0] + 0.5:
                self.closed = True  # the frames have passed the last kick

        def present(self, now: float) -> bool:
            did = super().present(now)
            if did and self.drawn_t is not None:
                drawn.append((self.clock.now(), self.drawn_t))
            return did

    def factory(show: Show) -> ShowWindow:
        assert isinstance(show.clock, WallClock)
        origin.append(show.clock.origin)
        window = Noting(show, (320, 200), visible=False, draw_rate=10.0)
        opened.set()
        return window

    def kicks() -> None:
        out = open_sender("rhy-ahead-kit", client="rhycap-ahead-sender")
        opened.wait(60)
        time.sleep(0.5)
        for _ in range(4):
            out.send_message([0x99, 36, 100])
            sent.append(time.monotonic())
            time.sleep(0.4)
        out.close_port()
        done.set()

    sender = threading.Thread(target=kicks)
    sender.start()
    trace = tmp_path / "live.jsonl"
    options = RunOptions(trace=trace, av_offset_s=ahead)
    live = LiveOptions(virtual=("rhy-ahead-kit",), midi_api="jack")
    summary = run_live(default_mapping(), None, options, live, factory)
    sender.join()
    assert summary.hits == 4 and drawn
    # never a frame beyond its offset ahead (how close to it depends on how busy the
    # machine is: the hand-stepped tests above check that it gets there)
    assert all(t <= wall + ahead + 1e-6 for wall, t in drawn)
    # each kick at or after it was sent (a port stamps on arrival; the loop reading it late
    # on a busy machine stamps it late, never early, and never the offset early)
    hits = [json.loads(x)["t"] for x in trace.read_text().splitlines() if '"hit"' in x]
    assert all(h >= s - origin[0] - 0.002 for h, s in zip(hits, sent, strict=True))
