"""MIDI ports: listing, opening (by name or virtual), and polling them without loss.

Input uses python-rtmidi's own C++ queue rather than a Python callback: RtMidi stamps each
message as it arrives (the delta since the previous one) and queues it inside RtMidi, so
nothing waits for the GIL in JACK's realtime thread and a busy frame loop loses nothing; the
loop drains the queue every frame (``PortInput.poll``). Messages are turned into
``core.events.MidiEvent`` at their arrival times.

A port that disappears (a pulled cable: RtMidi does not report an unplug on ALSA) is noticed
by watching the port list; the input then says ``disconnected`` and reopens by itself when
the port comes back.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import mido
import rtmidi

from ..core.events import MidiEvent
from ..formats.errors import UserInputError
from ..formats.smf import event_of

#: ``--midi-api`` names and RtMidi's constants, in the order the default tries them.
APIS: dict[str, int] = {
    "jack": rtmidi.API_UNIX_JACK,
    "alsa": rtmidi.API_LINUX_ALSA,
    "coremidi": rtmidi.API_MACOSX_CORE,
    "winmm": rtmidi.API_WINDOWS_MM,
}
#: Messages RtMidi may hold before dropping (a burst of 10,000 a second for a second).
QUEUE_LIMIT = 16384
#: How often the port list is checked for a pulled or returned cable, seconds.
WATCH_PERIOD = 0.5


class PortError(UserInputError):
    """A MIDI port or API that cannot be used (named by ``--port``, ``--midi-api``)."""

    kind = "port"


def compiled_apis() -> list[str]:
    """The ``--midi-api`` names this python-rtmidi was built with."""
    built = set(rtmidi.get_compiled_api())
    return [name for name, api in APIS.items() if api in built]


def pick_api(name: str | None) -> tuple[str, int]:
    """The API to use: ``name``, or the first compiled one that opens a client here (JACK
    only when a JACK server runs)."""
    names = compiled_apis()
    if name is not None:
        if name not in APIS:
            raise PortError(
                "--midi-api", "", f"unknown MIDI API {name!r} (one of {', '.join(APIS)})"
            )
        if name not in names:
            raise PortError(
                "--midi-api",
                "",
                f"{name} is not built into python-rtmidi here "
                f"(built: {', '.join(names) or 'none'})",
            )
        return name, APIS[name]
    for candidate in names:
        if api_problem(candidate) is None:
            return candidate, APIS[candidate]
    raise PortError(
        "--midi-api",
        "",
        "no MIDI system works here (start a JACK server, or "
        "load the ALSA sequencer: modprobe snd-seq)",
    )


def api_problem(name: str) -> str | None:
    """Why a client of the compiled API ``name`` does not open here, or None when it opens
    (JACK opens only where a JACK server runs)."""
    if name == "alsa" and not Path("/dev/snd/seq").exists():
        return "no ALSA sequencer (/dev/snd/seq)"  # probing would only make libasound complain
    with quiet_stderr():  # libjack and libasound report a failed probe on stderr
        try:
            rtmidi.MidiIn(APIS[name], "rhycap-live probe").delete()
        except (SystemError, RuntimeError, rtmidi.RtMidiError) as err:
            return str(err) or type(err).__name__
    return None


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Send the process's stderr (file descriptor 2, where C libraries write) to /dev/null."""
    sys.stderr.flush()
    saved = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def port_names(api: int) -> tuple[list[str], list[str]]:
    """Input and output port names of ``api``."""
    midi_in = rtmidi.MidiIn(api, "rhycap-live ports")
    midi_out = rtmidi.MidiOut(api, "rhycap-live ports")
    try:
        return midi_in.get_ports(), midi_out.get_ports()
    finally:
        midi_in.delete()
        midi_out.delete()


def find_port(ports: list[str], wanted: str) -> int | None:
    """The index of the port whose name is ``wanted`` or contains it (case-insensitive)."""
    lowered = [p.lower() for p in ports]
    if wanted.lower() in lowered:
        return lowered.index(wanted.lower())
    hits = [i for i, p in enumerate(lowered) if wanted.lower() in p]
    return hits[0] if hits else None


@dataclass
class PortStatus:
    """What the screen shows for a port: its name and ``connected`` / ``disconnected`` /
    ``waiting`` (not seen yet)."""

    name: str
    state: str


class PortInput:
    """One input: a named port (reconnecting when it comes back) or a virtual port.

    Args:
        api: RtMidi API constant.
        name: the port to open (exact name or a part of it) or, with ``virtual``, the name
            of the port to create.
        now: the clock that stamps arrivals (``time.monotonic`` relative to the show's start).
    """

    def __init__(
        self, api: int, name: str, now: Callable[[], float], virtual: bool = False
    ) -> None:
        self.api = api
        self.name = name
        self.virtual = virtual
        self.now = now
        self._midi: rtmidi.MidiIn | None = None
        self._last_t: float | None = None
        self._watched = -1e9
        self.port_name = name
        self.status = PortStatus(name, "waiting")
        if virtual:
            self._open_virtual()
        else:
            self._reconnect()

    def _new(self) -> rtmidi.MidiIn:
        midi = rtmidi.MidiIn(self.api, "rhycap-live", queue_size_limit=QUEUE_LIMIT)
        midi.ignore_types(sysex=False, timing=False, active_sense=True)
        return midi

    def _open_virtual(self) -> None:
        midi = self._new()
        midi.open_virtual_port(self.name)
        self._midi = midi
        self.status = PortStatus(self.name, "connected")

    def _reconnect(self) -> None:
        midi = self._new()
        index = find_port(midi.get_ports(), self.name)
        if index is None:
            midi.delete()
            if self.status.state == "connected":
                self.status = PortStatus(self.name, "disconnected")
            return
        self.port_name = midi.get_ports()[index]
        midi.open_port(index, "rhycap-live in")
        self._midi = midi
        self._last_t = None
        self.status = PortStatus(self.port_name, "connected")

    def _watch(self, t: float) -> None:
        """Every ``WATCH_PERIOD``: notice a vanished port, reopen a returned one."""
        if self.virtual or t - self._watched < WATCH_PERIOD:
            return
        self._watched = t
        if self._midi is None:
            self._reconnect()
            return
        if find_port(self._midi.get_ports(), self.port_name) is None:
            self.close()
            self.status = PortStatus(self.name, "disconnected")

    def poll(self) -> list[MidiEvent]:
        """Every message queued since the last poll, stamped with its arrival time."""
        t_now = self.now()
        self._watch(t_now)
        if self._midi is None:
            return []
        raw: list[tuple[list[int], float]] = []
        while True:
            got = self._midi.get_message()
            if got is None:
                break
            raw.append(got)
        if not raw:
            return []
        # RtMidi gives each message's delta to the one before; the newest arrived by now.
        total = sum(delta for _, delta in raw[1:])
        start = t_now - total if self._last_t is None else self._last_t + raw[0][1]
        start = min(start, t_now - total)
        out: list[MidiEvent] = []
        t = start
        # never before the last poll's newest: the deltas may add up to more than the time
        # since then (jitter), and a port's messages must keep their order in the merge
        floor = -math.inf if self._last_t is None else self._last_t
        for i, (data, delta) in enumerate(raw):
            if i:
                t += delta
            stamp = max(t, floor)
            event = _event(data, stamp, self.port_name)
            if event is not None:
                out.append(event)
        self._last_t = max(t, floor)
        return out

    def close(self) -> None:
        """Close the port (no callback is set, so nothing can fire while it closes)."""
        if self._midi is not None:
            self._midi.close_port()
            self._midi.delete()
            self._midi = None


def _event(data: list[int], t: float, port: str) -> MidiEvent | None:
    """A raw message as an event; malformed bytes become an ``other`` event, not a crash."""
    try:
        msg = mido.Message.from_bytes(data)
    except (ValueError, TypeError, IndexError) as err:
        return MidiEvent(t, port, "other", detail=f"malformed: {err}")
    return event_of(msg, t, port)
