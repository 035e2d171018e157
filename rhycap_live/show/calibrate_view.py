"""The calibration's window: the whole window flashes white on each beat of a flash phase,
and each beat of a click phase sounds a click (the window's own sound, ``WindowAudio``, as
the show sounds its drums); between them it is dark and says what to do.

It draws only when what it shows changes (a flash begins or ends, a beat passes), so a
flash is drawn in the first pass of the loop after its beat. Times are seconds of the
calibration's clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyglet
from pyglet import gl
from pyglet.text import Label

from ..core.calibration import Phase
from .audio import WindowAudio
from .clicks import CLICK_HOLD_S
from .gl_objects import OffscreenTarget
from .hud import FONT, WHITE
from .soundtrack import Sound

#: How long a flash stays on the screen, seconds.
FLASH_S = 0.08
DARK = (0.06, 0.05, 0.05, 1.0)
LIGHT = (1.0, 1.0, 1.0, 1.0)
SAY = {
    "flash": "Hit the pad with each flash",
    "click": "Hit the pad with each click",
}


class CalibrateView:
    """A window presenting ``phases``: flashes drawn, clicks sounded.

    Args:
        phases: the calibration's schedule.
        size: the window's size in pixels.
        fullscreen: open full screen.
        visible: show the window (False: a hidden one, for headless tests).
    """

    def __init__(
        self,
        phases: Sequence[Phase],
        size: tuple[int, int] = (960, 540),
        fullscreen: bool = False,
        visible: bool = True,
    ) -> None:
        self.phases = list(phases)
        self.flashes = sorted(t for p in phases if p.kind == "flash" for t in p.times)
        clicks = [t for p in phases if p.kind == "click" for t in p.times]
        self.audio = WindowAudio([Sound(t, "strike", 1.0, CLICK_HOLD_S) for t in clicks])
        self.window = pyglet.window.Window(
            size[0], size[1], "rhycap-live calibrate", fullscreen=fullscreen, visible=visible
        )
        self.window.push_handlers(on_close=self._on_close, on_key_press=self._on_key)
        fb = self.window.get_framebuffer_size()
        self.target = OffscreenTarget(fb[0], fb[1], samples=0)
        self.label = Label(
            "", font_name=FONT, font_size=max(12, fb[1] // 30), color=WHITE,
            x=fb[0] // 2, y=fb[1] // 8, anchor_x="center", anchor_y="center",
        )  # fmt: skip
        self.closed = False
        self._shown: tuple[bool, str] | None = None
        #: The calibration's times at which a flash was drawn (what the drummer saw).
        self.flash_draws: list[float] = []

    def _on_close(self) -> bool:
        self.closed = True
        return True

    def _on_key(self, symbol: int, modifiers: int) -> bool:
        if symbol == pyglet.window.key.ESCAPE:
            self.closed = True
        return True

    def state(self, now: float) -> tuple[bool, str]:
        """What the window shows at ``now``: whether a flash is on, and the words."""
        on = any(t <= now < t + FLASH_S for t in self.flashes)
        for phase in self.phases:
            first, last = phase.times[0], phase.times[-1] + phase.period_s
            if now < first:
                return on, f"{SAY[phase.kind]}: get ready"
            if now < last:
                done = sum(1 for t in phase.times if t <= now)
                count_in = phase.count_in
                if done <= count_in:
                    return on, f"{SAY[phase.kind]}: count-in {done} of {count_in}"
                counted = len(phase.times) - count_in
                return on, f"{SAY[phase.kind]}: {done - count_in} of {counted}"
        return on, "Done"

    def show(self, now: float) -> bool:
        """Handle the window's events, sound the clicks due and draw what changed by
        ``now``; False once the window is closed (or Esc)."""
        self.window.dispatch_events()
        self.audio.play_until(now)
        shown = self.state(now)
        if shown != self._shown:
            self._shown = shown
            self.draw(*shown)
            if shown[0]:
                self.flash_draws.append(now)
        return not self.closed

    def draw(self, flash: bool, words: str) -> None:
        self.window.switch_to()
        self.target.bind()
        gl.glClearColor(*(LIGHT if flash else DARK))
        gl.glClear(gl.GL_COLOR_BUFFER_BIT)
        if not flash:
            self.label.text = words
            self.label.draw()
        self.target.blit_to_screen()
        self.window.flip()

    def screenshot(self, path: Path | None = None) -> np.ndarray:
        """The picture as last drawn (``(height, width, 3)`` uint8), saved as PNG if asked."""
        return self.target.screenshot(path)

    def close(self) -> None:
        self.target.delete()
        self.window.close()
