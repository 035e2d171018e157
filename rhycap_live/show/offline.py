"""Offline rendering: every frame of the run drawn headless at a fixed size, saved as PNG
files (``--frames DIR``) and/or encoded with the run's drum sound (``--video FILE.mp4``),
with a progress bar on the terminal. Frame ``k`` is the run at ``t = k / fps``; the video
runs at the trace's fps.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyglet
from numpy.typing import NDArray
from PIL import Image

from ..app import Show
from ..core.conductor import HitRecord
from ..core.director import Frame
from ..run.loop import frame_count
from .audio import RATE, sounds_of
from .gl_objects import OffscreenTarget
from .progress import Progress
from .soundtrack import mix
from .stage_view import StageView
from .video import VideoWriter
from .watch import Watch


class OfflineView:
    """Renders each frame ``show``'s run makes, as fast as the CPU allows.

    Args:
        show: the run.
        size: ``(width, height)`` of the pictures, pixels.
        frames: a folder for ``frame_000000.png``... (made if missing), or None.
        video: an ``.mp4`` to write (with the drum sound), or None.
        hud: draw the HUD over the scene.
        camera: the camera mode (``follow``, ``orbit`` or ``top``).
        progress: show a progress bar on stderr.
    """

    def __init__(
        self,
        show: Show,
        size: tuple[int, int],
        frames: Path | None = None,
        video: Path | None = None,
        hud: bool = True,
        camera: str = "follow",
        progress: bool = True,
    ) -> None:
        self.show = show
        self.size = size
        self.hud = hud
        # a hidden 1x1 window only for its (headless EGL) context; pictures go offscreen
        self.window = pyglet.window.Window(16, 16, visible=False)
        self.watch = Watch(show.director, show.conductor, show.ports)
        self.view = StageView(show, self.watch, self.window, size)
        self.view.camera.mode = camera
        if camera == "follow":
            self.view.camera.distance = 6.5
            self.view.camera.pitch = 0.42
        self.target = OffscreenTarget(*size)
        self.frames_dir = frames
        if frames is not None:
            frames.mkdir(parents=True, exist_ok=True)
        total = frame_count(show.seconds or 0.0, show.fps)
        self.writer: VideoWriter | None = None
        if video is not None:
            seconds = (total - 1) / show.fps + 1.0 / show.fps
            audio = mix(sounds_of(show), seconds, RATE)
            self.writer = VideoWriter(video, size, show.fps, audio, RATE)
        self.progress = Progress(total, "rendering") if progress else None
        self.count = 0

    name = "offline"

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.watch.observe(frame, hits)
        if self.count == 0:
            self.view.follow(frame.poses, blend=1.0)
        image = self.render()
        if self.frames_dir is not None:
            Image.fromarray(image).save(self.frames_dir / f"frame_{self.count:06d}.png")
        if self.writer is not None:
            self.writer.add(image)
        self.count += 1
        if self.progress is not None:
            self.progress.update(self.count)

    def render(self) -> NDArray[np.uint8]:
        """The picture of the latest frame, ``(height, width, 3)`` uint8."""
        self.window.switch_to()
        self.target.bind()
        self.view.draw(hud=self.hud)
        return self.target.read()

    def close(self, failed: bool = False) -> None:
        """Finish the video (drop it if the run ``failed``) and the progress bar, and free
        the GL objects."""
        try:
            if self.writer is not None:
                if failed:
                    self.writer.__exit__(RuntimeError, RuntimeError("run failed"), None)
                else:
                    self.writer.close()
        finally:
            if self.progress is not None:
                self.progress.close()
            self.view.delete()
            self.target.delete()
            self.window.close()
