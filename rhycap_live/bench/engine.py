"""Benchmarks of the motion engine and of the batched IK (``rhycap-live bench``).

Two measurements, both timed with :func:`time.perf_counter`:

- **engine**: a :class:`~rhycap_live.core.director.Director` runs the bundled plays
  (``plays/*.toml`` in file-name order, the script mode) for a troupe of ``lions`` lions side
  by side, frame by frame at ``fps``; only ``Director.advance`` is timed. Reports the
  milliseconds per frame (median, mean, 95th percentile, max) and dancer-frames per second.
- **ik**: our batched analytic solver (:func:`rhycap_live.core.ik.solve`) on a batch of random
  reachable targets for the adult leg, against the peer ``ikpy`` (an iterative
  least-squares solver) on the same 7-DOF chain and the same targets. Reports solves per
  second, accuracy, and the ratio ours/ikpy.

Targets: 100 lions within 8 ms per frame (the median; half of a 60 fps frame), and our IK at
least 1000 times as many solves per second as ikpy with position and orientation. Missing a
target is reported, not an error: ``run`` returns 0 whenever the benchmark ran.

Random targets come from a seeded generator, so runs are comparable.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, fields
from importlib import metadata
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core import ik
from ..core.body import LIMBS, Body, adult
from ..core.commands import PlaySettings, script_commands
from ..core.director import Director, default_starts
from ..core.pose_solver import limb_chains
from ..core.rotations import axis_angle, euler_zxy
from ..core.script import Play
from ..formats import bundled
from ..formats.play import load_play
from ..run.loop import AHEAD_BUDGET_S, budget
from .report import banner, bench_parser, machine, parse, verdict, write_json

Array = NDArray[np.float64]

DEFAULT_FPS = 60.0
#: Troupe sizes of the engine table.
ENGINE_LIONS = (1, 10, 100)
#: Frames run (untimed) on a throwaway Director before the timed run.
WARMUP_FRAMES = 5
#: Engine target: this many lions ...
TARGET_LIONS = 100
#: ... within this many milliseconds per frame (median).
TARGET_MS = 8.0
#: IK target: ours / ikpy solves per second (position and orientation), at least.
TARGET_RATIO = 1000.0
#: Seed of the random IK targets.
SEED = 20060

_LEG = next(k for k, limb in enumerate(LIMBS) if limb.name == "l_leg")
#: Sampling ranges of the random leg poses (radians), inside every limit of both solvers:
#: hip Euler angles within +-0.6 (rotation angle <= 1.8 rad < 120 deg), knee 0.2..2.2 rad
#: (< 150 deg), ankle Euler angles within +-0.35 (<= 1.05 rad < 65 deg).
_HIP_SAMPLE = 0.6
_KNEE_SAMPLE = (0.2, 2.2)
_ANKLE_SAMPLE = 0.35

_INSTALL_HINT = "pip install rhycap_live[bench]"


# ---------------------------------------------------------------- plays


def plays_dir() -> Path:
    """The bundled ``plays/`` directory (in the installed package, or the source tree)."""
    path = bundled.folder(bundled.PLAY)
    if path is None or not path.is_dir():
        raise FileNotFoundError(
            f"the bundled plays are missing ({path}): the engine benchmark needs the plays/ "
            "folder that comes with rhycap_live; reinstall it from the source tree"
        )
    return path


def bundled_plays() -> list[Play]:
    """The bundled plays, in file-name order."""
    folder = plays_dir()
    files = sorted(folder.glob("*.toml"))
    if not files:
        raise FileNotFoundError(f"no play scripts (*.toml) in {folder}")
    return [load_play(f) for f in files]


def script_seconds() -> float:
    """Length in seconds of the bundled plays run one after another at their own tempos."""
    return script_commands(bundled_plays(), [0], PlaySettings())[1]


# ---------------------------------------------------------------- engine


def bench_engine(
    lions: int,
    seconds: float,
    fps: float = DEFAULT_FPS,
    warmup: int = WARMUP_FRAMES,
    ahead: bool = False,
) -> dict[str, Any]:
    """Time ``Director.advance`` over ``seconds`` of the bundled plays at ``fps``; with
    ``ahead``, also the work ahead the live loop does after it (``Director.work_ahead``
    within ``run.loop.AHEAD_BUDGET_S``), counted in the frame.

    Frames ``k / fps`` for ``k = 0 .. round(seconds * fps) - 1`` (at least one); each lion runs
    the whole script. ``warmup`` frames are first run on a throwaway Director (untimed), so the
    timed run starts at ``t = 0`` with every cache warm.
    """
    if lions < 1:
        raise ValueError(f"lions must be >= 1, got {lions}")
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    frames = max(1, round(seconds * fps))
    plays = bundled_plays()
    commands, _ = script_commands(plays, range(lions), PlaySettings())

    warm = Director(default_starts(lions))
    warm.schedule(commands)
    for k in range(warmup):
        warm.advance(k / fps)

    director = Director(default_starts(lions))
    director.schedule(commands)
    times = np.empty(frames)
    clock = time.perf_counter
    if ahead:
        director.prepare(0.0)  # as the show does before it starts (``run.loop``)
    for k in range(frames):
        t = k / fps
        t0 = clock()
        director.advance(t)
        if ahead:
            director.work_ahead(budget(AHEAD_BUDGET_S))
        times[k] = clock() - t0

    total = float(times.sum())
    dancers = len(director.dancers)
    ms = times * 1e3
    return {
        "lions": lions,
        "dancers": dancers,
        "frames": frames,
        "fps": fps,
        "seconds": frames / fps,
        "warmup_frames": warmup,
        "ms_median": float(np.median(ms)),
        "ms_mean": float(ms.mean()),
        "ms_p95": float(np.percentile(ms, 95)),
        "ms_p99": float(np.percentile(ms, 99)),
        "ms_max": float(ms.max()),
        "dancer_frames_per_s": dancers * frames / total,
        "wall_s": total,
        "ahead": ahead,
        "taken_ahead": director.taken_ahead,
    }


# ---------------------------------------------------------------- IK


@dataclass(frozen=True)
class LegTargets:
    """``M`` reachable targets of the leg, hip at the origin, pelvis unrotated.

    Attributes:
        position: ``(M, 3)`` ankle positions, metres.
        rotation: ``(M, 3, 3)`` ankle world rotations.
        knee: ``(M, 3)`` knee positions of the sampled poses (our pole directions).
        angles: ``(M, 7)`` the sampled joint angles: hip (z, x, y), knee, ankle (z, x, y).
    """

    position: Array
    rotation: Array
    knee: Array
    angles: Array


def leg_chain(body: Body, m: int) -> ik.LimbChain:
    """``M`` copies of the left leg's chain (the limb our solver and ikpy both solve)."""
    one = limb_chains(body, 1)
    return ik.LimbChain(
        **{f.name: np.repeat(getattr(one, f.name)[_LEG : _LEG + 1], m, axis=0) for f in fields(one)}
    )


def leg_targets(body: Body, m: int, seed: int = SEED) -> LegTargets:
    """``M`` random leg poses within both solvers' limits, by forward kinematics.

    The chain: hip rotation ``Rz Rx Ry``, the thigh, the knee hinge, the shin, the ankle
    rotation ``Rz Rx Ry`` (the ikpy chain of :func:`ikpy_leg_chain` has the same links).
    """
    leg = LIMBS[_LEG]
    rng = np.random.default_rng(seed)
    hip = rng.uniform(-_HIP_SAMPLE, _HIP_SAMPLE, (m, 3))
    knee = rng.uniform(*_KNEE_SAMPLE, m)
    ankle = rng.uniform(-_ANKLE_SAMPLE, _ANKLE_SAMPLE, (m, 3))
    hip_rot = euler_zxy(hip[:, 0], hip[:, 1], hip[:, 2])
    shin_rot = hip_rot @ axis_angle(np.array(leg.hinge_axis), knee)
    knee_pos = hip_rot @ body.offsets[leg.mid]
    ankle_pos = knee_pos + shin_rot @ body.offsets[leg.end]
    ankle_rot = shin_rot @ euler_zxy(ankle[:, 0], ankle[:, 1], ankle[:, 2])
    return LegTargets(ankle_pos, ankle_rot, knee_pos, np.column_stack([hip, knee, ankle]))


def _rotation_error(got: Array, want: Array) -> Array:
    """Angle in radians ``(...,)`` of ``got^T want``, from ``|got - want|_F = 2 sqrt 2 sin(a/2)``
    (accurate near zero, where the arccos of the trace is not)."""
    chord = np.linalg.norm(got - want, axis=(-2, -1)) / (2.0 * np.sqrt(2.0))
    return np.asarray(2.0 * np.arcsin(np.clip(chord, 0.0, 1.0)), dtype=np.float64)


def _bench_ours(body: Body, targets: LegTargets, repeats: int) -> dict[str, Any]:
    m = targets.position.shape[0]
    chain = leg_chain(body, m)
    root = np.zeros((m, 3))
    parent = np.repeat(np.eye(3)[None], m, axis=0)

    def once() -> ik.IKSolution:
        return ik.solve(chain, root, parent, targets.position, targets.rotation, targets.knee)

    for _ in range(3):
        once()
    times = np.empty(repeats)
    clock = time.perf_counter
    for r in range(repeats):
        t0 = clock()
        sol = once()
        times[r] = clock() - t0

    end_rot = parent @ sol.root_local @ axis_angle(chain.hinge_axis, sol.hinge) @ sol.end_local
    pos_err = np.linalg.norm(sol.end - targets.position, axis=1)
    rot_err = _rotation_error(end_rot, targets.rotation)
    median = float(np.median(times))
    return {
        "solves_per_s": m / median,
        "ms_per_batch_median": median * 1e3,
        "ms_per_batch_mean": float(times.mean()) * 1e3,
        "pos_err_mean_m": float(pos_err.mean()),
        "pos_err_max_m": float(pos_err.max()),
        "rot_err_mean_deg": float(np.degrees(rot_err.mean())),
        "clamped": int(sol.clamped.sum()),
    }


def import_ikpy() -> ModuleType | None:
    """The ``ikpy`` package with its ``chain`` and ``link`` modules, or None if not installed."""
    try:
        import ikpy
        import ikpy.chain
        import ikpy.link
    except ImportError:
        return None
    return sys.modules[ikpy.__name__]


def ikpy_leg_chain(ikpy: ModuleType, body: Body) -> Any:
    """The left leg as an ikpy ``Chain``: 7 revolute DOF with our limits, then the ankle.

    Hip: three links at the hip (no translation) about z, x, y, each within the hip's ball
    limit; knee: the thigh translation, then the hinge axis within the hinge range; ankle: the
    shin translation, then z, x, y within the ankle's ball limit; a fixed end link.
    """
    leg = LIMBS[_LEG]
    link = ikpy.link
    zero = np.zeros(3)
    hip_max = float(body.ball_max[leg.root])
    ankle_max = float(body.ball_max[leg.end])
    axes = {"x": np.eye(3)[0], "y": np.eye(3)[1], "z": np.eye(3)[2]}

    def revolute(name: str, translation: Array, axis: Array, bounds: tuple[float, float]) -> Any:
        return link.URDFLink(
            name,
            origin_translation=np.asarray(translation, dtype=np.float64),
            origin_orientation=zero,
            rotation=axis,
            bounds=bounds,
        )

    hip_b, ankle_b = (-hip_max, hip_max), (-ankle_max, ankle_max)
    knee_b = (body.hinge_min, body.hinge_max)
    hinge = np.array(leg.hinge_axis)
    links = [
        link.OriginLink(),
        revolute("hip_z", zero, axes["z"], hip_b),
        revolute("hip_x", zero, axes["x"], hip_b),
        revolute("hip_y", zero, axes["y"], hip_b),
        revolute("knee", body.offsets[leg.mid], hinge, knee_b),
        revolute("ankle_z", body.offsets[leg.end], axes["z"], ankle_b),
        revolute("ankle_x", zero, axes["x"], ankle_b),
        revolute("ankle_y", zero, axes["y"], ankle_b),
        link.URDFLink("ankle", zero, zero, joint_type="fixed"),
    ]
    mask = [False] + [True] * 7 + [False]
    return ikpy.chain.Chain(links, active_links_mask=mask, name="rhycap_leg")


def _bench_ikpy(ikpy: ModuleType, body: Body, targets: LegTargets, n: int) -> dict[str, Any]:
    chain = ikpy_leg_chain(ikpy, body)
    out: dict[str, Any] = {"version": metadata.version("ikpy"), "targets": n}
    clock = time.perf_counter
    for mode, orientation in (("pos_orient", True), ("pos_only", False)):

        def solve(i: int, orientation: bool = orientation) -> Any:
            if orientation:
                return chain.inverse_kinematics(
                    targets.position[i], targets.rotation[i], orientation_mode="all"
                )
            return chain.inverse_kinematics(targets.position[i])

        solve(0)  # warm up (not timed)
        times = np.empty(n)
        pos_err = np.empty(n)
        rot_err = np.empty(n)
        for i in range(n):
            t0 = clock()
            q = solve(i)
            times[i] = clock() - t0
            frame = np.asarray(chain.forward_kinematics(q), dtype=np.float64)
            pos_err[i] = np.linalg.norm(frame[:3, 3] - targets.position[i])
            rot_err[i] = _rotation_error(frame[:3, :3], targets.rotation[i])
        median = float(np.median(times))
        out[mode] = {
            "solves_per_s": 1.0 / median,
            "ms_per_solve_median": median * 1e3,
            "ms_per_solve_mean": float(times.mean()) * 1e3,
            "pos_err_mean_m": float(pos_err.mean()),
            "pos_err_max_m": float(pos_err.max()),
            "rot_err_mean_deg": float(np.degrees(rot_err.mean())),
        }
    return out


def bench_ik(
    limbs: int = 800, repeats: int = 200, peer_targets: int = 50, seed: int = SEED
) -> dict[str, Any]:
    """Our batched IK on ``limbs`` random leg targets (``repeats`` timed calls) against ikpy.

    ikpy solves the first ``peer_targets`` of the same targets one by one, with position and
    full orientation (``orientation_mode="all"``) and with position only. Solves per second
    come from the median time of a call (ours: one batch of ``limbs``; ikpy: one target).
    ``ikpy`` is None (and ``ikpy_missing`` says why) when ikpy is not installed.
    """
    if limbs < 1 or repeats < 1 or peer_targets < 1:
        raise ValueError("limbs, repeats and peer_targets must all be >= 1")
    body = adult()
    targets = leg_targets(body, max(limbs, peer_targets), seed)
    ours_targets = LegTargets(*(getattr(targets, f.name)[:limbs] for f in fields(targets)))
    result: dict[str, Any] = {
        "limbs": limbs,
        "repeats": repeats,
        "seed": seed,
        "ours": _bench_ours(body, ours_targets, repeats),
        "ikpy": None,
        "ikpy_missing": None,
        "ratio_pos_orient": None,
        "ratio_pos_only": None,
    }
    peer = import_ikpy()
    if peer is None:
        result["ikpy_missing"] = f"ikpy is not installed ({_INSTALL_HINT})"
        return result
    result["ikpy"] = _bench_ikpy(peer, body, targets, peer_targets)
    ours = result["ours"]["solves_per_s"]
    for mode in ("pos_orient", "pos_only"):
        result[f"ratio_{mode}"] = ours / result["ikpy"][mode]["solves_per_s"]
    return result


# ---------------------------------------------------------------- report


def _engine_lines(rows: list[dict[str, Any]]) -> list[str]:
    first = rows[0]
    lines = [
        f"engine: {first['seconds']:.1f} s of the bundled plays at {first['fps']:g} fps"
        f" ({first['frames']} frames) per troupe;",
        f"  timing Director.advance only, after {first['warmup_frames']} warm-up frames;"
        f" target: {TARGET_LIONS} lions < {TARGET_MS:g} ms/frame (median)",
        f"  {'lions':>5}  {'dancers':>7}  {'ms/frame median':>15}  {'p95':>6}  {'mean':>6}"
        f"  {'max':>6}  {'dancer-frames/s':>15}  target",
    ]
    for row in rows:
        if row["lions"] == TARGET_LIONS:
            p95 = "under" if row["ms_p95"] < TARGET_MS else "over"
            target = f"{verdict(row['ms_median'] < TARGET_MS)} (p95 {p95})"
        else:
            target = "-"
        lines.append(
            f"  {row['lions']:>5}  {row['dancers']:>7}  {row['ms_median']:>15.2f}"
            f"  {row['ms_p95']:>6.2f}  {row['ms_mean']:>6.2f}  {row['ms_max']:>6.2f}"
            f"  {row['dancer_frames_per_s']:>15,.0f}  {target}"
        )
    return lines


def _ik_lines(res: dict[str, Any]) -> list[str]:
    peer = res["ikpy"]
    lines = [
        f"IK: 7-DOF adult leg, {res['limbs']} seeded random reachable targets (seed {res['seed']})",
        f"  ours: one batched call for all of them, {res['repeats']} timed calls",
    ]
    if peer is not None:
        lines.append(
            f"  ikpy {peer['version']}: the first {peer['targets']} of them, one call per target"
        )
    lines += [
        f"  {'solver':<20}  {'solves/s':>12}  {'ms/call':>9}  {'mean pos err m':>14}"
        f"  {'mean rot err deg':>16}",
    ]

    def row(name: str, d: dict[str, Any], ms_key: str, rot: bool = True) -> str:
        rot_err = f"{d['rot_err_mean_deg']:>16.2e}" if rot else f"{'(not asked)':>16}"
        return (
            f"  {name:<20}  {d['solves_per_s']:>12,.0f}  {d[ms_key]:>9.3f}"
            f"  {d['pos_err_mean_m']:>14.2e}  {rot_err}"
        )

    lines.append(row("ours", res["ours"], "ms_per_batch_median"))
    if peer is None:
        lines.append(f"  ikpy: skipped, {res['ikpy_missing']}")
        lines.append(f"  target >= {TARGET_RATIO:g}x ikpy: not measured (no peer)")
        return lines
    lines.append(row("ikpy pos+orient", peer["pos_orient"], "ms_per_solve_median"))
    lines.append(row("ikpy pos only", peer["pos_only"], "ms_per_solve_median", rot=False))
    if res["ours"]["clamped"]:
        lines.append(f"  note: ours clamped {res['ours']['clamped']} of {res['limbs']} targets")
    ratio = res["ratio_pos_orient"]
    lines.append(
        f"  ratio ours/ikpy: {ratio:,.0f}x (pos+orient), {res['ratio_pos_only']:,.0f}x (pos only)"
        f"   target >= {TARGET_RATIO:g}x (pos+orient): {verdict(ratio >= TARGET_RATIO)}"
    )
    return lines


def _parser() -> argparse.ArgumentParser:
    parser = bench_parser(
        "rhycap-live bench",
        "Benchmark the motion engine and the batched IK (against ikpy).",
        "few frames and repeats (a smoke run, for tests)",
    )
    parser.add_argument(
        "what",
        nargs="?",
        choices=("all", "engine", "ik", "planner", "live", "render", "targets"),
        default="all",
        help="which benchmark to run (default: all = engine, ik, planner, render and the targets"
        " table; live needs a running JACK server or ALSA sequencer, so only `bench live` runs"
        " it; targets starts a JACK dummy server for its live rows when none runs)",
    )
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """``rhycap-live bench [all|engine|ik|planner|live|render|targets] [--quick] [--json
    FILE]``; prints the report. ``all`` is engine, ik, planner, render and the targets table
    (:mod:`rhycap_live.bench.targets`): ``live`` (MIDI through a virtual port,
    :mod:`rhycap_live.bench.live`) needs a MIDI server running, so it runs only when asked
    for (without one it prints how to start JACK and returns 0); the targets table starts a
    JACK dummy server for its live rows when none runs.

    ``argv`` is what follows ``bench`` on the command line (``sys.argv[1:]`` if None).
    Returns 0 when the benchmarks ran (whether or not they met their targets), 2 on bad
    arguments, 1 when the bundled plays cannot be found.
    """
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    out: dict[str, Any] = {"machine": machine(), "quick": args.quick}
    banner("benchmarks", args.quick, out["machine"])
    if args.what in ("all", "engine"):
        try:
            seconds = 0.5 if args.quick else script_seconds()
            rows = [bench_engine(lions, seconds) for lions in ENGINE_LIONS]
        except FileNotFoundError as exc:
            print(f"rhycap-live bench: {exc}", file=sys.stderr)
            return 1
        out["engine"] = rows
        target = next(r for r in rows if r["lions"] == TARGET_LIONS)
        out["engine_target"] = {
            "lions": TARGET_LIONS,
            "ms": TARGET_MS,
            "statistic": "median",
            "pass": target["ms_median"] < TARGET_MS,
        }
        print()
        print("\n".join(_engine_lines(rows)))
        from . import score as score_bench  # runs the plays and sessions: not at the top

        out["score"] = score_bench.bench_score(args.quick)
        print()
        print("\n".join(score_bench.report_lines(out["score"])))
        from . import smoothness as smooth_bench  # runs the plays: not at the top

        out["smoothness"] = smooth_bench.bench_smoothness(args.quick)
        print()
        print("\n".join(smooth_bench.report_lines(out["smoothness"])))
    if args.what in ("all", "ik"):
        res = bench_ik(repeats=10, peer_targets=3) if args.quick else bench_ik()
        out["ik"] = res
        ratio = res["ratio_pos_orient"]
        out["ik_target"] = {
            "ratio": TARGET_RATIO,
            "mode": "pos_orient",
            "pass": None if ratio is None else ratio >= TARGET_RATIO,
        }
        print()
        print("\n".join(_ik_lines(res)))
    if args.what in ("all", "planner"):
        from . import planner as planner_bench  # imports this module: not at the top

        try:
            planner_res = planner_bench.bench_planner(args.quick)
        except FileNotFoundError as exc:
            print(f"rhycap-live bench: {exc}", file=sys.stderr)
            return 1
        out["planner"] = planner_res
        print()
        print("\n".join(planner_bench.report_lines(planner_res)))
    if args.what == "live":  # not in "all": it needs a MIDI server
        from . import live as live_bench  # imports this module: not at the top

        live_res = live_bench.bench_live(args.quick)
        out["live"] = live_res
        print()
        print("\n".join(live_bench.report_lines(live_res)))
    if args.what in ("all", "render"):
        from . import render as render_bench  # pyglet: only when asked for

        print()
        try:
            render_res = render_bench.bench_render(args.quick)
        except render_bench.NoOpenGL as exc:
            print(f"render: skipped: {exc}")
        else:
            out["render"] = render_res
            print("\n".join(render_bench.report_lines(render_res)))
    if args.what in ("all", "targets"):
        from . import targets as targets_bench  # the live rows need rtmidi: not at the top

        try:
            target_rows, live_res = targets_bench.bench_targets(args.quick, out.get("engine"))
        except FileNotFoundError as exc:
            print(f"rhycap-live bench: {exc}", file=sys.stderr)
            return 1
        out["targets"] = [row.as_json() for row in target_rows]
        out["targets_live"] = live_res
        print()
        print("\n".join(targets_bench.table_lines(target_rows)))
    write_json(args.json, out)
    return 0


def main() -> None:
    """Entry point: ``python -m rhycap_live.bench.engine [args]``."""
    sys.exit(run())


if __name__ == "__main__":
    main()
