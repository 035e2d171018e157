"""The costume's cloth over whole runs: how far the dancers poke through it
(``scene.poke_through``) and whether it folds (``scene.cloth_fold``), on every bundled play,
on the Groove MIDI sessions beside the checkout and on a sharp turn on the spot. Reported by
``rhycap-live bench render``.

Per run: the worst poke-through depth of any lion in any frame (cm), the frames where a lion
pokes through by more than ``LIMIT``, where the worst one is (bone, part of the costume,
time), and the folded triangles' worst count.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..app import RunOptions, Show, replay, run_plays
from ..core.body import adult
from ..core.conductor import HitRecord
from ..core.director import Director, Frame, default_starts
from ..core.pose_solver import PoseBatch
from ..formats.mapping import default_mapping
from ..formats.play import load_play
from ..formats.smf import load_midi
from ..scene.cloth_fold import Folds, folds
from ..scene.costume import SkinnedMesh, costume_joint_matrices, costume_model, sheet, skin
from ..scene.dancer import surface_samples
from ..scene.lion_model import lion_bones
from ..scene.palette import PALETTES
from ..scene.poke_through import body_points, hidden_by_head, poke_through
from .engine import plays_dir
from .report import spread_ms

#: The issue's bound on how far a dancer may poke through the cloth, metres.
LIMIT = 0.01
#: Where the Groove MIDI excerpt lies beside the checkout (``/work/shared/data/groove``).
GROOVE = Path(__file__).resolve().parents[3] / "shared" / "data" / "groove"


@dataclass
class ClothRun:
    """The cloth over one run: ``name``, frames measured, the worst depth (m) with its
    time (s) and place, the frames over ``LIMIT`` and the most folded triangles."""

    name: str
    frames: int = 0
    worst: float = 0.0
    worst_t: float = 0.0
    where: str = ""
    over: int = 0
    folded: int = 0
    folded_t: float = 0.0
    depths: list[float] = field(default_factory=list)

    def row(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "frames": self.frames,
            "worst_cm": round(100.0 * self.worst, 2),
            "worst_t": round(self.worst_t, 3),
            "where": self.where,
            "frames_over_1cm": self.over,
            "folded_triangles": self.folded,
            "folded_t": round(self.folded_t, 3),
        }


class ClothMeter:
    """Measures every frame of a run it is shown (``observe``), all lions at once."""

    def __init__(self, name: str, model: SkinnedMesh | None = None) -> None:
        self.model = model if model is not None else costume_model(PALETTES[0])
        self.samples = surface_samples(adult())
        self.bind = sheet(self.model.mesh.positions[None])[0]
        self.result = ClothRun(name)

    def observe(self, frame: Frame, hits: Sequence[HitRecord] = ()) -> None:
        poses = frame.poses
        heads = np.arange(0, poses.root.shape[0], 2)
        pos, nrm = skin(self.model, costume_joint_matrices(poses, heads))
        points, owner = body_points(poses, heads, self.samples)
        joints = np.stack([poses.positions[heads], poses.positions[heads + 1]], axis=1)
        hidden = hidden_by_head(poses, heads, points)
        poke = poke_through(sheet(pos), sheet(nrm), points, owner, joints, hidden)
        fold: Folds = folds(self.bind, sheet(pos), sheet(nrm))
        r = self.result
        r.frames += 1
        worst = int(np.argmax(poke.depth))
        depth = float(poke.depth[worst])
        r.depths.append(depth)
        r.over += int(depth > LIMIT)
        if depth > r.worst:
            r.worst, r.worst_t, r.where = depth, frame.t, poke.where(worst)
        count = int(fold.count.max())
        if count > r.folded:
            r.folded, r.folded_t = count, frame.t

    def close(self, failed: bool) -> None:
        pass


def _metered(name: str, run: Callable[[Callable[[Show], ClothMeter]], Any]) -> ClothRun:
    meter = ClothMeter(name)
    run(lambda show: meter)
    return meter.result


def measure_play(path: Path, fps: float = 60.0) -> ClothRun:
    """The cloth over the bundled play ``path`` at ``fps``."""
    plays = [load_play(path)]
    return _metered(path.stem, lambda view: run_plays(plays, RunOptions(fps=fps), view))


def measure_session(path: Path, fps: float = 60.0, seconds: float | None = None) -> ClothRun:
    """The cloth over a replay of the MIDI session ``path`` (General MIDI mapping) at
    ``fps``, its first ``seconds`` (None: all of it)."""
    recording = load_midi(path)
    options = RunOptions(fps=fps, seconds=seconds)
    return _metered(path.stem, lambda view: replay(recording, default_mapping(), options, view))


def groove_sessions() -> list[Path]:
    """The Groove MIDI sessions beside the checkout (none where they are absent)."""
    return sorted(GROOVE.glob("*/*/*.mid")) if GROOVE.exists() else []


def bundled_plays() -> list[Path]:
    return sorted(plays_dir().glob("*.toml"))


def measure_all(fps: float = 60.0, seconds: float | None = None) -> Iterator[ClothRun]:
    """Every bundled play, then every Groove session (their first ``seconds``)."""
    for path in bundled_plays():
        yield measure_play(path, fps)
    for path in groove_sessions():
        yield measure_session(path, fps, seconds)


def measure_sharp_turn(steps: int = 13, degrees: float = 120.0) -> ClothRun:
    """The cloth over :func:`sharp_turn` (``worst_t`` and ``folded_t`` are the head
    dancer's turn there, radians, not a time)."""
    meter = ClothMeter(f"sharp turn (head dancer 0..{degrees:g} deg both ways, tail still)")
    for angle, poses in sharp_turn(steps, degrees):
        meter.observe(Frame(angle, poses, np.zeros((2, 2)), ()))
    return meter.result


#: Frames a second of the cloth measure in ``bench render`` (and with ``--quick``), and
#: how much of each Groove session it replays, seconds.
FPS, QUICK_FPS = 10.0, 2.0
SESSION_SECONDS = 20.0
#: With ``--quick``: only this play, and no Groove session.
QUICK_PLAY = "sneaking_lion.toml"


#: The troupe whose bones are timed, and how many times (with ``--quick``).
BONES_LIONS = 32
BONES_CALLS, QUICK_BONES_CALLS = 300, 30


def bones_cost(lions: int = BONES_LIONS, calls: int = BONES_CALLS) -> dict[str, Any]:
    """What the cloth's joints cost a frame for ``lions`` lions: ``costume_joint_matrices``
    alone and the whole ``lion_bones`` (every bone of every lion), ms per call (p50, p99,
    max) over ``calls`` calls on a troupe at rest and under way."""
    director = Director(default_starts(lions))
    poses = [director.advance(k / 10.0).poses for k in range(5)]
    heads = 2 * np.arange(lions)
    lion_bones(poses[0], 0.0)  # warm the cached models
    costume, bones = [], []
    for k in range(calls):
        p = poses[k % len(poses)]
        t0 = time.perf_counter()
        costume_joint_matrices(p, heads)
        t1 = time.perf_counter()
        lion_bones(p, 0.1 * k)
        t2 = time.perf_counter()
        costume.append(1e3 * (t1 - t0))
        bones.append(1e3 * (t2 - t1))
    return {"lions": lions, "costume_ms": spread_ms(costume), "lion_bones_ms": spread_ms(bones)}


def bench_cloth(quick: bool = False) -> dict[str, Any]:
    """The cloth over every bundled play and the first ``SESSION_SECONDS`` of every Groove
    session beside the checkout (``quick``: only ``QUICK_PLAY``), a sharp turn, and what its
    joints cost (:func:`bones_cost`)."""
    if quick:
        fps = QUICK_FPS
        runs = [measure_play(plays_dir() / QUICK_PLAY, fps)]
    else:
        fps = FPS
        runs = [measure_play(p, fps) for p in bundled_plays()]
        runs += [measure_session(p, fps, SESSION_SECONDS) for p in groove_sessions()]
    runs.append(measure_sharp_turn())
    cost = bones_cost(calls=QUICK_BONES_CALLS if quick else BONES_CALLS)
    return {"fps": fps, "limit_cm": 100.0 * LIMIT, "rows": [r.row() for r in runs], "cost": cost}


def report_lines(res: dict[str, Any]) -> list[str]:
    """The human-readable cloth report."""
    lines = [
        f"cloth: dancers through the costume (limit {res['limit_cm']:.0f} cm) and folded "
        f"triangles, at {res['fps']:.0f} fps",
        "  run                               frames   worst cm   over   folds   where",
    ]
    for r in res["rows"]:
        lines.append(
            f"  {r['name'][:34]:34s} {r['frames']:6d}   {r['worst_cm']:8.1f}"
            f"  {r['frames_over_1cm']:5d}   {r['folded_triangles']:5d}   {r['where']}"
        )
    cost = res.get("cost")
    if cost:
        c, b = cost["costume_ms"], cost["lion_bones_ms"]
        lines.append(
            f"  cloth joints for {cost['lions']} lions, ms (p50 / p99): costume "
            f"{c['p50']:.3f} / {c['p99']:.3f}, lion_bones {b['p50']:.3f} / {b['p99']:.3f}"
        )
    return lines


def turned_on_the_spot(poses: PoseBatch, angle: float) -> PoseBatch:
    """``poses`` of one lion (rows 0 and 1) with its head dancer turned ``angle`` radians
    about the vertical through his pelvis (to his left for > 0), the lion head with him,
    and the tail dancer left where he was: a sharp turn on the spot the moment before the
    tail catches up."""
    c, s = np.cos(angle), np.sin(angle)
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    pivot = poses.root[0] * np.array([1.0, 0.0, 1.0])
    out = {}
    for name, rows in (("positions", 3), ("world", 4), ("root", 2), ("held_at", 2)):
        a = np.array(getattr(poses, name), copy=True)
        if rows == 4:
            a[0] = turn @ a[0]
        else:
            a[0] = (a[0] - pivot) @ turn.T + pivot
        out[name] = a
    held_rot = np.array(poses.held_rot, copy=True)
    held_rot[0] = turn @ held_rot[0]
    return replace(poses, held_rot=held_rot, **out)


def sharp_turn(steps: int = 13, degrees: float = 120.0) -> Iterator[tuple[float, PoseBatch]]:
    """``(angle, poses)``: one lion at rest whose head dancer turns on the spot from 0 to
    ``degrees`` both ways, in ``steps`` a side (:func:`turned_on_the_spot`)."""
    rest = Director(default_starts(1)).advance(0.0).poses
    for sign in (1.0, -1.0):
        for angle in np.radians(np.linspace(0.0, degrees, steps)):
            yield sign * float(angle), turned_on_the_spot(rest, sign * float(angle))
