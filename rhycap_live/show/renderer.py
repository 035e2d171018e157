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
        self.lions = lions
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
        self.bones = BoneBuffer()

    def draw(self, scene: SceneState, camera: Camera, width: int, height: int) -> None:
        """Draw ``scene`` into the bound framebuffer's ``width x height`` viewport."""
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
        self.bones.upload(np.concatenate(blocks))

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
        for (model, members), first in zip(self.groups, bases, strict=True):
            self._draw_lit(model, first, per_lion, len(members))
        if len(goals):
            self._draw_lit(self.goal, base, GOAL_BONES, len(goals))
        lit.stop()

        pos, col = zip(
            decals.shadows(scene.poses.root, scene.rest_heights),
            decals.paths(scene.paths),
            decals.halos(goals, scene.t),
            strict=True,
        )
        self.decals.update(np.concatenate(pos), np.concatenate(col))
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
        self.bones.delete()
        self.lit.delete()
        self.flat.delete()
