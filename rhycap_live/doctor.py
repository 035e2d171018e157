"""``rhycap-live doctor``: what of the show works on this machine, one line a part, each with
``ok``, ``warn`` or ``missing``, what was found and the command that fixes it.

**The live show can run** (exit 0) when a MIDI system opens a client here (the one
``--midi-api`` names, else the first that opens, as ``rhycap-live live`` picks it) and the
shipped mappings load: then ``rhycap-live live --headless`` (a kit's port or ``--virtual``)
works. Everything else is a warning that names what it disables: no MIDI input yet (a kit not
plugged in; ``--virtual`` still works), another MIDI system, OpenGL in a window (the window),
headless OpenGL (``--video``, ``--frames``, the demo without a display), a sound device (the
window's drum sound), ffmpeg (``--video``). A missing part that the live show needs is
``missing`` and the exit status is 1.

Each system probe runs in a child process (``python -m rhycap_live.doctor PROBE``, printing
one JSON line) with a timeout: a hung JACK server, a broken GL driver or a crash in a C
library becomes a line, never a hang or a traceback, and C libraries' complaints stay off the
terminal. JACK is probed with ``JACK_NO_START_SERVER=1``, so probing never starts a server.
The checks turn the probes' answers into lines; they are plain functions of those answers.
"""

from __future__ import annotations

import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .live.jack_server import DUMMY_DRIVER, SERVER_OPTIONS

OK, WARN, MISSING = "ok", "warn", "missing"
#: Seconds a probe may take before it counts as hung.
TIMEOUT = 20.0
#: Seconds a probe still gets when its time ran out while another was awaited.
GRACE = 0.5
#: The start of the line a probe child prints its answer on.
MARK = "rhycap-doctor-probe "
#: What the show's shaders need (``#version 330 core``).
GL_NEEDED = (3, 3)
JACK_START = " ".join(("jackd", *SERVER_OPTIONS, "-n {name}", *DUMMY_DRIVER)) + " &"

Answer = dict[str, Any]


@dataclass(frozen=True)
class Check:
    """One line: a part, ``ok`` / ``warn`` / ``missing``, what was found, the fix command."""

    name: str
    status: str
    detail: str
    fix: str = ""


@dataclass(frozen=True)
class Machine:
    """What the checks read about the machine besides the probes' answers."""

    platform: str = sys.platform
    env: Mapping[str, str] = field(default_factory=lambda: dict(os.environ))
    jackd: str | None = None
    jack_servers: tuple[str, ...] = ()

    @property
    def linux(self) -> bool:
        return self.platform.startswith("linux")

    @property
    def macos(self) -> bool:
        return self.platform == "darwin"

    @property
    def jack_server(self) -> str:
        """The server JACK clients connect to here."""
        return self.env.get("JACK_DEFAULT_SERVER") or "default"

    @property
    def other_jack_servers(self) -> list[str]:
        """JACK servers running here that are not the one clients connect to."""
        return [s for s in self.jack_servers if s != self.jack_server]


# ---------------------------------------------------------------- the checks


def _jack_fix(machine: Machine) -> str:
    name = machine.env.get("JACK_DEFAULT_SERVER")
    start = JACK_START.format(name=name or "show")
    if name is None:
        start += " export JACK_DEFAULT_SERVER=show"
    others = machine.other_jack_servers
    if others:
        use = f"export JACK_DEFAULT_SERVER={others[0]}"
        return use if name is None else f"{use}  (or start yours: {start})"
    if machine.jackd is None:
        install = "brew install jack" if machine.macos else "apt-get install jackd2"
        return f"{install}, then: {start}"
    return start


def _api_fix(api: str, problem: str, machine: Machine) -> str:
    if api == "jack":
        return _jack_fix(machine)
    if api == "alsa":
        if "/dev/snd/seq" in problem:
            return "sudo modprobe snd-seq"
        return "sudo usermod -aG audio $USER  (then log in again)"
    return ""


def _api_line(api: str, problem: str | None, machine: Machine) -> Check:
    name = f"MIDI {api}"
    if api == "jack":
        server = f'JACK server "{machine.jack_server}"'
        if problem is None:
            return Check(name, OK, f"{server} runs")
        others = machine.other_jack_servers
        seen = f"; running here: {', '.join(others)}" if others else ""
        return Check(name, WARN, f"no {server} runs{seen}", _jack_fix(machine))
    if problem is None:
        return Check(name, OK, "opens")
    return Check(name, WARN, problem, _api_fix(api, problem, machine))


def _names(ports: Sequence[str]) -> str:
    return ", ".join(ports) if ports else "none"


def midi_checks(answer: Answer, machine: Machine, wanted: str | None = None) -> list[Check]:
    """python-rtmidi's APIs, each that opens or why not, and the ports of the one the live
    show uses (``wanted`` or the first that opens). ``answer`` is the ``midi`` probe's."""
    error = answer.get("error")
    if answer.get("hung"):
        return [
            Check(
                "MIDI ports",
                MISSING,
                f"the MIDI systems gave {error}: a JACK server that hangs? "
                f"(JACK_DEFAULT_SERVER={machine.jack_server})",
                "stop that jackd and start it again: " + _jack_fix(machine),
            )
        ]
    if error is not None:
        return [
            Check(
                "python-rtmidi",
                MISSING,
                f"does not load: {error}",
                "pip install --force-reinstall python-rtmidi",
            )
        ]
    apis: dict[str, Answer] = answer["apis"]
    built = list(apis)
    lines = [
        Check(
            "python-rtmidi",
            OK if built else MISSING,
            f"{answer['version']}, built with {', '.join(built) or 'no MIDI API'}",
            "" if built else "pip install --force-reinstall python-rtmidi",
        )
    ]
    lines += [_api_line(api, apis[api]["problem"], machine) for api in built]
    opening = [api for api in built if apis[api]["problem"] is None]
    if wanted is not None and wanted not in built:
        lines.append(
            Check(
                "MIDI ports",
                MISSING,
                f"--midi-api {wanted} is not built into python-rtmidi here "
                f"(built: {', '.join(built) or 'none'})",
            )
        )
    elif wanted is not None and wanted not in opening:
        problem = apis[wanted]["problem"]
        lines.append(
            Check(
                "MIDI ports",
                MISSING,
                f"--midi-api {wanted} does not open: the live show cannot start",
                _api_fix(wanted, problem, machine),
            )
        )
    elif not opening:
        first = built[0] if built else ""
        problem = apis[first]["problem"] if first else ""
        lines.append(
            Check(
                "MIDI ports",
                MISSING,
                "no MIDI system opens here: the live show cannot start",
                _api_fix(first, problem, machine),
            )
        )
    else:
        api = wanted or opening[0]
        inputs, outputs = apis[api]["inputs"], apis[api]["outputs"]
        where = f"{api}: inputs: {_names(inputs)}; outputs: {_names(outputs)}"
        if inputs:
            lines.append(Check("MIDI ports", OK, where))
        else:
            lines.append(
                Check(
                    "MIDI ports",
                    WARN,
                    f"{where} (no kit seen: plug it in; a DAW or a rig can use a virtual port)",
                    "rhycap-live live --virtual rhycap-in",
                )
            )
    return lines


def _gl_version(version: str) -> tuple[int, int] | None:
    match = re.match(r"\s*(\d+)\.(\d+)", version)
    return (int(match[1]), int(match[2])) if match else None


def _gl_line(name: str, answer: Answer, fix: str, disables: str) -> Check:
    error = answer.get("error")
    if error is not None:
        return Check(name, WARN, f"does not start ({error}): no {disables}", fix)
    found = f"OpenGL {answer['version']}, {answer['renderer']}"
    version = _gl_version(answer["version"])
    if version is None or version < GL_NEEDED:
        needed = ".".join(map(str, GL_NEEDED))
        return Check(name, WARN, f"{found}: the shaders need {needed}: no {disables}", fix)
    return Check(name, OK, found)


def gl_headless_check(answer: Answer, machine: Machine) -> Check:
    """Headless OpenGL (EGL) for offline renders; ``answer`` is the ``gl-headless`` probe's."""
    from .show.gl_setup import INSTALL_HINT

    fix = INSTALL_HINT if machine.linux else "headless OpenGL needs EGL (Linux)"
    return _gl_line("OpenGL headless", answer, fix, "--video, --frames or demo video")


def gl_window_check(answer: Answer | None, machine: Machine) -> Check:
    """OpenGL in a window; ``answer`` is the ``gl-window`` probe's, None where no display is
    there to ask."""
    if answer is None:
        return Check(
            "OpenGL window",
            WARN,
            "no display (DISPLAY and WAYLAND_DISPLAY are unset): no window; the show runs "
            "with --headless and renders with --video FILE.mp4",
            "run it on the desktop (or export DISPLAY=:0)",
        )
    fix = "apt-get install libgl1 libgl1-mesa-dri" if machine.linux else "update the GPU driver"
    display = {k: machine.env[k] for k in ("DISPLAY", "WAYLAND_DISPLAY") if machine.env.get(k)}
    where = " ".join(f"{k}={v}" for k, v in display.items())
    error = str(answer.get("error", ""))
    if where and "connect" in error.lower():  # pyglet: 'Cannot connect to "..."'
        return Check(
            "OpenGL window",
            WARN,
            f"no display at {where} ({error}): no window",
            "log in to the desktop there, or point DISPLAY at a running X server",
        )
    return _gl_line("OpenGL window", answer, fix, "window")


def audio_check(answer: Answer, machine: Machine) -> Check:
    """A sound device for the window's drum sound; ``answer`` is the ``audio`` probe's."""
    error = answer.get("error")
    if error is None and answer["driver"] != "SilentDriver":
        return Check("audio", OK, f"pyglet plays through {answer['driver']}")
    why = error or "; ".join(f"{k}: {v}" for k, v in answer.get("tried", {}).items())
    fix = (
        "apt-get install libpulse0 (with PulseAudio or PipeWire running) or libopenal1"
        if machine.linux
        else ""
    )
    return Check("audio", WARN, f"no sound device ({why}): the window's drums are silent", fix)


def ffmpeg_check(answer: Answer) -> Check:
    """The ffmpeg ``--video`` encodes with; ``answer`` is what ``probe_ffmpeg`` found."""
    fix = "pip install --force-reinstall imageio-ffmpeg"
    error = answer.get("error")
    if error is not None:
        return Check("ffmpeg", WARN, f"{error}: no --video", fix)
    lacking = [e for e in ("libx264", "aac") if e not in answer["encoders"]]
    if lacking:
        return Check(
            "ffmpeg", WARN, f"{answer['version']} has no {', '.join(lacking)}: no --video", fix
        )
    return Check("ffmpeg", OK, f"{answer['version']} (libx264, aac)")


def mappings_check() -> Check:
    """The shipped mappings: each loads, and the default is among them."""
    from .formats.errors import UserInputError
    from .formats.mapping import DEFAULT_MAPPING, load_mapping, shipped_mapping, shipped_mappings

    fix = "pip install --force-reinstall rhycap_live (or run from a checkout)"
    names = shipped_mappings()
    try:
        for name in dict.fromkeys([DEFAULT_MAPPING, *names]):  # the default first, once
            load_mapping(shipped_mapping(name))
    except UserInputError as err:
        return Check("mappings", MISSING, str(err), fix)
    shown = [f"{n} (default)" if n == DEFAULT_MAPPING else n for n in names]
    return Check("mappings", OK, f"{len(names)} load: {', '.join(shown)}")


def settings_check(env: dict[str, str] | None = None) -> Check:
    """The settings file ``live`` reads (docs/calibrate.md): its offsets, none, or what is
    wrong with it (the show would stop at once on it: missing)."""
    from .formats.settings import KEYS, SettingsError, default_path, load_settings

    path = default_path(env)
    if not path.exists():
        return Check("settings", OK, f"none at {path}: no offsets (rhycap-live calibrate)")
    try:
        settings = load_settings(path, required=True)
    except SettingsError as err:
        fix = "correct it, or remove it and run rhycap-live calibrate"
        return Check("settings", MISSING, str(err), fix)
    said = [f"{k} = {getattr(settings, k)}" for k in KEYS if getattr(settings, k) is not None]
    return Check("settings", OK, f"{path}: {', '.join(said) or 'no offsets'}")


def exit_status(checks: Sequence[Check]) -> int:
    """0 when the live show can run (nothing it needs is missing), else 1."""
    return 1 if any(c.status == MISSING for c in checks) else 0


def format_checks(checks: Sequence[Check]) -> list[str]:
    """One aligned line a check: status, part, what was found, the fix."""
    width = max((len(c.name) for c in checks), default=0)
    return [
        f"{c.status:<8}{c.name:<{width}}  {c.detail}" + (f"; fix: {c.fix}" if c.fix else "")
        for c in checks
    ]


# ---------------------------------------------------------------- the probes (children)


def _probe_midi() -> Answer:
    import rtmidi

    from .live.ports import APIS, api_problem, compiled_apis, port_names

    apis: dict[str, Answer] = {}
    for name in compiled_apis():
        problem = api_problem(name)
        inputs: list[str] = []
        outputs: list[str] = []
        if problem is None:
            inputs, outputs = port_names(APIS[name])
        apis[name] = {"problem": problem, "inputs": inputs, "outputs": outputs}
    return {"version": rtmidi.__version__, "apis": apis}


def _probe_gl(headless: bool) -> Answer:
    from .show.gl_setup import gl_strings, use_headless

    use_headless(headless)
    version, renderer = gl_strings()
    return {"version": version, "renderer": renderer}


def _probe_audio() -> Answer:
    import importlib

    from .show.gl_setup import use_headless

    use_headless(True)  # pyglet.media imports pyglet.window, which wants a display otherwise
    import pyglet
    import pyglet.media

    driver = type(pyglet.media.get_audio_driver()).__name__  # type: ignore[no-untyped-call]
    tried: dict[str, str] = {}
    if driver == "SilentDriver":
        windows = ("xaudio2", "directsound")  # pyglet tries these on Windows only
        for name in pyglet.options["audio"]:
            if name == "silent" or (name in windows and sys.platform != "win32"):
                continue
            try:
                importlib.import_module(f"pyglet.media.drivers.{name}").create_audio_driver()
            except Exception as err:  # what pyglet swallowed: the reason there is no sound
                tried[name] = str(err) or type(err).__name__
    return {"driver": driver, "tried": tried}


PROBES: dict[str, Callable[[], Answer]] = {
    "midi": _probe_midi,
    "gl-headless": lambda: _probe_gl(True),
    "gl-window": lambda: _probe_gl(False),
    "audio": _probe_audio,
}


def probe_main(argv: Sequence[str]) -> int:
    """The child: run one probe, print its answer (or its error) as one JSON line."""
    try:
        answer = PROBES[argv[0]]()
    except Exception as err:
        answer = {"error": str(err) or type(err).__name__}
    print(MARK + json.dumps(answer), flush=True)
    return 0


class Probe:
    """A probe running in a child process (started at once, so probes run side by side)."""

    def __init__(self, argv: Sequence[str], timeout: float, env: Mapping[str, str]) -> None:
        self.timeout = timeout
        self.deadline = time.monotonic() + timeout
        self.proc = subprocess.Popen(
            list(argv),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(env),
        )

    def answer(self) -> Answer:
        """The child's answer, or ``{"error": ...}`` when it hung, crashed or said nothing."""
        # a child that finished while another was awaited is read at once (the grace)
        remaining = max(GRACE, self.deadline - time.monotonic())
        try:
            out, err = self.proc.communicate(timeout=remaining)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()
            return {"error": f"no answer within {self.timeout:g} s", "hung": True}
        for line in reversed(out.splitlines()):
            if line.startswith(MARK):
                answer: Answer = json.loads(line[len(MARK) :])
                return answer
        tail = " ".join(err.strip().splitlines()[-2:])
        return {"error": f"the probe exited with {self.proc.returncode}: {tail}"}


def start_probe(name: str, timeout: float, env: Mapping[str, str]) -> Probe:
    """Probe ``name`` (one of ``PROBES``) in a child; JACK is never started by it."""
    argv = [sys.executable, "-m", "rhycap_live.doctor", name]
    return Probe(argv, timeout, {**env, "JACK_NO_START_SERVER": "1"})


def probe_ffmpeg(timeout: float) -> Answer:
    """The bundled ffmpeg's version line and its encoders (or the error)."""
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
        version = subprocess.run(
            [exe, "-hide_banner", "-version"], capture_output=True, text=True, timeout=timeout
        ).stdout
        encoders = subprocess.run(
            [exe, "-hide_banner", "-encoders"], capture_output=True, text=True, timeout=timeout
        ).stdout
    except subprocess.TimeoutExpired:
        return {"error": f"ffmpeg gave no answer within {timeout:g} s"}
    except (ImportError, RuntimeError, OSError) as err:
        return {"error": f"no ffmpeg ({err})"}
    names = [line.split()[1] for line in encoders.splitlines() if len(line.split()) > 1]
    first = version.splitlines()[0] if version.strip() else "ffmpeg"
    words = first.split()  # "ffmpeg version N Copyright ..."
    return {"version": " ".join(words[:1] + words[2:3]), "encoders": names}


# ---------------------------------------------------------------- the whole run


def run_checks(
    wanted: str | None = None, timeout: float = TIMEOUT, machine: Machine | None = None
) -> list[Check]:
    """Every check on this machine, in the order they print."""
    from .live.jack_server import running_servers
    from .show.gl_setup import display_available

    if machine is None:
        machine = Machine(jackd=shutil.which("jackd"), jack_servers=tuple(running_servers()))
    env = machine.env
    probes = {name: start_probe(name, timeout, env) for name in ("midi", "gl-headless", "audio")}
    window = start_probe("gl-window", timeout, env) if display_available() else None
    ffmpeg = probe_ffmpeg(timeout)
    return [
        *midi_checks(probes["midi"].answer(), machine, wanted),
        gl_headless_check(probes["gl-headless"].answer(), machine),
        gl_window_check(None if window is None else window.answer(), machine),
        audio_check(probes["audio"].answer(), machine),
        ffmpeg_check(ffmpeg),
        mappings_check(),
        settings_check(),
    ]


def report(checks: Sequence[Check]) -> list[str]:
    """The lines ``rhycap-live doctor`` prints: a heading, the checks and the verdict."""
    from . import __version__

    head = (
        f"rhycap-live {__version__} on {platform.system()} {platform.machine()}, "
        f"Python {platform.python_version()}"
    )
    missing = [c.name for c in checks if c.status == MISSING]
    verdict = (
        "the live show can run here (rhycap-live live --port NAME, or --virtual NAME)"
        if not missing
        else f"the live show cannot run here: fix what is missing ({', '.join(missing)})"
    )
    return [head, *format_checks(checks), verdict]


if __name__ == "__main__":
    sys.exit(probe_main(sys.argv[1:]))
