"""The show's window: the director's frames drawn at the display rate while the run goes at
its fixed step on the wall clock; keys and clicks are commands through the run's conductor
(source ``key``).

The window is a sink of the run (``observe`` each frame) and its display: the frame loop
pumps its events (``pump``) and, once it has caught up with the wall clock, lets it draw the
newest frame (``present``), at most once a display period. A slow draw drops draws, never
simulation frames; the HUD shows the draw rate. The same run with and without the window
gives the same trace unless someone presses a key. The window brings the run's wall clock
(a live show passes its own); it is injectable, so tests step it by hand in headless mode.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyglet
from pyglet import gl
from pyglet.window import key, mouse

from ..app import Show
from ..core.commands import GoalCommand
from ..core.conductor import HitRecord
from ..core.director import Frame
from ..core.mapping import Binding, parse_command
from ..run.clock import Clock, WallClock
from .audio import WindowAudio, sounds_of
from .gl_objects import OffscreenTarget
from .stage_view import StageView
from .watch import Watch

#: Keys that are drum pads: each key is the command it hits, like a pad bound to it.
KEY_COMMANDS: dict[int, str] = {
    key._1: "stance 1",
    key._2: "stance 2",
    key._3: "stance 3",
    key._4: "stance 4",
    key._5: "stance 5",
    key.Q: "gesture 1",
    key.W: "gesture 2",
    key.E: "gesture 3",
    key.R: "gesture 4",
    key.T: "gesture 5",
    key.SPACE: "step",
}
#: The velocity a key hits with (keys have no touch; the fixed curve gives ex 0.5).
KEY_VELOCITY = 96
#: What ``+``/``-`` change the free grid's tempo by, BPM.
TEMPO_STEP = 4.0
#: A press and release closer than this many pixels is a click, not a drag.
CLICK_PIXELS = 4
#: How often the window draws, frames per second (the display's rate on a real screen:
#: pyglet waits for vsync on flip; this caps a headless window).
DRAW_RATE = 60.0
#: The draw rate is counted over this many seconds of wall time.
RATE_SECONDS = 1.0


def key_bindings() -> dict[int, Binding]:
    """The key bindings, parsed like a mapping's pads (velocity ignored: ``curve=fixed``)."""
    out = {}
    for k, text in KEY_COMMANDS.items():
        takes_velocity = not text.startswith("stance")
        out[k] = parse_command(f"{text} curve=fixed" if takes_velocity else text, "note")
    return out


class ShowWindow:
    """A pyglet window showing ``show`` (resizable; F11 or F toggles full screen).

    Args:
        show: the run to watch and steer.
        size: the window's size in pixels.
        fullscreen: open full screen.
        clock: the run's wall clock (default: the show's, else a new ``WallClock`` that the
            run starts with its first frame).
        visible: show the window (False: a hidden one, for headless tests).
        draw_rate: at most this many drawn frames a second of wall time.
    """

    def __init__(
        self,
        show: Show,
        size: tuple[int, int] = (1280, 720),
        fullscreen: bool = False,
        clock: Clock | None = None,
        visible: bool = True,
        draw_rate: float = DRAW_RATE,
    ) -> None:
        self.show = show
        self.draw_period = 1.0 / draw_rate
        self.clock: Clock = clock or show.clock or WallClock()
        options = {"resizable": True, "fullscreen": fullscreen, "visible": visible}
        try:
            config = gl.Config(  # type: ignore[abstract]
                double_buffer=True, depth_size=24, major_version=3, minor_version=3
            )
            self.window = pyglet.window.Window(
                size[0], size[1], "rhycap-live", config=config, **options
            )
        except pyglet.window.NoSuchConfigException:  # take what the display offers
            self.window = pyglet.window.Window(size[0], size[1], "rhycap-live", **options)
        self.watch = Watch(show.director, show.conductor, show.ports)
        self.audio = WindowAudio(sounds_of(show), show.sound_lead_s)
        if self.audio.reason and self.audio.sounds:
            self.watch.say(0.0, self.audio.reason)
        fb = self.window.get_framebuffer_size()
        self.view = StageView(show, self.watch, self.window, fb)
        self.target = OffscreenTarget(*fb)
        self.bindings = key_bindings()
        self.closed = False
        self._deleted = False
        self._last_draw = -math.inf
        #: Wall times of the recent draws (the draw rate) and what each took, ms.
        self.draws: deque[float] = deque(maxlen=round(4 * draw_rate * RATE_SECONDS) + 1)
        #: The time of the frame last drawn, seconds (None before the first draw).
        self.drawn_t: float | None = None
        self._press: tuple[float, float] | None = None
        self._dragged = False
        self.window.push_handlers(self)
        for slider in self.view.hud.sliders:
            self.window.push_handlers(slider)

    # -- the run's side ------------------------------------------------------------------

    name = "window"

    def now(self) -> float:
        """Run time, seconds (the wall clock since the first frame)."""
        return self.clock.now()

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.watch.observe(frame, hits)
        self.audio.play_until(frame.t)

    def pump(self) -> bool:
        """Handle the window's events; False once it is closed (or Esc)."""
        self.window.dispatch_events()
        return not self.closed

    def present(self, now: float) -> bool:
        """Draw the newest frame if a display period has passed since the last draw (at
        ``now`` seconds of run time); True if it drew."""
        if self.watch.frame is None or now - self._last_draw < self.draw_period:
            return False
        self._last_draw = now
        self.draws.append(now)
        self.view.hud.draw_rate = self.draw_rate(now)
        self.draw()
        self.drawn_t = self.watch.frame.t
        return True

    def draw_rate(self, now: float) -> float | None:
        """Draws a second over the last ``RATE_SECONDS`` of wall time (None until a second
        has passed since the first draw)."""
        if not self.draws or now - self.draws[0] < RATE_SECONDS:
            return None
        return sum(1 for t in self.draws if now - t < RATE_SECONDS) / RATE_SECONDS

    def draw(self) -> None:
        """Draw the latest frame into the window and show it."""
        self.window.switch_to()
        self.target.bind()
        self.view.draw()
        self.target.blit_to_screen()
        self.window.flip()

    def screenshot(self, path: Path | None = None) -> np.ndarray:
        """The picture as last drawn (``(height, width, 3)`` uint8), saved as PNG if asked."""
        return self.target.screenshot(path)

    def close(self, failed: bool = False) -> None:
        if not self._deleted:
            self._deleted = True
            self.view.delete()
            self.target.delete()
            self.window.close()

    # -- pyglet events -------------------------------------------------------------------

    def on_close(self) -> bool:
        self.closed = True
        return True

    def on_resize(self, width: int, height: int) -> bool:
        ratio = self.window.get_pixel_ratio()
        fb = (max(1, round(width * ratio)), max(1, round(height * ratio)))
        if fb != (self.target.width, self.target.height):
            self.target.delete()
            self.target = OffscreenTarget(*fb)
        self.view.resize(*fb)
        return True

    def on_draw(self) -> bool:
        return True  # drawing happens in present, at the display rate

    def on_key_press(self, symbol: int, modifiers: int) -> bool:
        conductor = self.show.conductor
        lion = self.view.selected
        t = self.now()
        binding = self.bindings.get(symbol)
        if binding is not None:
            conductor.press(t, binding, lion, KEY_VELOCITY)
        elif symbol in (key.PLUS, key.EQUAL, key.NUM_ADD, key.MINUS, key.NUM_SUBTRACT):
            sign = 1.0 if symbol in (key.PLUS, key.EQUAL, key.NUM_ADD) else -1.0
            bpm = min(300.0, max(20.0, conductor.bpm(t) + sign * TEMPO_STEP))
            conductor.set_tempo(t, bpm, "fixed")
        elif symbol == key.TAB:
            self.view.camera.cycle()
        elif symbol == key.L:
            self.view.select(lion + 1)
        elif symbol == key.F1:
            self.view.hud.help = not self.view.hud.help
        elif symbol == key.H:
            self.view.hud.visible = not self.view.hud.visible
        elif symbol in (key.F11, key.F):
            self.window.set_fullscreen(not self.window.fullscreen)
        elif symbol == key.ESCAPE:
            self.closed = True
        return True

    def on_mouse_press(self, x: int, y: int, button: int, modifiers: int) -> None:
        if button == mouse.LEFT:
            self._press = (x, y)
            self._dragged = False

    def on_mouse_drag(self, x: int, y: int, dx: int, dy: int, buttons: int, modifiers: int) -> None:
        if self._press is not None and buttons & mouse.LEFT:
            if math.hypot(x - self._press[0], y - self._press[1]) > CLICK_PIXELS:
                self._dragged = True
            if self._dragged and not self._on_slider(x, y):
                self.view.camera.orbit(-dx * 0.008, -dy * 0.006)

    def on_mouse_release(self, x: int, y: int, button: int, modifiers: int) -> None:
        if button != mouse.LEFT or self._press is None:
            return
        press, self._press = self._press, None
        if self._dragged or self._on_slider(*press):
            return
        self.click(x, y)

    def on_mouse_scroll(self, x: int, y: int, scroll_x: float, scroll_y: float) -> None:
        self.view.camera.zoom(scroll_y)

    def click(self, x: float, y: float) -> tuple[float, float] | None:
        """A click at window pixel ``(x, y)``: the floor point under it becomes the selected
        lion's goal (a ``key`` goal command through the conductor); returns the point."""
        width, height = self.window.get_size()
        fb_w, fb_h = self.view.size
        sx, sy = fb_w / max(width, 1), fb_h / max(height, 1)
        point = self.view.camera.floor_point(x * sx, y * sy, fb_w, fb_h)
        if point is None:
            return None
        xmin, zmin, xmax, zmax = self.show.stage.bounds
        if not (xmin <= point[0] <= xmax and zmin <= point[1] <= zmax):
            self.watch.say(self.now(), f"({point[0]:.1f}, {point[1]:.1f}) is off the stage")
            return None
        self.show.conductor.send(GoalCommand(self.now(), self.view.selected, point, "key"))
        return point

    def _on_slider(self, x: float, y: float) -> bool:
        return any(
            s.x <= x <= s.x + s.width and s.y <= y <= s.y + s.height for s in self.view.hud.sliders
        )
