"""The catalogue of martial forms: five stances (AS1..AS5) and five gestures (AG1..AG5).

Each form is one row of data; the posers read these numbers, so a new form is a new row here
(and arcs in ``core.action_graph`` if it needs its own key poses), not new code.

Units: metres and radians. Pairs ``(moderate, extreme)`` are the values at exaggeration 0
and 1; posers interpolate linearly between them. Lateral offsets are measured towards the
free foot's own side (the left foot's side is +x when facing +z); forward offsets along the
dancer's facing.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import radians

import numpy as np
from numpy.typing import NDArray

Range = tuple[float, float]
Array = NDArray[np.float64]


@dataclass(frozen=True)
class StanceForm:
    """Where the feet and pelvis end up in a stance, relative to the planted stance foot.

    Attributes:
        number: the form digit of action codes (AS<number>).
        name: a short English name; ``chinese``: its usual name in lion-dance teaching.
        width: lateral distance from the stance foot to the free foot, metres.
        stride: how far ahead of the stance foot the free foot lands, metres.
        bias: where the pelvis settles between the stance foot (0) and the free foot (1).
        pelvis_height: pelvis height at the end of the step (sinks lower when extreme).
        free_turnout: toe-out of the free foot from the facing, radians (the stance foot
            stays as it was planted).
        free_heel: heel lift of the free foot at the end (the cat stance rests on the toes),
            metres of ankle lift; its toes pitch down to keep the toe tip on the floor.
        body_turn: pelvis yaw from the facing, towards the stance leg's side, radians.
    """

    number: int
    name: str
    chinese: str
    width: Range
    stride: Range
    bias: Range
    pelvis_height: Range
    free_turnout: Range
    free_heel: float
    body_turn: float


STANCES: dict[int, StanceForm] = {
    1: StanceForm(
        1,
        "horse stance",
        "ma bu",
        (0.62, 0.78),
        (0.26, 0.36),
        (0.5, 0.5),
        (0.88, 0.74),
        (radians(12), radians(22)),
        0.0,
        0.0,
    ),
    2: StanceForm(
        2,
        "bow-and-arrow",
        "gong bu",
        (0.30, 0.34),
        (0.50, 0.66),
        (0.55, 0.62),
        (0.86, 0.76),
        (radians(0), radians(5)),
        0.0,
        radians(15),
    ),
    3: StanceForm(
        3,
        "cat stance",
        "xu bu",
        (0.22, 0.26),
        (0.30, 0.36),
        (0.18, 0.10),
        (0.88, 0.78),
        (radians(0), radians(10)),
        0.055,
        radians(10),
    ),
    4: StanceForm(
        4,
        "triangle step",
        "san jiao ma",
        (0.06, -0.08),
        (0.42, 0.52),
        (0.45, 0.45),
        (0.87, 0.76),
        (radians(20), radians(35)),
        0.0,
        radians(-10),
    ),
    5: StanceForm(
        5,
        "cross step",
        "qi lin bu",
        (-0.16, -0.24),
        (0.22, 0.28),
        (0.45, 0.42),
        (0.84, 0.72),
        (radians(35), radians(55)),
        0.0,
        radians(-20),
    ),
}


@dataclass(frozen=True)
class StepMotion:
    """How the free foot and pelvis travel during a stance action (all stances share it).

    Attributes:
        shift_bias: PT1 at the start: pelvis between stance foot (0) and free foot (1).
        rise: PT2: how much the pelvis rises, metres.
        lift: PF2: how high the free ankle rises above its standing height, metres.
        point: PF2: toes pointing down while the foot is in the air, radians.
        clearance: PF1 ``clear``: lateral clearance of the free foot from the stance foot when
            it passes round it, metres.
        stamp: PF3: toes up (heel first) as the foot comes down, radians.
        touch_hover: PF3 ``touch``: ankle height above standing height as the foot comes
            down over its place (the settle puts it flat).
        skim: PF3 where the foot comes down away from its place (the triangle step's, beside
            the stance foot, a sweep carries it on): how far its sole stays above the floor,
            so that it sweeps through the air and comes down only over its place, metres.
            More than PF1's 3 cm test of a foot already down, which would put it on the
            floor and slide it there.
    """

    shift_bias: Range = (0.32, 0.08)
    rise: Range = (0.015, 0.07)
    lift: Range = (0.10, 0.38)
    point: Range = (radians(10), radians(40))
    clearance: Range = (0.22, 0.34)
    stamp: Range = (radians(0), radians(18))
    touch_hover: Range = (0.02, 0.0)
    skim: float = 0.04


STEP = StepMotion()


@dataclass(frozen=True)
class GestureForm:
    """A gesture of the lion head held by the head dancer (relative to his lower body).

    Attributes:
        number: the form digit of action codes (AG<number>).
        name: a short name; ``look``: what the lion seems to do.
    """

    number: int
    name: str
    look: str


GESTURES: dict[int, GestureForm] = {
    1: GestureForm(1, "aim", "looks towards the facing direction"),
    2: GestureForm(2, "push up", "rears up, the head thrust high"),
    3: GestureForm(3, "pull back", "recoils, the head drawn in"),
    4: GestureForm(4, "shake", "shakes its head, rolling it side to side"),
    5: GestureForm(5, "bow", "bows low in greeting"),
}


@dataclass(frozen=True)
class HeadPose:
    """The lion head's placement in the head dancer's lower-body frame (a gesture key pose).

    Attributes:
        azimuth: turn about the vertical from the pelvis facing, radians (+ to the left).
        elevation: angle above the horizontal seen from the shoulders, radians.
        reach: distance from the middle of the shoulders to the head's centre, metres.
        roll: roll of the head about its forward axis, radians (+ tips the left side down).
        pitch: nod of the head, radians (+ looks down).
        lean: forward lean of the dancer's chest, radians.
    """

    azimuth: float = 0.0
    elevation: float = radians(18)
    reach: float = 0.36
    roll: float = 0.0
    pitch: float = 0.0
    lean: float = radians(8)


REST_HEAD = HeadPose()

#: PH1 aim: (azimuth, elevation) of each facing digit at exaggeration 0 and 1.
AIM_DIRECTIONS: dict[int, tuple[tuple[float, float], tuple[float, float]]] = {
    1: ((0.0, radians(18)), (0.0, radians(22))),
    2: ((radians(35), radians(15)), (radians(80), radians(20))),
    3: ((radians(-35), radians(15)), (radians(-80), radians(20))),
    4: ((0.0, radians(40)), (0.0, radians(65))),
    5: ((0.0, radians(-5)), (0.0, radians(-30))),
}
FACINGS: dict[int, str] = {1: "front", 2: "left", 3: "right", 4: "up", 5: "down"}


@dataclass(frozen=True)
class HandMotion:
    """Ranges the hand posers use (metres, radians; (moderate, extreme))."""

    push_reach: Range = (0.44, 0.54)
    push_rise: Range = (radians(8), radians(25))
    #: the highest the arms push the head (elevation; a push-up on a push-up rises no more)
    push_top: float = radians(60)
    pull_reach: Range = (0.28, 0.22)
    pull_lean: Range = (radians(-2), radians(-10))
    spin_roll: Range = (radians(18), radians(45))
    bow_pitch: Range = (radians(30), radians(60))
    bow_lean: Range = (radians(22), radians(42))
    bow_drop: Range = (radians(-30), radians(-50))


HANDS = HandMotion()


def lerp(pair: Range, e: float | Array) -> Array:
    """The value of a ``(moderate, extreme)`` pair at exaggeration ``e`` (0..1, any shape)."""
    return pair[0] + (pair[1] - pair[0]) * np.asarray(e, dtype=np.float64)
