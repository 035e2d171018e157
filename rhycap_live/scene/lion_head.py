"""The southern lion's head (Fut San style) as plain numpy geometry, and its expression.

Head frame: the origin is ``PoseBatch.held_at`` of the head dancer and the axes are the
columns of ``held_rot`` (x left, y up, z forward), metres. The head dancer's hands grip the
handles ``core.pose_solver.HANDLES`` inside it, his skull sits about 0.3 m behind the origin
and he looks out of the lion's mouth; the head is open at the back and underneath, where he
goes in and where the costume (``scene.costume``) is sewn to the back rim.

The shell is a cap of a rounded box-ellipsoid around an axis that points forward and up;
everything else (eyes, eyelids, horn, mirror, ears, cheeks, nose, fur, the jaw) is placed on
it by direction. Four parts move: the jaw (``amount`` 1 = the mouth wide open), both upper
eyelids in one mesh (``amount`` 1 = closed) and each ear (``amount`` 1 = flicked back, as a
tom's accent does: ``core.accent``).

Shapes: ``L`` lions; matrices ``(L, 4, 4)``; ``blink``, ``mouth``, ``ears (L,)`` in 0..1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.accent import FACE_EARS, FACE_FLASH, FACE_JAW
from ..core.face import MOUTH, smoothstep
from ..core.pose_solver import PoseBatch
from ..core.rotations import axis_angle
from .mesh import (
    Mesh,
    disc,
    flipped,
    merge,
    spikes,
    surface,
    swept_tube,
    uv_sphere,
    vertex_normals,
)
from .palette import EYE_WHITE, MIRROR, PUPIL, LionPalette

Array = NDArray[np.float64]
RGB = tuple[float, float, float]


def _const(*values: float) -> Array:
    """A read-only constant vector."""
    a = np.array(values, dtype=np.float64)
    a.flags.writeable = False
    return a


#: Centre and semi-axes of the shell's rounded box-ellipsoid, head frame, metres.
SHELL_CENTRE = _const(0.0, 0.08, -0.10)
SHELL_RADII = _const(0.37, 0.34, 0.43)
#: Superellipsoid exponent of the shell: 2 is an ellipsoid, more is boxier.
SHELL_POWER = 2.5
#: The shell is the cap of directions within OPENING_ANGLE of an axis raised OPENING_TILT
#: above forward (both in the ellipsoid's unit-sphere space), radians: the back opening.
OPENING_TILT = np.radians(60.0)
OPENING_ANGLE = np.radians(110.0)
#: How far the mouth's inside is pushed into the shell behind the jaw (fraction of radius).
MOUTH_DEPTH = 0.22
#: Eyeball radius and the eyelids' radius, metres.
EYE_RADIUS = 0.07
LID_RADIUS = 0.079
#: Elevation about x of the open eyelid's lower and upper edges, radians (0 = forward).
LID_OPEN = (np.radians(38.0), np.radians(175.0))
#: How far the lids turn to close and the jaw to open, radians.
BLINK_ANGLE = np.radians(112.0)
JAW_ANGLE = 0.55
#: How far an ear turns back about its base when it flicks fully, radians.
EAR_ANGLE = 0.7
#: Where the left ear sits on the shell (head frame, before projecting onto it), metres.
EAR_AT = (0.27, 0.30, -0.12)
#: The lower jaw: top (lip) height, centre depth and semi-axes of its bowl, head frame.
JAW_TOP = -0.015
JAW_CENTRE_Z = 0.16
JAW_RADII = _const(0.27, 0.27, 0.23)
#: Tongue and teeth (not per lion), linear RGB.
TONGUE: RGB = (0.70, 0.12, 0.16)
TEETH: RGB = (0.95, 0.95, 0.90)

#: Blinks: mean seconds between two, how long one lasts (seconds).
BLINK_EVERY = 3.6
BLINK_SECONDS = 0.15
#: The mouth works a little all the time, at CHEW_HZ: an open mouth varies by the fraction
#: CHEW, and a shut one breathes, ajar by up to BREATH.
CHEW = 0.15
CHEW_HZ = 1.3
BREATH = 0.08

_X = _const(1.0, 0.0, 0.0)


@dataclass(frozen=True)
class HingedPart:
    """A part that turns by ``amount * max_angle`` radians about ``axis`` through ``pivot``.

    Attributes:
        mesh: its geometry at amount 0, head frame.
        pivot: ``(3,)`` a point on the hinge, head frame, metres.
        axis: ``(3,)`` unit hinge axis, head frame (right-hand rule for positive angles).
        max_angle: the turn at amount 1, radians.
    """

    mesh: Mesh
    pivot: Array
    axis: Array
    max_angle: float


@dataclass(frozen=True)
class LionHeadModel:
    """A lion head in its own frame: the rigid ``shell`` and the hinged parts (the ears
    left, then right)."""

    shell: Mesh
    jaw: HingedPart
    eyelids: HingedPart
    ears: tuple[HingedPart, HingedPart]

    @property
    def vertices(self) -> int:
        """Vertices of all the meshes."""
        parts = (self.jaw, self.eyelids, *self.ears)
        return self.shell.vertices + sum(p.mesh.vertices for p in parts)


# -- the shell surface ------------------------------------------------------------------


def _opening_axes() -> tuple[Array, Array, Array]:
    """``(a, e1, e2)`` right-handed: the cap axis and two directions across it."""
    a = np.array([0.0, np.sin(OPENING_TILT), np.cos(OPENING_TILT)])
    e1 = _X.copy()
    return a, e1, np.cross(a, e1)


def _mouth_weight(d: Array) -> Array:
    """``(...)`` 0..1: how much unit shell direction ``d (..., 3)`` lies behind the jaw."""
    front = smoothstep(d[..., 2], 0.0, 0.4)
    below = smoothstep(-d[..., 1], 0.10, 0.32)
    narrow = smoothstep(0.78 - np.abs(d[..., 0]), 0.0, 0.25)
    return front * below * narrow


def _radius(d: Array) -> Array:
    """``(...)`` the shell's radius along unit direction ``d (..., 3)`` (unit-sphere space)."""
    n = SHELL_POWER
    r = np.sum(np.abs(d) ** n, axis=-1) ** (-1.0 / n)
    # a high, rounded forehead
    brow = np.exp(-((d[..., 1] - 0.55) ** 2 + (d[..., 2] - 0.75) ** 2 + d[..., 0] ** 2) / 0.12)
    return np.asarray(r * (1.0 + 0.06 * brow) * (1.0 - MOUTH_DEPTH * _mouth_weight(d)), np.float64)


def _shell_point(d: Array) -> Array:
    """``(..., 3)`` head-frame shell points along unit directions ``d (..., 3)``."""
    return SHELL_CENTRE + SHELL_RADII * (_radius(d)[..., None] * d)


def _direction(target: Array) -> Array:
    """Unit shell direction of the head-frame point ``target (..., 3)``."""
    q = (np.asarray(target, np.float64) - SHELL_CENTRE) / SHELL_RADII
    return _unit(q)


def inside_shell(points: Array) -> NDArray[np.bool_]:
    """``(...)`` whether each head-frame point of ``points (..., 3)`` is inside the head's
    shell (hidden by it: the dancer's head and hands under the lion head)."""
    q = (np.asarray(points, np.float64) - SHELL_CENTRE) / SHELL_RADII
    r = np.linalg.norm(q, axis=-1)
    d = q / np.maximum(r, 1e-12)[..., None]
    return np.asarray(r < _radius(d), np.bool_)


def on_shell(target: Array) -> tuple[Array, Array]:
    """Where the ray from the shell's centre through ``target (..., 3)`` meets the shell:
    ``(points, outward unit normals)``, both ``(..., 3)``, head frame."""
    d = _direction(target)
    p = _shell_point(d)
    helper = np.where(np.abs(d[..., 1:2]) < 0.9, [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    t1 = np.cross(d, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(d, t1)
    h = 1e-4
    d1 = _shell_point(_unit(d + h * t1)) - _shell_point(_unit(d - h * t1))
    d2 = _shell_point(_unit(d + h * t2)) - _shell_point(_unit(d - h * t2))
    n = _unit(np.cross(d1, d2))
    n = np.where(np.sum(n * (p - SHELL_CENTRE), axis=-1, keepdims=True) < 0, -n, n)
    return p, n


def _unit(v: Array) -> Array:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True), np.float64)


def _cap_directions(rows: int, cols: int, theta_max: float) -> Array:
    """``(rows, cols, 3)`` unit directions: rows from the cap's pole out to ``theta_max``."""
    a, e1, e2 = _opening_axes()
    theta = np.linspace(0.0, theta_max, rows)[:, None, None]
    phi = np.linspace(0.0, 2 * np.pi, cols, endpoint=False)[None, :, None]
    # the first row is a small ring round the pole (a fan closes it), not a point
    theta = np.maximum(theta, 0.02)
    return np.asarray(
        np.cos(theta) * a + np.sin(theta) * (np.cos(phi) * e1 + np.sin(phi) * e2), np.float64
    )


def back_rim(points: int = 33, spread: float = np.radians(105.0)) -> Array:
    """``(points, 3)`` head-frame points along the shell's back rim, from the left
    (``+x``) over the top to the right, ``spread`` radians either side of the top (the part
    the costume is sewn to); the rim's bottom is in front, under the head."""
    a, e1, e2 = _opening_axes()
    phi = np.pi / 2 + np.linspace(-spread, spread, points)[:, None]
    d = np.cos(OPENING_ANGLE) * a + np.sin(OPENING_ANGLE) * (np.cos(phi) * e1 + np.sin(phi) * e2)
    return _shell_point(d)


# -- parts ------------------------------------------------------------------------------


_UP = _const(0.0, 1.0, 0.0)


def _frame(z: Array, up: Array = _UP) -> Array:
    """``(3, 3)`` rotation whose z column is unit ``z`` and whose y column leans to ``up``."""
    z = _unit(z)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(np.array([0.0, 0.0, 1.0]), z)
    x = _unit(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def _placed(
    mesh: Mesh, rot: Array, at: Array, scale: Array | tuple[float, float, float] | float = 1.0
) -> Mesh:
    """``mesh`` scaled along its own axes, turned by ``rot (3, 3)`` and moved to ``at``."""
    m = np.eye(4)
    m[:3, :3] = rot @ np.diag(np.broadcast_to(np.asarray(scale, np.float64), (3,)))
    m[:3, 3] = at
    return mesh.transformed(m)


def _mirror_x(mesh: Mesh) -> Mesh:
    """``mesh`` reflected to the other side (x -> -x), winding kept outward."""
    pos = mesh.positions * np.array([-1.0, 1.0, 1.0], np.float32)
    nrm = mesh.normals * np.array([-1.0, 1.0, 1.0], np.float32)
    return Mesh(pos, nrm, mesh.colours, np.ascontiguousarray(mesh.indices[:, ::-1]))


def _both_sides(mesh: Mesh) -> Mesh:
    return merge([mesh, _mirror_x(mesh)])


def _paint(mesh: Mesh, rgb: RGB | Array) -> Mesh:
    return mesh.coloured(np.asarray(rgb, np.float64).tolist())


def _shell_mesh(palette: LionPalette, eyes: Array) -> Mesh:
    """The outer shell (main; the face around the eyes; the mouth's inside) and its lining."""
    d = _cap_directions(22, 40, OPENING_ANGLE)
    p = _shell_point(d)
    main = np.asarray(palette.main)
    face = np.asarray(palette.face)
    rgb = np.broadcast_to(main, p.shape).copy()
    near_eye = np.min(np.linalg.norm(p[..., None, :] - eyes, axis=-1), axis=-1) < 0.118
    rgb[near_eye] = face
    rgb[_mouth_weight(d) > 0.35] = 0.55 * face
    outer = surface(p, rgb, wrap=True)
    # the lining, a little inside, seen through the back opening, and the strip that joins
    # the two round the rim
    d_in = _cap_directions(12, 40, OPENING_ANGLE)
    p_in = SHELL_CENTRE + (SHELL_RADII - 0.025) * (_radius(d_in)[..., None] * d_in)
    dark = 0.4 * face
    lining = flipped(surface(p_in, np.broadcast_to(dark, p_in.shape), wrap=True))
    edge = np.stack([p[-1], p_in[-1]])
    strip = surface(edge, np.broadcast_to(dark, edge.shape), wrap=True)
    # the fans that close both at the pole (the rings run counter-clockwise seen from it)
    a = _opening_axes()[0]
    pole = _fan(_shell_point(a), p[0], up=True).coloured(main.tolist())
    pole_in = _fan(SHELL_CENTRE + (SHELL_RADII - 0.025) * (_radius(a) * a), p_in[0], up=False)
    return merge([outer, lining, strip, pole, pole_in.coloured(dark.tolist())])


def _eye_centres() -> tuple[Array, Array]:
    """``(2, 3)`` centres of the left and right eyeballs and ``(2, 3)`` where they look."""
    p, n = on_shell(np.array([0.15, 0.17, 0.40]))
    centre = p - 0.018 * n
    both = np.stack([centre, centre * [-1.0, 1.0, 1.0]])
    look = _unit(np.array([[0.18, 0.02, 1.0], [-0.18, 0.02, 1.0]]))
    return both, look


def _eyes(eyes: Array, look: Array) -> Mesh:
    parts = []
    for c, f in zip(eyes, look, strict=True):
        parts.append(_paint(uv_sphere(EYE_RADIUS, 8, 14).transformed(_translate(c)), EYE_WHITE))
        pupil = _placed(uv_sphere(1.0, 6, 10), _frame(f), c + 0.056 * f, (0.03, 0.03, 0.016))
        parts.append(_paint(pupil, PUPIL))
    return merge(parts)


def _translate(v: Array) -> Array:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def _eyelids(palette: LionPalette, eyes: Array) -> Mesh:
    """Both upper lids (open): wedges of a sphere round each eye, about the x axis, with
    lashes of fur along their lower edges."""
    lo, hi = LID_OPEN
    alpha = np.linspace(lo, hi, 9)[:, None]
    beta = np.linspace(np.pi / 2 - 0.05, -np.pi / 2 + 0.05, 11)[None, :]
    # rows: elevation about x going up and over; columns: from left (+x) to right (-x)
    u = np.stack(
        np.broadcast_arrays(
            np.sin(beta), np.cos(beta) * np.sin(alpha), np.cos(beta) * np.cos(alpha)
        ),
        axis=-1,
    )
    parts = []
    for c in eyes:
        rgb = np.broadcast_to(np.asarray(palette.main), u.shape).copy()
        rgb[:2] = palette.accent
        parts.append(surface(c + LID_RADIUS * u, rgb))
        b = np.linspace(-1.0, 1.0, 7)
        edge = np.stack([np.sin(b), np.cos(b) * np.sin(lo), np.cos(b) * np.cos(lo)], -1)
        tips = edge + 0.55 * np.array([0.0, -0.35, 0.9])
        parts.append(
            _paint(
                spikes(
                    c + 0.98 * LID_RADIUS * edge, c + LID_RADIUS * edge + 0.035 * _unit(tips), 0.008
                ),
                palette.trim,
            )
        )
    return merge(parts)


def _fur_row(
    bases: Array, directions: Array, length: Array | float, radius: float, rgb: RGB
) -> Mesh:
    """Tufts of fur from ``bases (P, 3)`` along ``directions (P, 3)``."""
    length = np.broadcast_to(np.asarray(length, np.float64), (len(bases),))
    return _paint(spikes(bases, bases + _unit(directions) * length[:, None], radius), rgb)


def _eyebrows(palette: LionPalette, eyes: Array) -> Mesh:
    """Two rows of long fur arching over the left eye (mirrored to the right)."""
    c = eyes[0]
    s = np.linspace(-1.0, 1.0, 9)
    rows = []
    for lift, length in ((0.095, 0.085), (0.125, 0.07)):
        target = c + np.stack([0.085 * s, lift - 0.03 * s**2, -0.02 + 0.0 * s], -1)
        base, n = on_shell(target)
        direction = n + np.array([0.0, 0.9, 0.4]) + np.stack([0.5 * s, 0 * s, 0 * s], -1)
        rows.append(_fur_row(base, direction, length * (1.0 - 0.25 * s**2), 0.018, palette.trim))
    return _both_sides(merge(rows))


def _mirror_and_horn(palette: LionPalette) -> Mesh:
    p, n = on_shell(np.array([0.0, 0.34, 0.28]))
    rot = _frame(n)
    mirror = _paint(_placed(disc(0.065, 20), rot, p + 0.012 * n), MIRROR)
    ring = _paint(_placed(_torus(0.072, 0.014, 20, 6), rot, p + 0.008 * n), palette.accent)
    # the horn: a short, thick cone that curls forward, on a ring of fur
    hp, hn = on_shell(np.array([0.0, 0.45, 0.06]))
    t = np.linspace(0.0, 1.0, 8)[:, None]
    centres = hp - 0.012 * hn + 0.15 * t * hn + 0.07 * t**2 * np.array([0.0, -0.3, 1.0])
    radii = 0.055 * (1.0 - t[:, 0]) ** 0.8
    horn = _paint(swept_tube(centres, radii, 10), palette.accent)
    ang = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)[:, None]
    side = _unit(np.cross(hn, [1.0, 0.0, 0.0]))
    around = np.cos(ang) * np.array([1.0, 0.0, 0.0]) + np.sin(ang) * side
    collar = _fur_row(hp + 0.05 * around, around + 0.8 * hn, 0.045, 0.014, palette.trim)
    return merge([mirror, ring, horn, collar])


def _fan(centre: Array, ring: Array, up: bool) -> Mesh:
    """A fan from ``centre (3,)`` to the closed polygon ``ring (C, 3)`` (white), facing the
    side from which ``ring`` runs counter-clockwise if ``up``, else the other."""
    c = len(ring)
    pos = np.concatenate([np.asarray(centre, np.float64)[None], ring])
    k = np.arange(c)
    tri = np.stack([np.zeros(c, int), 1 + k, 1 + (k + 1) % c], -1)
    if not up:
        tri = tri[:, [0, 2, 1]]
    idx = tri.astype(np.uint32)
    return Mesh(
        pos.astype(np.float32),
        vertex_normals(pos, idx),
        np.ones_like(pos, dtype=np.float32),
        idx,
    )


def _torus(major: float, minor: float, segments: int, sides: int) -> Mesh:
    """A ring round the z axis in the xy plane (white)."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)[:, None]
    psi = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)[None, :]
    radial = np.stack(np.broadcast_arrays(np.cos(phi), np.sin(phi), 0 * phi), -1)
    z = np.array([0.0, 0.0, 1.0])
    tube = np.cos(psi)[..., None] * radial + np.sin(psi)[..., None] * z
    pts = major * radial + minor * tube
    # rows go round the ring, columns round the tube: d/dr x d/dc points out of the tube
    mesh = surface(pts, wrap=True)
    rows, cols = pts.shape[:2]
    extra = _wrap_rows(rows, cols)
    idx = np.concatenate([mesh.indices, extra])
    return Mesh(mesh.positions, vertex_normals(mesh.positions, idx), mesh.colours, idx)


def _wrap_rows(rows: int, cols: int) -> NDArray[np.uint32]:
    """The quads joining the last row of a wrapped grid back to its first."""
    c = np.arange(cols)
    a = (rows - 1) * cols + c
    b = (rows - 1) * cols + (c + 1) % cols
    d = c
    e = (c + 1) % cols
    return np.concatenate([np.stack([a, d, b], -1), np.stack([b, d, e], -1)]).astype(np.uint32)


def _ears(palette: LionPalette) -> tuple[HingedPart, HingedPart]:
    """The left and the right ear, each hinged at its base to flick back (the right one
    the left's mirror: its pivot and its axis mirrored, so that both flick back)."""
    mesh, pivot, axis = _ear(palette)
    left = HingedPart(mesh, pivot, axis, EAR_ANGLE)
    mirror = np.array([-1.0, 1.0, 1.0])
    # a rotation's axis mirrored as a pseudo-vector: the mirrored ear turns the same way
    right = HingedPart(_mirror_x(mesh), pivot * mirror, axis * -mirror, EAR_ANGLE)
    return left, right


def _ear(palette: LionPalette) -> tuple[Mesh, Array, Array]:
    """The left ear: its mesh, its pivot (where it meets the shell) and the unit axis that
    turns its tip back."""
    p, n = on_shell(np.array(EAR_AT))
    out = _unit(n + np.array([0.5, 0.3, -0.2]))
    rot = _frame(out, up=np.array([0.0, 0.0, 1.0]))
    cone = spikes(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), 1.0, segments=10)
    ear = _paint(_placed(cone, rot, p - 0.01 * out, (0.075, 0.03, 0.16)), palette.main)
    fwd = rot @ np.array([0.0, 1.0, 0.0])
    inner = _paint(_placed(cone, rot, p + 0.012 * fwd, (0.05, 0.025, 0.12)), palette.face)
    tips = p + 0.15 * out
    tuft = _fur_row(
        np.repeat(tips[None], 3, 0) - 0.02 * out,
        out + np.array([[0.3, 0.2, 0.0], [0.0, 0.4, 0.0], [-0.2, 0.2, 0.2]]),
        0.06,
        0.012,
        palette.trim,
    )
    return merge([ear, inner, tuft]), p, _unit(np.cross(np.array([0.0, 0.0, 1.0]), out))


def _cheeks_and_nose(palette: LionPalette) -> Mesh:
    p, n = on_shell(np.array([0.30, 0.00, 0.20]))
    cheek = _paint(
        _placed(uv_sphere(1.0, 8, 12), _frame(n), p - 0.02 * n, (0.10, 0.085, 0.075)),
        palette.accent,
    )
    s = np.linspace(-1.0, 1.0, 6)
    side = on_shell(np.stack([0.33 + 0.03 * s, -0.02 - 0.07 * s, 0.12 + 0.05 * s], -1))
    sideburns = _fur_row(side[0], side[1] + np.array([0.6, -0.8, -0.3]), 0.08, 0.016, palette.trim)
    cheeks = _both_sides(merge([cheek, sideburns]))
    np_, nn = on_shell(np.array([0.0, 0.05, 0.40]))
    nose = _paint(
        _placed(uv_sphere(1.0, 8, 14), _frame(nn), np_ + 0.01 * nn, (0.12, 0.065, 0.075)),
        palette.main,
    )
    tip = _paint(
        _placed(
            uv_sphere(1.0, 6, 10),
            _frame(nn),
            np_ + 0.06 * nn + np.array([0.0, -0.005, 0.0]),
            (0.06, 0.035, 0.03),
        ),
        palette.accent,
    )
    nostrils = []
    for x in (0.045, -0.045):
        nostrils.append(
            _paint(
                _placed(
                    uv_sphere(1.0, 4, 8),
                    _frame(nn),
                    np_ + np.array([x, -0.03, 0.045]),
                    (0.022, 0.014, 0.02),
                ),
                PUPIL,
            )
        )
    # the upper teeth along the upper lip
    s = np.linspace(-1.0, 1.0, 8)
    lip = on_shell(np.stack([0.2 * s, -0.03 + 0.03 * s**2, 0.35 - 0.12 * s**2], -1))[0]
    teeth = _paint(spikes(lip, lip + np.array([0.0, -0.045, 0.005]), 0.014), TEETH)
    return merge([cheeks, nose, tip, *nostrils, teeth])


def _back_fur(palette: LionPalette) -> Mesh:
    """Tufts round the back rim and a crest down the top of the head."""
    rim = back_rim(27, np.radians(150.0))
    centre_line = SHELL_CENTRE + np.array([0.0, 0.05, 0.0])
    out = _unit(rim - centre_line) + np.array([0.0, 0.0, -0.6])
    ring = _fur_row(rim, out, 0.07, 0.02, palette.trim)
    t = np.linspace(0.0, 1.0, 6)
    crest_target = np.stack([0 * t, 0.45 - 0.1 * t**2, -0.02 - 0.36 * t], -1)
    cb, cn = on_shell(crest_target)
    crest = _fur_row(cb, cn + np.array([0.0, 0.3, -0.6]), 0.08, 0.024, palette.trim)
    return merge([ring, crest])


def _jaw(palette: LionPalette) -> Mesh:
    """The lower jaw (closed): a bowl with the lip, the teeth, the tongue and the beard."""
    rx, ry, rz = JAW_RADII
    centre = np.array([0.0, JAW_TOP, JAW_CENTRE_Z])
    # rows from the lip down to the bottom, columns round; a rounded box bowl
    el = np.linspace(0.0, np.pi / 2 - 0.05, 9)[:, None]
    az = np.linspace(0.0, 2 * np.pi, 28, endpoint=False)[None, :]
    dirs = np.stack(
        np.broadcast_arrays(np.cos(el) * np.sin(az), -np.sin(el), np.cos(el) * np.cos(az)), -1
    )
    r = np.sum(np.abs(dirs) ** 2.6, axis=-1) ** (-1.0 / 2.6)
    bowl_p = centre + JAW_RADII * (r[..., None] * dirs)
    rgb = np.broadcast_to(np.asarray(palette.main), bowl_p.shape).copy()
    rgb[:2] = palette.accent
    # rows go down (d/dr ~ -y), columns go from +z towards +x: d/dr x d/dc points out
    bowl = surface(bowl_p, rgb, wrap=True)
    chin = _fan(centre + np.array([0.0, -ry, 0.0]), bowl_p[-1], up=False).coloured(palette.main)
    floor = _paint(_fan(centre, bowl_p[0], up=True), 0.6 * np.asarray(palette.face))
    tongue = _paint(
        _placed(
            uv_sphere(1.0, 6, 12),
            np.eye(3),
            centre + np.array([0.0, -0.022, 0.03]),
            (0.13, 0.03, 0.15),
        ),
        TONGUE,
    )
    s = np.linspace(-1.0, 1.0, 9)
    ang = s * 1.25
    lip = centre + np.stack([0.92 * rx * np.sin(ang), 0 * s, 0.92 * rz * np.cos(ang)], -1)
    big = np.abs(np.abs(s) - 0.5) < 0.01
    teeth = _paint(
        spikes(lip, lip + [0.0, 0.04, 0.0] + big[:, None] * [0.0, 0.03, 0.0], 0.014), TEETH
    )
    # the beard: rows of long tufts under the chin and along the jaw's sides
    beard = []
    for k, (level, reach) in enumerate(((0.35, 0.13), (0.6, 0.17), (0.85, 0.19))):
        m = 11 - 2 * k
        a2 = np.linspace(-1.1, 1.1, m) * (1.0 - 0.25 * k)
        e = level * np.pi / 2
        dd = np.stack([np.cos(e) * np.sin(a2), -np.sin(e) + 0 * a2, np.cos(e) * np.cos(a2)], -1)
        rr = np.sum(np.abs(dd) ** 2.6, axis=-1) ** (-1.0 / 2.6)
        base = centre + JAW_RADII * (rr[:, None] * dd)
        direction = np.array([0.0, -1.0, 0.25]) + 0.3 * dd
        beard.append(_fur_row(base, direction, reach, 0.026, palette.trim))
    return merge([bowl, chin, floor, tongue, teeth, *beard])


def lion_head_model(palette: LionPalette) -> LionHeadModel:
    """The lion head of ``palette`` in its own frame (see the module docstring)."""
    eyes, look = _eye_centres()
    shell = merge(
        [
            _shell_mesh(palette, eyes),
            _eyes(eyes, look),
            _eyebrows(palette, eyes),
            _mirror_and_horn(palette),
            _cheeks_and_nose(palette),
            _back_fur(palette),
        ]
    )
    jaw = HingedPart(
        _jaw(palette),
        pivot=np.array([0.0, JAW_TOP + 0.01, JAW_CENTRE_Z - JAW_RADII[2] + 0.02]),
        axis=_X.copy(),
        max_angle=JAW_ANGLE,
    )
    lids = HingedPart(
        _eyelids(palette, eyes),
        pivot=eyes.mean(axis=0),
        axis=_X.copy(),
        max_angle=float(BLINK_ANGLE),
    )
    return LionHeadModel(shell, jaw, lids, _ears(palette))


# -- placing and animating -----------------------------------------------------------------


def head_matrices(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L, 4, 4)`` world transforms of the lion heads carried by the dancers ``heads (L,)``
    (their ``held_at`` and ``held_rot``)."""
    h = np.asarray(heads, dtype=np.int_)
    m = np.zeros((len(h), 4, 4))
    m[:, :3, :3] = poses.held_rot[h]
    m[:, :3, 3] = poses.held_at[h]
    m[:, 3, 3] = 1.0
    return m


def hinge_matrix(part: HingedPart, amount: NDArray[np.floating]) -> Array:
    """``(L, 4, 4)`` the part's transforms in the head frame for ``amount (L,)`` in 0..1."""
    angle = np.clip(np.asarray(amount, np.float64), 0.0, 1.0) * part.max_angle
    rot = axis_angle(np.asarray(part.axis, np.float64), angle)
    m = np.zeros((*angle.shape, 4, 4))
    m[..., :3, :3] = rot
    m[..., :3, 3] = part.pivot - rot @ part.pivot
    m[..., 3, 3] = 1.0
    return m


def _hash01(k: NDArray[np.number], salt: float) -> Array:
    """Deterministic pseudo-random numbers in 0..1 from integers ``k`` (any shape)."""
    x = np.sin(np.asarray(k, np.float64) * 12.9898 + salt * 78.233) * 43758.5453
    return np.asarray(x - np.floor(x), np.float64)


def blink_amount(t: float, lions: NDArray[np.int_]) -> Array:
    """``(L,)`` how closed the eyelids of ``lions`` are at ``t`` seconds, 0..1.

    Each lion blinks about every BLINK_EVERY seconds on its own schedule: time is cut into
    slots of that length (shifted per lion) and each slot holds one blink at a place hashed
    from the lion and the slot, so the same ``t`` always gives the same answer."""
    lion = np.asarray(lions, np.float64)
    phase = t / BLINK_EVERY + _hash01(lion, 1.0)
    slot = np.floor(phase)
    start = 0.1 + 0.75 * _hash01(slot * 7.0 + lion * 131.0, 2.0)
    # a blink: quick close, a hold, then opening (sin^2 bump over BLINK_SECONDS)
    x = (phase - slot - start) * BLINK_EVERY / BLINK_SECONDS
    inside = (x >= 0.0) & (x <= 1.0)
    return np.where(inside, np.sin(np.pi * np.clip(x, 0.0, 1.0)) ** 2, 0.0)


def ear_amount(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L,)`` how far back the ears of the lions carried by ``heads (L,)`` are flicked,
    0..1: a drum hit's accent (``PoseBatch.face``), else 0."""
    face = poses.face_of(np.asarray(heads, dtype=np.int_))
    return np.asarray(np.clip(face[:, FACE_EARS], 0.0, 1.0), np.float64)


def expression(t: float, poses: PoseBatch, heads: NDArray[np.int_]) -> tuple[Array, Array]:
    """``(blink (L,), mouth (L,))`` of the lions carried by ``heads (L,)`` at ``t`` seconds,
    both 0..1 (1 = eyes shut, mouth wide open). Pure: the same time and poses give the same
    answer. Lion ``k`` is the one whose head dancer is row ``heads[k]`` (lion ``heads // 2``
    blinks on its own schedule). The mouth is the director's followed mouth
    (``PoseBatch.face``, ``core.face``: it follows the pose with its own smooth dynamics)
    and always works a little, so that it is never frozen. A drum hit's accent
    (``core.accent``) snaps the jaw open on top of that and flashes the eyelids shut for a
    moment, each rising over a frame or two."""
    h = np.asarray(heads, dtype=np.int_)
    face = poses.face_of(h)
    blink = np.maximum(blink_amount(t, h // 2), face[:, FACE_FLASH])
    chew = 0.5 - 0.5 * np.cos(2 * np.pi * (CHEW_HZ * t + _hash01(h // 2, 3.0)))
    mouth = np.maximum(face[:, MOUTH] * (1.0 - CHEW * chew), BREATH * chew)
    return np.clip(blink, 0.0, 1.0), np.clip(mouth + face[:, FACE_JAW], 0.0, 1.0)
