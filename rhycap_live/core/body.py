"""The dancer's body: 15 joints, 40 degrees of freedom, adult proportions, joint limits.

Frames and units: metres, radians, y up, the floor at y = 0, a dancer at rest faces +z with
its left side towards +x. Offsets are rest-pose vectors from a joint's parent to the joint,
expressed in the parent's local frame (all local frames coincide with the world axes at rest).

Shapes: ``J = 15`` joints; ``offsets (J, 3)``; a pose is a root position ``(N, 3)`` plus local
rotations ``(N, J, 3, 3)`` for ``N`` dancers.

Degrees of freedom (the paper's Figure 4): pelvis 6 (translation and rotation), chest 3,
head 3, and per limb 7: shoulder or hip 3, elbow or knee 1 (a hinge), wrist or ankle 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

JOINTS: tuple[str, ...] = (
    "pelvis",
    "chest",
    "head",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_hip",
    "r_knee",
    "r_ankle",
)
J = len(JOINTS)
INDEX = {name: i for i, name in enumerate(JOINTS)}

PARENTS: tuple[int, ...] = (-1, 0, 1, 1, 3, 4, 1, 6, 7, 0, 9, 10, 0, 12, 13)

#: Degrees of freedom per joint, in joint order (sums to 40).
DOF: tuple[int, ...] = (6, 3, 3, 3, 1, 3, 3, 1, 3, 3, 1, 3, 3, 1, 3)


@dataclass(frozen=True)
class Limb:
    """A 7-DOF chain: a ball root (shoulder/hip), a hinge (elbow/knee), a ball end (wrist/ankle).

    ``hinge_axis`` is the hinge's rotation axis in the upper segment's local frame; a positive
    angle about it is flexion. ``bend`` is the local direction the lower segment swings towards
    when the hinge flexes from straight.
    """

    name: str
    root: int
    mid: int
    end: int
    parent: int
    hinge_axis: tuple[float, float, float]
    bend: tuple[float, float, float]


LIMBS: tuple[Limb, ...] = (
    Limb("l_arm", 3, 4, 5, 1, (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    Limb("r_arm", 6, 7, 8, 1, (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    Limb("l_leg", 9, 10, 11, 0, (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
    Limb("r_leg", 12, 13, 14, 0, (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
)
ARMS = (0, 1)
LEGS = (2, 3)


@dataclass(frozen=True)
class Body:
    """Proportions and limits of one dancer build (metres, radians).

    Attributes:
        offsets: ``(J, 3)`` rest offsets from parent, metres.
        pelvis_rest_height: pelvis height when standing straight, metres.
        ankle_height: height of the ankle joint above the sole, metres.
        toe: ``(3,)`` offset from the ankle to the toe tip in the ankle frame (BVH end site).
        hand: ``(3,)`` offset from the wrist to the fingertips (BVH end site).
        head_top: ``(3,)`` offset from the head joint to the crown (BVH end site).
        hinge_min, hinge_max: flexion range of elbows and knees, radians.
        ball_max: ``(J,)`` largest rotation angle a ball joint may take from rest, radians
            (0 where the joint is the root or a hinge).
        radius: radius of the circle that encloses the dancer on the floor, metres.
        clearance: the free room a dancer of a lion keeps round his pelvis on a stage,
            metres: his circle, the costume's skirt that hangs out past it at the height of
            the props, and what the stance's sway still moves the pelvis (the planner grows
            obstacles by it; see ``core.sway``).
    """

    offsets: NDArray[np.float64]
    pelvis_rest_height: float
    ankle_height: float
    toe: NDArray[np.float64]
    hand: NDArray[np.float64]
    head_top: NDArray[np.float64]
    hinge_min: float
    hinge_max: float
    ball_max: NDArray[np.float64]
    radius: float
    clearance: float

    def segment(self, joint: int) -> float:
        """Length in metres of the bone from ``joint``'s parent to ``joint``."""
        return float(np.linalg.norm(self.offsets[joint]))

    def limb_lengths(self, limb: Limb) -> tuple[float, float]:
        """Upper and lower segment lengths of ``limb`` (metres)."""
        return self.segment(limb.mid), self.segment(limb.end)


def _frozen(a: list[list[float]] | list[float]) -> NDArray[np.float64]:
    arr = np.array(a, dtype=np.float64)
    arr.flags.writeable = False
    return arr


def adult(height: float = 1.75) -> Body:
    """An adult dancer of ``height`` metres (standard anthropometric ratios, 1.75 m default)."""
    s = height / 1.75
    offsets = [
        [0.0, 0.0, 0.0],  # pelvis (root; its position is a degree of freedom)
        [0.0, 0.22, 0.0],  # chest: lumbar spine
        [0.0, 0.31, 0.0],  # head: thoracic spine and neck
        [0.18, 0.22, 0.0],  # l_shoulder
        [0.0, -0.29, 0.0],  # l_elbow: upper arm
        [0.0, -0.26, 0.0],  # l_wrist: forearm
        [-0.18, 0.22, 0.0],  # r_shoulder
        [0.0, -0.29, 0.0],
        [0.0, -0.26, 0.0],
        [0.095, -0.07, 0.0],  # l_hip
        [0.0, -0.43, 0.0],  # l_knee: thigh
        [0.0, -0.41, 0.0],  # l_ankle: shin
        [-0.095, -0.07, 0.0],
        [0.0, -0.43, 0.0],
        [0.0, -0.41, 0.0],
    ]
    deg = np.pi / 180.0
    # Wrists and ankles are 3-DOF balls standing in for several real joints: with a 1-DOF
    # hinge at the knee and elbow, they also absorb the forearm's pronation and the shin's
    # axial rotation, hence ranges wider than a single anatomical joint's.
    ball = [0.0, 75, 60, 180, 0.0, 95, 180, 0.0, 95, 135, 0.0, 80, 135, 0.0, 80]
    return Body(
        offsets=_frozen([[c * s for c in row] for row in offsets]),
        pelvis_rest_height=0.99 * s,
        ankle_height=0.08 * s,
        toe=_frozen([0.0, -0.08 * s, 0.15 * s]),
        hand=_frozen([0.0, -0.09 * s, 0.0]),
        head_top=_frozen([0.0, 0.23 * s, 0.0]),
        hinge_min=0.0,
        hinge_max=150.0 * deg,
        ball_max=_frozen([b * deg for b in ball]),
        radius=0.45 * s,
        clearance=0.75 * s,
    )
