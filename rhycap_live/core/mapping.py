"""MIDI mappings as data: which note or controller, from which port and channel, does what.

A mapping (parsed from ``mappings/*.toml`` by ``formats.mapping``) binds note numbers and
controller (CC) numbers to *commands*, written as short texts such as ``"step 4"`` or
``"gesture 1 left 4"``. The commands, their arguments and their default durations are the
table :data:`COMMANDS`, so a new command is a new row there (and code where the live show
carries it out), not a new branch in the parser.

The grammar of a command text (tokens separated by white space)::

    NAME ARG... [curve=CURVE]

========================  ==========  ===============================================
command                   bound on    what it does
========================  ==========  ===============================================
``step [D]``              a note      a stance action in the current form, D
                                      sixteenths (default 4); the leg alternates
``stance F``              a note      choose the form F (AS1..AS5) of the next steps
``gesture F [S] [D]``     a note      gesture AG F facing S (front, left, right, up,
                                      down; default: :data:`DEFAULT_FACING`), D
                                      sixteenths (default 4)
``accent``                a note      the next action at full exaggeration
``tap``                   a note      tap tempo
``phrase FILE``           a note      start the play FILE at the next bar (FILE is
                                      the rest of the text, spaces and all)
``goal G``                a note      move the goal: left, right, ahead or home
``timing [L..H]``         a CC        run-time timing from the controller's value,
                                      0..127 -> L..H (default 0..1; 1..0 inverts)
``exaggeration [L..H]``   a CC        run-time exaggeration R, likewise
========================  ==========  ===============================================

Numbers and words cannot be mistaken for each other: a form and a duration are integers,
a facing and a goal are words. ``curve=CURVE`` (only on the commands that start an action:
``step``, ``gesture``) names the velocity curve of that binding instead of the mapping's.

Velocity curves map a note-on velocity 1..127 to the action's exaggeration 0..1 (see
:func:`velocity_exaggeration`): ``linear`` v/127, ``soft`` sqrt(v/127) (a light touch
already exaggerates), ``hard`` (v/127)^2 (only hard hits exaggerate), ``fixed`` always 0.5
(velocity ignored); a mapping may define more as points (:class:`Curve`).

Every mapped note also gives the lion an immediate accent (``core.accent``): its kind
comes from the command (:func:`accent_kind`: ``step`` a nod, ``gesture`` a jaw snap,
``gesture 4`` and ``accent`` a shake, ``stance`` an ear flick), its size from the velocity;
a binding's ``accent`` (0..1, 0 off) scales it and ``accent_kind`` changes its kind.

Routing: a :class:`Route` matches events by port (a case-insensitive substring of the
port's name) and/or MIDI channel, and sends them to a lion; a route may carry bindings of
its own, which beat the mapping's general ones. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .accent import KINDS
from .events import MidiEvent
from .script import BEAT_TRACKS

__all__ = [
    "BUILTIN_CURVES",
    "COMMANDS",
    "DEFAULT_CURVE",
    "DEFAULT_DRUMS_OUT",
    "DEFAULT_DRUMS_OUT_CHANNEL",
    "DEFAULT_FACING",
    "DIRECTIONS",
    "FACINGS",
    "MAX_DURATION",
    "ArgSpec",
    "Binding",
    "CommandError",
    "CommandSpec",
    "Curve",
    "Input",
    "Mapping",
    "Route",
    "accent_kind",
    "command_names",
    "parse_command",
    "velocity_exaggeration",
]

Input = Literal["note", "control"]
ArgKind = Literal["form", "facing", "duration", "direction", "file", "range"]

MAX_DURATION = 9  # sixteenths: the duration digit of an action code
FORMS = range(1, 6)
# Gesture facing words -> the facing digit of an action code (1 front ... 5 down).
FACINGS: dict[str, int] = {"front": 1, "left": 2, "right": 3, "up": 4, "down": 5}
# The facing a gesture form gets when the binding names none: AG1 aim, AG3 pull back and
# AG4 shake face the front, AG2 push up faces up, AG5 bow faces down.
DEFAULT_FACING: dict[int, int] = {1: 1, 2: 4, 3: 1, 4: 1, 5: 5}
DIRECTIONS: tuple[str, ...] = ("left", "right", "ahead", "home")

BUILTIN_CURVES: tuple[str, ...] = ("linear", "soft", "hard", "fixed")
DEFAULT_CURVE = "linear"
FIXED_EXAGGERATION = 0.5

# The General MIDI notes that sound a play's beat tracks when a mapping names none
# (GM Level 1 percussion key map): the lion-dance drum is a deep barrel drum -> 41 Low
# Floor Tom; its rim / second stroke -> 37 Side Stick; the gong -> 52 Chinese Cymbal (the
# closest GM sound to a gong's trashy wash); the hand cymbals -> 49 Crash Cymbal 1.
DEFAULT_DRUMS_OUT: dict[str, int] = dict(zip(BEAT_TRACKS, (41, 37, 52, 49), strict=True))
DEFAULT_DRUMS_OUT_CHANNEL = 10

_INT_RE = re.compile(r"[+-]?[0-9]+")
_WORD_RE = re.compile(r"[A-Za-z][A-Za-z_-]*")
_NUM = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)"
_RANGE_RE = re.compile(rf"({_NUM})\.\.({_NUM})")


class CommandError(ValueError):
    """A command text that does not parse; ``str(err)`` is the reason for the user."""


# ---------------------------------------------------------------- the command table


@dataclass(frozen=True)
class ArgSpec:
    """One argument of a command: its name in usage lines, its kind and whether it may be
    left out (then the command's default applies)."""

    name: str
    kind: ArgKind
    required: bool = True

    @property
    def usage(self) -> str:
        return self.name if self.required else f"[{self.name}]"


@dataclass(frozen=True)
class CommandSpec:
    """A command: where it may be bound, its arguments in order, its default duration in
    sixteenths (0: it takes no time and has no duration argument), whether the note's
    velocity sets the exaggeration of the action it starts (then ``curve=`` is allowed)
    and the kind of accent (``core.accent.KINDS``) a hit of it gives by default."""

    name: str
    input: Input
    summary: str
    args: tuple[ArgSpec, ...] = ()
    duration: int = 0
    velocity: bool = False
    accent: str = "nod"

    @property
    def usage(self) -> str:
        words = [self.name, *(a.usage for a in self.args)]
        if self.velocity:
            words.append("[curve=CURVE]")
        return " ".join(words)


_FORM = ArgSpec("FORM", "form")
_DURATION = ArgSpec("DURATION", "duration", required=False)

COMMANDS: dict[str, CommandSpec] = {
    spec.name: spec
    for spec in (
        CommandSpec(
            "step",
            "note",
            "a stance action in the current form; the stance leg alternates",
            (_DURATION,),
            duration=4,
            velocity=True,
        ),
        CommandSpec(
            "stance",
            "note",
            "choose the form (AS1..AS5) of the next steps",
            (_FORM,),
            accent="ear",
        ),
        CommandSpec(
            "gesture",
            "note",
            "a gesture action (AG1..AG5) facing FACING",
            (_FORM, ArgSpec("FACING", "facing", required=False), _DURATION),
            duration=4,
            velocity=True,
            accent="jaw",
        ),
        CommandSpec("accent", "note", "the next action at full exaggeration", accent="shake"),
        CommandSpec("tap", "note", "tap tempo"),
        CommandSpec(
            "phrase",
            "note",
            "start the play FILE at the next bar",
            (ArgSpec("FILE", "file"),),
            accent="shake",
        ),
        CommandSpec(
            "goal", "note", "move the goal", (ArgSpec("WHERE", "direction"),), accent="ear"
        ),
        CommandSpec(
            "timing",
            "control",
            "run-time timing from the controller's value",
            (ArgSpec("LOW..HIGH", "range", required=False),),
        ),
        CommandSpec(
            "exaggeration",
            "control",
            "run-time exaggeration R from the controller's value",
            (ArgSpec("LOW..HIGH", "range", required=False),),
        ),
    )
}

# What each kind of argument must be, for messages.
_KIND_HELP: dict[ArgKind, str] = {
    "form": "1-5",
    "facing": "|".join(FACINGS),
    "duration": f"1-{MAX_DURATION} sixteenths",
    "direction": "|".join(DIRECTIONS),
    "file": "a play file",
    "range": "two numbers in 0..1 such as 0..1 or 1..0",
}


def command_names(on: Input | None = None) -> tuple[str, ...]:
    """The known commands, in table order; only those bound on ``on`` if given."""
    return tuple(name for name, spec in COMMANDS.items() if on is None or spec.input == on)


# ---------------------------------------------------------------- bindings and curves


@dataclass(frozen=True)
class Binding:
    """A parsed command text.

    Attributes:
        command: the command's name (a key of :data:`COMMANDS`).
        text: the command text as written, for messages and the screen.
        form: ``stance``, ``gesture``: the form 1-5.
        facing: ``gesture``: the facing digit 1-5 (1 front, 2 left, 3 right, 4 up, 5 down).
        direction: ``goal``: left, right, ahead or home.
        file: ``phrase``: the play file, as written (resolved by the live show, which
            reports a missing file on screen and goes on).
        duration: the action's length in sixteenths; 0 for commands that take no time.
        curve: the velocity curve that sets the action's exaggeration.
        low, high: ``timing``, ``exaggeration``: controller value 0 gives ``low``, 127
            gives ``high``.
        accent: how big this pad's accents are, 0..1 (0: none), times the lion's level.
        accent_kind: the kind of accent (``core.accent.KINDS``); None: the command's.
    """

    command: str
    text: str = ""
    form: int | None = None
    facing: int | None = None
    direction: str | None = None
    file: str | None = None
    duration: int = 0
    curve: str = DEFAULT_CURVE
    low: float = 0.0
    high: float = 1.0
    accent: float = 1.0
    accent_kind: str | None = None

    def level(self, value: int) -> float:
        """A controller value 0..127 (clamped) as this binding's level, ``low``..``high``."""
        return self.low + (self.high - self.low) * (min(max(value, 0), 127) / 127.0)


@dataclass(frozen=True)
class Curve:
    """A velocity curve given as points ``(velocity, exaggeration)``, velocities strictly
    increasing in 0..127, exaggerations in 0..1; straight lines between the points, the
    end values beyond them."""

    name: str
    points: tuple[tuple[int, float], ...]

    def __call__(self, velocity: int) -> float:
        xs = [float(v) for v, _ in self.points]
        ys = [e for _, e in self.points]
        return float(np.interp(float(min(max(velocity, 0), 127)), xs, ys))


def velocity_exaggeration(curve: str | Curve, velocity: int) -> float:
    """The exaggeration 0..1 that a note-on ``velocity`` (clamped to 0..127) gives through
    ``curve``: a :class:`Curve` or a built-in name -- ``linear`` v/127, ``soft``
    sqrt(v/127), ``hard`` (v/127)^2, ``fixed`` 0.5 whatever the velocity. All are
    non-decreasing in the velocity; all but ``fixed`` give 0 at 0 and 1 at 127."""
    if isinstance(curve, Curve):
        return curve(velocity)
    x = min(max(velocity, 0), 127) / 127.0
    if curve == "linear":
        return x
    if curve == "soft":
        return math.sqrt(x)
    if curve == "hard":
        return x * x
    if curve == "fixed":
        return FIXED_EXAGGERATION
    raise ValueError(f"unknown velocity curve {curve!r} (known: {', '.join(BUILTIN_CURVES)})")


#: The gesture forms whose hits shake the head instead of snapping the jaw: AG4 shake (the
#: ride's bow on the shipped kits: a cymbal).
SHAKING_GESTURES = frozenset({4})


def accent_kind(binding: Binding) -> str:
    """The kind of accent (one of ``core.accent.KINDS``) a hit of ``binding`` gives: its
    own ``accent_kind``, else its command's (a ``gesture 4`` shakes)."""
    if binding.accent_kind is not None:
        return binding.accent_kind
    if binding.command == "gesture" and binding.form in SHAKING_GESTURES:
        return "shake"
    spec = COMMANDS.get(binding.command)
    kind = spec.accent if spec is not None else KINDS[0]
    return kind


# ---------------------------------------------------------------- routes and the mapping


@dataclass(frozen=True)
class Route:
    """Events from a port (case-insensitive substring of its name) and/or a channel (1-16)
    go to lion ``lion``; ``notes`` and ``controls`` are bindings only for those events.
    A route with neither port nor channel matches every event. ``midi_offset_s``: how late
    its events arrive, seconds (a slow USB kit; None: the run's ``--midi-offset``)."""

    port: str | None = None
    channel: int | None = None
    lion: int = 0
    notes: dict[int, Binding] = field(default_factory=dict)
    controls: dict[int, Binding] = field(default_factory=dict)
    midi_offset_s: float | None = None

    def matches(self, event: MidiEvent) -> bool:
        if self.port is not None and self.port.casefold() not in event.port.casefold():
            return False
        return self.channel is None or self.channel == event.channel

    @property
    def specificity(self) -> int:
        """Port and channel 3, port 2, channel 1, neither 0: the higher wins."""
        return 2 * (self.port is not None) + (self.channel is not None)


@dataclass(frozen=True)
class Mapping:
    """A parsed mapping.

    Attributes:
        name: what the mapping is called (shown on screen).
        source: where it came from (a file path), for messages.
        reference: the published note map it follows, if it says.
        curve: the default velocity curve of the bindings.
        curves: the mapping's own curves, by name.
        notes, controls: the general bindings, by note / controller number 0-127.
        routes: in file order; see :meth:`lion`, :meth:`note`.
        drums_out: beat track (drum, strike, gong, cymbal) -> the note that sounds it.
        drums_out_channel: the channel 1-16 those notes are sent on.
    """

    name: str
    source: str = "<mapping>"
    reference: str = ""
    curve: str = DEFAULT_CURVE
    curves: dict[str, Curve] = field(default_factory=dict)
    notes: dict[int, Binding] = field(default_factory=dict)
    controls: dict[int, Binding] = field(default_factory=dict)
    routes: tuple[Route, ...] = ()
    drums_out: dict[str, int] = field(default_factory=lambda: dict(DEFAULT_DRUMS_OUT))
    drums_out_channel: int = DEFAULT_DRUMS_OUT_CHANNEL

    def bindings(self) -> list[Binding]:
        """Every binding of the mapping, general and per route."""
        out = [*self.notes.values(), *self.controls.values()]
        for route in self.routes:
            out += [*route.notes.values(), *route.controls.values()]
        return out

    def _matching(self, event: MidiEvent) -> list[Route]:
        """The routes ``event`` matches, most specific first (file order among equals)."""
        routes = [r for r in self.routes if r.matches(event)]
        return sorted(routes, key=lambda r: -r.specificity)  # sorted() is stable

    def lion(self, event: MidiEvent) -> int:
        """The lion ``event`` drives: that of the most specific route it matches, else 0."""
        routes = self._matching(event)
        return routes[0].lion if routes else 0

    def midi_offset(self, event: MidiEvent) -> float | None:
        """How late ``event`` arrived, seconds, as the most specific matching route that
        says (``midi_offset_ms``) gives it; None when none does."""
        offsets = [r.midi_offset_s for r in self._matching(event) if r.midi_offset_s is not None]
        return offsets[0] if offsets else None

    def note(self, event: MidiEvent) -> Binding | None:
        """The binding a note-on triggers (None for anything else, a note-off included):
        the most specific matching route's binding of the note, else the general one."""
        if event.type != "note_on" or event.velocity <= 0:
            return None
        for route in self._matching(event):
            if event.note in route.notes:
                return route.notes[event.note]
        return self.notes.get(event.note)

    def control(self, event: MidiEvent) -> Binding | None:
        """The binding a control change sets, chosen like :meth:`note`'s."""
        if event.type != "control_change":
            return None
        for route in self._matching(event):
            if event.control in route.controls:
                return route.controls[event.control]
        return self.controls.get(event.control)

    def exaggeration(self, binding: Binding, velocity: int) -> float:
        """The exaggeration 0..1 a note-on of ``velocity`` gives ``binding``'s action."""
        curve: str | Curve = self.curves.get(binding.curve, binding.curve)
        return velocity_exaggeration(curve, velocity)


# ---------------------------------------------------------------- parsing a command text


def parse_command(
    text: str,
    on: Input,
    *,
    curve: str = DEFAULT_CURVE,
    curves: tuple[str, ...] = BUILTIN_CURVES,
) -> Binding:
    """Parse the command ``text`` bound on a note or a controller (``on``); ``curve`` is
    the mapping's default velocity curve and ``curves`` the names a ``curve=`` may give.
    Raises :class:`CommandError` with the reason."""
    words = text.split()
    if not words:
        raise CommandError(f"empty command (known {on} commands: {_known(on)})")
    name = words[0].lower()
    spec = COMMANDS.get(name)
    if spec is None:
        raise CommandError(f"unknown command {words[0]!r} (known {on} commands: {_known(on)})")
    if spec.input != on:
        if spec.input == "note":
            reason = f"{name!r} is played on a note: bind it under notes, not controls"
        else:
            reason = f"{name!r} needs a controller's value: bind it under controls, not notes"
        raise CommandError(reason)
    parsed = _Parsed(curve=curve)
    if any(a.kind == "file" for a in spec.args):
        rest = text.strip()[len(words[0]) :].strip()
        if not rest:
            raise CommandError(f"FILE: missing ({_usage(spec)})")
        parsed.file = rest
    else:
        for option in (w for w in words[1:] if "=" in w):
            parsed.curve = _option(option, spec, curves)
        _arguments(spec, [w for w in words[1:] if "=" not in w], parsed)
    return parsed.binding(spec, text.strip())


def _known(on: Input) -> str:
    return ", ".join(command_names(on))


def _usage(spec: CommandSpec) -> str:
    helps = "; ".join(f"{a.name} {_KIND_HELP[a.kind]}" for a in spec.args)
    return f"usage: {spec.usage}" + (f"; {helps}" if helps else "")


def _option(option: str, spec: CommandSpec, curves: tuple[str, ...]) -> str:
    key, _, value = option.partition("=")
    if key.lower() != "curve":
        raise CommandError(f"unknown option {option!r} (the only option is curve=CURVE)")
    if not spec.velocity:
        raise CommandError(f"{spec.name!r} takes no velocity, so no curve= ({_usage(spec)})")
    if value not in curves:
        raise CommandError(f"unknown curve {value!r} (known: {', '.join(curves)})")
    return value


def _fits(kind: ArgKind, token: str) -> bool:
    if kind in ("form", "duration"):
        return bool(_INT_RE.fullmatch(token))
    if kind in ("facing", "direction"):
        return bool(_WORD_RE.fullmatch(token))
    return kind == "range" and ".." in token


def _arguments(spec: CommandSpec, tokens: list[str], parsed: _Parsed) -> None:
    """Fill ``parsed`` from ``tokens`` by ``spec.args``: an optional argument whose kind
    does not fit the next token is left out (its default applies)."""
    i = 0
    for arg in spec.args:
        if i < len(tokens) and _fits(arg.kind, tokens[i]):
            _convert(arg, tokens[i], spec, parsed)
            i += 1
        elif arg.required:
            found = f"found {tokens[i]!r}" if i < len(tokens) else "missing"
            raise CommandError(f"{arg.name}: {found} ({_usage(spec)})")
    if i < len(tokens):
        if not spec.args:
            raise CommandError(f"{spec.name!r} takes no arguments, found {tokens[i]!r}")
        raise CommandError(f"unexpected argument {tokens[i]!r} ({_usage(spec)})")


def _convert(arg: ArgSpec, token: str, spec: CommandSpec, parsed: _Parsed) -> None:
    bad = CommandError(
        f"{arg.name} must be {_KIND_HELP[arg.kind]}, found {token!r} ({_usage(spec)})"
    )
    word = token.lower()
    if arg.kind == "form":
        parsed.form = int(token)
        if parsed.form not in FORMS:
            raise bad
    elif arg.kind == "duration":
        parsed.duration = int(token)
        if not 1 <= parsed.duration <= MAX_DURATION:
            raise bad
    elif arg.kind == "facing":
        if word not in FACINGS:
            raise bad
        parsed.facing = FACINGS[word]
    elif arg.kind == "direction":
        if word not in DIRECTIONS:
            raise bad
        parsed.direction = word
    else:  # "range"
        match = _RANGE_RE.fullmatch(token)
        if not match:
            raise bad
        parsed.low, parsed.high = float(match.group(1)), float(match.group(2))
        if not (0.0 <= parsed.low <= 1.0 and 0.0 <= parsed.high <= 1.0):
            raise bad


@dataclass
class _Parsed:
    """The arguments of a command text as they are parsed."""

    curve: str
    form: int | None = None
    facing: int | None = None
    duration: int | None = None
    direction: str | None = None
    file: str | None = None
    low: float = 0.0
    high: float = 1.0

    def binding(self, spec: CommandSpec, text: str) -> Binding:
        facing = self.facing
        if spec.name == "gesture" and facing is None and self.form is not None:
            facing = DEFAULT_FACING[self.form]
        return Binding(
            command=spec.name,
            text=text,
            form=self.form,
            facing=facing,
            direction=self.direction,
            file=self.file,
            duration=spec.duration if self.duration is None else self.duration,
            curve=self.curve,
            low=self.low,
            high=self.high,
        )
