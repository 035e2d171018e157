"""The accent layer: every mapped drum hit marks the lion in the very next frame.

A quantised action waits for its sixteenth line (and for a step in progress); an accent
does not. It starts at the hit's own time, at full size, and decays to nothing over about a
sixteenth at the tempo of the hit, layered on whatever action runs. Its shape comes from the
pad (see :data:`SHAPES`): a **nod** (the kick: the lion head dips, the head dancer's chest
bows), a **jaw** snap (the snare: the mouth snaps open, the head lifts a little), a **shake**
(cymbals: the head rolls side to side, the eyes flash), an **ear** flick (toms: the ears
flick, the head tips one way). The tail dancer's back echoes it, smaller. Under it, the
lion head's own motion (the gesture it is in) has a **still moment**: it stops dead at the
hit and catches up within :data:`STILL_S` (:meth:`AccentState.lag`), so the body's speed
has a minimum on the hit, the motion beat of ``core.score``, whatever the gesture was doing.

It only rotates the upper body: offsets to the lion head's placement (the upper key-pose
vector, ``core.keypose``: azimuth, elevation, reach, roll, pitch, lean; the head dancer's
hands follow the head by IK) and a forward bend of the tail dancer's chest. The legs are
solved from the feet targets alone, so a planted foot never moves, and IK never changes a
bone's length. The result stays inside :data:`UPPER_LIMITS` (a pose already beyond a limit
is never pulled further) and the tail's chest inside ``TAIL_BEND_MAX``.

Face channels ``(L, FACE)``: ``jaw`` (added to how open the mouth is, 0..1), ``flash``
(how far the eyelids snap shut, 0..1), ``ears`` (how far the ears flick, 0..1); they rise
over a frame or two (:data:`FACE_RISE_OMEGA`) rather than in one step, then decay with the
rest of the accent (``core.face`` has the face's own dynamics). Pure and deterministic: the
state is a fixed-size array per lion (:data:`MAX_ACTIVE` accents; a new one takes the slot
of the oldest).

Shapes: ``L`` lions, ``K = MAX_ACTIVE`` slots; times in seconds, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import radians

import numpy as np
from numpy.typing import NDArray

from . import keypose as kp
from .commands import AccentCommand

Array = NDArray[np.float64]

KINDS: tuple[str, ...] = ("nod", "jaw", "shake", "ear")
NOD, JAW, SHAKE, EAR = range(4)
FACE: tuple[str, ...] = ("jaw", "flash", "ears")
FACE_JAW, FACE_FLASH, FACE_EARS = range(3)

#: Accents kept per lion at once (a burst beyond it drops the oldest).
MAX_ACTIVE = 8
#: How long an accent lasts, in sixteenths at the hit's tempo, and within what bounds
#: (seconds: at a fast tempo it still shows for a few frames, at a slow one it stays snappy).
DECAY_SIXTEENTHS = 1.0
DECAY_BOUNDS = (0.1, 0.25)
#: A hit's still moment (:meth:`AccentState.lag`): the lion head's own motion (its gesture,
#: under the accent) stops dead at the hit for ``HOLD_S``, then catches up, back on its own
#: time ``STILL_S`` after the hit, before the next sixteenth at most tempos (a longer catch-up
#: moved the gesture's own motion beats off the next hits: 0.15 s scored 0.923 on the Groove
#: session jazz-swing 215, 0.09 s 0.936). Seconds.
HOLD_S = 0.025
STILL_S = 0.09
#: The default accent level (``--accent``).
DEFAULT_LEVEL = 0.6
#: The face channels of an accent rise as a critically damped system's step response at
#: this natural frequency, rad/s (``1 - (1 + w tau) exp(-w tau)``, tau since the hit): 50%
#: of the way one 30 fps frame after the hit, 85% two frames after. Quick enough to be
#: seen, never a one-frame step; a function of the time since the hit, so the same at
#: every frame rate. Their decay starts FACE_RISE_S later than the pose's (when the rise
#: is 59% of the way), so that the face still opens most of the way.
FACE_RISE_OMEGA = 50.0
FACE_RISE_S = 2.0 / FACE_RISE_OMEGA
#: Size of an accent at velocity 0 and 127 (a soft hit still leaves a mark).
VELOCITY_GAIN = (0.6, 1.0)
#: Swings of a shake over its decay: it starts at full swing (visible at once) and swings
#: faster as it settles (the phase grows as the square of the time).
SHAKE_CYCLES = 1.25
#: The tail dancer's chest bends forward at most this far in all (his chest's range).
TAIL_BEND_MAX = radians(74)
#: ``(UPPER, 2)`` low and high bounds of the upper key-pose vector an accent may reach:
#: azimuth, elevation, reach (metres), roll, pitch, lean.
UPPER_LIMITS = np.array(
    [
        [radians(-95), radians(95)],
        [radians(-55), radians(70)],
        [0.2, 0.58],
        [radians(-60), radians(60)],
        [radians(-35), radians(75)],
        [radians(-15), radians(50)],
    ]
)
UPPER_LIMITS.flags.writeable = False


@dataclass(frozen=True)
class AccentShape:
    """An accent of size 1 at its peak: offsets to the upper key-pose vector (radians,
    reach in metres), the tail dancer's chest bend and the face channels. ``sways``: the
    roll and azimuth swing to and fro (a shake) instead of one deflection."""

    azimuth: float = 0.0
    elevation: float = 0.0
    reach: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    lean: float = 0.0
    tail: float = 0.0
    jaw: float = 0.0
    flash: float = 0.0
    ears: float = 0.0
    sways: bool = False

    @property
    def upper(self) -> Array:
        """``(UPPER,)`` in the key-pose vector's order."""
        values = (self.azimuth, self.elevation, self.reach, self.roll, self.pitch, self.lean)
        return np.array(values)

    @property
    def face(self) -> Array:
        """``(FACE,)`` jaw, flash, ears."""
        return np.array([self.jaw, self.flash, self.ears])


SHAPES: dict[int, AccentShape] = {
    NOD: AccentShape(pitch=radians(22), elevation=radians(-8), lean=radians(5), tail=radians(7)),
    JAW: AccentShape(pitch=radians(-16), reach=0.04, tail=radians(3), jaw=0.9),
    SHAKE: AccentShape(
        roll=radians(22), azimuth=radians(8), tail=radians(3), flash=0.8, sways=True
    ),
    EAR: AccentShape(roll=radians(18), azimuth=radians(10), tail=radians(2), ears=1.0, jaw=0.2),
}
_UPPER = np.stack([SHAPES[k].upper for k in range(len(KINDS))])  # (KINDS, UPPER)
_TAIL = np.array([SHAPES[k].tail for k in range(len(KINDS))])
_FACE = np.stack([SHAPES[k].face for k in range(len(KINDS))])
_SWAYS = np.array([SHAPES[k].sways for k in range(len(KINDS))])
_SWAY_COLUMNS = np.array([kp.AZIMUTH, kp.ROLL])


def kind_index(name: str) -> int:
    """The index of the accent kind ``name`` (one of :data:`KINDS`)."""
    return KINDS.index(name)


def decay_seconds(sixteenth: float) -> float:
    """How long an accent lasts at a tempo whose sixteenth lasts ``sixteenth`` seconds."""
    return min(max(DECAY_SIXTEENTHS * sixteenth, DECAY_BOUNDS[0]), DECAY_BOUNDS[1])


def velocity_gain(velocity: int) -> float:
    """The size 0.6..1 of an accent from a note-on ``velocity`` (clamped to 0..127)."""
    lo, hi = VELOCITY_GAIN
    return lo + (hi - lo) * min(max(velocity, 0), 127) / 127.0


@dataclass(frozen=True)
class AccentPose:
    """What the accents add at one instant, per lion.

    Attributes:
        upper: ``(L, UPPER)`` offsets to the head dancer's upper key-pose vector.
        tail: ``(L,)`` forward bend of the tail dancer's chest, radians.
        face: ``(L, FACE)`` jaw, flash, ears, each 0..1.
    """

    upper: Array
    tail: Array
    face: Array


class AccentState:
    """The active accents of ``lions`` lions (fixed-size arrays, ``MAX_ACTIVE`` a lion)."""

    def __init__(self, lions: int) -> None:
        self.lions = lions
        self.start = np.full((lions, MAX_ACTIVE), -np.inf)
        self.decay = np.ones((lions, MAX_ACTIVE))
        self.kind = np.zeros((lions, MAX_ACTIVE), dtype=np.int_)
        self.amplitude = np.zeros((lions, MAX_ACTIVE))
        self.sign = np.ones((lions, MAX_ACTIVE))

    def add(
        self, lion: int, t: float, kind: int, amplitude: float, decay: float, sign: float = 1.0
    ) -> None:
        """An accent of ``kind`` on ``lion`` from ``t`` seconds, of size ``amplitude``
        (0..1, clamped), lasting ``decay`` seconds; ``sign`` -1 mirrors it (left/right)."""
        slot = int(np.argmin(self.start[lion]))  # the oldest (or an unused) slot
        self.start[lion, slot] = t
        self.decay[lion, slot] = max(decay, 1e-3)
        self.kind[lion, slot] = kind
        self.amplitude[lion, slot] = min(max(amplitude, 0.0), 1.0)
        self.sign[lion, slot] = 1.0 if sign >= 0 else -1.0

    def copy(self) -> AccentState:
        """An independent copy (adding to it leaves this one as it was)."""
        out = AccentState.__new__(AccentState)
        out.lions = self.lions
        out.start, out.decay, out.kind = self.start.copy(), self.decay.copy(), self.kind.copy()
        out.amplitude, out.sign = self.amplitude.copy(), self.sign.copy()
        return out

    def lag(self, t: float) -> Array:
        """``(L,)`` how far (seconds) each lion head's own motion lags behind ``t``: a hit's
        still moment, so that the body's speed has a minimum (a motion beat, ``core.score``)
        on the hit whatever the gesture under it was doing. ``tau`` after a hit the lag is
        ``tau`` up to ``HOLD_S`` (the motion stops dead), then eases back to 0 at ``STILL_S``
        (a cubic with the same value and rate at both ends: the motion catches up, at most
        1.9 times as fast, and rejoins its own time smoothly); the largest of the lions'
        running hits counts (continuous)."""
        tau = t - self.start  # (L, K)
        live = (tau >= 0.0) & (tau < STILL_S)
        tau = np.where(live, tau, 0.0)
        u = np.clip((tau - HOLD_S) / (STILL_S - HOLD_S), 0.0, 1.0)
        back = HOLD_S * (2.0 * u**3 - 3.0 * u**2 + 1.0) + (STILL_S - HOLD_S) * u * (1.0 - u) ** 2
        lag = np.where(live, np.where(tau <= HOLD_S, tau, back), 0.0)
        out: Array = lag.max(axis=1)
        return out

    def add_command(self, cmd: AccentCommand) -> None:
        """:meth:`add` of a hit's accent command."""
        self.add(cmd.lion, cmd.t, cmd.kind, cmd.amplitude, cmd.decay, cmd.sign)

    def running(self, t: float) -> bool:
        """Whether any accent adds something at ``t`` seconds (to the pose or the face)."""
        tau = t - self.start
        return bool(np.any((tau >= 0.0) & (tau < self.decay + FACE_RISE_S)))

    def evaluate(self, t: float) -> AccentPose:
        """The accents' sum at ``t`` seconds (zero for a lion with none running)."""
        tau = t - self.start  # (L, K)
        on_face = (tau >= 0.0) & (tau < self.decay + FACE_RISE_S)
        if not on_face.any():  # the common case between hits: nothing to add
            lions = self.lions
            face = np.zeros((lions, len(FACE)))
            return AccentPose(np.zeros((lions, kp.UPPER)), np.zeros(lions), face)
        live = (tau >= 0.0) & (tau < self.decay)
        u = np.where(live, tau / self.decay, 1.0)
        # full at once, held a moment, then easing out to rest
        env = np.where(live, self.amplitude * (1.0 - u * u) ** 2, 0.0)
        swing = np.where(_SWAYS[self.kind], np.cos(2.0 * np.pi * SHAKE_CYCLES * u * u), 1.0)
        upper = env[..., None] * _UPPER[self.kind]  # (L, K, UPPER)
        upper[..., _SWAY_COLUMNS] *= (swing * self.sign)[..., None]
        tail = np.sum(env * _TAIL[self.kind], axis=1)
        # the face: a quick rise, then the same easing out, FACE_RISE_S later
        since = np.where(on_face, tau, 0.0)
        w = FACE_RISE_OMEGA * since
        rise = 1.0 - (1.0 + w) * np.exp(-w)
        u_face = np.clip((since - FACE_RISE_S) / self.decay, 0.0, 1.0)
        face_env = np.where(on_face, self.amplitude * rise * (1.0 - u_face**2) ** 2, 0.0)
        face = np.clip(np.sum(face_env[..., None] * _FACE[self.kind], axis=1), 0.0, 1.0)
        return AccentPose(np.sum(upper, axis=1), tail, face)


def accented_upper(upper: Array, offset: Array) -> Array:
    """``upper + offset`` (both ``(M, UPPER)``), kept inside :data:`UPPER_LIMITS`; a value
    already outside a limit is left where it is, never pushed further out."""
    lo = np.minimum(UPPER_LIMITS[:, 0], upper)
    hi = np.maximum(UPPER_LIMITS[:, 1], upper)
    out: Array = np.clip(upper + offset, lo, hi)
    return out


def accented_bend(base: Array, bend: Array) -> Array:
    """The tail dancer's extra chest bend ``bend (M,)`` such that ``base + bend`` stays
    within ``TAIL_BEND_MAX`` (or at ``base`` where it already is beyond)."""
    total = np.clip(base + bend, np.minimum(base, -TAIL_BEND_MAX), np.maximum(base, TAIL_BEND_MAX))
    out: Array = total - base
    return out
