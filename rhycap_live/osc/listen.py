"""OSC in (``--osc-in [HOST:]PORT``): commands from a lighting desk or a controller app.

A UDP socket read by its own thread, which stamps each packet on the run's clock as it
arrives; the frame loop polls it like a MIDI port (``run.source.PortEvents``), so its
commands go through the same conductor and quantiser as the pads and keys. An address names
a command of a mapping (``core.remote``) and, optionally, the lion; the arguments are the
command's, typed::

    /rhycap/step [duration i] [velocity f]        /rhycap/1/step ...  (lion 1)
    /rhycap/gesture form i [facing s] [duration i] [velocity f]
    /rhycap/stance form i [velocity f]            /rhycap/goal where s [velocity f]
    /rhycap/goal x f z f                          /rhycap/phrase file s [velocity f]
    /rhycap/accent [velocity f]                   /rhycap/tap [velocity f]
    /rhycap/tempo bpm f                           /rhycap/exaggeration r f
    /rhycap/timing r f

The velocity is a pad's 0..1 (a controller's button sends 1 on press and 0 on release: a
0 is a release and does nothing); numbers may come as ``i`` or ``f`` where a float is
meant. A bundle's time tag in the future delays its commands to that time (at most
``MAX_AHEAD_S``). Bad OSC (a packet that does not parse, an unknown address, wrong
arguments) is counted and shown in the port's state, never a crash. ``docs/osc.md`` has
the table.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pythonosc.osc_packet import OscPacket, ParseError

from ..core.mapping import COMMANDS, CommandError
from ..core.remote import LEVELS, InputEvent, RemoteCommand, remote_names
from ..formats.errors import UserInputError
from .endpoint import Target

#: Every address prefix we take: ``/rhycap/COMMAND`` (lion 0) or ``/rhycap/LION/COMMAND``.
PREFIX = "/rhycap/"
#: The furthest ahead a bundle's time tag may put its commands, seconds.
MAX_AHEAD_S = 10.0
#: How often the state shown for the port takes in a new count of bad messages, seconds
#: (a flood of them must not print a line a frame).
SHOW_BAD_EVERY_S = 1.0
#: The velocity of a command sent without one (as a key press).
DEFAULT_VELOCITY = 96
_RECV_BYTES = 65536
_WAKE_S = 0.1  # how often the reading thread looks whether it should stop


@dataclass(frozen=True)
class OscStatus:
    """What the screen shows for the OSC input: its name and state."""

    name: str
    state: str


def command_text(address: str, args: Sequence[object]) -> tuple[int, str, int | None]:
    """The lion, the command text and the velocity (1..127; None: a release, to be
    ignored) of the OSC message ``address`` ``args``. Raises ``CommandError`` naming what
    is wrong (the text itself is checked by ``RemoteCommand.of``)."""
    if not address.startswith(PREFIX):
        raise CommandError(f"unknown address {address!r} (ours start with {PREFIX})")
    parts = address[len(PREFIX) :].split("/")
    lion = 0
    if len(parts) == 2 and parts[0].isdigit():
        lion = int(parts[0])
        parts = parts[1:]
    name = parts[0] if len(parts) == 1 else ""
    if name not in remote_names():
        raise CommandError(f"unknown address {address!r} (docs/osc.md lists ours)")
    words: list[str] = [name]
    values = list(args)
    velocity: int | None = DEFAULT_VELOCITY
    if name in LEVELS:
        if len(values) != 1 or not _is_number(values[0]):
            raise CommandError(f"{address}: expected one number, found {_types(values)}")
        return lion, f"{name} {_number_text(values[0])}", velocity
    if name == "goal" and len(values) == 2 and all(_is_number(v) for v in values):
        return lion, f"goal {_number_text(values[0])} {_number_text(values[1])}", velocity
    last = values[-1] if values else None
    if isinstance(last, float):  # a pad's velocity, 0..1
        values.pop()
        level = last
        if not 0.0 <= level <= 1.0:
            raise CommandError(f"{address}: velocity must be in 0..1, found {level:g}")
        velocity = round(level * 127) or None
    for value in values:
        if isinstance(value, bool) or not isinstance(value, int | str):
            raise CommandError(f"{address}: wrong argument types {_types(list(args))} "
                               f"(usage: {COMMANDS[name].usage})")  # fmt: skip
        words.append(str(value))
    return lion, " ".join(words), velocity


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number_text(value: object) -> str:
    """An OSC number as text: a float (OSC's are 32-bit) to the 7 digits it holds."""
    return f"{value:.7g}" if isinstance(value, float) else str(value)


def _types(values: Sequence[object]) -> str:
    """The OSC type tags of ``values``, as ``oscsend`` writes them (``if``)."""
    tags = {int: "i", float: "f", str: "s", bytes: "b", bool: "T/F"}
    return "'" + "".join(tags.get(type(v), "?") for v in values) + "'" if values else "none"


class OscIn:
    """Listens on ``target`` (UDP) for commands, stamped by ``now`` (the run's clock,
    seconds). An ``EventSource``: ``poll`` hands over what came since the last poll.

    Attributes:
        taken: commands handed over so far; ``bad``: messages refused, ``last_bad`` why.
    """

    def __init__(self, target: Target, now: Callable[[], float]) -> None:
        self.target = target
        self.now = now
        self.taken = 0
        self.bad = 0
        self.last_bad = ""
        self._lock = threading.Lock()
        self._came: list[InputEvent] = []
        self._status = OscStatus(f"OSC in {target.text}", "listening")
        self._shown_at = -1e9
        self._shown_bad = 0
        try:
            self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._sock.bind((target.host, target.port))
        except OSError as err:
            self._sock.close()
            raise UserInputError("--osc-in", target.text, f"cannot listen: {err}") from None
        self._sock.settimeout(_WAKE_S)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name="osc in", daemon=True)
        self._thread.start()

    @property
    def status(self) -> OscStatus:
        """``listening``, with how many bad messages came and the last one's reason (taken
        in at most every ``SHOW_BAD_EVERY_S``)."""
        t = self.now()
        if self.bad != self._shown_bad and (
            self._shown_bad == 0 or t - self._shown_at >= SHOW_BAD_EVERY_S
        ):
            self._shown_at, self._shown_bad = t, self.bad
            self._status = OscStatus(
                self._status.name, f"listening, {self.bad} bad OSC (last: {self.last_bad})"
            )
        return self._status

    def poll(self) -> list[InputEvent]:
        with self._lock:
            came, self._came = self._came, []
        self.taken += len(came)
        return came

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._sock.close()

    # -- the reading thread ---------------------------------------------------------------

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                data, _ = self._sock.recvfrom(_RECV_BYTES)
            except TimeoutError:
                continue
            except OSError:
                return  # the socket was closed
            arrived = self.now()
            self.take(data, arrived, time.time())

    def take(self, data: bytes, arrived: float, unix_now: float) -> None:
        """Take one packet ``data`` that arrived at ``arrived`` seconds of run time, when
        Unix time was ``unix_now`` (a bundle's time tag is Unix time)."""
        try:
            messages = OscPacket(data).messages
        except ParseError as err:
            self._refuse(f"not an OSC packet ({err})")
            return
        events: list[InputEvent] = []
        for timed in messages:
            msg = timed.message
            ahead = max(0.0, timed.time - unix_now)
            if ahead > MAX_AHEAD_S:
                self._refuse(f"{msg.address}: time tag {ahead:.0f} s ahead")
                continue
            try:
                lion, text, velocity = command_text(msg.address, msg.params)
                if velocity is None:
                    continue  # a button's release
                t = arrived + ahead
                events.append(RemoteCommand.of(t, self._status.name, lion, text, velocity))
            except CommandError as err:
                self._refuse(str(err))
        with self._lock:
            self._came += events

    def _refuse(self, reason: str) -> None:
        self.bad += 1
        self.last_bad = reason
