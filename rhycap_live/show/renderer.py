"""Draws the troupe on its stage with OpenGL 3.3: reads a ``SceneState``, never changes it.

One bone buffer a frame holds every matrix the frame needs: the identity (for the static
stage), every lion's bones (lions grouped by palette, so each palette is one instanced draw)
and the goals' bones. Everything solid goes through the ``LIT`` program; shadows, paths and
goal halos through ``FLAT``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from pyglet import gl
from pyglet.graphics.shader import Shader, ShaderProgram

from ..core.body import Body
from ..core.pose_solver import PoseBatch
from ..core.stage import Stage
from ..scene import decals
from ..scene.lion_model import lion_bones, lion_mesh
from ..scene.palette import PALETTES
from ..scene.stage_model import GOAL_BONES, goal_bones, goal_model, stage_mesh
from . import shaders
from .camera import Camera
from .gl_objects import BoneBuffer, FlatTriangles, LitModel

Array = NDArray[np.float64]

SKY = (0.10, 0.09, 0.12)


@dataclass
class SceneState:
    """What is on stage at ``t`` seconds: the poses, each dancer's standing pelvis height
    ``rest_heights (N,)``, the goals ``(G, 2)`` and the planned paths (each ``(P, 2)``)."""

    t: float
    poses: PoseBatch
    rest_heights: Array
    goals: Array = field(default_factory=lambda: np.zeros((0, 2)))
    paths: list[Array] = field(default_factory=list)


@dataclass(frozen=True)
class Prepared:
    """A frame's CPU work, ready to upload: ``bones (M, 4, 4)`` (identity, lions by palette
    group, goals), where each group's and the goals' matrices start, and the decals."""

    bones: Array
    bases: list[int]
    per_lion: int
    goal_base: int
    goals: int
    decal_positions: Array
    decal_colours: Array


class Renderer:
    """The GPU side of the show for one stage and troupe (create it with a current context).

    Args:
        stage: the stage to build the floor and props of.
        lions: how many lions dance (lion ``k`` wears ``PALETTES[k % len(PALETTES)]``).
        body: the dancers' build.
    """

    def __init__(self, stage: Stage, lions: int, body: Body) -> None:
        self.lit = ShaderProgram(
            Shader(shaders.LIT_VERTEX, "vertex"), Shader(shaders.LIT_FRAGMENT, "fragment")
        )
        self.flat = ShaderProgram(
            Shader(shaders.FLAT_VERTEX, "vertex"), Shader(shaders.FLAT_FRAGMENT, "fragment")
        )
        self.stage = LitModel(stage_mesh(stage))
        self.groups: list[tuple[LitModel, NDArray[np.int_]]] = []
        for p, palette in enumerate(PALETTES[: max(1, min(lions, len(PALETTES)))]):
            members = np.arange(p, lions, len(PALETTES))
            mesh, bones, weights = lion_mesh(body, palette)
            self.groups.append((LitModel(mesh, bones, weights), members))
        goal_mesh, goal_bone = goal_model()
        gb = np.zeros((goal_mesh.vertices, 4))
        gb[:, 0] = goal_bone
        self.goal = LitModel(goal_mesh, gb)
        self.decals = FlatTriangles()
        self.overlay_triangles = FlatTriangles()
        self._ribbon_key: tuple[int, ...] | None = None
        self._ribbon_cache = decals.paths([])
        self.bones = BoneBuffer()

    def prepare(self, scene: SceneState) -> Prepared:
        """Everything the frame needs computed on the CPU (numpy; no GL calls)."""
        lion_mats = lion_bones(scene.poses, scene.t)  # (L, B, 4, 4)
        per_lion = lion_mats.shape[1]
        blocks = [np.eye(4)[None]]
        bases = []
        base = 1
        for _, members in self.groups:
            blocks.append(lion_mats[members].reshape(-1, 4, 4))
            bases.append(base)
            base += len(members) * per_lion
        goals = scene.goals
        if len(goals):
            blocks.append(goal_bones(goals, scene.t).reshape(-1, 4, 4))
        pos, col = zip(
            decals.shadows(scene.poses.root, scene.rest_heights),
            self._ribbons(scene.paths),
            decals.halos(goals, scene.t),
            strict=True,
        )
        return Prepared(
            np.concatenate(blocks),
            bases,
            per_lion,
            base,
            len(goals),
            np.concatenate(pos),
            np.concatenate(col),
        )

    def _ribbons(self, paths: list[Array]) -> tuple[Array, Array]:
        """The paths' ribbons, built again only when the paths change (a replan)."""
        key = tuple(id(p) for p in paths)
        if self._ribbon_key != key:
            self._ribbon_key = key
            self._ribbon_cache = decals.paths(paths)
        return self._ribbon_cache

    def submit(self, data: Prepared, camera: Camera, width: int, height: int) -> None:
        """Upload and draw what ``prepare`` computed into the bound framebuffer's
        ``width x height`` viewport."""
        self.bones.upload(data.bones)
        gl.glViewport(0, 0, width, height)
        gl.glClearColor(*SKY, 1.0)
        gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
        gl.glEnable(gl.GL_DEPTH_TEST)
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_CULL_FACE)
        gl.glDisable(gl.GL_BLEND)
        vp = camera.projection(width / max(height, 1)) @ camera.view()
        vp_cols = tuple(float(v) for v in vp.T.flatten())

        lit = self.lit
        lit.use()
        lit["u_view_projection"] = vp_cols
        lit["u_eye"] = tuple(float(v) for v in camera.eye())
        lit["u_bones"] = 0
        self._draw_lit(self.stage, 0, 1, 1)
        for (model, members), first in zip(self.groups, data.bases, strict=True):
            self._draw_lit(model, first, data.per_lion, len(members))
        if data.goals:
            self._draw_lit(self.goal, data.goal_base, GOAL_BONES, data.goals)
        lit.stop()

        self.decals.update(data.decal_positions, data.decal_colours)
        self.flat.use()
        self.flat["u_view_projection"] = vp_cols
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        gl.glDepthMask(gl.GL_FALSE)
        self.decals.draw()
        gl.glDepthMask(gl.GL_TRUE)
        self.flat.stop()
        gl.glBindVertexArray(0)
        gl.glDisable(gl.GL_DEPTH_TEST)

    def overlay(self, positions: Array, colours: Array, width: int, height: int) -> None:
        """Draw flat RGBA triangles given in window pixels (``(V, 3)``, ``(V, 4)``) over the
        picture: the HUD's lane."""
        ortho = np.array(
            [
                [2.0 / width, 0, 0, -1.0],
                [0, 2.0 / height, 0, -1.0],
                [0, 0, -1.0, 0],
                [0, 0, 0, 1.0],
            ]
        )
        self.overlay_triangles.update(positions, colours)
        self.flat.use()
        self.flat["u_view_projection"] = tuple(float(v) for v in ortho.T.flatten())
        gl.glDisable(gl.GL_DEPTH_TEST)
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        self.overlay_triangles.draw()
        self.flat.stop()
        gl.glBindVertexArray(0)

    def _draw_lit(self, model: LitModel, base: int, bone_count: int, instances: int) -> None:
        self.lit["u_base"] = base
        self.lit["u_bone_count"] = bone_count
        model.draw(instances)

    def delete(self) -> None:
        for model, _ in self.groups:
            model.delete()
        self.stage.delete()
        self.goal.delete()
        self.decals.delete()
        self.overlay_triangles.delete()
        self.bones.delete()
        self.lit.delete()
        self.flat.delete()
