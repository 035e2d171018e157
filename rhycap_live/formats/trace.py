"""The motion trace: JSON Lines, one object per line (format ``rhycap-trace``, version 1).

Line 1 is the header; then, for each frame in time order, the ``action`` lines of the actions
that started since the previous frame, then the ``frame`` line. Documented with an example in
``docs/trace.md``. Numbers are rounded (times to 1 microsecond, positions to 10 micrometres)
so that the same run gives the same bytes on every machine.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..core.body import JOINTS, LIMBS
from ..core.conductor import HitRecord
from ..core.director import ActionRecord, Dancer
from ..core.link_grid import LinkSample
from ..core.navigation import PlanRecord
from ..core.stage import Box, Circle, Obstacle, Stage

FORMAT = "rhycap-trace"
VERSION = 1
_TIME_DIGITS = 6
_POS_DIGITS = 5


def _dumps(obj: dict[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False)


def _t(t: float) -> float:
    return round(float(t), _TIME_DIGITS)


def header_line(fps: float, dancers: Sequence[Dancer], extra: dict[str, Any]) -> str:
    """The header: format, version, fps, joint names, dancers, then ``extra`` keys."""
    obj: dict[str, Any] = {
        "type": "header",
        "format": FORMAT,
        "version": VERSION,
        "fps": fps,
        "joints": list(JOINTS),
        "dancers": [{"id": d.id, "lion": d.lion, "role": d.role} for d in dancers],
    }
    obj.update(extra)
    return _dumps(obj)


def action_line(a: ActionRecord) -> str:
    """One ``action`` line."""
    return _dumps(
        {
            "type": "action",
            "dancer": a.dancer,
            "kind": a.kind,
            "code": a.code,
            "t_start": _t(a.t_start),
            "t_split": _t(a.t_split),
            "t_end": _t(a.t_end),
            "ex": round(a.ex, 6),
            "timing": a.timing,
            "tempo_bpm": a.tempo_bpm,
            "posers": list(a.posers),
            "source": a.source,
        }
    )


def frame_line(
    t: float,
    positions: NDArray[np.float64],
    facing: NDArray[np.float64],
    clamped: NDArray[np.bool_] | None = None,
) -> str:
    """One ``frame`` line: joints ``(N, J, 3)`` metres and facing ``(N, 2)`` as ``(x, z)``;
    with ``clamped (N, 4)`` (the limbs of ``core.body.LIMBS`` whose target was out of
    reach) the key ``clamped``, ``[[dancer, limb name], ...]``, only when a limb was (a frame
    with none is written as without it)."""
    joints = np.round(positions, _POS_DIGITS) + 0.0  # + 0.0 turns -0.0 into 0.0
    face = np.round(facing, _POS_DIGITS) + 0.0
    obj: dict[str, Any] = {"type": "frame", "t": _t(t), "joints": joints.tolist()}
    obj["facing"] = face.tolist()
    if clamped is not None and clamped.any():
        obj["clamped"] = [[int(d), LIMBS[k].name] for d, k in np.argwhere(clamped)]
    return _dumps(obj)


class TraceWriter:
    """Writes a trace to ``path`` as a run goes (use as a context manager)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file: IO[str] | None = None

    def __enter__(self) -> TraceWriter:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", encoding="utf-8", newline="\n")
        return self

    def __exit__(self, *exc: object) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def write(self, line: str) -> None:
        if self._file is None:
            raise RuntimeError("TraceWriter used outside its with-block")
        self._file.write(line)
        self._file.write("\n")


def read_trace(path: str | Path) -> list[dict[str, Any]]:
    """All lines of a trace file as dicts (for tests and tools)."""
    with Path(path).open(encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


def _obstacle(o: Obstacle) -> dict[str, Any]:
    if isinstance(o, Circle):
        return {"circle": [o.x, o.z, o.r]}
    if isinstance(o, Box):
        return {"box": [o.xmin, o.zmin, o.xmax, o.zmax]}
    return {"polygon": [list(p) for p in o.points]}


def stage_header(stage: Stage, radius: float, clearance: float) -> dict[str, Any]:
    """The header's ``stage`` object: bounds, cell, obstacles, the dancer's radius r, the
    clearance the planner keeps (``Body.clearance``) and lions (start
    ``[x, z, heading_deg]`` and goal)."""
    return {
        "bounds": list(stage.bounds),
        "cell": stage.cell,
        "obstacles": [_obstacle(o) for o in stage.obstacles],
        "radius": radius,
        "clearance": clearance,
        "lions": [
            {
                "start": [s.start[0], s.start[1], round(math.degrees(s.start[2]), 6)],
                "goal": None if s.goal is None else list(s.goal),
            }
            for s in stage.lions
        ],
    }


def plan_line(p: PlanRecord) -> str:
    """One ``plan`` line: the path, or ``"path":null`` with the ``reason``."""
    obj: dict[str, Any] = {"type": "plan", "t": _t(p.t), "lion": p.lion, "goal": list(p.goal)}
    if p.path is None:
        obj["path"] = None
        obj["reason"] = p.reason
    else:
        obj["path"] = [[round(x, _POS_DIGITS), round(z, _POS_DIGITS)] for x, z in p.path]
    return _dumps(obj)


def hit_line(h: HitRecord) -> str:
    """One ``hit`` line: every note-on, mapped (``command``) or not (null); or one
    ``command`` line: a remote command (OSC in)."""
    if h.source != "midi":
        return _dumps(
            {
                "type": "command",
                "t": _t(h.t),
                "source": h.source,
                "port": h.port,
                "lion": h.lion,
                "command": h.command,
                "velocity": h.velocity,
                "grid_t": None if h.grid_t is None else _t(h.grid_t),
            }
        )
    return _dumps(
        {
            "type": "hit",
            "t": _t(h.t),
            "port": h.port,
            "channel": h.channel,
            "note": h.note,
            "velocity": h.velocity,
            "command": h.command,
            "grid_t": None if h.grid_t is None else _t(h.grid_t),
        }
    )


def link_line(s: LinkSample) -> str:
    """One ``link`` line: what the show read of an Ableton Link session (``--link``) when
    its tempo, transport or peer count changed."""
    return _dumps(
        {
            "type": "link",
            "t": _t(s.t),
            "beat": round(s.beat, 6),
            "tempo_bpm": round(s.bpm, 6),
            "playing": s.playing,
            "start_beat": None if s.start_beat is None else round(s.start_beat, 6),
            "peers": s.peers,
        }
    )
