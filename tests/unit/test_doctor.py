"""``rhycap-live doctor``'s checks: what each probe answer turns into (status, detail, fix),
the exit status, the layout, and a probe child that hangs or crashes."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from rhycap_live import doctor
from rhycap_live.doctor import MISSING, OK, WARN, Check, Machine

LINUX = Machine(platform="linux", env={}, jackd="/usr/bin/jackd")
NOT_RUNNING = "MidiInJack::initialize: JACK server not running?"
NO_SEQ = "no ALSA sequencer (/dev/snd/seq)"


def midi(jack: str | None = None, alsa: str | None = NO_SEQ, inputs: tuple[str, ...] = ()):  # type: ignore[no-untyped-def]
    """A ``midi`` probe answer: python-rtmidi with JACK and ALSA, each opening or not."""

    def api(problem: str | None) -> dict[str, object]:
        ports = list(inputs) if problem is None else []
        return {"problem": problem, "inputs": ports, "outputs": ports}

    return {"version": "1.5.8", "apis": {"jack": api(jack), "alsa": api(alsa)}}


def by_name(checks: list[Check]) -> dict[str, Check]:
    return {c.name: c for c in checks}


def test_jack_running_with_a_kit_is_ok() -> None:
    machine = Machine(platform="linux", env={"JACK_DEFAULT_SERVER": "gig"})
    checks = by_name(doctor.midi_checks(midi(inputs=("TD-17 MIDI 1",)), machine))
    assert checks["python-rtmidi"].detail == "1.5.8, built with jack, alsa"
    assert checks["MIDI jack"] == Check("MIDI jack", OK, 'JACK server "gig" runs')
    assert checks["MIDI alsa"].status == WARN
    assert checks["MIDI alsa"].fix == "sudo modprobe snd-seq"
    assert checks["MIDI ports"].status == OK
    assert "jack: inputs: TD-17 MIDI 1" in checks["MIDI ports"].detail
    assert doctor.exit_status(list(checks.values())) == 0


def test_no_input_is_a_warning_that_names_the_virtual_port() -> None:
    ports = by_name(doctor.midi_checks(midi(), LINUX))["MIDI ports"]
    assert ports.status == WARN
    assert "inputs: none" in ports.detail
    assert "--virtual" in ports.fix


def test_no_midi_system_opens_is_missing_with_the_command_that_starts_jack() -> None:
    checks = doctor.midi_checks(midi(jack=NOT_RUNNING), LINUX)
    lines = by_name(checks)
    assert lines["MIDI jack"].status == WARN
    assert lines["MIDI jack"].detail == 'no JACK server "default" runs'
    assert lines["MIDI ports"].status == MISSING
    start = "jackd -S -n show -d dummy -r 48000 -p 64 & export JACK_DEFAULT_SERVER=show"
    assert lines["MIDI jack"].fix == lines["MIDI ports"].fix == start
    assert doctor.exit_status(checks) == 1


def test_the_fix_starts_the_server_jack_default_server_names() -> None:
    machine = Machine(platform="linux", env={"JACK_DEFAULT_SERVER": "gig"}, jackd="/usr/bin/jackd")
    jack = by_name(doctor.midi_checks(midi(jack=NOT_RUNNING), machine))["MIDI jack"]
    assert jack.fix == "jackd -S -n gig -d dummy -r 48000 -p 64 &"


def test_another_running_server_is_named_in_the_fix() -> None:
    machine = Machine(platform="linux", env={"JACK_DEFAULT_SERVER": "gig"}, jack_servers=("show",))
    jack = by_name(doctor.midi_checks(midi(jack=NOT_RUNNING), machine))["MIDI jack"]
    assert "running here: show" in jack.detail
    assert jack.fix == (
        "export JACK_DEFAULT_SERVER=show  "
        "(or start yours: jackd -S -n gig -d dummy -r 48000 -p 64 &)"
    )
    unset = Machine(platform="linux", env={}, jack_servers=("show",))
    fix = by_name(doctor.midi_checks(midi(jack=NOT_RUNNING), unset))["MIDI jack"].fix
    assert fix == "export JACK_DEFAULT_SERVER=show"


@pytest.mark.parametrize(
    ("platform", "install"), [("linux", "apt-get install jackd2"), ("darwin", "brew install jack")]
)
def test_jackd_not_installed_is_installed_per_platform(platform: str, install: str) -> None:
    machine = Machine(platform=platform, env={}, jackd=None)
    jack = by_name(doctor.midi_checks(midi(jack=NOT_RUNNING), machine))["MIDI jack"]
    assert jack.fix.startswith(f"{install}, then: jackd -S -n show")


def test_alsa_opening_runs_the_show_without_jack() -> None:
    checks = doctor.midi_checks(midi(jack=NOT_RUNNING, alsa=None, inputs=("kit",)), LINUX)
    assert by_name(checks)["MIDI ports"].detail.startswith("alsa: inputs: kit")
    assert doctor.exit_status(checks) == 0


def test_midi_api_asked_for_must_open() -> None:
    answer = midi(jack=NOT_RUNNING, alsa=None, inputs=("kit",))
    checks = doctor.midi_checks(answer, LINUX, wanted="jack")
    ports = by_name(checks)["MIDI ports"]
    assert ports.status == MISSING and "--midi-api jack does not open" in ports.detail
    assert ports.fix.startswith("jackd -S -n show")
    unbuilt = by_name(doctor.midi_checks(answer, LINUX, wanted="coremidi"))["MIDI ports"]
    assert unbuilt.status == MISSING and "not built into python-rtmidi" in unbuilt.detail


def test_a_hung_or_broken_rtmidi_is_missing() -> None:
    hung = doctor.midi_checks({"error": "no answer within 5 s", "hung": True}, LINUX)
    assert [c.status for c in hung] == [MISSING]
    assert "hangs" in hung[0].detail and "jackd -S -n show" in hung[0].fix
    broken = doctor.midi_checks({"error": "libjack.so.0: cannot open"}, LINUX)
    assert broken[0].status == MISSING and "libjack.so.0" in broken[0].detail
    assert broken[0].fix == "pip install --force-reinstall python-rtmidi"
    none_built = doctor.midi_checks({"version": "1.5.8", "apis": {}}, LINUX)
    assert doctor.exit_status(none_built) == 1


def test_opengl_strings_and_the_version_the_shaders_need() -> None:
    mesa = {"version": "4.5 (Core Profile) Mesa 22.3.6", "renderer": "llvmpipe (LLVM 15.0.6)"}
    ok = doctor.gl_headless_check(mesa, LINUX)
    assert (
        ok.status == OK
        and ok.detail == "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe (LLVM 15.0.6)"
    )
    old = doctor.gl_window_check({"version": "3.1 Mesa 10.0", "renderer": "i915"}, LINUX)
    assert old.status == WARN and "need 3.3" in old.detail and "no window" in old.detail
    broken = doctor.gl_headless_check({"error": "No EGL"}, LINUX)
    assert broken.status == WARN and "--video" in broken.detail
    assert broken.fix.endswith("(apt-get install libegl1 libgl1-mesa-dri)")


def test_no_display_names_the_headless_way() -> None:
    check = doctor.gl_window_check(None, LINUX)
    assert check.status == WARN
    assert (
        "no display" in check.detail and "--headless" in check.detail and "--video" in check.detail
    )


def test_a_display_that_is_not_there_is_named() -> None:
    machine = Machine(platform="linux", env={"DISPLAY": ":3"})
    check = doctor.gl_window_check({"error": 'Cannot connect to "None"'}, machine)
    assert check.status == WARN and check.detail.startswith("no display at DISPLAY=:3")
    other = doctor.gl_window_check({"error": "GLXBadFBConfig"}, machine)
    assert other.detail.startswith("does not start (GLXBadFBConfig)")
    assert other.fix == "apt-get install libgl1 libgl1-mesa-dri"


def test_audio_silent_driver_is_a_warning_with_the_reason() -> None:
    assert doctor.audio_check({"driver": "PulseAudioDriver", "tried": {}}, LINUX).status == OK
    silent = {"driver": "SilentDriver", "tried": {"pulse": 'Library "pulse" not found.'}}
    check = doctor.audio_check(silent, LINUX)
    assert check.status == WARN and 'pulse: Library "pulse" not found.' in check.detail
    assert "libpulse0" in check.fix
    assert doctor.audio_check(silent, Machine(platform="darwin", env={})).fix == ""


def test_ffmpeg_needs_its_encoders() -> None:
    full = {"version": "ffmpeg 6.1", "encoders": ["libx264", "aac", "mpeg4"]}
    assert doctor.ffmpeg_check(full).status == OK
    lacking = doctor.ffmpeg_check({"version": "ffmpeg 6.1", "encoders": ["aac"]})
    assert lacking.status == WARN and "no libx264" in lacking.detail
    assert doctor.ffmpeg_check({"error": "no ffmpeg (gone)"}).fix.startswith("pip install")


def test_the_shipped_mappings_load() -> None:
    check = doctor.mappings_check()
    assert check.status == OK
    assert "general_midi (default)" in check.detail


def test_warnings_alone_let_the_show_run() -> None:
    checks = [Check("a", OK, ""), Check("b", WARN, "", "fix b")]
    assert doctor.exit_status(checks) == 0
    assert doctor.exit_status([*checks, Check("c", MISSING, "")]) == 1
    assert doctor.report(checks)[-1].startswith("the live show can run here")
    assert "cannot run here" in doctor.report([Check("c", MISSING, "")])[-1]


def test_lines_are_aligned_and_carry_the_fix() -> None:
    lines = doctor.format_checks(
        [Check("ffmpeg", OK, "ffmpeg 6"), Check("MIDI ports", MISSING, "none", "jackd &")]
    )
    assert lines == [
        "ok      ffmpeg      ffmpeg 6",
        "missing MIDI ports  none; fix: jackd &",
    ]


def test_a_probe_that_hangs_is_cut_off_and_one_that_crashes_says_so() -> None:
    env = {"PATH": "/usr/bin:/bin"}
    hang = doctor.Probe([sys.executable, "-c", "import time; time.sleep(30)"], 0.5, env)
    crash = doctor.Probe([sys.executable, "-c", "import os; os.abort()"], 0.5, env)
    quick = doctor.Probe(
        [sys.executable, "-c", f"print('noise'); print({doctor.MARK!r} + '{{\"a\": 1}}')"],
        0.5,
        env,
    )
    start = time.monotonic()
    assert hang.answer() == {"error": "no answer within 0.5 s", "hung": True}
    assert time.monotonic() - start < 5
    assert hang.proc.poll() is not None  # killed, not left behind
    # their time ran out while the hung one was awaited: they finished, so they answer
    assert crash.answer()["error"].startswith("the probe exited with -6")
    assert quick.answer() == {"a": 1}


def test_the_settings_file_is_read_as_the_show_reads_it(tmp_path: Path) -> None:
    env = {"XDG_CONFIG_HOME": str(tmp_path)}
    assert doctor.settings_check(env).status == OK  # none: no offsets
    path = tmp_path / "rhycap-live" / "settings.toml"
    path.parent.mkdir()
    path.write_text("av_offset_ms = 31.5\n")
    check = doctor.settings_check(env)
    assert (check.status, check.detail) == (OK, f"{path}: av_offset_ms = 31.5")
    path.write_text("av_offset_ms = 'late'\n")
    check = doctor.settings_check(env)
    assert check.status == MISSING and "line 1: av_offset_ms must be a number" in check.detail
