"""The show's window in headless mode (pyglet over EGL on Mesa): it draws the run, reacts to
keys, clicks and resizes, and never changes the trace by only watching.

The window's wall clock and sleep are stepped by hand, so these runs are deterministic.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from jack_sender import open_sender
from manual_time import ManualTime

from rhycap_live.app import RunOptions, Show, run_plays
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.director import Frame
from rhycap_live.formats.play import load_play
from rhycap_live.formats.stage import load_stage
from rhycap_live.run.clock import WallClock

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("headless_gl")]

REPO = Path(__file__).resolve().parents[2]
SNEAKING = REPO / "plays" / "sneaking_lion.toml"
COURTYARD = REPO / "plays" / "stages" / "courtyard.toml"


Step = tuple[float, Callable[["object"], None]]


def send(w: object, event: str, *args: object) -> None:
    """Dispatch a window event as pyglet would (it queues them until dispatch_events)."""
    w.window.dispatch_event(event, *args)  # type: ignore[attr-defined]
    w.window.dispatch_events()  # type: ignore[attr-defined]


def run_window(
    tmp_path: Path,
    seconds: float | None,
    script: Sequence[Step] = (),
    size: tuple[int, int] = (480, 270),
) -> tuple[Path, list[object]]:
    """Run the sneaking lion on the courtyard in a hidden window; ``script`` gives
    ``(t, action(window))`` steps done once the frame at ``t`` has been seen. Returns the
    trace and the window (closed)."""
    from rhycap_live.show.window import ShowWindow

    windows: list[object] = []
    pending = sorted(script, key=lambda s: s[0])

    class Scripted(ShowWindow):
        def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
            super().observe(frame, hits)
            while pending and frame.t >= pending[0][0] - 1e-9:
                pending.pop(0)[1](self)

    def factory(show: Show) -> Scripted:
        manual = ManualTime(100.0)
        clock = WallClock(manual, manual.sleep)
        window = Scripted(show, size, clock=clock, visible=False, draw_rate=8.0)
        windows.append(window)
        return window

    trace = tmp_path / "window.jsonl"
    options = RunOptions(
        seconds=seconds, trace=trace, stage=load_stage(COURTYARD), until_closed=seconds is None
    )
    run_plays([load_play(SNEAKING)], options, factory)
    return trace, windows


def headless_trace(tmp_path: Path, seconds: float) -> Path:
    trace = tmp_path / "headless.jsonl"
    options = RunOptions(seconds=seconds, trace=trace, stage=load_stage(COURTYARD))
    run_plays([load_play(SNEAKING)], options)
    return trace


def test_watching_in_a_window_leaves_the_trace_byte_identical(tmp_path: Path) -> None:
    shots: list[np.ndarray] = []
    script = [(t, lambda w: shots.append(w.screenshot())) for t in (0.5, 1.5)]
    trace, _ = run_window(tmp_path, 2.0, script)
    assert trace.read_bytes() == headless_trace(tmp_path, 2.0).read_bytes()
    # and it did draw: not blank, and the picture changes as the lion dances
    for shot in shots:
        assert shot.shape == (270, 480, 3)
        assert shot.std() > 20
    assert np.abs(shots[0].astype(int) - shots[1].astype(int)).mean() > 1.0


def test_a_click_on_the_floor_sets_the_goal_through_the_pipeline(tmp_path: Path) -> None:
    target = np.array([-2.0, 0.0, -1.0])  # in the open: the lion's 0.75 m room from every prop

    def click(w: object) -> None:
        from rhycap_live.show.window import ShowWindow

        assert isinstance(w, ShowWindow)
        fb_w, fb_h = w.view.size
        x, y = w.view.camera.pixel(target, fb_w, fb_h)
        send(w, "on_mouse_press", round(x), round(y), 1, 0)
        send(w, "on_mouse_release", round(x), round(y), 1, 0)

    trace, _ = run_window(tmp_path, 2.5, [(1.0, click)])
    plans = [json.loads(line) for line in trace.read_text().splitlines() if '"plan"' in line]
    later = [p for p in plans if p["t"] >= 1.0]
    assert later, "the click made no plan"
    goal = later[0]["goal"]
    assert abs(goal[0] - target[0]) < 0.03 and abs(goal[1] - target[2]) < 0.03
    assert later[0]["path"] is not None


def test_keys_are_commands_with_source_key(tmp_path: Path) -> None:
    from pyglet.window import key

    def press(symbol: int) -> Callable[[object], None]:
        return lambda w: send(w, "on_key_press", symbol, 0)

    script = [(0.2, press(key._2)), (0.25, press(key.SPACE)), (0.3, press(key.W))]
    trace, _ = run_window(tmp_path, 2.0, script)
    actions = [json.loads(line) for line in trace.read_text().splitlines() if '"action"' in line]
    keyed = [a for a in actions if a["source"] == "key"]
    stances = [a for a in keyed if a["kind"] == "stance"]
    gestures = [a for a in keyed if a["kind"] == "gesture"]
    assert stances and stances[0]["code"][0] == "2"  # the form key 2 chose
    assert gestures and gestures[0]["code"][0] == "2"  # W is gesture 2
    assert all(a["t_start"] >= 0.25 for a in keyed)
    # on the grid: every keyed action starts on a sixteenth line of the play's 92 BPM
    sixteenth = 60.0 / 92.0 / 4.0
    for a in keyed:
        assert abs(a["t_start"] / sixteenth - round(a["t_start"] / sixteenth)) < 1e-6


def test_tempo_keys_and_help_and_camera(tmp_path: Path) -> None:
    from pyglet.window import key

    seen: dict[str, object] = {}

    def keys(w: object) -> None:
        from rhycap_live.show.window import ShowWindow

        assert isinstance(w, ShowWindow)
        before = w.show.conductor.bpm(w.now())
        for symbol in (key.PLUS, key.PLUS, key.TAB, key.F1):
            send(w, "on_key_press", symbol, 0)
        seen["bpm"] = (before, w.show.conductor.bpm(w.now()), w.show.conductor.tempo_source)
        seen["camera"] = w.view.camera.mode
        w.draw()
        seen["help"] = w.screenshot()

    run_window(tmp_path, 1.0, [(0.5, keys)])
    before, after, source = seen["bpm"]  # type: ignore[misc]
    assert after == pytest.approx(before + 8.0) and source == "fixed"
    assert seen["camera"] == "follow"
    help_shot = seen["help"]
    assert isinstance(help_shot, np.ndarray) and help_shot.mean() < 90  # dimmed by the overlay


def test_a_resize_redraws_at_the_new_size(tmp_path: Path) -> None:
    shots: list[np.ndarray] = []

    def resize(w: object) -> None:
        w.window.set_size(320, 200)  # type: ignore[attr-defined]
        send(w, "on_resize", 320, 200)
        w.draw()  # type: ignore[attr-defined]
        shots.append(w.screenshot())  # type: ignore[attr-defined]

    run_window(tmp_path, 1.0, [(0.5, resize)])
    assert shots[0].shape == (200, 320, 3)
    assert shots[0].std() > 20


def test_each_lion_head_is_drawn_where_its_head_dancer_holds_it_in_its_colours() -> None:
    """Three lions of the troupe stage in three palettes: at the pixel where each lion
    head's centre projects, the picture has that lion's main colour (lit, so compared by
    its dominant channels), and the floor beside the troupe has none of them."""
    import pyglet.window

    from rhycap_live.app import build_director
    from rhycap_live.core.commands import PlaySettings, script_commands
    from rhycap_live.core.conductor import Conductor
    from rhycap_live.core.mapping import Mapping
    from rhycap_live.scene.palette import palette_for
    from rhycap_live.show.gl_objects import OffscreenTarget
    from rhycap_live.show.stage_view import StageView
    from rhycap_live.show.watch import Watch

    stage = load_stage(REPO / "plays" / "stages" / "troupe.toml")
    director = build_director(stage)
    play = load_play(SNEAKING)
    director.schedule(script_commands([play], range(director.lions), PlaySettings())[0])
    window = pyglet.window.Window(16, 16, visible=False)
    conductor = Conductor(Mapping("test"), director.lions, play.tempo_bpm, "play")
    watch = Watch(director, conductor)
    size = (640, 400)
    view = StageView(Show(director, stage, conductor, [play]), watch, window, size)
    target = OffscreenTarget(*size)
    try:
        for k in range(61):
            frame = director.advance(k / 60)
            watch.observe(frame, [])
        view.camera.mode = "top"
        centre = frame.poses.held_at[0::2].mean(axis=0)
        view.camera.target = np.array([centre[0], 0.0, centre[2]])
        spread = np.ptp(frame.poses.held_at[0::2][:, [0, 2]], axis=0).max()
        view.camera.distance = 1.2 * spread + 3.0
        target.bind()
        view.draw(hud=False)
        image = target.read().astype(int)
        assert director.lions >= 3
        seen = []
        for lion in range(3):
            x, y = view.camera.pixel(frame.poses.held_at[2 * lion], *size)
            row, col = size[1] - 1 - round(y), round(x)
            patch = np.median(image[row - 6 : row + 7, col - 6 : col + 7].reshape(-1, 3), axis=0)
            seen.append(patch)
        gold, red, black = seen
        assert palette_for(0).name.startswith("gold") and palette_for(1).name.startswith("red")
        assert gold[0] > 150 and gold[1] > gold[2] + 60, gold  # gold: red and green, no blue
        assert red[0] > red[1] + 60 and red[0] > red[2] + 60, red  # red: red alone
        assert black.sum() < gold.sum() - 150, (black, gold)  # black: dark
        floor = np.median(image[5:20, 5:20].reshape(-1, 3), axis=0)
        assert not np.allclose(floor, gold, atol=30)
    finally:
        view.delete()
        target.delete()
        window.close()


def test_without_a_sound_device_the_window_goes_on_silently() -> None:
    from rhycap_live.core.commands import PlaySettings
    from rhycap_live.show.audio import WindowAudio
    from rhycap_live.show.soundtrack import play_sounds

    play = load_play(SNEAKING)
    audio = WindowAudio(play_sounds([play], PlaySettings()))
    if audio.enabled:
        pytest.skip("this machine has a sound device: the silent path is not taken")
    assert "no sound" in audio.reason
    audio.play_until(5.0)
    assert 0 < audio.cursor < len(audio.sounds)
    assert all(s.t <= 5.0 for s in audio.sounds[: audio.cursor])


def test_a_live_show_in_the_window_shows_its_port_and_takes_the_kit(
    jack: dict[str, str], tmp_path: Path
) -> None:
    """``live`` with the window over a real virtual port (JACK dummy server): the HUD lists
    the port as connected, kicks from a sender become steps, and the window paces the run."""
    import threading
    import time

    from rhycap_live.formats.mapping import default_mapping
    from rhycap_live.live.show import LiveOptions, run_live
    from rhycap_live.show.window import ShowWindow

    seen: dict[str, object] = {}

    class Watching(ShowWindow):
        def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
            super().observe(frame, hits)
            if frame.t > 2.5 and "ports" not in seen:
                seen["ports"] = self.watch.status().ports

    def factory(show: Show) -> ShowWindow:
        return Watching(show, (320, 200), visible=False, draw_rate=10.0)

    def kicks() -> None:
        out = open_sender("rhy-window-kit", client="rhycap-window-sender")
        time.sleep(0.5)
        for _ in range(4):
            out.send_message([0x99, 36, 100])
            time.sleep(0.4)
        out.close_port()

    sender = threading.Thread(target=kicks)
    sender.start()
    trace = tmp_path / "live.jsonl"
    options = RunOptions(seconds=3.5, trace=trace)
    live = LiveOptions(virtual=("rhy-window-kit",), midi_api="jack")
    summary = run_live(default_mapping(), None, options, live, factory)
    sender.join()
    assert summary.hits == 4
    assert 3.4 <= summary.seconds <= 3.5
    steps = [json.loads(line) for line in trace.read_text().splitlines() if '"action"' in line]
    assert steps and all(s["source"] == "midi" for s in steps)
    assert seen["ports"] == (("rhy-window-kit", "connected"),)


def test_without_seconds_the_window_runs_past_the_play_until_closed(tmp_path: Path) -> None:
    from pyglet.window import key

    play_seconds = 64 * 60.0 / 92.0 / 4.0  # the sneaking lion: 64 sixteenths at 92 BPM
    when = play_seconds + 1.0
    trace, _ = run_window(
        tmp_path, None, [(when, lambda w: send(w, "on_key_press", key.ESCAPE, 0))]
    )
    frames = [json.loads(line) for line in trace.read_text().splitlines() if '"frame"' in line]
    assert frames[-1]["t"] == pytest.approx(when, abs=0.02)


def test_the_sliders_set_the_lions_exaggeration_timing_and_accent_and_f11_toggles(
    tmp_path: Path,
) -> None:
    from pyglet.window import key

    seen: dict[str, float] = {}

    def drag(w: object) -> None:
        from rhycap_live.show.window import ShowWindow

        assert isinstance(w, ShowWindow)
        ex_slider, timing_slider, accent_slider = w.view.hud.sliders
        for slider, name in ((ex_slider, "ex"), (timing_slider, "timing"), (accent_slider, "ac")):
            y = slider.y + slider.height // 2
            send(w, "on_mouse_press", slider.x + slider.width // 2, y, 1, 0)
            right = slider.x + slider.width - 2 if name == "ex" else slider.x + 2
            send(w, "on_mouse_drag", right, y, right - slider.x, 0, 1, 0)
            send(w, "on_mouse_release", right, y, 1, 0)
        state = w.show.conductor.state[0]
        seen["ex"], seen["timing"], seen["accent"] = state.ex, state.timing, state.accent_level
        fullscreen = w.window.fullscreen
        send(w, "on_key_press", key.F11, 0)
        seen["toggled"] = float(w.window.fullscreen != fullscreen)

    trace, _ = run_window(tmp_path, 1.0, [(0.5, drag)])
    assert seen["ex"] > 0.9 and seen["timing"] < 0.1 and seen["accent"] < 0.1
    assert seen["toggled"] == 1.0
    plans = [line for line in trace.read_text().splitlines() if '"plan"' in line]
    assert len(plans) == 1  # dragging a slider is not a click on the floor


#: How long a draw takes in the slow-renderer tests, seconds (a weak GPU at a large size).
SLOW_DRAW = 0.05


def slow_window(show: Show, windows: list[object]) -> object:
    """A window whose every draw takes at least ``SLOW_DRAW`` (it draws, then waits)."""
    import time

    from rhycap_live.show.window import ShowWindow

    class Slow(ShowWindow):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.took: list[float] = []  # what each draw took, seconds

        def draw(self) -> None:
            t0 = time.perf_counter()
            super().draw()
            time.sleep(max(0.0, SLOW_DRAW - (time.perf_counter() - t0)))
            self.took.append(time.perf_counter() - t0)

    window = Slow(show, (320, 200), visible=False)
    windows.append(window)
    return window


def check_kept_time(windows: list[object], summary: object, seconds: float) -> None:
    """The run ended within half a second of its length on its wall clock (which a live
    show starts before it opens the window, a play at its first frame), never skipped a
    frame, and drew its newest frames: the last one drawn is within two frames of the
    director's last."""
    from rhycap_live.show.window import ShowWindow

    (window,) = windows
    assert isinstance(window, ShowWindow)
    wall = window.clock.now()
    fps = 60.0
    assert wall <= seconds + 0.5, f"the show took {wall:.2f} s of wall time for {seconds} s"
    assert summary.frames == round(seconds * fps) + 1  # type: ignore[attr-defined]
    assert window.drawn_t is not None
    assert summary.seconds - window.drawn_t <= 2 / fps + 1e-9  # type: ignore[attr-defined]
    took = getattr(window, "took")  # noqa: B009  (the slow window's own record)
    draws = summary.draws  # type: ignore[attr-defined]
    assert draws == len(took)
    assert 2 * seconds <= draws <= seconds / SLOW_DRAW + 1  # it drew on, dropping draws
    assert min(took) >= SLOW_DRAW
    assert "slow display" in window.view.hud.rate.text  # the HUD says so


def test_a_slow_renderer_drops_draws_and_play_keeps_time(tmp_path: Path) -> None:
    """``play --seconds 8`` in a window whose every draw takes 50 ms ends in 8.5 s of wall
    time, with every simulation frame, the trace as headless, the newest frame drawn."""
    windows: list[object] = []
    trace = tmp_path / "slow.jsonl"
    options = RunOptions(seconds=8.0, trace=trace, stage=load_stage(COURTYARD))
    summary = run_plays([load_play(SNEAKING)], options, lambda s: slow_window(s, windows))
    check_kept_time(windows, summary, 8.0)
    assert trace.read_bytes() == headless_trace(tmp_path, 8.0).read_bytes()


def test_a_slow_renderer_drops_draws_and_live_keeps_time(
    jack: dict[str, str], tmp_path: Path
) -> None:
    """``live --seconds 8`` over a virtual JACK port in the same slow window: it ends in 8.5 s
    and each hit is traced where it was sent (the lion is not seconds behind the kit)."""
    import threading
    import time

    from rhycap_live.formats.mapping import default_mapping
    from rhycap_live.live.show import LiveOptions, run_live

    sent: list[float] = []

    def kicks() -> None:
        out = open_sender("rhy-slow-kit", client="rhycap-slow-sender")
        time.sleep(1.0)
        for _ in range(8):  # a step (0.6 s at 100 BPM) apart: the lion is free for each
            out.send_message([0x99, 36, 100])
            sent.append(time.monotonic())
            time.sleep(0.8)
        out.close_port()

    windows: list[object] = []
    sender = threading.Thread(target=kicks)
    sender.start()
    trace = tmp_path / "live.jsonl"
    live = LiveOptions(virtual=("rhy-slow-kit",), midi_api="jack")
    summary = run_live(default_mapping(), None, RunOptions(seconds=8.0, trace=trace), live,
                       lambda s: slow_window(s, windows))  # fmt: skip
    sender.join()
    check_kept_time(windows, summary, 8.0)
    hits = [json.loads(line) for line in trace.read_text().splitlines() if '"hit"' in line]
    assert len(hits) == 8
    frames = {round(json.loads(line)["t"], 6) for line in trace.read_text().splitlines()
              if '"frame"' in line}  # fmt: skip
    assert len(frames) == summary.frames  # every frame, none skipped
    # each hit's step starts within a sixteenth and a frame of its arrival on the run's clock,
    # or of the end of the step before it where the lion was still in it (the first kick read
    # late, on a loaded machine, moves the next one back: CI once saw it)
    steps = [json.loads(line) for line in trace.read_text().splitlines() if '"action"' in line]
    heads = sorted((s["t_start"], s["t_end"]) for s in steps if s["dancer"] == 0)
    sixteenth = 60.0 / 100.0 / 4.0
    free = 0.0
    for hit in hits:
        ready = max(hit["t"], free)
        step = [(t, end) for t, end in heads if 0 <= t - ready <= sixteenth + 1 / 60 + 1e-6]
        assert step, (hit, heads)
        free = step[0][1]
