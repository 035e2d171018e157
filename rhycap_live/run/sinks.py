"""Sinks: everything a run's frames go to, in one shape (``observe`` each frame, ``close``
at the end). A sink is made (and its files or ports opened) inside the run's ``ExitStack``,
so one that fails to open closes those made before it. A new output is one class here (or
beside its port: ``live/sinks.py``), never a branch in the frame loop.

The window is also a ``Display``: besides watching each frame it draws the newest one, at
most once a display period, when the loop has caught up with the wall clock.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..core.conductor import HitRecord
from ..core.director import Director, Frame
from ..formats import bvh, gltf, trace


class Sink(Protocol):
    """An output of the run."""

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        """Take the frame the director just made and the hits that came before it."""
        ...

    def close(self, failed: bool) -> None:
        """The run is over (``failed``: it stopped on an error: drop unfinished files)."""
        ...


#: Makes (opens) a sink; called inside the run's ``ExitStack``.
SinkFactory = Callable[[], Sink]


@runtime_checkable
class Display(Protocol):
    """A sink on a screen: the loop pumps its events and lets it draw the newest frame."""

    def pump(self) -> bool:
        """Handle the window's events (keys, clicks); False once it is closed."""
        ...

    def present(self, now: float) -> bool:
        """Draw the newest frame if a display period has passed since the last draw at
        ``now`` seconds of run time; True if it drew."""
        ...


class TraceSink:
    """``--trace``: the header at once, then per frame the source's own lines (``more``:
    a Link session's changes), its hits, plans, actions and poses."""

    name = "trace"

    def __init__(
        self,
        path: Path,
        fps: float,
        director: Director,
        header: dict[str, Any],
        more: Callable[[], list[str]] = list,
    ):
        self.more = more
        self.writer = trace.TraceWriter(path).__enter__()
        try:
            self.writer.write(trace.header_line(fps, director.dancers, header))
        except BaseException:
            self.writer.__exit__(None, None, None)
            raise

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        write = self.writer.write
        for line in self.more():
            write(line)
        for hit in hits:
            write(trace.hit_line(hit))
        for plan in frame.plans:
            write(trace.plan_line(plan))
        for action in frame.actions:
            write(trace.action_line(action))
        poses = frame.poses
        write(trace.frame_line(frame.t, poses.positions, frame.facing, poses.clamped))

    def close(self, failed: bool) -> None:
        self.writer.__exit__(None, None, None)


class GltfSink:
    """``--export FILE.glb``: the whole troupe as glTF, every file written at the end (none
    when no frame ran or the run failed); ``written`` lists them."""

    name = "glTF"

    def __init__(self, paths: Sequence[Path], director: Director, written: list[Path]):
        self.paths = list(paths)
        self.director = director
        self.recorder = gltf.GltfRecorder(director.dancers)
        self.written = written

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.recorder.add(frame.t, frame.poses)

    def close(self, failed: bool) -> None:
        if failed or not len(self.recorder):
            return
        director = self.director
        animation = self.recorder.animation()
        for path in self.paths:
            path.parent.mkdir(parents=True, exist_ok=True)
            gltf.write_glb(path, director.body, director.dancers, animation)
            self.written.append(path)


class BvhSink:
    """``--export STEM``: one BVH per dancer and stem, written at the end (none when no frame
    ran or the run failed); ``written`` lists them."""

    name = "BVH"

    def __init__(
        self, stems: Sequence[Path], director: Director, fps: float, written: list[Path]
    ) -> None:
        self.stems = list(stems)
        self.director = director
        self.fps = fps
        self.written = written
        self.roots: list[NDArray[np.float64]] = []
        self.locals: list[NDArray[np.float64]] = []

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.roots.append(frame.poses.root)
        self.locals.append(frame.poses.local)

    def close(self, failed: bool) -> None:
        if failed or not self.roots:
            return
        director = self.director
        root, local = np.stack(self.roots), np.stack(self.locals)
        dancers = [(d.lion, d.role) for d in director.dancers]
        for stem in self.stems:
            paths = bvh.bvh_paths(stem, dancers)
            for d, path in zip(director.dancers, paths, strict=True):
                path.parent.mkdir(parents=True, exist_ok=True)
                bvh.write_bvh(path, director.body, root[:, d.id], local[:, d.id], self.fps)
            self.written += paths


def export_sinks(
    paths: Sequence[Path], director: Director, fps: float, glb: list[Path], bvhs: list[Path]
) -> list[SinkFactory]:
    """The ``--export`` sinks: ``.glb`` files as glTF, anything else a BVH stem (each format
    collected once however many files ask for it)."""
    glbs = [p for p in paths if p.suffix.lower() == ".glb"]
    stems = [p for p in paths if p.suffix.lower() != ".glb"]
    out: list[SinkFactory] = []
    if glbs:
        out.append(lambda: GltfSink(glbs, director, glb))
    if stems:
        out.append(lambda: BvhSink(stems, director, fps, bvhs))
    return out
