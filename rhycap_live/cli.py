"""The ``rhycap-live`` command line.

User errors (bad files, bad arguments) print one line ``rhycap-live: error: ...`` and exit
with status 2; they never show a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import importlib
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NoReturn

from . import __version__
from .core.commands import PlaySettings
from .formats.errors import ArgumentError, UserInputError

PROG = "rhycap-live"
DEMO_SESSION, DEMO_STAGE = "courtyard_jam", "courtyard"  # bundled names
#: The demo's video where there is no display: this much of the session, at this rate.
DEMO_SECONDS, DEMO_FPS = 16.0, 30.0


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{PROG}: error: {message} (see {self.prog} --help)\n")


def _osc_target(text: str):  # type: ignore[no-untyped-def]
    """``--osc-out HOST:PORT`` (argparse's error names it on bad text, exit 2)."""
    from .formats.errors import UserInputError
    from .osc.out import parse_target

    try:
        return parse_target(text)
    except UserInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _osc_listen(text: str):  # type: ignore[no-untyped-def]
    """``--osc-in [HOST:]PORT`` (argparse's error names it on bad text, exit 2)."""
    from .formats.errors import UserInputError
    from .osc.endpoint import LISTEN_HOST, parse_target

    try:
        return parse_target(text, "--osc-in", default_host=LISTEN_HOST)
    except UserInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _number(name: str, low: float, high: float, low_open: bool = False):  # type: ignore[no-untyped-def]
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        too_low = value <= low if low_open else value < low
        if too_low or value > high or value != value:
            bound = f"({low}, {high}]" if low_open else f"[{low}, {high}]"
            raise argparse.ArgumentTypeError(f"{name} must be in {bound}, got {text}")
        return value

    return parse


def _point(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, z = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--goal must be X,Z in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(z)):
        raise argparse.ArgumentTypeError(f"--goal must be finite, got {text!r}")
    return (x, z)


def _size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    try:
        if len(parts) != 2:
            raise ValueError
        w, h = (int(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must be WxH in pixels, got {text!r}") from None
    if not (16 <= w <= 7680 and 16 <= h <= 4320):
        raise argparse.ArgumentTypeError(f"--size must be from 16x16 to 7680x4320, got {text}")
    return (w, h)


def _add_api_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--midi-api",
        choices=("alsa", "jack", "coremidi", "winmm"),
        help="the MIDI system (default: the first that works here)",
    )


def _add_run_options(p: argparse.ArgumentParser, midi: bool = True) -> None:
    """The options of a run; ``midi``: it reads MIDI (replay, live), so it may offset it."""
    from .latency_cli import add_latency_options

    p.add_argument(
        "--tempo",
        type=_number("--tempo", 0, 400, True),
        metavar="BPM",
        help="override every play's tempo (quarter notes per minute)",
    )
    p.add_argument(
        "--ex",
        type=_number("--ex", 0, 1),
        metavar="R",
        help="run-time exaggeration 0..1 (0.5 plays the script as written)",
    )
    p.add_argument(
        "--timing",
        type=_number("--timing", 0, 1),
        metavar="R",
        help="run-time timing 0..1 (0 fluent, 1 fully anticipated)",
    )
    p.add_argument(
        "--accent",
        type=_number("--accent", 0, 1),
        metavar="R",
        help="how big a drum hit's instant accent is, 0 (off) .. 1 (default 0.6)",
    )
    p.add_argument(
        "--fps",
        type=_number("--fps", 0, 1000, True),
        default=60.0,
        help="frames per second of the simulation and the trace (default 60)",
    )
    p.add_argument("--headless", action="store_true", help="run without a window")
    p.add_argument(
        "--frames", type=Path, metavar="DIR", help="render every frame offline to DIR/*.png"
    )
    p.add_argument(
        "--video",
        type=Path,
        metavar="FILE.mp4",
        help="render offline to an H.264 video with the drum sound",
    )
    p.add_argument(
        "--size",
        type=_size,
        default=(1280, 720),
        metavar="WxH",
        help="window or render size in pixels (default 1280x720)",
    )
    p.add_argument(
        "--camera",
        choices=("orbit", "follow", "top"),
        help="the first camera view (default: orbit in the window, follow in renders)",
    )
    p.add_argument("--no-hud", action="store_true", help="renders: leave the HUD out")
    p.add_argument("--fullscreen", action="store_true", help="open the window full screen")
    p.add_argument(
        "--seconds",
        type=_number("--seconds", 0, 86400, True),
        metavar="S",
        help="stop after S seconds (default: the end of the last play)",
    )
    p.add_argument("--trace", type=Path, metavar="FILE.jsonl", help="write the motion trace")
    p.add_argument(
        "--osc-out",
        type=_osc_target,
        action="append",
        default=[],
        metavar="HOST:PORT",
        help="send hits, actions, beats, bars, tempo and the lions' places as OSC over UDP "
        "(docs/osc.md); repeatable",
    )
    p.add_argument(
        "--osc-rate",
        type=_number("--osc-rate", 0, 1000, True),
        default=30.0,
        metavar="HZ",
        help="the lions' places sent this many times a second (default 30)",
    )
    add_latency_options(p, midi)
    p.add_argument(
        "--profile",
        action="store_true",
        help="at the end, print where a frame's time went: each stage of the frame loop "
        "(prepare, poll/feed, schedule, advance, each output, work ahead, accents ahead, "
        "draw), p50/p99/max in ms",
    )
    p.add_argument(
        "--export",
        type=Path,
        action="append",
        default=[],
        metavar="STEM.bvh|FILE.glb",
        help="write one BVH per dancer (STEM-<lion>-<role>.bvh), or with .glb the whole "
        "troupe as glTF 2.0; repeatable (one run writes every export)",
    )
    p.add_argument(
        "--stage",
        type=Path,
        metavar="STAGE.toml",
        help="the stage: bounds, obstacles, lions and their goals (a file or a bundled "
        "name such as courtyard)",
    )
    p.add_argument(
        "--goal",
        type=_point,
        metavar="X,Z",
        help="send the (first) lion to X,Z metres (an open 12 m stage if no --stage)",
    )


def build_parser() -> argparse.ArgumentParser:
    from .latency_cli import add_calibrate_parser

    parser = _Parser(prog=PROG, description="A drum kit leads a Chinese lion dance (RhyCAP).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    play = sub.add_parser("play", help="play one or more play scripts (plays/*.toml)")
    play.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="FILE",
        help="play scripts, in order: files or bundled names (sneaking_lion)",
    )
    _add_run_options(play, midi=False)

    replay = sub.add_parser("replay", help="replay a recorded MIDI session (.mid)")
    replay.add_argument(
        "file",
        type=Path,
        metavar="FILE.mid",
        help="a Standard MIDI File, or a bundled session's name (courtyard_jam)",
    )
    replay.add_argument(
        "--mapping",
        type=Path,
        metavar="FILE.toml",
        help="notes and CCs -> commands: a file or a bundled name such as roland_td17 "
        "(default: general_midi)",
    )
    replay.add_argument(
        "--clock-out",
        metavar="PORT",
        help="in the window: send MIDI clock from the recording's tempo to this output "
        "port (created if absent; docs/clock-out.md)",
    )
    _add_run_options(replay)

    ports = sub.add_parser("ports", help="list MIDI inputs and outputs")
    _add_api_option(ports)

    live = sub.add_parser("live", help="the live show: a drum kit drives the lion")
    live.add_argument(
        "--port",
        action="append",
        default=[],
        metavar="NAME",
        help="an input port to listen to (its name or a part of it); repeatable",
    )
    live.add_argument(
        "--virtual",
        action="append",
        default=[],
        metavar="NAME",
        help="create a virtual input port NAME (test rigs, DAWs); repeatable",
    )
    live.add_argument(
        "--mapping",
        type=Path,
        metavar="FILE.toml",
        help="notes and CCs -> commands: a file or a bundled name such as roland_td17 "
        "(default: general_midi)",
    )
    live.add_argument(
        "--play",
        type=Path,
        metavar="FILE",
        help="a play to run under the pads (a file or a bundled name)",
    )
    live.add_argument(
        "--drums-out",
        metavar="PORT",
        help="send the play's beat tracks to this output port (created if absent)",
    )
    live.add_argument(
        "--clock-out",
        metavar="PORT",
        help="send MIDI clock, Start/Stop and Song Position from the grid (the tempo, "
        "taps, a clock in) to this output port (created if absent; docs/clock-out.md)",
    )
    live.add_argument(
        "--record",
        type=Path,
        metavar="FILE.mid",
        help="record every received message (crash-safe, with a journal)",
    )
    live.add_argument(
        "--osc-in",
        type=_osc_listen,
        metavar="[HOST:]PORT",
        help="take commands as OSC over UDP (docs/osc.md) on PORT of 127.0.0.1, or of HOST",
    )
    live.add_argument(
        "--link",
        action="store_true",
        help="join the Ableton Link session on this network: its tempo and beat are the grid "
        "(docs/link.md; needs the extra rhycap_live[link])",
    )
    live.add_argument(
        "--link-quantum",
        type=_number("--link-quantum", 0, 64, True),
        default=4.0,
        metavar="BEATS",
        help="beats in a Link bar, the phase shared with the session (default 4)",
    )
    live.add_argument(
        "--link-start-stop",
        action="store_true",
        help="with --link: follow the session's start/stop (a --play starts on the bar the "
        "session starts on, and waits while it is stopped)",
    )
    _add_api_option(live)
    _add_run_options(live)

    learn = sub.add_parser("learn", help="MIDI learn: hit each pad when asked, get a mapping")
    learn_from = learn.add_mutually_exclusive_group(required=True)
    learn_from.add_argument("--port", metavar="NAME", help="the kit's input port")
    learn_from.add_argument("--virtual", metavar="NAME", help="create a virtual input port")
    learn.add_argument(
        "--out", type=Path, required=True, metavar="FILE.toml", help="the mapping to write"
    )
    learn.add_argument(
        "--timeout",
        type=_number("--timeout", 0, 600, True),
        default=10.0,
        metavar="S",
        help="seconds to wait for each pad before skipping it",
    )
    _add_api_option(learn)

    add_calibrate_parser(sub)

    recover = sub.add_parser("recover", help="rebuild a recording from its journal after a crash")
    recover.add_argument("file", type=Path, metavar="FILE.mid", help="the recording (.mid)")

    plot = sub.add_parser("plot", help="the paper's Figures 11 and 12 from a trace")
    plot.add_argument("trace", type=Path, metavar="TRACE.jsonl", help="a trace (--trace)")
    plot.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="the image")
    plot.add_argument("--lion", type=int, default=0, help="which lion (default 0)")

    score = sub.add_parser("score", help="how musical a run's dance is, from its trace")
    score.add_argument(
        "traces", nargs="+", type=Path, metavar="TRACE.jsonl", help="traces (--trace)"
    )
    score.add_argument(
        "--music",
        choices=("auto", "plays", "hits"),
        default="auto",
        help="the music beats: the plays' beat tracks or the mapped hits (default auto: "
        "the plays when the trace names any, else the hits)",
    )
    score.add_argument("--json", type=Path, metavar="FILE", help="also write the numbers as JSON")

    demo = sub.add_parser(
        "demo",
        help="replay the bundled drum session on the bundled stage (a window, or a video "
        "where there is no display)",
    )
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    demo.add_argument(
        "--video-only", action="store_true", help="render the video even where a display is"
    )
    demo.add_argument(
        "--seconds",
        type=_number("--seconds", 0, 3600, True),
        default=DEMO_SECONDS,
        metavar="S",
        help=f"how much of the session the video shows (default {DEMO_SECONDS:g})",
    )
    demo.add_argument(
        "--size", type=_size, default=(960, 540), metavar="WxH",
        help="the video's size (default 960x540)",
    )  # fmt: skip

    doctor = sub.add_parser("doctor", help="what works here: MIDI, JACK, OpenGL, sound, ffmpeg")
    _add_api_option(doctor)
    doctor.add_argument(
        "--timeout", type=_number("--timeout", 0, 600, True), default=20.0, metavar="SECONDS",
        help="how long a probe may take before it counts as hung (default 20)",
    )  # fmt: skip

    bench = sub.add_parser("bench", help="benchmarks: engine throughput, IK beside ikpy")
    bench.add_argument(
        "rest",
        nargs=argparse.REMAINDER,
        help="[engine|ik|planner|live|render|targets|clock] [--quick] [--json FILE]",
    )
    return parser


@dataclass(frozen=True)
class ViewRequest:
    """How a run asked to be seen: headless, in the window, or rendered offline."""

    command: str
    headless: bool = False
    frames: Path | None = None
    video: Path | None = None
    size: tuple[int, int] = (1280, 720)
    camera: str | None = None
    hud: bool = True
    fullscreen: bool = False

    @classmethod
    def of(cls, args: argparse.Namespace) -> ViewRequest:
        return cls(args.command, args.headless, args.frames, args.video, args.size,
                   args.camera, not args.no_hud, args.fullscreen)  # fmt: skip

    @property
    def offline(self) -> bool:
        return self.frames is not None or self.video is not None

    @property
    def window(self) -> bool:
        return not self.headless and not self.offline


def _options(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    """The run's options; in the window without ``--seconds`` a run goes on until the
    window is closed."""
    from .app import RunOptions
    from .formats.bundled import STAGE, resolve
    from .formats.settings import offsets_of
    from .formats.stage import load_stage

    offsets = offsets_of(
        args.settings,
        ViewRequest.of(args).window or args.command == "live",
        args.command == "live",
        args.av_offset,
        args.audio_offset,
        getattr(args, "midi_offset", None),
    )
    return RunOptions(
        settings=PlaySettings(
            tempo_bpm=args.tempo, ex=args.ex, timing=args.timing, accent=args.accent
        ),
        fps=args.fps,
        seconds=args.seconds,
        trace=args.trace,
        exports=tuple(args.export),
        stage=None if args.stage is None else load_stage(resolve(STAGE, args.stage)),
        goal=args.goal,
        until_closed=ViewRequest.of(args).window,
        profile=args.profile,
        osc_out=tuple(args.osc_out),
        osc_rate=args.osc_rate,
        midi_offset_s=offsets.midi_s,
        av_offset_s=offsets.av_s,
        audio_offset_s=offsets.audio_s,
    )


def _check_outputs(args: argparse.Namespace) -> None:
    for flag, path in (
        ("--trace", args.trace),
        *(("--export", p) for p in args.export),
        ("--video", getattr(args, "video", None)),
    ):
        if path is not None and path.exists() and path.is_dir():
            raise ArgumentError(flag, "", f"{path} is a folder, expected a file name")
    # a BVH stem names the same files with or without its .bvh
    stems = [p.with_suffix("") if p.suffix.lower() == ".bvh" else p for p in args.export]
    twice = next((p for k, p in enumerate(args.export) if stems[k] in stems[:k]), None)
    if twice is not None:
        raise ArgumentError("--export", "", f"{twice} is exported twice")
    frames = getattr(args, "frames", None)
    if frames is not None and frames.exists() and not frames.is_dir():
        raise ArgumentError("--frames", "", f"{frames} is a file, expected a folder")
    video = getattr(args, "video", None)
    if video is not None and video.suffix.lower() not in (".mp4", ".m4v", ".mov"):
        raise ArgumentError("--video", "", f"{video}: give an .mp4 file name")


def _view(request: ViewRequest, live: bool = False):  # type: ignore[no-untyped-def]
    """The view a run asked for: an offline render, a window, or None (headless)."""
    from .show.gl_setup import display_available, use_headless

    args = request
    if args.offline and live:
        raise ArgumentError(
            "--video",
            "",
            "live shows are not rendered offline: --record "
            "the session, then replay it with --video",
        )
    if args.offline:
        use_headless(True)
        _check_gl("--video" if args.video is not None else "--frames")
        from .show.offline import OfflineView

        def offline_view(show):  # type: ignore[no-untyped-def]
            return OfflineView(
                show,
                args.size,
                args.frames,
                args.video,
                hud=args.hud,
                camera=args.camera or "follow",
            )

        return offline_view
    if args.headless:
        return None
    if not display_available():
        raise ArgumentError(
            args.command,
            "",
            "no display to open the window on (DISPLAY is not set): run "
            "with --headless, or render offline with --video FILE.mp4 or --frames DIR",
        )
    use_headless(False)
    from .show.window import ShowWindow

    def window_view(show):  # type: ignore[no-untyped-def]
        window = ShowWindow(show, args.size, fullscreen=args.fullscreen)
        if args.camera:
            window.view.camera.mode = args.camera
        return window

    return window_view


def _check_gl(flag: str) -> None:
    """Fail with one line when headless OpenGL cannot start (no EGL, no Mesa)."""
    from .show.gl_setup import INSTALL_HINT, headless_gl_problem

    problem = headless_gl_problem()
    if problem is not None:
        raise ArgumentError(
            flag, "", f"headless OpenGL (EGL) does not start here: {problem}; {INSTALL_HINT}"
        )


def _report(summary, view: ViewRequest | None = None) -> None:  # type: ignore[no-untyped-def]
    print(f"played {summary.seconds:.2f} s: {summary.frames} frames, {summary.actions} actions")
    if summary.clamped_frames:
        print(f"note: {summary.clamped_frames} frames had a limb target out of reach (clamped)")
    if summary.trace is not None:
        print(f"trace: {summary.trace}")
    for path in summary.bvh:
        print(f"bvh: {path}")
    for path in summary.glb:
        print(f"glb: {path}")
    for refusal in summary.refusals:
        print(f"planner: {refusal}")
    if summary.refused > len(summary.refusals):
        print(f"planner: ... {summary.refused - len(summary.refusals)} more refusals")
    for message in summary.messages:
        print(f"note: {message}")
    if view is not None and view.frames is not None:
        print(f"frames: {view.frames}/frame_*.png")
    if view is not None and view.video is not None:
        print(f"video: {view.video}")
    if summary.draws:
        rate = summary.draws / max(summary.wall_seconds or 0.0, 1e-9)
        print(f"window: {summary.draws} draws in {summary.wall_seconds:.2f} s of wall time "
              f"({rate:.0f} a second; frames are never dropped, draws are)")  # fmt: skip
    if summary.profile is not None:
        print("\n".join(summary.profile.lines()))


def cmd_play(args: argparse.Namespace) -> int:
    from .app import load_plays, run_plays
    from .formats.bundled import PLAY, resolve

    _check_outputs(args)
    plays = load_plays([resolve(PLAY, f) for f in args.files])
    request = ViewRequest.of(args)
    _report(run_plays(plays, _options(args), _view(request)), request)
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from .app import replay
    from .formats.bundled import SESSION, resolve
    from .formats.smf import load_midi

    _check_outputs(args)
    request = ViewRequest.of(args)
    if args.clock_out is not None and (not request.window or not args.clock_out.strip()):
        raise ArgumentError(
            "--clock-out", "", "a clock needs the wall clock: replay in the window (not "
            "--headless, --video or --frames), with the output port's name",
        )  # fmt: skip
    recording = load_midi(resolve(SESSION, args.file))
    mapping = _mapping(args.mapping)
    options = replace(_options(args), clock_out=args.clock_out)
    summary = replay(recording, mapping, options, _view(request))
    print(f"replayed {args.file}: {summary.hits} hits")
    _report(summary, request)
    return 0


def _mapping(given: Path | None):  # type: ignore[no-untyped-def]
    """The ``--mapping`` asked for (a file or a bundled name), else the default one."""
    from .formats.bundled import MAPPING, resolve
    from .formats.mapping import default_mapping, load_mapping

    return default_mapping() if given is None else load_mapping(resolve(MAPPING, given))


def cmd_ports(args: argparse.Namespace) -> int:
    from .live.ports import pick_api, port_names

    name, api = pick_api(args.midi_api)
    inputs, outputs = port_names(api)
    print(f"MIDI system: {name}")
    print("inputs:" + ("".join(f"\n  {p}" for p in inputs) or " none"))
    print("outputs:" + ("".join(f"\n  {p}" for p in outputs) or " none"))
    return 0


def cmd_live(args: argparse.Namespace) -> int:
    from .app import load_plays
    from .formats.bundled import PLAY, resolve
    from .live.link_session import LinkOptions, load_link
    from .live.show import LiveOptions, run_live

    _check_outputs(args)
    link = None
    if args.link:
        load_link()  # one line and exit 2 when the optional binding is missing
        link = LinkOptions(args.link_quantum, args.link_start_stop)
    elif args.link_start_stop:
        raise ArgumentError("--link-start-stop", "", "needs --link")
    mapping = _mapping(args.mapping)
    play = load_plays([resolve(PLAY, args.play)])[0] if args.play is not None else None
    if not args.port and not args.virtual and args.osc_in is None:
        raise ArgumentError(
            "live",
            "",
            "give --port NAME, --virtual NAME (see rhycap-live ports) or --osc-in PORT",
        )
    if args.clock_out is not None and not args.clock_out.strip():
        raise ArgumentError("--clock-out", "", "give the output port's name (or a part of it)")
    request = ViewRequest.of(args)
    view = _view(request, live=True)
    live = LiveOptions(
        tuple(args.port),
        tuple(args.virtual),
        args.midi_api,
        args.record,
        args.drums_out,
        args.osc_in,
        clock_out=args.clock_out,
        link=link,
    )
    summary = run_live(mapping, play, _options(args), live, view)
    print(f"live: {summary.hits} hits, {summary.actions} actions in {summary.seconds:.1f} s")
    _report(summary, request)
    return 0


def cmd_learn(args: argparse.Namespace) -> int:
    import time

    from .live.learn import learn
    from .live.ports import PortInput, pick_api

    if args.out.exists() and args.out.is_dir():
        raise ArgumentError("--out", "", f"{args.out} is a folder, expected a file name")
    _, api = pick_api(args.midi_api)
    start = time.monotonic()
    port = PortInput(
        api,
        args.port or args.virtual,
        lambda: time.monotonic() - start,
        virtual=args.virtual is not None,
    )
    try:
        learn(port, args.out, args.timeout, lambda text: print(text, flush=True))
    finally:
        port.close()
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    import json

    from .show.plot import plot_trace

    try:
        out = plot_trace(args.trace, args.out, args.lion)
    except FileNotFoundError:
        raise ArgumentError(str(args.trace), "", "no such file") from None
    except (json.JSONDecodeError, KeyError, IndexError, ValueError) as err:
        raise ArgumentError(str(args.trace), "", f"not a rhycap trace ({err})") from None
    print(f"plot: {out}")
    return 0


def cmd_score(args: argparse.Namespace) -> int:
    from .scoring import score_trace, write_json

    scores = [score_trace(path, args.music) for path in args.traces]
    for k, result in enumerate(scores):
        print("\n".join(([""] if k else []) + result.lines()))
    if args.json is not None:
        write_json(args.json, scores)
        print(f"json: {args.json}")
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    from .live.recorder import describe_lines, journal_path, recover

    done = recover(args.file)
    print(f"recovered {done.messages} messages from {journal_path(args.file)} into {args.file}")
    if done.damaged:
        print(f"skipped {describe_lines(list(done.damaged))} damaged")
    if done.cut:
        print("dropped the last line, cut off by the crash")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Replay the bundled drum session on the bundled stage: in the window where there is a
    display, else rendered to a short video (with its drum sound) whose path is printed."""
    from .app import RunOptions, replay
    from .formats.bundled import SESSION, STAGE, bundled_file
    from .formats.mapping import default_mapping
    from .formats.smf import load_midi
    from .formats.stage import load_stage
    from .show.gl_setup import display_available

    session = bundled_file(SESSION, DEMO_SESSION)
    stage_path = bundled_file(STAGE, DEMO_STAGE)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    windowed = not args.video_only and display_available()
    seconds = None if windowed else args.seconds
    options = RunOptions(
        fps=60.0 if windowed else DEMO_FPS,
        seconds=seconds,
        trace=out / "demo.jsonl",
        exports=(out / "demo.glb",),
        stage=load_stage(stage_path),
        until_closed=windowed,
    )
    request = ViewRequest("demo", video=None if windowed else out / "demo.mp4", size=args.size)
    where = "in the window" if windowed else f"to {request.video} (no display here)"
    print(f"demo: replaying {session.name} on the stage {stage_path.name} {where}")
    summary = replay(load_midi(session), default_mapping(), options, _view(request))
    print(f"replayed {summary.hits} hits")
    _report(summary, request)
    return 0


def cmd_doctor(args: argparse.Namespace) -> int:
    from .doctor import exit_status, report, run_checks

    checks = run_checks(args.midi_api, args.timeout)
    print("\n".join(report(checks)))
    return exit_status(checks)


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import engine

    # benchmarks with options of their own: the accent's marks, memory over a three-hour
    # replay, --record's cost a frame late in a long show, --clock-out's jitter
    if args.rest[:1] in (["accent"], ["soak"], ["record"], ["clock"]):
        bench = importlib.import_module(f".bench.{args.rest[0]}", __package__)
        return int(bench.run(list(args.rest[1:])))
    return int(engine.run(list(args.rest)))


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .latency_cli import cmd_calibrate as calibrate

    return calibrate(args)


def main(argv: Sequence[str] | None = None) -> int:
    # a crash inside a C library (RtMidi, JACK, OpenGL) says where it was, on stderr (when
    # stderr is a file: not under a test's captured stream)
    with contextlib.suppress(OSError, ValueError, AttributeError):
        faulthandler.enable()
    parser = build_parser()
    words = list(sys.argv[1:] if argv is None else argv)
    if words[:1] == ["bench"] and not {"-h", "--help"} & set(words[1:2]):
        # the benchmark parses its own words, in their order (an option's value never
        # lands where a benchmark's name goes)
        args = parser.parse_args(["bench"])
        args.rest = words[1:]
    else:
        args = parser.parse_args(words)
    commands = {
        "play": cmd_play,
        "replay": cmd_replay,
        "ports": cmd_ports,
        "live": cmd_live,
        "recover": cmd_recover,
        "learn": cmd_learn,
        "calibrate": cmd_calibrate,
        "plot": cmd_plot,
        "score": cmd_score,
        "demo": cmd_demo,
        "bench": cmd_bench,
        "doctor": cmd_doctor,
    }
    try:
        return commands[args.command](args)
    except UserInputError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except OSError as err:
        print(f"{PROG}: error: {err.filename or ''}: {err.strerror or err}", file=sys.stderr)
        return 2
