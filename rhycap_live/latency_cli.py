"""The command line of the latency offsets: the run options (``--av-offset``,
``--audio-offset``, ``--midi-offset``, ``--settings``) and ``rhycap-live calibrate``
(docs/calibrate.md). ``cli`` builds its parser with these.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .cli import _add_api_option, _number, _size
from .formats.errors import ArgumentError

if TYPE_CHECKING:
    from .core.calibration import Phase
    from .show.calibrate_view import CalibrateView


def _whole(name: str, low: int, high: int):  # type: ignore[no-untyped-def]
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a whole number, got {text!r}"
            ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{name} must be {low}-{high}, got {value}")
        return value

    return parse


def add_latency_options(p: argparse.ArgumentParser, midi: bool) -> None:
    """The latency offsets (docs/calibrate.md); ``midi``: the run reads MIDI."""
    from .formats.settings import AV_LIMIT_MS, MIDI_LIMIT_MS

    av = _number("--av-offset", -AV_LIMIT_MS, AV_LIMIT_MS)
    p.add_argument(
        "--av-offset",
        type=av,
        metavar="MS",
        help="the window shows (and sounds) each frame MS ms early, for the display's and "
        "sound's lag (negative: late; default: the settings file's, else 0)",
    )
    p.add_argument(
        "--audio-offset",
        type=_number("--audio-offset", -AV_LIMIT_MS, AV_LIMIT_MS),
        metavar="MS",
        help="the window's sound MS ms early on its own (default: as --av-offset)",
    )
    if midi:
        p.add_argument(
            "--midi-offset",
            type=_number("--midi-offset", 0, MIDI_LIMIT_MS),
            metavar="MS",
            help="every port's hits arrive MS ms late: they count that much earlier (a "
            "mapping's route may say its own; default: the settings file's, else 0)",
        )
    p.add_argument(
        "--settings",
        type=Path,
        metavar="FILE.toml",
        help="the settings file with the offsets (default: ~/.config/rhycap-live/"
        "settings.toml, read by live and window runs)",
    )


def add_calibrate_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from .formats.settings import MIDI_LIMIT_MS

    cal = sub.add_parser(
        "calibrate",
        help="measure how late the picture and the sound reach you: hit a pad with flashes, "
        "then clicks; the offsets go to the settings file (docs/calibrate.md)",
    )
    pad = cal.add_mutually_exclusive_group(required=True)
    pad.add_argument("--port", metavar="NAME", help="the pad's input port")
    pad.add_argument("--virtual", metavar="NAME", help="create a virtual input port NAME")
    _add_api_option(cal)
    cal.add_argument(
        "--tempo",
        type=_number("--tempo", 30, 240),
        default=100.0,
        metavar="BPM",
        help="the beat (default 100)",
    )
    cal.add_argument(
        "--beats",
        type=_whole("--beats", 4, 128),
        default=16,
        metavar="N",
        help="beats that count in each phase, 4-128 (default 16)",
    )
    cal.add_argument(
        "--count-in",
        type=_whole("--count-in", 0, 16),
        default=4,
        metavar="N",
        help="beats to lock in before each phase counts, 0-16 (default 4)",
    )
    cal.add_argument(
        "--only", choices=("flash", "click"), help="one phase only (default: flashes, then clicks)"
    )
    cal.add_argument(
        "--midi-offset",
        type=_number("--midi-offset", 0, MIDI_LIMIT_MS),
        metavar="MS",
        help="the kit's own latency if known: taken off the hits "
        "and written too (default: the settings file's, else 0)",
    )
    cal.add_argument(
        "--settings",
        type=Path,
        metavar="FILE.toml",
        help="the settings file to write (default: ~/.config/rhycap-live/settings.toml)",
    )
    cal.add_argument("--no-write", action="store_true", help="report only; write nothing")
    cal.add_argument(
        "--headless",
        action="store_true",
        help="no window: no flashes, no clicks (a test rig plays the pad against the schedule)",
    )
    cal.add_argument(
        "--click-wav",
        type=Path,
        metavar="FILE.wav",
        help="also write the clicks as a WAV (sample 0 at the clock's origin)",
    )
    cal.add_argument(
        "--size",
        type=_size,
        default=(960, 540),
        metavar="WxH",
        help="the window's size (default 960x540)",
    )
    cal.add_argument("--fullscreen", action="store_true", help="open the window full screen")


def cmd_calibrate(args: argparse.Namespace) -> int:
    """``rhycap-live calibrate`` (docs/calibrate.md): 0 when a phase had enough hits, 1
    when none had, 2 when the settings file could not be written."""
    import contextlib
    from dataclasses import replace

    from .core.calibration import PHASES, schedule
    from .formats.settings import default_path, load_settings
    from .live.calibrate import MIN_HITS, conclude, listen
    from .live.ports import PortInput, pick_api
    from .live.show import StopOnSignal
    from .run.clock import WallClock
    from .show.clicks import click_track, write_wav

    path = args.settings or default_path()
    old = load_settings(path, required=False)  # calibrate makes the file
    if args.midi_offset is not None:
        old = replace(old, midi_offset_ms=args.midi_offset)
    phases = schedule(args.tempo, args.beats, args.count_in, (args.only,) if args.only else PHASES)
    if args.click_wav is not None:
        write_wav(args.click_wav, click_track(phases))
    _, api = pick_api(args.midi_api)
    clock = WallClock()
    with contextlib.ExitStack() as stack:
        view = None
        if not args.headless:
            view = _calibrate_view(phases, args.size, args.fullscreen)
            stack.callback(view.close)
            if view.audio.sounds and not view.audio.enabled:
                print("note: no sound device here: the clicks are silent", flush=True)
        name = args.port or args.virtual
        port = PortInput(api, name, clock, virtual=args.virtual is not None)
        stack.callback(port.close)
        clock.start()
        if port.status.state == "waiting":
            print(f"note: no port matches {name} yet (see rhycap-live ports): it is opened "
                  "when it appears", flush=True)  # fmt: skip
        kinds = " then ".join(f"{p.kind}es" if p.kind == "flash" else f"{p.kind}s" for p in phases)
        print(f"calibrate: {kinds} at {args.tempo:g} BPM on port {port.status.name} "
              f"({port.status.state}): {args.count_in} beats to lock in, then {args.beats} "
              f"that count; the clock's origin is monotonic {clock.origin:.6f} s",
              flush=True)  # fmt: skip
        stop = stack.enter_context(StopOnSignal())
        hits = listen(
            port, clock, phases, view, (old.midi_offset_ms or 0.0) / 1000.0, stop.requested
        )
    outcome = conclude(phases, hits, old, None if args.no_write else path)
    print("\n".join(outcome.lines))
    if args.click_wav is not None:
        print(f"clicks: {args.click_wav}")
    if outcome.write_error is not None:
        return 2
    return 0 if any(r.count >= MIN_HITS for r in outcome.results) else 1


def _calibrate_view(
    phases: Sequence[Phase], size: tuple[int, int], fullscreen: bool
) -> CalibrateView:
    """The calibration's window (its GL opens here: after the arguments and the file)."""
    from .show.gl_setup import display_available, use_headless

    if not display_available():
        raise ArgumentError(
            "calibrate", "", "no display for the flashes (DISPLAY is not set): run it where "
            "the show's window will be, or --headless to test a rig"
        )  # fmt: skip
    use_headless(False)
    from .show.calibrate_view import CalibrateView

    return CalibrateView(phases, size, fullscreen)
