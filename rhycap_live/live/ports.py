"""MIDI ports: listing, opening (by name or virtual), and reading them without loss.

Each input has a reading thread of its own (``PortInput``), which stamps every message on
the run's clock as it arrives and holds it for the frame loop, which takes what came at its
next poll (``PortInput.poll``): a loop that polls late (a show still starting, a frame that
overran) takes the messages late but with the times they came at. The thread drains
python-rtmidi's own C++ queue every ``READ_PERIOD_S``, not a Python callback: with JACK,
python-rtmidi calls a callback from JACK's realtime thread, which would have to wait there
for the GIL (``bench live``'s receivers table measures it), while RtMidi's queue is filled
there without it. RtMidi stamps each message with its delta to the one before; a drain
stamps its newest message at the drain and spaces the others by their deltas, so messages
that came together in a burst keep their spacing. The thread asks for the lowest realtime
priority (``_prefer_realtime``), so that a loaded machine wakes it on time.

A port that disappears (a pulled cable: RtMidi does not report an unplug on ALSA) is noticed
by the thread watching the port list; the input then says ``disconnected`` and reopens by
itself when the port comes back.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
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
#: Messages RtMidi may hold before dropping, and the stamped ones the frame loop may have
#: not polled yet (a burst of 10,000 a second for a second, each).
QUEUE_LIMIT = 16384
#: How often the port list is checked for a pulled or returned cable, seconds.
WATCH_PERIOD = 0.5
#: How often the reading thread drains RtMidi's queue when it found it empty, seconds: a
#: message is stamped about this much after it came at most (more on a loaded machine, or
#: while the frame loop holds the GIL: up to the interpreter's switch interval, 5 ms).
READ_PERIOD_S = 0.001
#: How long ``close`` waits for the reading thread to close the port, seconds.
CLOSE_WAIT_S = 2.0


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


#: One message as RtMidi's queue hands it over: its bytes and its delta to the one before,
#: seconds.
Queued = tuple[list[int], float]


class ArrivalStamps:
    """Arrival times for what a drain of RtMidi's queue took, on the run's clock.

    RtMidi gives each message its delta to the one before; the newest of a drain arrived by
    the drain. A drain's first message is chained to the last one stamped (its delta) when
    that puts it no later than the newest arrival allows, so a drain that comes a little
    late does not move the messages it finds. A stamp is never before the last drain's
    newest: the deltas jitter and may add up to more than the time since, and a port's
    messages must keep their order in the merge.
    """

    def __init__(self) -> None:
        self._last_t: float | None = None

    def restart(self) -> None:
        """A new connection: its first delta is not to the last message stamped."""
        self._last_t = None

    def stamp(self, raw: Sequence[Queued], t_now: float) -> list[float]:
        """The arrival times of ``raw`` (one drain, oldest first, at least one message)
        drained at ``t_now``, seconds."""
        total = sum(delta for _, delta in raw[1:])
        start = t_now - total if self._last_t is None else self._last_t + raw[0][1]
        start = min(start, t_now - total)
        floor = -math.inf if self._last_t is None else self._last_t
        stamps: list[float] = []
        t = start
        for i, (_, delta) in enumerate(raw):
            if i:
                t += delta
            stamps.append(max(t, floor))
        self._last_t = stamps[-1]
        return stamps


class PortInput:
    """One input: a named port (reconnecting when it comes back) or a virtual port, read by
    a thread of its own that stamps each message as it arrives (see the module's doc).

    The thread owns the RtMidi input (opening, draining, watching and closing it), so no
    other thread touches it while it is in use; the frame loop only takes the stamped
    messages (``poll``) and reads ``status``.

    Args:
        api: RtMidi API constant.
        name: the port to open (exact name or a part of it) or, with ``virtual``, the name
            of the port to create.
        now: the clock that stamps arrivals (``time.monotonic`` relative to the show's
            start), called from the reading thread.
    """

    def __init__(
        self, api: int, name: str, now: Callable[[], float], virtual: bool = False
    ) -> None:
        self.api = api
        self.name = name
        self.virtual = virtual
        self.now = now
        self._midi: rtmidi.MidiIn | None = None
        self._stamps = ArrivalStamps()
        self._watched = -1e9
        # the state shown has been polled past (a change waits WATCH_PERIOD after that)
        self._acked = True
        self._lock = threading.Lock()
        self._came: list[tuple[list[int], float]] = []  # stamped, not polled yet
        self.port_name = name
        self.status = PortStatus(name, "waiting")
        # opened here, so the port exists (and says so) once the input is made
        if virtual:
            self._open_virtual()
        else:
            self._reconnect()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name=f"midi in {name}", daemon=True)
        self._thread.start()

    def poll(self) -> list[MidiEvent]:
        """Every message that came since the last poll, stamped with its arrival time.

        The thread changes ``status`` (a pulled cable, a returned one) no sooner than
        ``WATCH_PERIOD`` after the first poll that followed the last change: a frame loop
        stalled through a short pull still shows the pull, as when it watched itself."""
        if not self._acked:
            self._watched, self._acked = self.now(), True
        with self._lock:
            came, self._came = self._came, []
        out: list[MidiEvent] = []
        for data, t in came:
            event = _event(data, t, self.port_name)
            if event is not None:
                out.append(event)
        return out

    def close(self) -> None:
        """Stop the reading thread, which closes the port (no callback is set, so nothing
        fires while it closes)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=CLOSE_WAIT_S)

    # -- the reading thread ---------------------------------------------------------------

    def _read(self) -> None:
        _prefer_realtime()
        try:
            while not self._stop.is_set():
                try:
                    self._watch(self.now())
                    took = self._drain()
                except (SystemError, RuntimeError, rtmidi.RtMidiError):
                    self._shut()  # the port went from under us: the watch reopens it
                    self._show(PortStatus(self.name, "disconnected"))
                    took = False
                if not took:
                    time.sleep(READ_PERIOD_S)
        finally:
            self._shut()

    def _drain(self) -> bool:
        """Take what RtMidi holds, stamped; whether anything came. While the frame loop has
        ``QUEUE_LIMIT`` messages not polled yet, the rest waits in RtMidi's queue."""
        room = QUEUE_LIMIT - len(self._came)
        if self._midi is None or room <= 0:
            return False
        raw: list[Queued] = []
        while len(raw) < room:
            got = self._midi.get_message()
            if got is None:
                break
            raw.append(got)
        if not raw:
            return False
        stamps = self._stamps.stamp(raw, self.now())
        with self._lock:
            self._came += [(data, t) for (data, _), t in zip(raw, stamps, strict=True)]
        return True

    def _new(self) -> rtmidi.MidiIn:
        midi = rtmidi.MidiIn(self.api, "rhycap-live", queue_size_limit=QUEUE_LIMIT)
        midi.ignore_types(sysex=False, timing=False, active_sense=True)
        return midi

    def _open_virtual(self) -> None:
        midi = self._new()
        midi.open_virtual_port(self.name)
        self._midi = midi
        self._show(PortStatus(self.name, "connected"))

    def _reconnect(self) -> None:
        midi = self._new()
        index = find_port(midi.get_ports(), self.name)
        if index is None:
            midi.delete()
            if self.status.state == "connected":
                self._show(PortStatus(self.name, "disconnected"))
            return
        self.port_name = midi.get_ports()[index]
        midi.open_port(index, "rhycap-live in")
        self._midi = midi
        self._stamps.restart()
        self._show(PortStatus(self.port_name, "connected"))

    def _watch(self, t: float) -> None:
        """Every ``WATCH_PERIOD``: notice a vanished port, reopen a returned one (or a virtual
        one RtMidi failed on)."""
        if not self._acked or t - self._watched < WATCH_PERIOD:
            return
        self._watched = t
        if self._midi is None:
            if self.virtual:
                self._open_virtual()  # after an error of RtMidi's
            else:
                self._reconnect()
            return
        if not self.virtual and find_port(self._midi.get_ports(), self.port_name) is None:
            self._shut()
            self._show(PortStatus(self.name, "disconnected"))

    def _show(self, status: PortStatus) -> None:
        """Change the state shown (held until a poll has followed it, see ``poll``)."""
        if status != self.status:
            self.status, self._acked = status, False

    def _shut(self) -> None:
        """Close the RtMidi input, if open (the reading thread only)."""
        if self._midi is not None:
            midi, self._midi = self._midi, None
            with contextlib.suppress(SystemError, RuntimeError, rtmidi.RtMidiError):
                midi.close_port()
            midi.delete()


def _prefer_realtime() -> None:
    """Run the calling thread on the lowest realtime priority where the system allows it
    (Linux: root, or an ``rtprio`` limit as audio users have; JACK's own threads run
    higher): woken from its sleep at once on a loaded machine, the reading thread stamps
    a message within about 2 ms of its arrival rather than up to 10 ms. Elsewhere it runs
    as it is."""
    with contextlib.suppress(OSError, AttributeError):  # no permission; not Linux
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(1))


def _event(data: list[int], t: float, port: str) -> MidiEvent | None:
    """A raw message as an event; malformed bytes become an ``other`` event, not a crash."""
    try:
        msg = mido.Message.from_bytes(data)
    except (ValueError, TypeError, IndexError) as err:
        return MidiEvent(t, port, "other", detail=f"malformed: {err}")
    return event_of(msg, t, port)
