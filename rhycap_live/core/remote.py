"""Commands from outside the kit (OSC in): a mapping's command text, sent for a lion.

A pad's command text (``core.mapping``: ``step 4``, ``gesture 1 left``, ``goal home``...)
names what a hit does; a lighting desk or a controller app sends the same commands with no
pad behind them. They are given here as texts too, so one parser checks them all and a
trace or a recording shows them as they were sent. Beyond the pads' commands:

========================  ===================================================
text                      what it does
========================  ===================================================
``tempo BPM``             the tempo from now (``TEMPO_RANGE``), as a tap sets it
``exaggeration R``        the lion's run-time exaggeration, R in 0..1
``timing R``              the lion's run-time timing, R in 0..1
``goal X Z``              the lion's goal at the point (X, Z), metres
========================  ===================================================

(``exaggeration`` and ``timing`` are a controller's commands in a mapping, where a range
maps the controller's value; here the value itself is sent.) A command that starts a pad's
command is taken like a hit of it of ``velocity`` (1..127: how hard). Pure: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .events import MidiEvent
from .mapping import Binding, CommandError, command_names, parse_command

__all__ = [
    "LEVELS",
    "TEMPO_RANGE",
    "InputEvent",
    "Level",
    "Point",
    "RemoteCommand",
    "parse_remote",
    "remote_names",
]

#: The commands that set a value of the grid or of a lion.
LEVELS = ("tempo", "exaggeration", "timing")
#: The tempos a ``tempo`` command may set, BPM (as the tempo keys allow).
TEMPO_RANGE = (20.0, 300.0)


@dataclass(frozen=True)
class Level:
    """``tempo``, ``exaggeration`` or ``timing`` set to ``value``."""

    name: str
    value: float


@dataclass(frozen=True)
class Point:
    """A goal at ``(x, z)`` metres on the floor."""

    x: float
    z: float


def remote_names() -> tuple[str, ...]:
    """Every command a remote may send: a pad's, then the levels."""
    return (*command_names("note"), *LEVELS)


def parse_remote(text: str) -> Binding | Level | Point:
    """Parse a remote command text: a pad's command (a ``Binding``, checked as a mapping
    checks it), a level or a goal point. Raises ``CommandError`` with the reason."""
    words = text.split()
    name = words[0].lower() if words else ""
    if name in LEVELS:
        value = _number(words[1:], name, "R in 0..1" if name != "tempo" else "BPM")
        low, high = TEMPO_RANGE if name == "tempo" else (0.0, 1.0)
        if not low <= value <= high:
            raise CommandError(f"{name} must be in {low:g}..{high:g}, found {value:g}")
        return Level(name, value)
    if name == "goal" and len(words) == 3:
        try:
            x, z = float(words[1]), float(words[2])
        except ValueError:
            pass  # not a point: the pad's goal says what is wrong
        else:
            if not (math.isfinite(x) and math.isfinite(z)):
                raise CommandError(f"goal X Z must be finite metres, found {text.strip()!r}")
            return Point(x, z)
    if name and name not in remote_names():
        raise CommandError(f"unknown command {words[0]!r} (known: {', '.join(remote_names())})")
    return parse_command(text, "note")


def _number(words: list[str], name: str, what: str) -> float:
    if len(words) != 1:
        raise CommandError(f"usage: {name} {what.split()[0]} ({what})")
    try:
        value = float(words[0])
    except ValueError:
        raise CommandError(f"{name}: {what} must be a number, found {words[0]!r}") from None
    if not math.isfinite(value):
        raise CommandError(f"{name}: {what} must be a finite number, found {words[0]!r}")
    return value


@dataclass(frozen=True)
class RemoteCommand:
    """A command text ``text`` for lion ``lion`` at ``t`` seconds of run time, from
    ``port`` (for OSC, what we listen on) by ``source`` (``osc``), as hard as a hit of
    ``velocity`` 1..127. ``command`` is the text parsed (``parse_remote``): make one with
    :meth:`of`, which checks the text."""

    t: float
    port: str
    lion: int
    text: str
    command: Binding | Level | Point
    velocity: int = 96
    source: str = "osc"

    @classmethod
    def of(
        cls, t: float, port: str, lion: int, text: str, velocity: int = 96, source: str = "osc"
    ) -> RemoteCommand:
        """The command ``text`` (raises ``CommandError`` when it does not parse)."""
        if not 1 <= velocity <= 127:
            raise CommandError(f"velocity must be 1..127, found {velocity}")
        return cls(t, port, lion, text.strip(), parse_remote(text), velocity, source)


#: What the conductor takes in: a port's or a file's MIDI message, or a remote command.
InputEvent = MidiEvent | RemoteCommand
