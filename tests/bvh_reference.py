"""An independent reading of BVH files for tests: the PyPI ``bvh`` parser and scipy rotations,
sharing no code with ``rhycap_live.formats.bvh``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from bvh import Bvh
from scipy.spatial.transform import Rotation


def end_site_offset(mocap: Bvh, name: str) -> tuple[float, float, float] | None:
    for child in mocap.get_joint(name):
        if child.value[:2] == ["End", "Site"]:
            offset = child["OFFSET"]
            return (float(offset[0]), float(offset[1]), float(offset[2]))
    return None


def parsed_fk(
    mocap: Bvh, frames: Sequence[int] | None = None
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World positions (F, 3) cm and rotations (F, 3, 3) per joint, from the file only, at
    every frame or at ``frames`` (then F = len(frames), in that order)."""
    frames = range(mocap.nframes) if frames is None else frames
    positions: dict[str, np.ndarray] = {}
    world: dict[str, np.ndarray] = {}
    for name in mocap.get_joints_names():
        channels = mocap.joint_channels(name)
        offset = np.array(mocap.joint_offset(name))
        rot_channels = [c for c in channels if c.endswith("rotation")]
        axes = "".join(c[0] for c in rot_channels)
        parent = mocap.joint_parent(name)
        pos = np.empty((len(frames), 3))
        rot = np.empty((len(frames), 3, 3))
        for i, f in enumerate(frames):
            angles = mocap.frame_joint_channels(f, name, rot_channels)
            local = Rotation.from_euler(axes, angles, degrees=True).as_matrix()
            if parent is None:
                xyz = ["Xposition", "Yposition", "Zposition"]
                pos[i] = offset + np.array(mocap.frame_joint_channels(f, name, xyz))
                rot[i] = local
            else:
                pos[i] = positions[parent.name][i] + world[parent.name][i] @ offset
                rot[i] = world[parent.name][i] @ local
        positions[name] = pos
        world[name] = rot
    return positions, world
