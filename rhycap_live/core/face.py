"""The lion's face and its own dynamics: how wide the mouth opens follows the pose smoothly.

The head dancer works the jaw with his hands as he lifts, thrusts, tips up and shakes the lion
head (:func:`mouth_target`, a function of the pose). Shown as it is, a quick thrust opens the
mouth by 0.4 to 0.56 of its range between two frames at 30 fps; the mouth has weight, so it
follows that target as a critically damped second-order system,

    m'' = OMEGA^2 (target - m) - 2 OMEGA m',

stepped once a frame with the exact solution for a target that moves in a straight line from
the last frame's value to this one's (:func:`follow`): the result hardly depends on the frame
rate (a target sampled finer is followed a little more closely) and a frame never steps the
mouth by more than about ``OMEGA / e`` times the target's change per second.

The state, one value and velocity per lion (:class:`FaceState`), lives in the director next
to the accents and is stepped in ``Director.advance``, so a play, a replay and a live show
that give the same frames give the same face; ``PoseBatch.face`` carries it to the scene
(the window, video, glTF export): the channels :data:`CHANNELS`, the first three what the
drum accents add (``core.accent``: the jaw snap, the eye flash, the ear flick, each with its
own quick rise), then ``mouth``, the followed pose-driven opening. The blinks and the mouth's
chewing are smooth functions of time alone (``scene.lion_head.expression``).

Shapes: ``L`` lions; values 0..1 (1 = wide open), velocities per second, times in seconds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .accent import FACE
from .body import INDEX

if TYPE_CHECKING:
    from .pose_solver import PoseBatch

Array = NDArray[np.float64]

#: ``PoseBatch.face``'s channels: the accents' (``core.accent.FACE``), then the mouth.
CHANNELS: tuple[str, ...] = (*FACE, "mouth")
MOUTH = CHANNELS.index("mouth")
#: The mouth's natural frequency, rad/s: it settles within about 5 / OMEGA (0.4 s) and a
#: step of its whole range moves it by at most OMEGA / (e fps), 0.15 at 30 fps.
MOUTH_OMEGA = 12.0

#: Mouth target, in the head dancer's chest frame, metres: the lion head's height above his
#: chest at which the mouth starts to open and is wide open (about 0.4 at rest), and its
#: reach forward at which a thrust starts to open it and opens it by THRUST_OPEN.
MOUTH_RISE = (0.42, 0.60)
MOUTH_THRUST = (0.335, 0.42)
THRUST_OPEN = 0.6
#: ... and the lion head's pitch above the chest's forward (about 0.35 rad at rest) and its
#: roll (radians) at which looking up or a shake of the head open the mouth, and how far a
#: shake opens it.
MOUTH_LOOK_UP = (0.45, 0.75)
MOUTH_SHAKE = (0.25, 0.8)
SHAKE_OPEN = 0.5


def smoothstep(x: Array, lo: Array | float, hi: Array | float) -> Array:
    """0 below ``lo``, 1 above ``hi``, the cubic smoothstep between (elementwise; the
    bounds broadcast against ``x``)."""
    u = np.clip((x - lo) / (np.subtract(hi, lo)), 0.0, 1.0)
    return np.asarray(u * u * (3.0 - 2.0 * u), np.float64)


#: The four ways the pose opens the mouth (rows of :func:`mouth_target`'s measures): the
#: lion head raised, thrust forward, tipped up, shaken; each one's ramp and how far it opens.
_OPENERS_LO = np.array([[MOUTH_RISE[0]], [MOUTH_THRUST[0]], [MOUTH_LOOK_UP[0]], [MOUTH_SHAKE[0]]])
_OPENERS_HI = np.array([[MOUTH_RISE[1]], [MOUTH_THRUST[1]], [MOUTH_LOOK_UP[1]], [MOUTH_SHAKE[1]]])
_OPENERS_GAIN = np.array([[1.0], [THRUST_OPEN], [1.0], [SHAKE_OPEN]])


def mouth_target(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L,)`` 0..1 how wide the head dancers' pose (rows ``heads (L,)``) asks the mouth
    to open: the lion head raised above his chest, thrust forward, tipped up or shaken
    (lowered or at rest, the mouth is shut). Continuous in the pose."""
    h = np.asarray(heads, dtype=np.int_)
    chest_rot = poses.world[h, INDEX["chest"]]
    chest = poses.positions[h, INDEX["chest"]]
    rel = np.einsum("lji,lj->li", chest_rot, poses.held_at[h] - chest)
    # the head's y and z axes in the chest frame (L, 3, 2)
    axes = np.einsum("lji,ljk->lik", chest_rot, poses.held_rot[h][:, :, 1:])
    pitch = np.arctan2(axes[:, 1, 1], np.hypot(axes[:, 0, 1], axes[:, 2, 1]))
    roll = np.arctan2(axes[:, 0, 0], axes[:, 1, 0])
    measures = np.stack([rel[:, 1], rel[:, 2], pitch, np.abs(roll)])  # (4, L)
    opened = _OPENERS_GAIN * smoothstep(measures, _OPENERS_LO, _OPENERS_HI)
    return np.asarray(np.clip(opened.max(axis=0), 0.0, 1.0), np.float64)


def follow(
    value: Array, velocity: Array, start: Array, end: Array, h: float, omega: float
) -> tuple[Array, Array]:
    """The critically damped follower ``m'' = omega^2 (x - m) - 2 omega m'`` after ``h``
    seconds, exactly, for a target ``x`` going in a straight line from ``start`` to ``end``
    (all ``(L,)``) over those seconds; from ``value`` and ``velocity``. Returns the new
    value and velocity ``(L,)``.

    With the error ``e = m - x`` and the target's slope ``r``, ``e'' + 2 omega e' + omega^2
    e = -2 omega r``, whose solution is ``-2 r / omega`` plus the critically damped
    ``(z0 + (z0' + omega z0) s) exp(-omega s)``."""
    r = (end - start) / h
    z0 = value - start + 2.0 * r / omega
    dz0 = velocity - r
    decay = math.exp(-omega * h)
    c = dz0 + omega * z0
    z = (z0 + c * h) * decay
    dz = (dz0 - omega * c * h) * decay
    return end + z - 2.0 * r / omega, r + dz


class FaceState:
    """The followed mouth of ``lions`` lions: its value and velocity ``(L,)`` at the last
    frame's time ``t`` and that frame's target (None before the first frame: the mouth
    starts at rest on its target)."""

    def __init__(self, lions: int, omega: float = MOUTH_OMEGA) -> None:
        self.omega = omega
        self.t: float | None = None
        self.value = np.zeros(lions)
        self.velocity = np.zeros(lions)
        self.target = np.zeros(lions)

    def step(self, t: float, target: Array) -> Array:
        """The mouth ``(L,)`` at the frame at ``t`` seconds, whose target is ``target (L,)``
        (frames come in time order; the first one starts the mouth on its target)."""
        target = np.asarray(target, dtype=np.float64)
        if self.t is None:
            self.value, self.velocity = target.copy(), np.zeros_like(target)
        elif t > self.t:
            self.value, self.velocity = follow(
                self.value, self.velocity, self.target, target, t - self.t, self.omega
            )
        self.t, self.target = t, target.copy()
        return np.asarray(np.clip(self.value, 0.0, 1.0), np.float64)
