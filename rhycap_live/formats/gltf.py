"""Export a whole run to glTF 2.0 binary (``.glb``): every lion with both dancers'
skeletons and skinned bodies, its head (jaw and eyelids moving) and its skinned costume, and
the animation, so Blender or a web viewer plays the whole dance.

File layout: a GLB container (12-byte header, a JSON chunk padded with spaces, a BIN chunk
padded with zeros; every chunk and every buffer view starts on a 4-byte boundary, one buffer
view per accessor, no strides) holding one buffer, one scene and one animation ``dance``.

Scene graph (``k`` a lion, ``role`` ``head`` or ``tail``, ``joint`` a name of
:data:`rhycap_live.core.body.JOINTS`)::

    lion<k>                      group node, identity: the common root of the lion's skins
      lion<k>_<role>.pelvis      translation and rotation animated
        lion<k>_<role>.chest     translation = the rest offset; rotation animated
          ...                    the 15 joints nested as core.body.PARENTS
      lion<k>_<derived>          a DERIVED_JOINTS frame (role.hips, ...); translation and
                                 rotation animated
      lion<k>_lion_head          the head's shell; translation and rotation animated
        lion<k>_lion_head.jaw      translation = the hinge's pivot; rotation animated
        lion<k>_lion_head.eyelids  likewise
        lion<k>_lion_head.l_ear    likewise (and .r_ear): a drum hit's ear flick
    lion<k>_<role>.body          the dancer's body, skinned to its 15 joint nodes
    lion<k>_costume              the costume, skinned to the nodes of COSTUME_JOINTS

Every joint node's translation is its rest offset from its parent (the pelvis's is its
world position), its rotation the local rotation of the pose, so a node's world transform is
the joint's world position and rotation (:func:`rhycap_live.core.fk.forward`). The lion-head
node's world transform is :func:`rhycap_live.scene.lion_head.head_matrices` (the head
dancer's ``held_at`` and ``held_rot``), a derived node's is
:func:`rhycap_live.scene.costume.derived_matrices`; the jaw and eyelid nodes turn about
their hinge by ``amount * max_angle`` with the amounts of
:func:`rhycap_live.scene.lion_head.expression` (the ears': ``ear_amount``),
so that a node's transform applied to its mesh equals ``hinge_matrix`` applied to the
part's own mesh. Skinned-mesh nodes are scene roots without transforms (as glTF asks); the
static TRS of every animated node is its first frame's.

Meshes, one set per lion palette (lions of the same palette share them):

- body: the :data:`rhycap_live.scene.dancer.SEGMENTS` merged, each vertex weighted 1.0 to its
  segment's joint; bound in the rest pose standing at the origin (pelvis at
  ``(0, pelvis_rest_height, 0)``, every rotation the identity), so a joint's inverse bind
  matrix is the inverse of its rest world transform (:func:`rest_world`);
- lion head: the shell, with its mirror (the triangles coloured ``palette.MIRROR``) as a
  second primitive of a metallic material; the jaw, eyelid and ear meshes moved by
  ``-pivot``;
- costume: :func:`rhycap_live.scene.costume.costume_model`'s mesh, weights and inverse bind
  matrices, bound in :func:`costume_bind` (influences of weight 0 are written as joint 0).

Vertex colours are ``COLOR_0`` (linear RGB, as glTF expects) under a white rough dielectric
material (metallic 0, roughness 0.8).

Animation: LINEAR samplers sharing one time accessor (seconds, with min and max; every
accessor has exact min and max); rotations are unit quaternions ``(x, y, z, w)``, each
node's kept on one hemisphere from frame to frame so the interpolation takes the short way.

Units: metres, seconds, y up (glTF's convention and the core's). Everything is
deterministic: the same input gives the same bytes.

Shapes: ``F`` frames, ``N`` dancers, ``J = 15`` joints, ``L`` lions, ``K`` costume
influences.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.body import JOINTS, PARENTS, Body
from ..core.director import Dancer, Director, default_starts
from ..core.pose_solver import PoseBatch
from ..core.rotations import axis_angle
from ..scene.costume import DERIVED_JOINTS, SkinnedMesh, costume_model, derived_matrices
from ..scene.dancer import SEGMENTS, segment_colour, segment_mesh
from ..scene.lion_head import (
    HingedPart,
    LionHeadModel,
    ear_amount,
    expression,
    head_matrices,
    lion_head_model,
)
from ..scene.mesh import Mesh, merge
from ..scene.palette import MIRROR, PALETTES, palette_for

Array = NDArray[np.float64]
Json = dict[str, Any]

_MAGIC = 0x46546C67  # b"glTF"
_CHUNK_JSON = 0x4E4F534A  # b"JSON"
_CHUNK_BIN = 0x004E4942  # b"BIN\0"
_ARRAY_BUFFER = 34962
_ELEMENT_ARRAY_BUFFER = 34963
_COMPONENT = {
    np.dtype(np.float32): 5126,
    np.dtype(np.uint32): 5125,
    np.dtype(np.uint16): 5123,
    np.dtype(np.uint8): 5121,
}
_TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
#: Material indices.
_CLOTH, _MIRROR = 0, 1


# --------------------------------------------------------------------------------------------
# The frames of a run


@dataclass(frozen=True)
class GltfAnimation:
    """What :func:`write_glb` animates, frame-major.

    Attributes:
        times: ``(F,)`` frame times, seconds, strictly increasing.
        root: ``(F, N, 3)`` pelvis positions of the ``N`` dancers, metres.
        local: ``(F, N, J, 3, 3)`` joint rotations relative to their parents (the pelvis's
            is its world rotation), as ``PoseBatch.local``.
        head: ``(F, L, 4, 4)`` world transforms of the ``L`` lion heads
            (:func:`rhycap_live.scene.lion_head.head_matrices`), rigid.
        blink: ``(F, L)`` how closed the eyelids are, 0..1.
        mouth: ``(F, L)`` how open the jaw is, 0..1.
        ears: ``(F, L)`` how far back the ears are flicked, 0..1.
        derived: ``(F, L, D, 4, 4)`` world transforms of the lions' costume influences
            that are no dancer's joint (:func:`rhycap_live.scene.costume.derived_matrices`,
            ``D = len(DERIVED_JOINTS)``), rigid.
    """

    times: Array
    root: Array
    local: Array
    head: Array
    blink: Array
    mouth: Array
    ears: Array
    derived: Array

    @property
    def frames(self) -> int:
        """``F``, the number of frames."""
        return int(self.times.shape[0])

    @property
    def dancers(self) -> int:
        """``N``, the number of dancers."""
        return int(self.root.shape[1])

    @property
    def lions(self) -> int:
        """``L``, the number of lions."""
        return int(self.head.shape[1])


def head_rows(dancers: Sequence[Dancer]) -> NDArray[np.int_]:
    """``(L,)`` the row of each lion's head dancer (lion ``k`` at index ``k``).

    Raises:
        ValueError: unless the dancers are rows ``0 .. N-1`` once each and every lion
            ``0 .. L-1`` has one ``head`` and one ``tail`` dancer.
    """
    if sorted(d.id for d in dancers) != list(range(len(dancers))):
        raise ValueError(f"dancers must be rows 0..{len(dancers) - 1}, once each")
    lions = sorted({d.lion for d in dancers})
    if lions != list(range(len(lions))):
        raise ValueError(f"lions must be numbered 0..{len(lions) - 1}, got {lions}")
    heads = np.full(len(lions), -1, dtype=np.int_)
    for lion in lions:
        roles = sorted((d.role, d.id) for d in dancers if d.lion == lion)
        if [r for r, _ in roles] != ["head", "tail"]:
            raise ValueError(f"lion {lion} must have one head and one tail dancer, got {roles}")
        heads[lion] = roles[0][1]
    return heads


class GltfRecorder:
    """Collects the frames of a run one by one: ``add`` after each ``Director.advance``.

    Each frame keeps the root and local rotations (as the BVH export does) and the lion
    heads' transforms and expressions, computed as it comes (a few small numpy calls).

    Args:
        dancers: the troupe (``Director.dancers``).

    Raises:
        ValueError: as :func:`head_rows`.
    """

    def __init__(self, dancers: Sequence[Dancer]) -> None:
        #: ``(L,)`` the row of each lion's head dancer.
        self.heads = head_rows(dancers)
        self._times: list[float] = []
        self._root: list[Array] = []
        self._local: list[Array] = []
        self._head: list[Array] = []
        self._blink: list[Array] = []
        self._mouth: list[Array] = []
        self._ears: list[Array] = []
        self._derived: list[Array] = []

    def __len__(self) -> int:
        return len(self._times)

    def add(self, t: float, poses: PoseBatch) -> None:
        """Record the poses of the frame at ``t`` seconds (copied: the caller may reuse them).

        Raises:
            ValueError: when ``poses`` is not of the troupe's ``N`` dancers.
        """
        n = 2 * self.heads.shape[0]
        if poses.root.shape[0] != n:
            raise ValueError(f"poses of {poses.root.shape[0]} dancers, the troupe has {n}")
        blink, mouth = expression(float(t), poses, self.heads)
        self._times.append(float(t))
        self._root.append(np.array(poses.root, dtype=np.float64))
        self._local.append(np.array(poses.local, dtype=np.float64))
        self._head.append(head_matrices(poses, self.heads))
        self._blink.append(np.asarray(blink, dtype=np.float64))
        self._mouth.append(np.asarray(mouth, dtype=np.float64))
        self._ears.append(ear_amount(poses, self.heads))
        self._derived.append(derived_matrices(poses, self.heads))

    def animation(self) -> GltfAnimation:
        """The recorded frames.

        Raises:
            ValueError: when there are none.
        """
        if not self._times:
            raise ValueError("no frames to export")
        return GltfAnimation(
            times=np.array(self._times),
            root=np.stack(self._root),
            local=np.stack(self._local),
            head=np.stack(self._head),
            blink=np.stack(self._blink),
            mouth=np.stack(self._mouth),
            ears=np.stack(self._ears),
            derived=np.stack(self._derived),
        )


# --------------------------------------------------------------------------------------------
# Rotations


def quaternions(m: Array) -> Array:
    """Unit quaternions ``(..., 4)`` as ``(x, y, z, w)`` of rotation matrices ``(..., 3, 3)``.

    Shepperd's method, batched: each matrix uses the formula pivoting on its largest of
    ``w, x, y, z`` (so it stays exact near 180 degrees); the result is normalised.
    """
    m = np.asarray(m, dtype=np.float64)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    trace = m00 + m11 + m22
    # four times the quaternion times its pivot component, one candidate per pivot
    cand = np.stack(
        [
            np.stack([m21 - m12, m02 - m20, m10 - m01, 1.0 + trace], axis=-1),
            np.stack([1.0 + m00 - m11 - m22, m01 + m10, m02 + m20, m21 - m12], axis=-1),
            np.stack([m01 + m10, 1.0 - m00 + m11 - m22, m12 + m21, m02 - m20], axis=-1),
            np.stack([m02 + m20, m12 + m21, 1.0 - m00 - m11 + m22, m10 - m01], axis=-1),
        ],
        axis=-2,
    )
    pivot = np.argmax(np.stack([trace, m00, m11, m22], axis=-1), axis=-1)
    q = np.take_along_axis(cand, pivot[..., None, None], axis=-2)[..., 0, :]
    out: Array = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return out


def continuous(q: Array) -> Array:
    """Quaternions ``(F, ..., 4)`` with signs flipped so that each is on the hemisphere of the
    previous frame's (``dot >= 0``); the first frame has ``w >= 0``."""
    q = np.array(q, dtype=np.float64)
    sign = np.ones(q.shape[:-1])
    sign[0] = np.where(q[0, ..., 3] < 0.0, -1.0, 1.0)
    if q.shape[0] > 1:
        dots = np.sum(q[1:] * q[:-1], axis=-1)
        sign[1:] = np.where(dots < 0.0, -1.0, 1.0)
    out: Array = q * np.cumprod(sign, axis=0)[..., None]
    return out


def _decompose(m: Array) -> tuple[Array, Array]:
    """Translations ``(..., 3)`` and unit quaternions ``(..., 4)`` of rigid ``(..., 4, 4)``."""
    rot = m[..., :3, :3]
    scale = np.linalg.norm(rot, axis=-2)
    if not np.allclose(scale, 1.0, atol=1e-5):
        raise ValueError("a transform to export as translation and rotation has a scale")
    return m[..., :3, 3].copy(), quaternions(rot)


# --------------------------------------------------------------------------------------------
# The binary buffer and its accessors


class _Document:
    """The glTF JSON being built and the bytes of its one buffer."""

    def __init__(self) -> None:
        self.nodes: list[Json] = []
        self.meshes: list[Json] = []
        self.skins: list[Json] = []
        self.accessors: list[Json] = []
        self.views: list[Json] = []
        self.samplers: list[Json] = []
        self.channels: list[Json] = []
        self._chunks: list[bytes] = []
        self._length = 0

    def accessor(self, data: NDArray[Any], kind: int, target: int | None = None) -> int:
        """Append ``data`` ``(count, ...)`` (float32 or unsigned ints; ``kind`` components a
        element, matrices already column-major) as a buffer view of its own and an accessor
        with exact ``min`` and ``max``; returns the accessor's index."""
        data = np.ascontiguousarray(data)
        count = int(data.shape[0])
        flat = data.reshape(count, kind)
        raw = flat.astype(flat.dtype.newbyteorder("<"), copy=False).tobytes()
        view: Json = {"buffer": 0, "byteOffset": self._length, "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        pad = -len(raw) % 4
        self._chunks += [raw, b"\0" * pad]
        self._length += len(raw) + pad
        self.views.append(view)
        is_float = data.dtype == np.float32
        low, high = flat.min(axis=0).tolist(), flat.max(axis=0).tolist()
        accessor: Json = {
            "bufferView": len(self.views) - 1,
            "componentType": _COMPONENT[data.dtype],
            "count": count,
            "type": _TYPE[kind],
            "min": [float(v) for v in low] if is_float else [int(v) for v in low],
            "max": [float(v) for v in high] if is_float else [int(v) for v in high],
        }
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def node(self, node: Json) -> int:
        self.nodes.append(node)
        return len(self.nodes) - 1

    def animate(self, node: int, path: str, times: int, values: Array) -> None:
        """A LINEAR channel moving ``path`` of ``node`` through ``values (F, 3 or 4)``."""
        output = self.accessor(values.astype(np.float32), values.shape[-1])
        self.samplers.append({"input": times, "interpolation": "LINEAR", "output": output})
        self.channels.append(
            {"sampler": len(self.samplers) - 1, "target": {"node": node, "path": path}}
        )

    def binary(self) -> bytes:
        return b"".join(self._chunks)


def _floats(v: Array) -> list[float]:
    """A vector as JSON numbers (float32 precision, as the viewer will read it)."""
    return [float(c) for c in np.asarray(v, dtype=np.float32)]


def _ibm(matrices: NDArray[np.floating[Any]]) -> NDArray[np.float32]:
    """``(K, 4, 4)`` matrices as the column-major float32 rows of a MAT4 accessor."""
    return np.ascontiguousarray(np.swapaxes(matrices, -1, -2)).reshape(-1, 16).astype(np.float32)


def _primitive(
    doc: _Document,
    mesh: Mesh,
    material: int,
    joints: NDArray[Any] | None = None,
    weights: NDArray[np.float32] | None = None,
) -> Json:
    attributes = {
        "POSITION": doc.accessor(mesh.positions.astype(np.float32), 3, _ARRAY_BUFFER),
        "NORMAL": doc.accessor(mesh.normals.astype(np.float32), 3, _ARRAY_BUFFER),
        "COLOR_0": doc.accessor(mesh.colours.astype(np.float32), 3, _ARRAY_BUFFER),
    }
    if joints is not None and weights is not None:
        attributes["JOINTS_0"] = doc.accessor(joints, 4, _ARRAY_BUFFER)
        attributes["WEIGHTS_0"] = doc.accessor(weights.astype(np.float32), 4, _ARRAY_BUFFER)
    index_type = np.uint16 if mesh.vertices <= 0xFFFF else np.uint32
    indices = doc.accessor(mesh.indices.reshape(-1).astype(index_type), 1, _ELEMENT_ARRAY_BUFFER)
    return {"attributes": attributes, "indices": indices, "material": material}


def _joint_indices(influences: NDArray[Any], joints: int) -> NDArray[Any]:
    return influences.astype(np.uint8 if joints <= 0xFF else np.uint16)


# --------------------------------------------------------------------------------------------
# The dancers


def rest_world(body: Body, root: Array | None = None) -> Array:
    """``(J, 4, 4)`` each joint's world transform at rest, the pelvis at ``root (3,)``
    (default ``(0, pelvis_rest_height, 0)``): translations only, metres."""
    origin = np.array([0.0, body.pelvis_rest_height, 0.0]) if root is None else root
    m = np.tile(np.eye(4), (len(JOINTS), 1, 1))
    for j, p in enumerate(PARENTS):
        m[j, :3, 3] = origin if p < 0 else m[p, :3, 3] + body.offsets[j]
    return m


def dancer_mesh(body: Body, lion: int) -> tuple[Mesh, NDArray[np.int_]]:
    """The body of a dancer of lion ``lion`` in the rest pose of :func:`rest_world` (vertex
    colours from its palette), and ``(V,)`` the joint each vertex rides."""
    rest = rest_world(body)
    palette = palette_for(lion)
    parts = [
        segment_mesh(s, body).coloured(segment_colour(s, palette)).transformed(rest[s.joint])
        for s in SEGMENTS
    ]
    joint = np.concatenate(
        [np.full(p.vertices, s.joint) for p, s in zip(parts, SEGMENTS, strict=True)]
    )
    return merge(parts), joint


def _check(dancers: Sequence[Dancer], anim: GltfAnimation) -> None:
    """Validate the inputs (see :func:`format_glb`)."""
    f, n, lions, j = anim.frames, anim.dancers, anim.lions, len(JOINTS)
    if f == 0:
        raise ValueError("no frames to export")
    expected = {
        "times": (f,),
        "root": (f, n, 3),
        "local": (f, n, j, 3, 3),
        "head": (f, lions, 4, 4),
        "blink": (f, lions),
        "mouth": (f, lions),
        "ears": (f, lions),
        "derived": (f, lions, len(DERIVED_JOINTS), 4, 4),
    }
    for name, shape in expected.items():
        a = getattr(anim, name)
        if a.shape != shape:
            raise ValueError(f"animation.{name} must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"animation.{name} must be finite")
    for name in ("head", "derived"):
        rot = getattr(anim, name)[..., :3, :3]
        if not np.allclose(rot @ np.swapaxes(rot, -1, -2), np.eye(3), atol=1e-5):
            raise ValueError(f"animation.{name} must be rigid (rotation and translation)")
    if f > 1 and not np.all(np.diff(anim.times.astype(np.float32)) > 0):
        raise ValueError("frame times must increase strictly (at float32 precision)")
    if len(dancers) != n or len(head_rows(dancers)) != lions:
        raise ValueError(
            f"the animation has {n} dancers in {lions} lions, got {len(dancers)} dancers"
        )


def _add_dancer(
    doc: _Document, dancer: Dancer, anim: GltfAnimation, body: Body, times: int
) -> list[int]:
    """The joint nodes of ``dancer`` (animated); returns their indices in joint order."""
    prefix = f"lion{dancer.lion}_{dancer.role}."
    rot = continuous(quaternions(anim.local[:, dancer.id]))  # (F, J, 4)
    nodes: list[int] = []
    for j, name in enumerate(JOINTS):
        translation = anim.root[0, dancer.id] if PARENTS[j] < 0 else body.offsets[j]
        nodes.append(
            doc.node(
                {
                    "name": prefix + name,
                    "translation": _floats(translation),
                    "rotation": _floats(rot[0, j]),
                }
            )
        )
    for j, p in enumerate(PARENTS):
        if p >= 0:
            doc.nodes[nodes[p]].setdefault("children", []).append(nodes[j])
    doc.animate(nodes[0], "translation", times, anim.root[:, dancer.id])
    for j in range(len(JOINTS)):
        doc.animate(nodes[j], "rotation", times, rot[:, j])
    return nodes


# --------------------------------------------------------------------------------------------
# The file


def _submesh(mesh: Mesh, triangles: NDArray[np.bool_]) -> Mesh:
    """The triangles of ``mesh`` where ``triangles (T,)`` is set, with only their vertices."""
    idx = mesh.indices[triangles]
    used = np.unique(idx)
    remap = np.zeros(mesh.vertices, dtype=np.uint32)
    remap[used] = np.arange(used.shape[0], dtype=np.uint32)
    return Mesh(mesh.positions[used], mesh.normals[used], mesh.colours[used], remap[idx])


def _shell_primitives(doc: _Document, shell: Mesh) -> list[Json]:
    """The lion head's shell: its mirror (every triangle all in ``MIRROR``) as a primitive of
    the metallic material, the rest of the cloth one."""
    mirror_vertex = np.all(np.abs(shell.colours - np.asarray(MIRROR, np.float32)) < 1e-6, axis=1)
    mirror = np.all(mirror_vertex[shell.indices], axis=1)
    parts = [(_submesh(shell, ~mirror), _CLOTH), (_submesh(shell, mirror), _MIRROR)]
    return [_primitive(doc, m, material) for m, material in parts if m.indices.shape[0]]


def _moved(mesh: Mesh, offset: Array) -> Mesh:
    m = np.eye(4)
    m[:3, 3] = offset
    return mesh.transformed(m)


def _hinge(
    doc: _Document, name: str, part: HingedPart, mesh: int, amount: Array, times: int
) -> int:
    """A node turning about ``part``'s hinge by ``amount (F,)`` (0..1), its mesh ``part.mesh``
    moved so the node's origin is the pivot."""
    angle = np.clip(amount, 0.0, 1.0) * part.max_angle
    rot = continuous(quaternions(axis_angle(np.asarray(part.axis, np.float64), angle)))
    node = doc.node(
        {
            "name": name,
            "translation": _floats(part.pivot),
            "rotation": _floats(rot[0]),
            "mesh": mesh,
        }
    )
    doc.animate(node, "rotation", times, rot)
    return node


def _skinned_primitive(doc: _Document, model: SkinnedMesh) -> Json:
    """The costume's primitive: its bind-pose mesh with up to four influences a vertex (an
    influence of weight 0 is written as joint 0, as glTF asks)."""
    weights = model.weights.astype(np.float32)
    joints = np.where(weights > 0.0, model.influences, 0)
    return _primitive(doc, model.mesh, _CLOTH, _joint_indices(joints, len(model.joints)), weights)


@dataclass(frozen=True)
class _LionMeshes:
    """The meshes (indices into ``meshes``) and models of the lions of one palette."""

    dancer: int
    shell: int
    jaw: int
    eyelids: int
    ears: tuple[int, int]
    costume: int
    costume_ibm: int
    head_model: LionHeadModel
    costume_model: SkinnedMesh


def _lion_meshes(doc: _Document, body: Body, lion: int, bind: PoseBatch) -> _LionMeshes:
    """Add the meshes of lion ``lion``'s palette: the dancers' body (skinned rigidly), the
    lion head's shell, jaw and eyelids (each hinged part's mesh moved so its pivot is the
    origin), and the costume (skinned, bound in ``bind``)."""
    palette = palette_for(lion)
    mesh, joint = dancer_mesh(body, lion)
    joints = np.zeros((mesh.vertices, 4), dtype=np.uint8)
    joints[:, 0] = joint
    weights = np.zeros((mesh.vertices, 4), dtype=np.float32)
    weights[:, 0] = 1.0
    head = lion_head_model(palette)
    costume = costume_model(palette, bind)
    jaw = _moved(head.jaw.mesh, -head.jaw.pivot)
    lids = _moved(head.eyelids.mesh, -head.eyelids.pivot)
    ears = [_moved(ear.mesh, -ear.pivot) for ear in head.ears]

    def add(name: str, primitives: list[Json]) -> int:
        doc.meshes.append({"name": f"{name} ({palette.name})", "primitives": primitives})
        return len(doc.meshes) - 1

    return _LionMeshes(
        dancer=add("dancer", [_primitive(doc, mesh, _CLOTH, joints, weights)]),
        shell=add("lion head", _shell_primitives(doc, head.shell)),
        jaw=add("jaw", [_primitive(doc, jaw, _CLOTH)]),
        eyelids=add("eyelids", [_primitive(doc, lids, _CLOTH)]),
        ears=(
            add("left ear", [_primitive(doc, ears[0], _CLOTH)]),
            add("right ear", [_primitive(doc, ears[1], _CLOTH)]),
        ),
        costume=add("costume", [_skinned_primitive(doc, costume)]),
        costume_ibm=doc.accessor(_ibm(costume.inverse_bind), 16),
        head_model=head,
        costume_model=costume,
    )


def _add_lion(
    doc: _Document,
    lion: int,
    meshes: _LionMeshes,
    dancers: Sequence[Dancer],
    body: Body,
    animation: GltfAnimation,
    body_ibm: int,
    times: int,
) -> list[int]:
    """Add lion ``lion``: its group node with both dancers' skeletons (``dancers``, head
    first) and the lion head, the dancers' body nodes and the costume node. Returns the
    lion's scene root nodes."""
    group = doc.node({"name": f"lion{lion}", "children": []})
    roots = [group]
    for dancer in dancers:
        nodes = _add_dancer(doc, dancer, animation, body, times)
        doc.nodes[group]["children"].append(nodes[0])
        doc.skins.append(
            {
                "name": f"lion{lion}_{dancer.role}",
                "inverseBindMatrices": body_ibm,
                "skeleton": nodes[0],
                "joints": nodes,
            }
        )
        holder = {
            "name": f"lion{lion}_{dancer.role}.body",
            "mesh": meshes.dancer,
            "skin": len(doc.skins) - 1,
        }
        roots.append(doc.node(holder))

    # the costume's influences that are no dancer's joint
    for d, derived in enumerate(DERIVED_JOINTS):
        at, rot = _decompose(animation.derived[:, lion, d])
        rot = continuous(rot)
        node = doc.node(
            {
                "name": f"lion{lion}_{derived}",
                "translation": _floats(at[0]),
                "rotation": _floats(rot[0]),
            }
        )
        doc.nodes[group]["children"].append(node)
        doc.animate(node, "translation", times, at)
        doc.animate(node, "rotation", times, rot)

    # the lion head, carried by the head dancer, with its jaw and eyelids
    at, rot = _decompose(animation.head[:, lion])
    rot = continuous(rot)
    name = f"lion{lion}_lion_head"
    head = doc.node(
        {
            "name": name,
            "translation": _floats(at[0]),
            "rotation": _floats(rot[0]),
            "mesh": meshes.shell,
        }
    )
    doc.nodes[group]["children"].append(head)
    doc.animate(head, "translation", times, at)
    doc.animate(head, "rotation", times, rot)
    blink, mouth = animation.blink[:, lion], animation.mouth[:, lion]
    model = meshes.head_model
    doc.nodes[head]["children"] = [
        _hinge(doc, name + ".jaw", model.jaw, meshes.jaw, mouth, times),
        _hinge(doc, name + ".eyelids", model.eyelids, meshes.eyelids, blink, times),
        *(
            _hinge(doc, f"{name}.{side}_ear", ear, mesh, animation.ears[:, lion], times)
            for side, ear, mesh in zip("lr", model.ears, meshes.ears, strict=True)
        ),
    ]

    # the costume, skinned to the lion head, the dancers' joints and the derived nodes
    by_name = {doc.nodes[i]["name"]: i for i in range(group, len(doc.nodes))}
    doc.skins.append(
        {
            "name": f"lion{lion}_costume",
            "inverseBindMatrices": meshes.costume_ibm,
            "skeleton": group,
            "joints": [by_name[f"lion{lion}_{j}"] for j in meshes.costume_model.joints],
        }
    )
    holder = {"name": f"lion{lion}_costume", "mesh": meshes.costume, "skin": len(doc.skins) - 1}
    roots.append(doc.node(holder))
    return roots


def _materials(doc: _Document) -> list[Json]:
    """The cloth material (vertex colours, rough dielectric) and, if a primitive uses it,
    the mirror's (metallic; the last, so dropping it renumbers nothing)."""

    def pbr(name: str, metallic: float, roughness: float) -> Json:
        return {
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "metallicFactor": metallic,
                "roughnessFactor": roughness,
            },
        }

    used = {p["material"] for m in doc.meshes for p in m["primitives"]}
    materials = [pbr("cloth", 0.0, 0.8)]
    if _MIRROR in used:
        materials.append(pbr("mirror", 1.0, 0.15))
    return materials


def costume_bind(body: Body) -> PoseBatch:
    """The pose the costume is bound in for dancers of ``body``: one lion at rest at the
    origin facing +z (``scene.costume.bind_pose`` for that body)."""
    return Director(default_starts(1), body).advance(0.0).poses


def format_glb(body: Body, dancers: Sequence[Dancer], animation: GltfAnimation) -> bytes:
    """The GLB bytes of a run (see the module docstring for what is in it).

    Args:
        body: the dancers' build.
        dancers: every dancer of the troupe (``Director.dancers``): ``id`` is its row in
            ``animation``; every lion ``0 .. L-1`` has one ``head`` and one ``tail``.
        animation: the run's frames.

    Raises:
        ValueError: on wrong shapes, no frames, non-finite values, times that do not
            increase, dancers that do not make whole lions, or lion-head transforms that
            are not rigid.
    """
    _check(dancers, animation)
    doc = _Document()
    times = doc.accessor(animation.times.astype(np.float32), 1)

    # meshes: one set per palette, shared by the lions (and both dancers) of that palette
    body_ibm = doc.accessor(_ibm(np.linalg.inv(rest_world(body))), 16)
    bind = costume_bind(body)
    meshes: dict[int, _LionMeshes] = {}
    for lion in range(animation.lions):
        if lion % len(PALETTES) not in meshes:
            meshes[lion % len(PALETTES)] = _lion_meshes(doc, body, lion, bind)

    roots: list[int] = []
    for lion in range(animation.lions):
        roots += _add_lion(
            doc,
            lion,
            meshes[lion % len(PALETTES)],
            sorted((d for d in dancers if d.lion == lion), key=lambda d: d.role),
            body,
            animation,
            body_ibm,
            times,
        )

    gltf: Json = {
        "asset": {"version": "2.0", "generator": "rhycap_live glTF export"},
        "scene": 0,
        "scenes": [{"name": "lion dance", "nodes": roots}],
        "nodes": doc.nodes,
        "meshes": doc.meshes,
        "materials": _materials(doc),
        "skins": doc.skins,
        "animations": [{"name": "dance", "samplers": doc.samplers, "channels": doc.channels}],
        "accessors": doc.accessors,
        "bufferViews": doc.views,
        "buffers": [{"byteLength": len(doc.binary())}],
    }
    return _glb(gltf, doc.binary())


def _glb(gltf: Json, binary: bytes) -> bytes:
    text = json.dumps(gltf, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return b"".join(
        [
            struct.pack("<III", _MAGIC, 2, total),
            struct.pack("<II", len(text), _CHUNK_JSON),
            text,
            struct.pack("<II", len(binary), _CHUNK_BIN),
            binary,
        ]
    )


def write_glb(
    path: str | Path, body: Body, dancers: Sequence[Dancer], animation: GltfAnimation
) -> None:
    """Write :func:`format_glb` of the run to ``path`` atomically (a temporary file in the
    same folder, renamed over ``path``; a failed write leaves ``path`` as it was).

    Raises:
        ValueError: as :func:`format_glb` (nothing is written then).
        OSError: when the file cannot be written.
    """
    data = format_glb(body, dancers, animation)
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
