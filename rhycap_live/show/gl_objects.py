"""Thin owners of OpenGL objects: vertex arrays for meshes, the bone texture buffer, an
offscreen target. Each creates its objects in the current context and deletes them in
``delete()``; nothing here knows about lions.

Arrays in: float32 (converted if needed); matrices ``(M, 4, 4)`` row-major numpy, uploaded as
columns (OpenGL's order).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pyglet import gl

from ..scene.mesh import Mesh


def _gen(fn: object) -> int:
    handle = gl.GLuint(0)
    fn(1, ctypes.byref(handle))  # type: ignore[operator]
    return int(handle.value)


def _delete(fn: object, handle: int) -> None:
    fn(1, ctypes.byref(gl.GLuint(handle)))  # type: ignore[operator]


def _buffer(target: int, data: NDArray[np.generic], usage: int = gl.GL_STATIC_DRAW) -> int:
    handle = _gen(gl.glGenBuffers)
    gl.glBindBuffer(target, handle)
    array = np.ascontiguousarray(data)
    gl.glBufferData(target, array.nbytes, array.ctypes.data, usage)
    return handle


class LitModel:
    """A mesh on the GPU for the ``LIT`` program: position, normal, colour, four bone
    indices and weights per vertex (``bones``/``weights`` ``(V, 4)``; default: every vertex
    rigidly on bone 0)."""

    def __init__(
        self,
        mesh: Mesh,
        bones: NDArray[np.generic] | None = None,
        weights: NDArray[np.generic] | None = None,
    ) -> None:
        v = mesh.vertices
        if bones is None:
            bones = np.zeros((v, 4))
        if weights is None:
            weights = np.zeros((v, 4))
            weights[:, 0] = 1.0
        interleaved = np.concatenate(
            [mesh.positions, mesh.normals, mesh.colours, bones, weights], axis=1
        ).astype(np.float32)
        self.count = int(mesh.indices.size)
        self.vao = _gen(gl.glGenVertexArrays)
        gl.glBindVertexArray(self.vao)
        self.vbo = _buffer(gl.GL_ARRAY_BUFFER, interleaved)
        stride = interleaved.shape[1] * 4
        offset = 0
        for location, size in enumerate((3, 3, 3, 4, 4)):
            gl.glEnableVertexAttribArray(location)
            gl.glVertexAttribPointer(
                location, size, gl.GL_FLOAT, gl.GL_FALSE, stride, ctypes.c_void_p(offset)
            )
            offset += size * 4
        self.ebo = _buffer(gl.GL_ELEMENT_ARRAY_BUFFER, mesh.indices.astype(np.uint32))
        gl.glBindVertexArray(0)

    def draw(self, instances: int = 1) -> None:
        """Draw ``instances`` copies (the program and its bone uniforms are set by the caller)."""
        if instances <= 0 or self.count == 0:
            return
        gl.glBindVertexArray(self.vao)
        gl.glDrawElementsInstanced(
            gl.GL_TRIANGLES, self.count, gl.GL_UNSIGNED_INT, ctypes.c_void_p(0), instances
        )

    def delete(self) -> None:
        _delete(gl.glDeleteBuffers, self.vbo)
        _delete(gl.glDeleteBuffers, self.ebo)
        _delete(gl.glDeleteVertexArrays, self.vao)


class FlatTriangles:
    """Unlit RGBA triangles whose vertices change (shadows, paths): ``update`` uploads
    ``positions (V, 3)`` and ``colours (V, 4)`` (every three vertices a triangle)."""

    def __init__(self) -> None:
        self.vao = _gen(gl.glGenVertexArrays)
        gl.glBindVertexArray(self.vao)
        self.vbo = _gen(gl.glGenBuffers)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self.vbo)
        for location, (size, offset) in enumerate(((3, 0), (4, 12))):
            gl.glEnableVertexAttribArray(location)
            gl.glVertexAttribPointer(
                location, size, gl.GL_FLOAT, gl.GL_FALSE, 28, ctypes.c_void_p(offset)
            )
        gl.glBindVertexArray(0)
        self.count = 0

    def update(self, positions: NDArray[np.generic], colours: NDArray[np.generic]) -> None:
        data = np.ascontiguousarray(np.concatenate([positions, colours], axis=1), np.float32)
        self.count = int(data.shape[0])
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self.vbo)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, data.nbytes, data.ctypes.data, gl.GL_STREAM_DRAW)

    def draw(self) -> None:
        if self.count:
            gl.glBindVertexArray(self.vao)
            gl.glDrawArrays(gl.GL_TRIANGLES, 0, self.count)

    def delete(self) -> None:
        _delete(gl.glDeleteBuffers, self.vbo)
        _delete(gl.glDeleteVertexArrays, self.vao)


class BoneBuffer:
    """The frame's bone matrices as a float texture (RGBA32F; a matrix is four texels in a
    row, ``width`` texels a row; pyglet's programs take no buffer-texture samplers)."""

    def __init__(self, width: int = 1024) -> None:
        self.width = width
        self.texture = _gen(gl.glGenTextures)
        gl.glBindTexture(gl.GL_TEXTURE_2D, self.texture)
        for name in (gl.GL_TEXTURE_MIN_FILTER, gl.GL_TEXTURE_MAG_FILTER):
            gl.glTexParameteri(gl.GL_TEXTURE_2D, name, gl.GL_NEAREST)
        self._rows = 0

    def upload(self, matrices: NDArray[np.float64]) -> None:
        """Upload ``(M, 4, 4)`` matrices (row-major numpy; stored as columns) and bind the
        texture to unit 0."""
        texels = np.swapaxes(matrices, 1, 2).reshape(-1, 4)
        rows = -(-texels.shape[0] // self.width)
        image = np.zeros((rows * self.width, 4), np.float32)
        image[: texels.shape[0]] = texels
        gl.glActiveTexture(gl.GL_TEXTURE0)
        gl.glBindTexture(gl.GL_TEXTURE_2D, self.texture)
        gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 4)
        if rows > self._rows:
            self._rows = rows
            gl.glTexImage2D(
                gl.GL_TEXTURE_2D,
                0,
                gl.GL_RGBA32F,
                self.width,
                rows,
                0,
                gl.GL_RGBA,
                gl.GL_FLOAT,
                image.ctypes.data,
            )
        else:
            gl.glTexSubImage2D(
                gl.GL_TEXTURE_2D,
                0,
                0,
                0,
                self.width,
                rows,
                gl.GL_RGBA,
                gl.GL_FLOAT,
                image.ctypes.data,
            )

    def delete(self) -> None:
        _delete(gl.glDeleteTextures, self.texture)


class OffscreenTarget:
    """A ``width x height`` framebuffer (8-bit RGBA, 24-bit depth, ``samples``x MSAA) that
    ``read()`` resolves and returns as an ``(height, width, 3)`` uint8 image, top row first."""

    def __init__(self, width: int, height: int, samples: int = 4) -> None:
        self.width, self.height, self.samples = width, height, samples
        self.fbo = _gen(gl.glGenFramebuffers)
        self.colour = _gen(gl.glGenRenderbuffers)
        self.depth = _gen(gl.glGenRenderbuffers)
        self.resolve_fbo = _gen(gl.glGenFramebuffers)
        self.resolve_colour = _gen(gl.glGenRenderbuffers)
        for rb, fmt, s in (
            (self.colour, gl.GL_RGBA8, samples),
            (self.depth, gl.GL_DEPTH_COMPONENT24, samples),
            (self.resolve_colour, gl.GL_RGBA8, 0),
        ):
            gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, rb)
            gl.glRenderbufferStorageMultisample(gl.GL_RENDERBUFFER, s, fmt, width, height)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, self.fbo)
        gl.glFramebufferRenderbuffer(
            gl.GL_FRAMEBUFFER, gl.GL_COLOR_ATTACHMENT0, gl.GL_RENDERBUFFER, self.colour
        )
        gl.glFramebufferRenderbuffer(
            gl.GL_FRAMEBUFFER, gl.GL_DEPTH_ATTACHMENT, gl.GL_RENDERBUFFER, self.depth
        )
        status = gl.glCheckFramebufferStatus(gl.GL_FRAMEBUFFER)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, self.resolve_fbo)
        gl.glFramebufferRenderbuffer(
            gl.GL_FRAMEBUFFER, gl.GL_COLOR_ATTACHMENT0, gl.GL_RENDERBUFFER, self.resolve_colour
        )
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, 0)
        if status != gl.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"offscreen framebuffer incomplete (status {status:#x})")

    def bind(self) -> None:
        """Draw into this target from now on (viewport set to its size)."""
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, self.fbo)
        gl.glViewport(0, 0, self.width, self.height)

    def _resolve(self) -> None:
        """Resolve the multisampled picture into the plain target, and read from that."""
        w, h = self.width, self.height
        gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, self.fbo)
        gl.glBindFramebuffer(gl.GL_DRAW_FRAMEBUFFER, self.resolve_fbo)
        gl.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, gl.GL_COLOR_BUFFER_BIT, gl.GL_NEAREST)
        gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, self.resolve_fbo)

    def read(self) -> NDArray[np.uint8]:
        """The finished image ``(height, width, 3)``, top row first."""
        w, h = self.width, self.height
        self._resolve()
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        out = np.empty((h, w, 4), np.uint8)
        gl.glReadPixels(0, 0, w, h, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, out.ctypes.data)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, 0)
        return np.ascontiguousarray(out[::-1, :, :3])

    def screenshot(self, path: Path | None = None) -> NDArray[np.uint8]:
        """The finished image (as ``read``), saved as PNG at ``path`` if given."""
        image = self.read()
        if path is not None:
            from PIL import Image

            Image.fromarray(image).save(path)
        return image

    def blit_to_screen(self) -> None:
        """Copy the (resolved) picture into the window's own framebuffer."""
        w, h = self.width, self.height
        self._resolve()
        gl.glBindFramebuffer(gl.GL_DRAW_FRAMEBUFFER, 0)
        gl.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, gl.GL_COLOR_BUFFER_BIT, gl.GL_NEAREST)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, 0)

    def delete(self) -> None:
        for fbo in (self.fbo, self.resolve_fbo):
            _delete(gl.glDeleteFramebuffers, fbo)
        for rb in (self.colour, self.depth, self.resolve_colour):
            _delete(gl.glDeleteRenderbuffers, rb)
