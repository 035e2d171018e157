"""The whole picture of a run at one instant, scene and HUD, drawn into the bound
framebuffer: the one drawing path the window, the offline frames and the video share."""

from __future__ import annotations

import math
import time

import numpy as np
from pyglet.math import Mat4

from ..app import Show
from ..core.pose_solver import PoseBatch
from .camera import Camera
from .hud import Hud
from .renderer import Renderer, SceneState
from .watch import Watch

#: How quickly the follow camera catches up with the lion, per drawn frame (0..1).
FOLLOW_BLEND = 0.08


class StageView:
    """Draws ``show``'s run as ``watch`` has seen it, through ``camera``.

    Args:
        show: the run (director, stage, conductor).
        watch: what has been seen of it.
        window: the pyglet window whose context and HUD projection are used.
        size: the drawing size in pixels (the window's framebuffer or an offscreen target).
    """

    def __init__(self, show: Show, watch: Watch, window: object, size: tuple[int, int]) -> None:
        self.show = show
        self.watch = watch
        self.window = window
        director = show.director
        self.renderer = Renderer(show.stage, director.lions, director.body)
        self.camera = Camera()
        self.camera.frame_stage(show.stage.bounds)
        self.size = size
        self.hud = Hud(watch, size[0], size[1], self._slider)
        self.selected = 0
        self.timing: dict[str, float] = {}
        self.rest_heights = np.full(2 * director.lions, director.body.pelvis_rest_height)
        self.hud.set_sliders(*self._levels())

    def _levels(self) -> tuple[float, float, float]:
        state = self.show.conductor.state[self.selected]
        return state.ex, state.timing, state.accent_level

    def _slider(self, name: str, value: float) -> None:
        state = self.show.conductor.state[self.selected]
        if name == "exaggeration":
            state.ex = value
        elif name == "accent":
            state.accent_level = value
        else:
            state.timing = value

    def select(self, lion: int) -> None:
        """Keys, clicks and sliders act on lion ``lion`` from now on."""
        self.selected = lion % self.show.director.lions
        self.hud.lion = self.selected
        self.hud.set_sliders(*self._levels())

    def resize(self, width: int, height: int) -> None:
        self.size = (width, height)
        self.hud.resize(width, height)

    def scene(self) -> SceneState | None:
        frame = self.watch.frame
        if frame is None:
            return None
        goals = np.array(list(self.watch.goals.values()), np.float64).reshape(-1, 2)
        return SceneState(
            frame.t, frame.poses, self.rest_heights, goals, list(self.watch.paths.values())
        )

    def follow(self, poses: PoseBatch, blend: float = FOLLOW_BLEND) -> None:
        """Let a ``follow`` camera swing towards the selected lion (between its dancers)."""
        head, tail = poses.root[2 * self.selected], poses.root[2 * self.selected + 1]
        middle = (head + tail) / 2.0
        heading = math.atan2(head[0] - tail[0], head[2] - tail[2])
        self.camera.follow(np.array([middle[0], 0.8, middle[2]]), heading, blend)

    def draw(self, hud: bool = True) -> None:
        """Draw the latest frame (and the HUD) into the bound framebuffer at ``size``.
        ``timing`` then holds the milliseconds spent on the CPU outside GL (``cpu_ms``:
        the scene's numpy work and the HUD's text) and in GL calls (``gl_ms``)."""
        scene = self.scene()
        width, height = self.size
        if scene is None:
            return
        t0 = time.perf_counter()
        self.follow(scene.poses)
        prepared = self.renderer.prepare(scene)
        if hud and self.hud.visible:
            self.hud.update()
        t1 = time.perf_counter()
        self.renderer.submit(prepared, self.camera, width, height)
        if hud:
            window = self.window
            saved = window.projection  # type: ignore[attr-defined]
            ortho = Mat4.orthogonal_projection(0, width, 0, height, -255, 255)
            window.projection = ortho  # type: ignore[attr-defined]
            self.hud.draw()
            if self.hud.visible:
                self.renderer.overlay(*self.hud.quad_triangles(), width, height)
            self.hud.draw_help()
            window.projection = saved  # type: ignore[attr-defined]
        t2 = time.perf_counter()
        self.timing = {"cpu_ms": 1e3 * (t1 - t0), "gl_ms": 1e3 * (t2 - t1)}

    def delete(self) -> None:
        self.renderer.delete()
