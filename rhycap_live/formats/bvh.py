"""Export a dancer's motion to BVH (Biovision Hierarchy), e.g. for import into Blender.

File layout (tab-indented, ``\\n`` line ends, ASCII)::

    HIERARCHY
    ROOT pelvis
    {
        OFFSET 0.000000 0.000000 0.000000
        CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
        JOINT chest
        {
            OFFSET 0.000000 22.000000 0.000000
            CHANNELS 3 Zrotation Xrotation Yrotation
            JOINT head
            {
                ...
                End Site
                {
                    OFFSET 0.000000 23.000000 0.000000
                }
            }
            ...
    }
    MOTION
    Frames: F
    Frame Time: 0.0166666667
    <one line per frame: every joint's channel values, in hierarchy order>

Hierarchy: the joints are named as :data:`rhycap_live.core.body.JOINTS` and nested as
:data:`~rhycap_live.core.body.PARENTS`, children in joint-index order, so the depth-first
order of the file (the order of the values on a frame line) is the order of ``JOINTS``.
Every joint without children (head, wrists, ankles) ends in an ``End Site``: the crown
(``body.head_top``), the fingertips (``body.hand``) and the toe tips (``body.toe``).

Units: ``OFFSET`` values and the root position are in centimetres (the body is in metres);
rotations in degrees; y up, as in the core. Blender's importer reads it with Scale 0.01 and
its default axes (Forward -Z, Up Y); the README gives every option, and a test imports our
files with Blender itself.

Channels (48 per frame): the root ``pelvis`` has ``6 Xposition Yposition Zposition Zrotation
Xrotation Yrotation``, every other joint ``3 Zrotation Xrotation Yrotation``, because DCC
importers (Blender's among them) build each joint's Euler order from its three rotation
channels and refuse a joint with fewer. The body still has 40 degrees of freedom
(:data:`rhycap_live.core.body.DOF`); the 8 extra channels are the Z and Y rotations of the
hinge joints (elbows and knees, ``DOF == 1``), always ``0.000000``. A hinge's ``Xrotation`` is
its signed angle about local +x. The hinge axes of :data:`~rhycap_live.core.body.LIMBS` are -x
for elbows and +x for knees, so a flexed elbow has a negative and a flexed knee a positive
``Xrotation``. The angle is read as ``atan2(R[2,1], R[1,1])``, i.e. a hinge matrix is
projected onto a rotation about x (and kept whole: a 150 degree knee stays 150 degrees, where
a ZXY decomposition would fold it into ``X <= 90``).

Euler order ZXY means a joint's local rotation is ``R = Rz @ Rx @ Ry`` (the channels are
listed in the order the rotations are multiplied; see
:func:`rhycap_live.core.rotations.to_euler_zxy`). Numbers are written with fixed precision
(``%.6f``, the frame time ``%.10f``: close enough that Blender's Update Scene FPS sets
exactly 60 fps, not a "custom" 59.99998) and ``-0.000000`` as ``0.000000``, so the same
input always gives byte-identical output.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..core.body import DOF, JOINTS, PARENTS, Body
from ..core.rotations import to_euler_zxy

Array = NDArray[np.float64]

_ROOT_CHANNELS = "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
_JOINT_CHANNELS = "3 Zrotation Xrotation Yrotation"
_CM = 100.0
_NUM = "%.6f"


def _children(joint: int) -> list[int]:
    return [j for j, p in enumerate(PARENTS) if p == joint]


def _depth_first(joint: int = 0) -> list[int]:
    order = [joint]
    for child in _children(joint):
        order.extend(_depth_first(child))
    return order


#: Joint indices in the order they appear in the file (equal to ``range(J)`` for ``JOINTS``).
ORDER: tuple[int, ...] = tuple(_depth_first())


def _fix_zero(text: str) -> str:
    # '-' only ever starts a number, and every number has exactly six decimals, so this
    # touches only numbers that round to zero.
    return text.replace("-0.000000", "0.000000")


def _vec(v: Array) -> str:
    return _fix_zero(" ".join(_NUM % float(c) for c in v))


def _end_site(body: Body, joint: int) -> Array:
    name = JOINTS[joint]
    if name == "head":
        return body.head_top
    if name.endswith("_wrist"):
        return body.hand
    if name.endswith("_ankle"):
        return body.toe
    return np.zeros(3)


def _channels(joint: int) -> str:
    return _ROOT_CHANNELS if PARENTS[joint] < 0 else _JOINT_CHANNELS


def _hierarchy(body: Body) -> list[str]:
    lines = ["HIERARCHY"]

    def emit(joint: int, depth: int) -> None:
        pad = "\t" * depth
        keyword = "ROOT" if PARENTS[joint] < 0 else "JOINT"
        lines.append(f"{pad}{keyword} {JOINTS[joint]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {_vec(body.offsets[joint] * _CM)}")
        lines.append(f"{pad}\tCHANNELS {_channels(joint)}")
        children = _children(joint)
        for child in children:
            emit(child, depth + 1)
        if not children:
            lines.append(f"{pad}\tEnd Site")
            lines.append(f"{pad}\t{{")
            lines.append(f"{pad}\t\tOFFSET {_vec(_end_site(body, joint) * _CM)}")
            lines.append(f"{pad}\t}}")
        lines.append(f"{pad}}}")

    emit(ORDER[0], 0)
    return lines


def _check(body: Body, root: Array, local: Array, fps: float) -> tuple[Array, Array]:
    j = len(JOINTS)
    if body.offsets.shape != (j, 3):
        raise ValueError(f"body.offsets must have shape ({j}, 3), got {body.offsets.shape}")
    root = np.asarray(root, dtype=np.float64)
    local = np.asarray(local, dtype=np.float64)
    if root.ndim != 2 or root.shape[1] != 3:
        raise ValueError(f"root must have shape (F, 3), got {root.shape}")
    if local.shape != (root.shape[0], j, 3, 3):
        raise ValueError(
            f"local must have shape (F, {j}, 3, 3) with F = {root.shape[0]} frames of root, "
            f"got {local.shape}"
        )
    if root.shape[0] == 0:
        raise ValueError("no frames to export")
    if not (np.all(np.isfinite(root)) and np.all(np.isfinite(local))):
        raise ValueError("root and local must be finite")
    if not (math.isfinite(fps) and fps > 0.0):
        raise ValueError(f"fps must be positive and finite, got {fps!r}")
    return root, local


def _motion_values(root: Array, local: Array) -> Array:
    """``(F, 48)`` channel values in file order: centimetres and degrees."""
    columns: list[Array] = []
    for joint in ORDER:
        rot = local[:, joint]
        if PARENTS[joint] < 0:
            columns.append(root * _CM)
        if DOF[joint] == 1:
            angle = np.degrees(np.arctan2(rot[:, 2, 1], rot[:, 1, 1]))
            zero = np.zeros_like(angle)
            columns.append(np.stack([zero, angle, zero], axis=1))  # Z X Y
        else:
            columns.append(np.degrees(to_euler_zxy(rot)))
    return np.concatenate(columns, axis=1)


def format_bvh(body: Body, root: Array, local: Array, fps: float) -> str:
    """The BVH text of one dancer's motion (see the module docstring for the layout).

    Args:
        body: the dancer's proportions (``offsets`` and end sites are written in cm).
        root: ``(F, 3)`` world pelvis positions per frame, metres.
        local: ``(F, J, 3, 3)`` local joint rotations per frame (the pelvis's is its world
            rotation), as taken by :func:`rhycap_live.core.fk.forward`.
        fps: frames per second; the frame time written is ``1 / fps`` seconds.

    Raises:
        ValueError: on wrong shapes, no frames, non-finite values or ``fps <= 0``.
    """
    root, local = _check(body, root, local, fps)
    values = _motion_values(root, local)
    lines = _hierarchy(body)
    lines.append("MOTION")
    lines.append(f"Frames: {values.shape[0]}")
    lines.append("Frame Time: %.10f" % (1.0 / fps))
    row = " ".join([_NUM] * values.shape[1])
    lines.append(_fix_zero("\n".join(row % tuple(frame) for frame in values.tolist())))
    return "\n".join(lines) + "\n"


def write_bvh(path: str | Path, body: Body, root: Array, local: Array, fps: float) -> None:
    """Write :func:`format_bvh` of the motion to ``path`` (ASCII, ``\\n`` line ends).

    Raises:
        ValueError: as :func:`format_bvh` (nothing is written then).
        OSError: when the file cannot be written.
    """
    text = format_bvh(body, root, local, fps)
    with open(path, "w", encoding="ascii", newline="\n") as f:
        f.write(text)


def bvh_paths(stem: str | Path, dancers: Sequence[tuple[int, str]]) -> list[Path]:
    """One BVH path per dancer from ``--export STEM.bvh``: ``STEM-<lion>-<role>.bvh``.

    ``out/dance.bvh`` with dancers ``[(0, "head"), (0, "tail")]`` gives
    ``out/dance-0-head.bvh`` and ``out/dance-0-tail.bvh``; a stem without the ``.bvh`` suffix
    (any case) is treated the same way (``out/dance`` gives the same paths).

    Raises:
        ValueError: on an empty file stem, a negative lion, a role that is empty or holds a
            path separator, or the same dancer twice.
    """
    stem = Path(stem)
    base = stem.name
    if base.lower().endswith(".bvh"):
        base = base[: -len(".bvh")]
    if not base:
        raise ValueError(f"export path {str(stem)!r} has an empty file name")
    seen: set[tuple[int, str]] = set()
    paths: list[Path] = []
    for lion, role in dancers:
        if lion < 0:
            raise ValueError(f"lion index must be >= 0, got {lion}")
        if not role or "/" in role or "\\" in role:
            raise ValueError(f"bad dancer role {role!r}")
        if (lion, role) in seen:
            raise ValueError(f"dancer ({lion}, {role!r}) listed twice")
        seen.add((lion, role))
        paths.append(stem.with_name(f"{base}-{lion}-{role}.bvh"))
    return paths
