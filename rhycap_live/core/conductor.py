"""The conductor: MIDI events in, timed director commands out (mapping, grid, quantiser).

One conductor serves a live kit and a replayed recording alike; only the clock that stamps
the events differs. ``feed(event)`` takes each event in time order; ``due(t)`` hands over
the commands whose start has come by ``t`` (actions wait in the quantiser until then, so a
newer hit can still replace a waiting one; a mapped hit's accent, ``core.accent``, comes
with the next ``due`` at the hit's own time). Pure and deterministic: times come in with
the events.

The grid is the MIDI clock while one runs, else an Ableton Link session's grid when the show
follows one (``follow_link``), else a free grid at the tempo of ``--tempo``, a
play, a recording's tempo map or tap tempo (``tempo_source`` says which). A recording's
tempo map (``follow_tempo_map``) holds like a running clock: taps and the tempo keys do not
move it (they say so once in ``messages``); a clock in the file still wins over it. While
Link holds the grid a tempo we set (a tap, the tempo keys) is proposed to the session.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from collections.abc import Mapping as MappingABC
from dataclasses import dataclass, field

from . import accent as ac
from .commands import (
    AccentCommand,
    ActionCommand,
    Command,
    GoalCommand,
    PlaySettings,
    play_commands,
)
from .events import MidiEvent
from .link_grid import LinkGrid, LinkSample
from .mapping import Binding, Mapping, accent_kind
from .quantiser import Quantiser, Scheduled
from .remote import InputEvent, Level, Point, RemoteCommand
from .rhythm import sixteenth_seconds
from .script import ActionCode, ActionKind, Play
from .tempo import ClockFollower, FreeGrid, TapTempo

#: Sixteenths in a bar (phrases start on the next bar line).
BAR = 16
#: How many of its messages the conductor keeps (the screen shows a few; a long show must
#: not grow by one for every unrouted hit).
MESSAGES_KEPT = 64


@dataclass(frozen=True)
class HitRecord:
    """A note-on as the trace reports it: what it was mapped to (``command`` None when the
    mapping has nothing for it) and the grid line it fell nearest (``grid_t``); or a
    remote command (``source`` ``osc``: ``command`` its text, for ``lion``; no channel or
    note)."""

    t: float
    port: str
    channel: int
    note: int
    velocity: int
    command: str | None
    grid_t: float | None
    source: str = "midi"
    lion: int | None = None


@dataclass
class LionState:
    """What the drummer has set for one lion: the stance form of the next steps, the next
    stance leg, a pending accent, the run-time exaggeration and timing, and the size of
    the hits' accents (``accent_level`` 0..1, 0 off) and the side the next one leans to."""

    form: int = 1
    right_next: bool = True
    accent: bool = False
    ex: float = 0.5
    timing: float = 0.5
    accent_level: float = ac.DEFAULT_LEVEL
    accent_left: bool = True


@dataclass
class _Slot:
    quantiser: Quantiser = field(default_factory=Quantiser)
    pending: dict[tuple[float, float, int], tuple[ActionCode, float, float, str]] = field(
        default_factory=dict
    )


class MessageLog:
    """Messages for the screen, oldest first: the newest ``keep`` are kept, ``told`` counts
    every one ever appended, so each reader (the terminal, the window) keeps its own place
    in that count (``since``)."""

    def __init__(self, keep: int = MESSAGES_KEPT) -> None:
        self._kept: deque[str] = deque(maxlen=keep)
        self.told = 0

    def append(self, message: str) -> None:
        self._kept.append(message)
        self.told += 1

    def since(self, told: int) -> list[str]:
        """The messages appended after the first ``told`` (those still kept)."""
        new = min(self.told - told, len(self._kept))
        return list(self._kept)[len(self._kept) - new :] if new > 0 else []

    def clear(self) -> None:
        self._kept.clear()

    def __iter__(self) -> Iterator[str]:
        return iter(self._kept)

    def __len__(self) -> int:
        return len(self._kept)


class Conductor:
    """Maps and quantises MIDI events into commands for a troupe of ``lions``.

    Args:
        mapping: notes and controllers -> commands, and routes to lions.
        lions: how many lions the director runs (routes to others are ignored).
        bpm: the free grid's tempo until a clock or taps say otherwise.
        tempo_source: what ``bpm`` came from (``fixed``, ``play``, ``file``).
        phrases: play files a ``phrase`` pad may start, loaded by the caller (a file that
            failed to load maps to its error message, reported when the pad is hit).
        accent: the size of every lion's hit accents, 0 (off) .. 1 (None: the default).
    """

    def __init__(
        self,
        mapping: Mapping,
        lions: int,
        bpm: float,
        tempo_source: str = "fixed",
        phrases: MappingABC[str, Play | str] | None = None,
        accent: float | None = None,
    ) -> None:
        self.mapping = mapping
        self.lions = lions
        self.clock = ClockFollower(default_bpm=bpm)
        self.free = FreeGrid(bpm)
        self.taps = TapTempo()
        self.tempo_source = tempo_source
        self.phrases = dict(phrases or {})
        level = ac.DEFAULT_LEVEL if accent is None else min(max(accent, 0.0), 1.0)
        self.state = [LionState(accent_level=level) for _ in range(lions)]
        self._slots: dict[tuple[int, ActionKind], _Slot] = {}
        self._ready: list[Command] = []
        #: Messages for the screen (a missing phrase, an unrouted lion), oldest first; the
        #: newest ``MESSAGES_KEPT``: each reader keeps its own place (``messages.since``).
        self.messages = MessageLog()
        #: When each lion's current action of a kind ends (the director's, set by the
        #: caller; a play or phrase under the pads keeps a hit waiting until then).
        self.busy: Callable[[int, ActionKind], float] = lambda lion, kind: -math.inf
        #: The tempo map ``(t, bpm)`` the free grid follows (a recording's), if any.
        self.tempo_map: tuple[tuple[float, float], ...] = ()
        self._told: set[str] = set()
        self._map_holds = ""
        #: The Link session's grid when the show follows one (``follow_link``).
        self.link: LinkGrid | None = None

    # -- the grid ----------------------------------------------------------------------

    @property
    def grid(self) -> ClockFollower | LinkGrid | FreeGrid:
        """The clock while it runs (or holds after a loss), else Link's grid when the show
        follows a session, else the free grid."""
        if self.clock.running:
            return self.clock
        return self.free if self.link is None else self.link

    def follow_link(self, sample: LinkSample) -> None:
        """Take what the edge read of the Link session (``LinkGrid.feed``); from the first
        sample on Link holds the grid whenever no MIDI clock runs."""
        if self.link is None:
            raise ValueError("follow_link needs a LinkGrid in Conductor.link")
        self.link.feed(sample)
        if not self.clock.running:
            self.tempo_source = "link"

    def bpm(self, t: float) -> float:
        return self.grid.bpm(t)

    def tempo_since(self, t: float) -> float:
        """When the tempo in force at ``t`` began, seconds: the free grid's (or Link's) last
        change (a tap's time, not the frame's), or ``t`` itself while a clock runs."""
        if self.clock.running:
            return t
        return (self.free if self.link is None else self.link).changed_at(t)

    def set_tempo(self, t: float, bpm: float, source: str) -> None:
        """A new tempo from ``t`` (the ``+``/``-`` keys, a tap): proposed to the Link session
        while it holds the grid, else the free grid's; ignored, with a message the first
        time, while a tempo map holds the grid."""
        if self.tempo_map:
            self.tell(f"tempo change ignored: {self._map_holds}")
            return
        if self.link is not None and not self.clock.running:
            self.link.propose(t, bpm)
            return
        self.free.set_tempo(t, bpm)
        self.tempo_source = source

    def follow_tempo_map(self, tempos: Sequence[tuple[float, float]], source: str) -> None:
        """The free grid follows ``tempos`` ``(t seconds, bpm)`` (a recording's tempo map, in
        time order; ``source`` names it, e.g. ``file``) and keeps it: from now on taps and
        the tempo keys leave it alone, as they leave a running MIDI clock."""
        for t, bpm in tempos:
            self.free.set_tempo(t, bpm)
        self.tempo_map = tuple(tempos)
        self.tempo_source = source
        self._map_holds = f"the {source}'s tempo map sets the grid"

    def tell(self, message: str) -> None:
        """Add ``message`` to ``messages`` unless it was told already."""
        if message not in self._told:
            self._told.add(message)
            self.messages.append(message)

    # -- input -------------------------------------------------------------------------

    def feed(self, event: InputEvent) -> HitRecord | None:
        """Take one event; returns the hit record of a note-on or a remote command (None
        for anything else)."""
        if isinstance(event, RemoteCommand):
            return self._remote(event)
        if event.type in ("clock", "start", "stop", "continue", "songpos"):
            self.clock.feed(event)
            if self.clock.running:
                self.tempo_source = "clock"
            return None
        if event.type == "control_change":
            self._control(event)
            return None
        if event.type != "note_on":
            return None  # note-offs, SysEx, active sensing...: nothing for the lion
        binding = self.mapping.note(event)
        _, grid_t = self.grid.nearest_line(event.t)
        if binding is not None:
            lion = self.mapping.lion(event)
            if 0 <= lion < self.lions:
                self._note(event, binding, lion)
            else:
                self.messages.append(f"{binding.text}: no lion {lion} in this troupe")
        return HitRecord(
            event.t,
            event.port,
            event.channel,
            event.note,
            event.velocity,
            None if binding is None else binding.text,
            grid_t,
        )

    def due(self, t: float) -> list[Command]:
        """Commands whose start has come by ``t`` (in start order)."""
        out, self._ready = self._ready, []
        for (lion, kind), slot in sorted(self._slots.items()):
            for s in slot.quantiser.take_due(t):
                code, ex, timing, source = slot.pending.pop(id_of(s))
                out.append(self._command(lion, kind, code, s, ex, timing, source))
        out.sort(key=lambda c: c.t)
        return out

    def waiting(self, lion: int, kind: ActionKind) -> Scheduled | None:
        """The hit of ``lion`` and ``kind`` waiting for its line or for the dancer, if any."""
        slot = self._slots.get((lion, kind))
        return None if slot is None else slot.quantiser.waiting

    # -- commands ----------------------------------------------------------------------

    def _control(self, event: MidiEvent) -> None:
        binding = self.mapping.control(event)
        if binding is None:
            return
        lion = self.mapping.lion(event)
        if not 0 <= lion < self.lions:
            return
        if binding.command == "timing":
            self.state[lion].timing = binding.level(event.value)
        elif binding.command == "exaggeration":
            self.state[lion].ex = binding.level(event.value)

    def press(
        self,
        t: float,
        binding: Binding,
        lion: int,
        velocity: int = 100,
        source: str = "key",
        port: str = "keyboard",
    ) -> None:
        """A command from the keyboard, the mouse or a remote at ``t`` seconds, taken like a
        pad hit of ``velocity`` bound to ``binding`` (same state, grid and quantiser; its
        commands carry ``source``)."""
        if 0 <= lion < self.lions:
            event = MidiEvent(t, port, "note_on", channel=0, velocity=velocity)
            self._note(event, binding, lion, source)

    def _remote(self, cmd: RemoteCommand) -> HitRecord:
        """A remote command: a pad's taken as ``press`` takes it, a level set, a goal point
        sent; for a lion not in the troupe, a message and nothing else."""
        if not 0 <= cmd.lion < self.lions:
            self.messages.append(f"{cmd.source} {cmd.text}: no lion {cmd.lion} in this troupe")
        elif isinstance(cmd.command, Level):
            self._level(cmd.t, cmd.lion, cmd.command, cmd.source)
        elif isinstance(cmd.command, Point):
            goal = (cmd.command.x, cmd.command.z)
            self._ready.append(GoalCommand(cmd.t, cmd.lion, goal, cmd.source))
        else:
            self.press(cmd.t, cmd.command, cmd.lion, cmd.velocity, cmd.source, cmd.port)
        _, grid_t = self.grid.nearest_line(cmd.t)
        return HitRecord(
            cmd.t, cmd.port, 0, 0, cmd.velocity, cmd.text, grid_t, cmd.source, cmd.lion
        )

    def _level(self, t: float, lion: int, level: Level, source: str) -> None:
        if level.name == "tempo":
            self.set_tempo(t, level.value, source)
        elif level.name == "exaggeration":
            self.state[lion].ex = level.value
        else:
            self.state[lion].timing = level.value

    def send(self, command: Command) -> None:
        """Hand ``command`` (a clicked goal) over with the next ``due``, as it is."""
        self._ready.append(command)

    def _note(self, event: MidiEvent, b: Binding, lion: int, source: str = "midi") -> None:
        state = self.state[lion]
        self._accent(event, b, lion, source)
        if b.command == "step":
            side = 1 if state.right_next else 2
            state.right_next = not state.right_next
            self._action(event, b, lion, "stance", state.form, side, source)
        elif b.command == "gesture":
            self._action(event, b, lion, "gesture", b.form or 1, b.facing or 1, source)
        elif b.command == "stance":
            state.form = b.form or state.form
        elif b.command == "accent":
            state.accent = True
        elif b.command == "tap":
            self._tap(event.t)
        elif b.command == "goal":
            self._ready.append(GoalCommand(event.t, lion, None, source, b.direction))
        elif b.command == "phrase":
            self._phrase(event, b, lion)

    def _accent(self, event: MidiEvent, b: Binding, lion: int, source: str) -> None:
        """The hit's accent, handed over with the next ``due`` at the hit's own time (not
        its grid line); tips and shakes lean to alternate sides."""
        state = self.state[lion]
        cmd = self._accent_command(event, b, lion, state.accent_left, source)
        if cmd is not None:
            state.accent_left = not state.accent_left
            self._ready.append(cmd)

    def _accent_command(
        self, event: MidiEvent, b: Binding, lion: int, left: bool, source: str
    ) -> AccentCommand | None:
        """The accent of a hit on pad ``b`` for ``lion`` (None when it has none): sized by
        the velocity, the lion's level and the pad's ``accent``, shaped by the pad's kind,
        leaning left when ``left``."""
        size = self.state[lion].accent_level * b.accent * ac.velocity_gain(event.velocity)
        if size <= 0.0:
            return None
        decay = ac.decay_seconds(sixteenth_seconds(self.grid.bpm(event.t)))
        kind = ac.kind_index(accent_kind(b))
        return AccentCommand(event.t, lion, kind, size, decay, 1.0 if left else -1.0, source)

    def accents_coming(self, events: Sequence[InputEvent]) -> list[AccentCommand]:
        """The accents ``feed`` would hand over for ``events`` (polled, not fed yet), in the
        order ``due`` would, leaving the conductor as it was: a guess for working the
        accents ahead (``Director.accents_ahead``), right unless something fed before
        them changes the grid or a lion's level."""
        left = {lion: state.accent_left for lion, state in enumerate(self.state)}
        out = []
        for event in events:
            hit = _pad_hit(event, self.mapping)
            if hit is None or not 0 <= hit[2] < self.lions:
                continue
            note, binding, lion, source = hit
            cmd = self._accent_command(note, binding, lion, left[lion], source)
            if cmd is not None:
                left[lion] = not left[lion]
                out.append(cmd)
        out.sort(key=lambda c: c.t)
        return out

    def _tap(self, t: float) -> None:
        """A tap at ``t``: the free grid's tempo from the fourth tap of a count on, unless a
        tempo map (said once) or a running clock holds the grid."""
        if self.tempo_map:
            self.tell(f"tap tempo ignored: {self._map_holds}")
            return
        bpm = self.taps.tap(t)
        if bpm is not None and not self.clock.running:
            self.set_tempo(t, bpm, "tap")

    def _action(
        self,
        event: MidiEvent,
        b: Binding,
        lion: int,
        kind: ActionKind,
        form: int,
        side: int,
        source: str,
    ) -> None:
        state = self.state[lion]
        e = self.mapping.exaggeration(b, event.velocity)
        ex = state.ex
        if state.accent:  # the next action at full exaggeration
            e, ex, state.accent = 1.0, 1.0, False
        digit = min(9, max(0, round(e * 9)))
        code = ActionCode(form, side, digit, b.duration)
        slot = self._slots.setdefault((lion, kind), _Slot())
        scheduled = slot.quantiser.hit(event.t, b.duration, self.grid, self.busy(lion, kind))
        if scheduled.replaced is not None:
            slot.pending.pop(id_of(scheduled.replaced), None)
        slot.pending[id_of(scheduled)] = (code, ex, state.timing, source)

    def _command(
        self,
        lion: int,
        kind: ActionKind,
        code: ActionCode,
        s: Scheduled,
        ex: float,
        timing: float,
        source: str,
    ) -> ActionCommand:
        return ActionCommand(
            t=s.start,
            lion=lion,
            kind=kind,
            code=code,
            tempo_bpm=s.tempo_bpm,
            ex=ex,
            timing=timing,
            source=source,
            length_s=s.length,
        )

    def _phrase(self, event: MidiEvent, b: Binding, lion: int) -> None:
        play = self.phrases.get(b.file or "")
        if not isinstance(play, Play):
            reason = play if isinstance(play, str) else "not loaded"
            self.messages.append(f"{b.text}: {reason}")
            return
        index, _ = self.grid.nearest_line(event.t)
        bar = -(-index // BAR) * BAR
        start = self.line_time(bar)
        settings = PlaySettings(tempo_bpm=self.grid.bpm(event.t))
        self._ready.extend(play_commands(play, start, [lion], settings, source="phrase"))

    def line_time(self, index: int) -> float:
        """When sixteenth line ``index`` falls, seconds (a stopped clock: Link's or the free
        grid's)."""
        time = self.clock.line_time(index) if self.clock.running else None
        if time is None:
            time = (self.free if self.link is None else self.link).line_time(index)
        return time


def _pad_hit(event: InputEvent, mapping: Mapping) -> tuple[MidiEvent, Binding, int, str] | None:
    """What ``event`` hits as a pad (the note-on, its binding, the lion, the source), if
    it hits one: a mapped note-on, or a remote command of a pad's command."""
    if isinstance(event, RemoteCommand):
        if not isinstance(event.command, Binding):
            return None
        note = MidiEvent(event.t, event.port, "note_on", velocity=event.velocity)
        return note, event.command, event.lion, event.source
    binding = mapping.note(event) if event.type == "note_on" else None
    return None if binding is None else (event, binding, mapping.lion(event), "midi")


def id_of(s: Scheduled) -> tuple[float, float, int]:
    """A key that identifies a scheduled hit within its slot."""
    return (s.t, s.start, s.grid_index)
