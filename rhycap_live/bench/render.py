"""Benchmark of offline rendering (``rhycap-live bench render``): frames per second at
1280x720 on this machine's OpenGL (llvmpipe here: Mesa's CPU rasteriser), for 1 and 8 lions,
and the CPU milliseconds a frame spends outside OpenGL.

The troupe walks ``plays/procession.toml`` on the planner bench's troupe stage
(:func:`rhycap_live.bench.planner.troupe_stage`); its frames are simulated first (not timed
here: that is ``bench engine``), then drawn one by one into an offscreen target, HUD
included, and read back, as ``--video`` does. Per frame:

- **cpu outside GL**: the scene's numpy work (bone matrices, decals), the follow camera and
  the HUD's text and lane (``StageView.timing["cpu_ms"]``). On a real GPU this is what the
  window pays on the CPU per drawn frame beside the driver's submission;
- **gl**: the GL calls (on llvmpipe they include the rasterising), and **read** the
  resolve and ``glReadPixels``;
- **offline** the whole frame as ``--video`` pays it (watch, draw, read back), and
  **window** what a draw of the show's window takes (a hidden ``ShowWindow`` at the same
  size: draw into its target, blit, flip), each p50 / p99 / max. A window whose draw takes
  longer than a display period draws less often (the show keeps time: see ``run.loop``).

Target: the window holds 60 fps with 8 lions on a real GPU, which here means CPU time outside
GL under 4 ms a frame (median). Missing it is reported, not an error.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..app import Show, build_director
from ..core.commands import PlaySettings, script_commands
from ..core.conductor import Conductor
from ..core.director import Frame
from ..core.mapping import Mapping
from ..formats.play import load_play
from .cloth import bench_cloth
from .cloth import report_lines as cloth_lines
from .engine import plays_dir
from .planner import PROCESSION, troupe_stage
from .report import spread_ms, verdict

LIONS = (1, 8)
SIZE = (1280, 720)
FRAMES, QUICK_FRAMES = 240, 12
FPS = 60.0
TARGET_CPU_MS = 4.0
#: Frames drawn before timing (shader compilation, first uploads).
WARMUP = 3


def bench_render_case(lions: int, frames: int, size: tuple[int, int] = SIZE) -> dict[str, Any]:
    """Render ``frames`` frames of ``lions`` lions at ``size``; times per frame in ms."""
    import pyglet.window
    from pyglet.gl import gl_info

    from ..show.gl_objects import OffscreenTarget
    from ..show.stage_view import StageView
    from ..show.watch import Watch

    stage = troupe_stage(lions)
    play = load_play(plays_dir() / PROCESSION)
    one = script_commands([play], [0], PlaySettings())[1]
    seconds = (frames + WARMUP) / FPS
    plays = [play] * max(1, math.ceil(seconds / one))
    director = build_director(stage)
    director.schedule(script_commands(plays, range(lions), PlaySettings())[0])
    sim = [director.advance(k / FPS) for k in range(frames + WARMUP)]

    window = pyglet.window.Window(16, 16, visible=False)
    conductor = Conductor(Mapping("bench"), lions, play.tempo_bpm, "play")
    show = Show(director, stage, conductor, [play], None, seconds, FPS)
    watch = Watch(director, conductor)
    view = StageView(show, watch, window, size)
    view.camera.frame_stage(stage.bounds)
    target = OffscreenTarget(*size)
    cpu, gl, read, total = [], [], [], []
    try:
        for k, frame in enumerate(sim):
            t0 = time.perf_counter()
            watch.observe(frame, ())
            target.bind()
            view.draw()
            t1 = time.perf_counter()
            image = target.read()
            t2 = time.perf_counter()
            if k >= WARMUP:
                cpu.append(view.timing["cpu_ms"])
                gl.append(view.timing["gl_ms"])
                read.append(1e3 * (t2 - t1))
                total.append(1e3 * (t2 - t0))
        blank = float(image.std()) < 1.0
        renderer = str(gl_info.get_renderer())
    finally:
        view.delete()
        target.delete()
        window.close()
    drawn = window_draw_ms(show, sim, size)
    return {
        "lions": lions,
        "size": list(size),
        "frames": len(total),
        "fps": 1e3 / float(np.mean(total)),
        "cpu_outside_gl_ms_median": float(np.median(cpu)),
        "cpu_outside_gl_ms_p95": float(np.percentile(cpu, 95)),
        "gl_ms_median": float(np.median(gl)),
        "read_ms_median": float(np.median(read)),
        "offline_ms": spread_ms(total),
        "window_ms": spread_ms(drawn),
        "blank": blank,
        "renderer": renderer,
    }


def window_draw_ms(show: Show, sim: list[Frame], size: tuple[int, int]) -> list[float]:
    """What each draw of the show's window takes, ms, over the frames ``sim`` (a hidden
    window of ``size``; the first ``WARMUP`` draws are not counted)."""
    from ..show.window import ShowWindow

    window = ShowWindow(show, size, visible=False)
    out = []
    try:
        for k, frame in enumerate(sim):
            window.observe(frame, ())
            t0 = time.perf_counter()
            window.draw()
            if k >= WARMUP:
                out.append(1e3 * (time.perf_counter() - t0))
    finally:
        window.close()
    return out


class NoOpenGL(RuntimeError):
    """Headless OpenGL does not start on this machine."""


def bench_render(quick: bool = False) -> dict[str, Any]:
    """Both troupe sizes, and the target's verdict; ``NoOpenGL`` where EGL is missing."""
    from ..show.gl_setup import INSTALL_HINT, headless_gl_problem, use_headless

    use_headless(True)
    problem = headless_gl_problem()
    if problem is not None:
        raise NoOpenGL(f"headless OpenGL (EGL) does not start here ({problem}): {INSTALL_HINT}")
    frames = QUICK_FRAMES if quick else FRAMES
    rows = [bench_render_case(lions, frames) for lions in LIONS]
    eight = next(r for r in rows if r["lions"] == max(LIONS))
    return {
        "cloth": bench_cloth(quick),
        "renderer": rows[0]["renderer"],
        "rows": rows,
        "target": {
            "lions": max(LIONS),
            "cpu_ms": TARGET_CPU_MS,
            "statistic": "median",
            "pass": eight["cpu_outside_gl_ms_median"] < TARGET_CPU_MS,
        },
    }


def report_lines(res: dict[str, Any]) -> list[str]:
    """The human-readable report."""
    w, h = res["rows"][0]["size"]
    lines = [f"render: offline {w}x{h} with the HUD, read back each frame ({res['renderer']})"]
    lines.append("  lions   frames/s   cpu outside GL ms (median / p95)   gl ms   read ms")
    for r in res["rows"]:
        lines.append(
            f"  {r['lions']:5d}   {r['fps']:8.1f}   {r['cpu_outside_gl_ms_median']:12.2f} / "
            f"{r['cpu_outside_gl_ms_p95']:5.2f}              {r['gl_ms_median']:6.1f}"
            f"  {r['read_ms_median']:6.1f}" + ("   BLANK FRAMES" if r["blank"] else "")
        )
    lines.append("  lions   frame ms (p50 / p99 / max): offline (draw + read back)   window draw")
    for r in res["rows"]:
        o, w_ = r["offline_ms"], r["window_ms"]
        lines.append(
            f"  {r['lions']:5d}   {o['p50']:6.1f} / {o['p99']:6.1f} / {o['max']:6.1f}"
            f"                  {w_['p50']:6.1f} / {w_['p99']:6.1f} / {w_['max']:6.1f}"
        )
    t = res["target"]
    verdict_text = verdict(t["pass"])
    lines.append(
        f"  target: {t['lions']} lions under {t['cpu_ms']:.0f} ms CPU outside GL a frame "
        f"({t['statistic']}): {verdict_text}"
    )
    return lines + cloth_lines(res["cloth"])
