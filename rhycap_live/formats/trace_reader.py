"""Reading a motion trace (``docs/trace.md``) into arrays, checking it line by line.

``read_run(path)`` gives a :class:`RunTrace`: the header, the frames as arrays, the action and
hit lines. A file that is not a trace, or a damaged line, raises :class:`TraceError` naming
the file, the line and what is wrong (the CLI prints it in one line and exits 2). Line types
the reader does not use (plans, commands, types it does not know) are skipped.

Shapes: ``F`` frames, ``D`` dancers, ``J`` joints; times in seconds, positions in metres.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.conductor import HitRecord
from ..core.director import ActionRecord
from .errors import UserInputError
from .trace import FORMAT

Array = NDArray[np.float64]


class TraceError(UserInputError):
    """A file that is not a readable motion trace."""

    kind = "trace"


@dataclass(frozen=True)
class RunTrace:
    """A trace as arrays.

    Attributes:
        path: the file.
        header: line 1 as it was written (``fps``, ``joints``, ``dancers``, ``plays`` ...).
        times: ``(F,)`` frame times.
        joints: ``(F, D, J, 3)`` joint positions of every dancer.
        clamped: ``(F,)`` whether a limb target of the frame was out of reach (the frame
            line's ``clamped`` key).
        actions: the action lines, in file order, as the director recorded them.
        hits: the hit lines (note-ons), in file order, as the conductor recorded them.
    """

    path: Path
    header: dict[str, Any]
    times: Array
    joints: Array
    clamped: NDArray[np.bool_]
    actions: tuple[ActionRecord, ...]
    hits: tuple[HitRecord, ...]

    @property
    def joint_names(self) -> list[str]:
        return list(self.header["joints"])


def _number(obj: dict[str, Any], key: str, where: str) -> float:
    value = obj.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{where} {key!r} must be a finite number, got {value!r}")
    return float(value)


def _header(obj: Any) -> dict[str, Any]:
    if not isinstance(obj, dict) or obj.get("type") != "header" or obj.get("format") != FORMAT:
        raise ValueError(f"not a {FORMAT} file (no header)")
    fps = _number(obj, "fps", "the header's")
    if fps <= 0:
        raise ValueError(f"the header's fps must be > 0, got {fps}")
    joints, dancers = obj.get("joints"), obj.get("dancers")
    if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints) or not joints:
        raise ValueError("the header's 'joints' must be a list of joint names")
    if not isinstance(dancers, list) or not dancers:
        raise ValueError("the header's 'dancers' must be a non-empty list")
    return obj


def _action(obj: dict[str, Any]) -> ActionRecord:
    posers = obj.get("posers")
    if not isinstance(posers, list) or not all(isinstance(p, str) for p in posers):
        raise ValueError("an action's 'posers' must be a list of poser names")
    kind, dancer = obj.get("kind"), obj.get("dancer")
    if kind not in ("stance", "gesture") or not isinstance(dancer, int):
        raise ValueError("an action needs 'kind' (stance or gesture) and a 'dancer' number")
    start, end = _number(obj, "t_start", "an action's"), _number(obj, "t_end", "an action's")
    if end < start:
        raise ValueError(f"an action ends ({end}) before it starts ({start})")
    return ActionRecord(
        dancer=dancer,
        kind=kind,
        code=str(obj.get("code", "")),
        t_start=start,
        t_split=_number(obj, "t_split", "an action's"),
        t_end=end,
        ex=_number(obj, "ex", "an action's"),
        timing=_number(obj, "timing", "an action's"),
        tempo_bpm=_number(obj, "tempo_bpm", "an action's"),
        posers=tuple(posers),
        source=str(obj.get("source", "")),
    )


def _hit(obj: dict[str, Any]) -> HitRecord:
    command, grid = obj.get("command"), obj.get("grid_t")
    if command is not None and not isinstance(command, str):
        raise ValueError(f"a hit's 'command' must be text or null, got {command!r}")
    return HitRecord(
        t=_number(obj, "t", "a hit's"),
        port=str(obj.get("port", "")),
        channel=int(_number(obj, "channel", "a hit's")),
        note=int(_number(obj, "note", "a hit's")),
        velocity=int(_number(obj, "velocity", "a hit's")),
        command=command,
        grid_t=None if grid is None else _number(obj, "grid_t", "a hit's"),
    )


def read_run(path: str | Path) -> RunTrace:
    """The trace at ``path`` as a :class:`RunTrace`.

    Raises:
        TraceError: the file is missing, is not a trace, or a line is damaged (not JSON, a
            key missing or of the wrong type, a frame of the wrong shape, frames out of
            order); the message names the file and the line.
    """
    file = Path(path)
    times: list[float] = []
    frames: list[Any] = []
    clamped: list[bool] = []
    actions: list[ActionRecord] = []
    hits: list[HitRecord] = []
    header: dict[str, Any] = {}
    shape: tuple[int, int, int] = (0, 0, 3)
    try:
        handle = file.open(encoding="utf-8")
    except FileNotFoundError:
        raise TraceError(str(file), "", "no such file") from None
    except OSError as err:
        raise TraceError(str(file), "", err.strerror or str(err)) from None
    number = 0
    with handle:
        try:
            for number, text in enumerate(handle, start=1):
                if number > 1 and not text.strip():
                    continue
                obj = json.loads(text)
                if number == 1:
                    header = _header(obj)
                    shape = (len(header["dancers"]), len(header["joints"]), 3)
                    continue
                if not isinstance(obj, dict):
                    raise ValueError("a line must be a JSON object")
                kind = obj.get("type")
                if kind == "frame":
                    t = _number(obj, "t", "a frame's")
                    if times and t <= times[-1]:
                        raise ValueError(f"frame time {t} is not after the last ({times[-1]})")
                    joints = np.asarray(obj.get("joints"), dtype=np.float64)
                    if joints.shape != shape:
                        raise ValueError(f"a frame's joints must be {shape}, got {joints.shape}")
                    times.append(t)
                    frames.append(joints)
                    clamped.append(bool(obj.get("clamped")))
                elif kind == "action":
                    actions.append(_action(obj))
                elif kind == "hit":
                    hits.append(_hit(obj))
        except UnicodeDecodeError:
            raise TraceError(str(file), f"line {number + 1}", "not UTF-8 text") from None
        except json.JSONDecodeError as err:
            raise TraceError(str(file), f"line {number}", f"not JSON ({err.msg})") from None
        except (ValueError, TypeError) as err:
            raise TraceError(str(file), f"line {number}", str(err)) from None
    if not header:
        raise TraceError(str(file), "", f"empty: not a {FORMAT} file")
    if not frames:
        raise TraceError(str(file), "", "no frame lines")
    return RunTrace(
        path=file,
        header=header,
        times=np.array(times),
        joints=np.stack(frames),
        clamped=np.array(clamped, dtype=np.bool_),
        actions=tuple(actions),
        hits=tuple(hits),
    )
