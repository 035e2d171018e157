"""The HUD a drummer reads at a glance, drawn over the scene with pyglet text and shapes.

Top left: tempo and what sets it (clock, tap, play, fixed, file), ``bar:beat:sixteenth``,
the clock's state, and in the window the draw rate (red, with a note, under 30 draws a
second: the display is slow and draws are dropped; the show itself keeps time). Top right:
each MIDI port's state. Left: each lion's stance and gesture.
Bottom: the lane, sixteenth columns scrolling right to left past the beat line: hits where
they fell against the grid (mapped ones bright, unmapped ones grey), the stance and gesture
actions they scheduled and the commands queued ahead (a play's tracks). Bottom right: the
exaggeration, timing and accent sliders (``pyglet.gui``). Middle: messages (planner refusals, file
errors, port trouble) and, on F1, the help overlay with every key.

Pixels: origin bottom left, as pyglet counts; sizes scale with the window's height.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyglet
from pyglet import shapes
from pyglet.gui import Slider
from pyglet.text import Label

from .watch import LANE_AHEAD, LANE_BEHIND, Watch

FONT = "DejaVu Sans"
WHITE = (240, 236, 224, 255)
DIM = (160, 150, 140, 255)
GOLD = (240, 180, 40, 255)
RED = (230, 70, 50, 255)
ROW_COLOURS = {
    "hit": (250, 240, 200, 255),
    "stance": (220, 60, 40, 230),
    "gesture": (240, 170, 30, 230),
    "ahead": (120, 150, 220, 160),
}
ROWS = ("hit", "stance", "gesture", "ahead")
#: The sliders, bottom up: the selected lion's run-time exaggeration and timing, and how big
#: the hits' accents are.
SLIDERS = ("exaggeration", "timing", "accent")
#: Under this many draws a second the draw rate is shown as slow.
SLOW_FPS = 30.0

HELP = """\
Keys (they drive the selected lion, through the same conductor as the drum pads)
  1 2 3 4 5     stance form of the next steps: horse, bow-and-arrow, cat, triangle, cross
  Q W E R T     gesture: aim, push up, pull back, shake, bow
  space         a step in the current stance form
  + / -         tempo up / down 4 BPM (the free grid; a running MIDI clock wins)
  L             select the next lion
  click floor   set the selected lion's goal
Camera
  drag          orbit          wheel       zoom
  Tab           orbit / follow the lion / top view
Window
  F1            this help      F11 / F     full screen
  H             hide the HUD   Esc         quit"""


def _slider_images(
    width: int, height: int
) -> tuple[pyglet.image.ImageData, pyglet.image.ImageData]:
    """A bar and a knob for a slider, drawn as pixels."""
    bar = np.zeros((height, width, 4), np.uint8)
    bar[height // 2 - 2 : height // 2 + 2, :] = (200, 190, 170, 200)
    knob = np.zeros((height, height // 2, 4), np.uint8)
    knob[:, :] = GOLD
    return (
        pyglet.image.ImageData(width, height, "RGBA", bar.tobytes()),
        pyglet.image.ImageData(height // 2, height, "RGBA", knob.tobytes()),
    )


def _rgba(colour: tuple[int, int, int, int]) -> tuple[float, float, float, float]:
    """An sRGB byte colour as linear RGB and alpha 0..1 (the FLAT program re-encodes it)."""
    r, g, b, a = (c / 255.0 for c in colour)
    return (r**2.2, g**2.2, b**2.2, a)


def draw_rate_text(fps: float | None) -> str:
    """What the HUD says of the window's draw rate (draws a second; None: nothing)."""
    if fps is None:
        return ""
    if fps < SLOW_FPS:
        return f"draw {fps:.0f} fps: slow display, draws dropped (the show keeps time)"
    return f"draw {fps:.0f} fps"


def _set(label: Label, text: str) -> None:
    """Change a label's text only when it changed (each change lays the text out anew)."""
    if label.text != text:
        label.text = text


class Hud:
    """The HUD of a ``width x height`` window over ``watch``; ``on_slider(name, value)`` is
    called when the drummer moves one of the :data:`SLIDERS` (value 0..1)."""

    def __init__(
        self, watch: Watch, width: int, height: int, on_slider: Callable[[str, float], None]
    ) -> None:
        self.watch = watch
        self.batch = pyglet.graphics.Batch()
        self.help_batch = pyglet.graphics.Batch()
        self.back = pyglet.graphics.Group(order=0)
        self.front = pyglet.graphics.Group(order=1)
        self.top = pyglet.graphics.Group(order=2)
        self.visible = True
        self.help = False
        self.lion = 0
        b, g = self.batch, self.front
        self.tempo = Label(
            "", font_name=FONT, font_size=16, weight="bold", color=WHITE, batch=b, group=g
        )
        self.where = Label("", font_name=FONT, font_size=12, color=GOLD, batch=b, group=g)
        #: Draws a second of the window (set by it before each draw; None: not shown).
        self.draw_rate: float | None = None
        self.rate = Label("", font_name=FONT, font_size=10, color=DIM, batch=b, group=g)
        self.ports = Label(
            "",
            font_name=FONT,
            font_size=11,
            color=WHITE,
            anchor_x="right",
            multiline=True,
            width=420,
            align="right",
            batch=b,
            group=g,
        )
        self.names = Label(
            "",
            font_name=FONT,
            font_size=11,
            color=WHITE,
            multiline=True,
            width=520,
            batch=b,
            group=g,
        )
        self.messages = Label(
            "",
            font_name=FONT,
            font_size=12,
            color=RED,
            anchor_x="center",
            multiline=True,
            width=900,
            align="center",
            batch=b,
            group=g,
        )
        self.lane_bg = shapes.Rectangle(0, 0, 1, 1, color=(0, 0, 0, 150), batch=b, group=self.back)
        self.columns = [
            shapes.Rectangle(0, 0, 1, 1, color=(255, 255, 255, 40), batch=b, group=self.back)
            for _ in range(LANE_BEHIND + LANE_AHEAD + 2)
        ]
        self.now_line = shapes.Rectangle(0, 0, 2, 1, color=GOLD, batch=b, group=g)
        self.row_labels = [
            Label(
                r,
                font_name=FONT,
                font_size=9,
                color=DIM,
                anchor_x="right",
                anchor_y="center",
                batch=b,
                group=g,
            )
            for r in ROWS
        ]
        self.quads = (np.zeros((0, 4)), np.zeros((0, 4)))
        self.slider_labels = [
            Label(n, font_name=FONT, font_size=10, color=WHITE, anchor_y="center", batch=b, group=g)
            for n in SLIDERS
        ]
        base, knob = _slider_images(160, 18)
        self.sliders: list[Slider] = []
        for name in SLIDERS:
            slider = Slider(0, 0, base, knob, edge=4, batch=b, group=g)
            slider.value = 50.0

            def changed(widget: Slider, value: float, name: str = name) -> None:
                on_slider(name, value / 100.0)

            slider.set_handler("on_change", changed)
            self.sliders.append(slider)
        self.help_bg = shapes.Rectangle(
            0, 0, 1, 1, color=(10, 8, 12, 215), batch=self.help_batch, group=self.back
        )
        self.help_text = Label(
            HELP,
            font_name="DejaVu Sans Mono",
            font_size=12,
            color=WHITE,
            multiline=True,
            width=1100,
            anchor_x="center",
            anchor_y="center",
            batch=self.help_batch,
            group=self.front,
        )
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        """Lay the HUD out for a ``width x height`` window."""
        self.width, self.height = width, height
        pad = 12
        self.tempo.position = (pad, height - 28, 0)
        self.where.position = (pad, height - 50, 0)
        self.ports.position = (width - pad, height - 22, 0)
        self.names.position = (pad, height - 76, 0)
        self.messages.position = (width / 2, height - 30, 0)
        self.messages.width = max(200, int(width * 0.5))
        self.lane_h = max(70, int(height * 0.16))
        # the draw rate just above the lanes: clear of the messages along the top
        self.rate.position = (pad, self.lane_h + 16, 0)
        self.lane_x0, self.lane_x1 = 70, width - 230
        self.lane_bg.position = (0, 0)
        self.lane_bg.width, self.lane_bg.height = width, self.lane_h + 8
        row_h = self.lane_h / len(ROWS)
        self.row_y = {r: 4 + (len(ROWS) - 1 - k) * row_h for k, r in enumerate(ROWS)}
        self.row_h = row_h
        for label, r in zip(self.row_labels, ROWS, strict=True):
            label.position = (self.lane_x0 - 6, self.row_y[r] + row_h / 2, 0)
        for k, slider in enumerate(self.sliders):
            slider.position = (width - 200, 10 + k * 44)
            self.slider_labels[k].position = (width - 200, 36 + k * 44, 0)
        self.help_bg.width, self.help_bg.height = width, height
        self.help_text.position = (width / 2, height / 2, 0)
        # the help's longest line is 88 characters of a monospaced font (a character about
        # 0.83 of the font size wide): fit it, and centre the block
        size = max(6.0, min(12.0, (width - 40) / (90 * 0.83)))
        self.help_text.font_size = size
        self.help_text.width = round(90 * 0.83 * size)

    def set_sliders(self, exaggeration: float, timing: float, accent: float) -> None:
        """Show the lion's current run-time exaggeration, timing and accent level (0..1)."""
        for slider, value in zip(self.sliders, (exaggeration, timing, accent), strict=True):
            slider.value = 100.0 * value

    def update(self) -> None:
        """Refresh every text and the lane from the watch (once per drawn frame)."""
        w = self.watch
        status = w.status()
        _set(self.tempo, f"{status.tempo_bpm:5.1f} BPM  ({status.tempo_source})")
        link = f"   {status.link}" if status.link else ""
        _set(self.where, f"{status.position}   clock: {status.clock}{link}")
        _set(self.rate, draw_rate_text(self.draw_rate))
        colour = RED if self.draw_rate is not None and self.draw_rate < SLOW_FPS else DIM
        if tuple(self.rate.color) != colour:
            self.rate.color = colour
        ports = "\n".join(f"{name}: {state}" for name, state in status.ports)
        _set(self.ports, ports or "no MIDI ports")
        lions = w.director.lions
        lines = []
        for lion in range(min(lions, 6)):
            stance, gesture = w.names(lion)
            mark = ">" if lion == self.lion else " "
            lines.append(f"{mark} lion {lion}: {stance} / {gesture}")
        if lions > 6:
            lines.append(f"  ... {lions - 6} more lions")
        _set(self.names, "\n".join(lines))
        _set(self.messages, "\n".join(w.shown_messages()))
        self._lane(status.line)

    def _lane(self, line: int) -> None:
        """Lay the lane out as rectangles ``self.quads`` (pixels): column lines one per
        sixteenth (brighter on beats, brightest on bars) scrolling past the beat line, and
        the watch's lane items on their rows."""
        w = self.watch
        six = w.sixteenth()
        span = LANE_BEHIND + LANE_AHEAD
        scale = (self.lane_x1 - self.lane_x0) / span
        now_x = self.lane_x0 + LANE_BEHIND * scale
        line_t = w.line_time(line)
        j = np.arange(-LANE_BEHIND - 1, LANE_AHEAD + 2)
        index = line + j
        x = now_x + ((line_t - w.t) / six + j) * scale
        keep = (x >= self.lane_x0) & (x <= self.lane_x1)
        x, index = x[keep], index[keep]
        bar, beat = index % 16 == 0, index % 4 == 0
        alpha = np.where(bar, 0.45, np.where(beat, 0.25, 0.1))
        rects = [np.column_stack([x, x + np.where(bar, 2.0, 1.0), np.full(len(x), 4.0),
                                  np.full(len(x), 4.0 + self.lane_h)])]  # fmt: skip
        colours = [np.column_stack([np.ones((len(x), 3)), alpha])]
        rects.append(np.array([[now_x, now_x + 2, 2.0, 6.0 + self.lane_h]]))
        colours.append(np.array([_rgba(GOLD)]))
        for item in w.lane(self.lion):
            y = self.row_y[item.row]
            x0 = max(self.lane_x0, now_x + (item.t - w.t) / six * scale)
            if item.row == "hit":
                x1, h = x0 + 4, self.row_h * 0.8
                colour = ROW_COLOURS["hit"] if item.mapped else DIM
            else:
                end = now_x + (item.t + item.length - w.t) / six * scale
                x1, h = min(self.lane_x1, end) - 2, self.row_h * 0.6
                colour = ROW_COLOURS[item.row]
            if x1 > x0 and x0 <= self.lane_x1:
                y0 = y + (self.row_h - h) / 2
                rects.append(np.array([[x0, x1, y0, y0 + h]]))
                colours.append(np.array([_rgba(colour)]))
        self.quads = (np.concatenate(rects), np.concatenate(colours))

    def quad_triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """The lane's rectangles as triangles for the ``FLAT`` program: positions ``(V, 3)``
        in pixels and linear RGBA ``(V, 4)``."""
        r, c = self.quads
        x0, x1, y0, y1 = r.T
        z = np.zeros_like(x0)
        corners = np.stack(
            [np.column_stack(p) for p in ((x0, y0, z), (x1, y0, z), (x1, y1, z),
                                          (x0, y0, z), (x1, y1, z), (x0, y1, z))], axis=1
        )  # fmt: skip
        return corners.reshape(-1, 3), np.repeat(c, 6, axis=0)

    def draw(self) -> None:
        """Draw the HUD's texts and panels as last updated (not the lane's rectangles)."""
        if self.visible:
            self.batch.draw()

    def draw_help(self) -> None:
        """Draw the help overlay, if it is on (over everything else)."""
        if self.help:
            self.help_batch.draw()
