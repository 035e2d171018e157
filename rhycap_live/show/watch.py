"""What the show knows of a run, gathered from the frames as they pass (pure, no GL).

The window and the offline renderer only watch: ``observe`` takes each frame the director
made and the hits the conductor saw; nothing here feeds back into the run. From it they read
the ``SceneState`` to draw and the ``Lane`` of sixteenth columns the HUD scrolls.

Times in seconds; floor points ``(x, z)`` metres.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..core.commands import ActionCommand, Command
from ..core.conductor import Conductor, HitRecord
from ..core.director import ActionRecord, Director, Frame
from ..core.forms import GESTURES, STANCES
from ..core.rhythm import sixteenth_seconds

Array = NDArray[np.float64]

#: Sixteenth columns the lane shows behind and ahead of the beat.
LANE_BEHIND, LANE_AHEAD = 8, 24
#: How many messages the HUD keeps, and for how long, seconds.
MESSAGES, MESSAGE_SECONDS = 5, 8.0


@dataclass(frozen=True)
class LaneItem:
    """Something on the lane: ``t`` seconds, ``row`` (``hit``, ``stance``, ``gesture``,
    ``ahead``), a ``label`` and, for actions, its ``length`` in seconds; for a hit,
    ``grid_t`` the line it fell nearest and whether it was mapped."""

    t: float
    row: str
    label: str
    length: float = 0.0
    grid_t: float | None = None
    mapped: bool = True


@dataclass(frozen=True)
class Status:
    """The HUD's top line: tempo and what sets it, where the beat is, MIDI ports."""

    tempo_bpm: float
    tempo_source: str
    line: int
    clock: str
    ports: tuple[tuple[str, str], ...] = ()
    #: An Ableton Link session's state (``link: 2 peers``), "" without ``--link``.
    link: str = ""

    @property
    def position(self) -> str:
        """``bar:beat:sixteenth``, 1-based, 16 sixteenths a bar."""
        line = max(self.line, 0)
        return f"{line // 16 + 1}:{line % 16 // 4 + 1}:{line % 4 + 1}"


def action_name(kind: str, code: str) -> str:
    """The form's name of a four-digit action code (``"3134"`` -> ``cat stance``)."""
    forms = STANCES if kind == "stance" else GESTURES
    form = forms.get(int(code[0]))
    return form.name if form is not None else code


@dataclass
class Watch:
    """The run as seen so far.

    Args:
        director: the run's director (read: its body, its queued commands for the lane).
        conductor: the run's conductor (read: tempo, grid, messages).
        ports: a function giving each MIDI port's ``(name, state)`` (live only).
    """

    director: Director
    conductor: Conductor
    ports: Callable[[], Sequence[tuple[str, str]]] = lambda: ()
    t: float = 0.0
    frame: Frame | None = None
    goals: dict[int, tuple[float, float]] = field(default_factory=dict)
    paths: dict[int, Array] = field(default_factory=dict)
    hits: deque[HitRecord] = field(default_factory=lambda: deque(maxlen=256))
    actions: deque[ActionRecord] = field(default_factory=lambda: deque(maxlen=256))
    messages: deque[tuple[float, str]] = field(default_factory=lambda: deque(maxlen=MESSAGES))
    current: dict[tuple[int, str], ActionRecord] = field(default_factory=dict)
    _messages_read: int = 0

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        """Take the frame the director just made and the hits that came before it."""
        self.frame = frame
        self.t = frame.t
        self.hits.extend(hits)
        for plan in frame.plans:
            self.goals[plan.lion] = plan.goal
            if plan.path is None:
                self.paths.pop(plan.lion, None)
                self.say(frame.t, f"lion {plan.lion}: no way to the goal: {plan.reason}")
            else:
                self.paths[plan.lion] = np.asarray(plan.path, np.float64)
        for action in frame.actions:
            self.actions.append(action)
            if action.dancer % 2 == 0:  # what the lion does is what its head dancer does
                self.current[(action.dancer // 2, action.kind)] = action
        for message in self.conductor.messages.since(self._messages_read):
            self.say(frame.t, message)
        self._messages_read = self.conductor.messages.told

    def say(self, t: float, text: str) -> None:
        """Show ``text`` on screen for a while (a refusal, a file error, a port event)."""
        if not self.messages or self.messages[-1][1] != text:
            self.messages.append((t, text))

    def shown_messages(self) -> list[str]:
        """The messages still on screen at the current time, oldest first."""
        return [m for t, m in self.messages if self.t - t < MESSAGE_SECONDS]

    def names(self, lion: int) -> tuple[str, str]:
        """The stance and gesture lion ``lion`` is doing now (or last did)."""
        out = []
        for kind in ("stance", "gesture"):
            record = self.current.get((lion, kind))
            out.append("-" if record is None else action_name(kind, record.code))
        return out[0], out[1]

    # -- the HUD's numbers ---------------------------------------------------------------

    def status(self) -> Status:
        t, c = self.t, self.conductor
        line, line_t = c.grid.nearest_line(t)
        if line_t > t + 1e-9:  # the beat shown is the last line passed, not the next one
            line -= 1
        link = "" if c.link is None else c.link.status()
        return Status(c.bpm(t), c.tempo_source, line, c.clock.status(t), tuple(self.ports()), link)

    def line_time(self, line: int) -> float:
        """When sixteenth line ``line`` falls, seconds (on the conductor's grid)."""
        return self.conductor.line_time(line)

    def sixteenth(self) -> float:
        """The length of a sixteenth now, seconds."""
        return sixteenth_seconds(self.conductor.bpm(self.t))

    def lane(self, lion: int = 0) -> list[LaneItem]:
        """What the lane shows for ``lion``: hits and actions within ``LANE_BEHIND`` columns
        behind now, and the commands queued up to ``LANE_AHEAD`` columns ahead."""
        six = self.sixteenth()
        t0, t1 = self.t - LANE_BEHIND * six, self.t + LANE_AHEAD * six
        items = [
            LaneItem(
                h.t,
                "hit",
                h.command or f"note {h.note}",
                grid_t=h.grid_t,
                mapped=h.command is not None,
            )
            for h in self.hits
            if t0 <= h.t <= t1
        ]
        items += [
            LaneItem(a.t_start, a.kind, a.code, a.t_end - a.t_start)
            for a in self.actions
            if a.dancer == 2 * lion and a.t_end >= t0 and a.t_start <= t1
        ]
        items += [_ahead(c) for c in self.director.upcoming(t1) if c.lion == lion and c.t >= self.t]
        return items


def _ahead(c: Command) -> LaneItem:
    if isinstance(c, ActionCommand):
        return LaneItem(c.t, "ahead", f"{c.kind[0]}{c.code.text}", c.seconds)
    return LaneItem(c.t, "ahead", "goal")
