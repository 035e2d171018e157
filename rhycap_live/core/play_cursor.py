"""A play under the pads in a live show: its columns on the live grid.

Column ``c`` of the play starts on grid line ``c``: with MIDI clock running, line 0 is the
first clock after Start and a Song Position Pointer moves the play with it; without clock,
line 0 is the start of the show; following Ableton Link, line 0 is a Link bar (``core.link_grid``:
the session's next bar, or with start/stop sync the bar its transport started on, the play
waiting while the session is stopped). A Start (the line index going back) plays it again from
the top. Its actions go to the director, its beat tracks (for ``--drums-out``) become MIDI
messages on the same lines. Pure: the grid and the time come in.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Generic, TypeVar

from .commands import ActionCommand, PlaySettings
from .drum_notes import hit_sound
from .link_grid import LinkGrid
from .script import ActionKind, Play, ScriptAction
from .tempo import ClockFollower, FreeGrid

T = TypeVar("T")
#: The grids a live show's conductor may hold (``Conductor.grid``).
LiveGrid = ClockFollower | LinkGrid | FreeGrid
#: A jump of more lines than this (forward) is a move of the song position, not a slow frame.
JUMP = 8


class _Column(Generic[T]):
    """Items at columns, handed over as the grid's line passes them."""

    def __init__(self, items: list[tuple[int, T]]) -> None:
        self.items = sorted(items, key=lambda x: x[0])
        self.next = 0
        self.last: int | None = None

    def passed(self, line: int) -> list[tuple[int, T]]:
        if self.last is None or line < self.last or line > self.last + JUMP:
            # the first look, Start again, or the song position moved: from this line on
            self.next = 0
            while self.next < len(self.items) and self.items[self.next][0] < line:
                self.next += 1
        self.last = line
        out = []
        while self.next < len(self.items) and self.items[self.next][0] <= line:
            out.append(self.items[self.next])
            self.next += 1
        return out


class PlayCursor:
    """Hands over the play's actions (and beat sounds) as their grid lines come."""

    def __init__(self, play: Play, lions: int, settings: PlaySettings) -> None:
        self.play = play
        self.lions = lions
        self.settings = settings
        actions: list[tuple[int, tuple[ActionKind, ScriptAction]]] = [
            (a.column, ("stance", a)) for a in play.stance
        ] + [(a.column, ("gesture", a)) for a in play.gesture]
        self._actions = _Column(actions)
        self._beats = _Column(
            [(h.column, (track, h)) for track, hits in play.beats.items() for h in hits]
        )

    @staticmethod
    def _line(grid: LiveGrid, t: float) -> tuple[int, float]:
        line, line_t = grid.nearest_line(t)
        return (line - 1, line_t) if line_t > t else (line, line_t)

    def due(self, grid: LiveGrid, t: float) -> list[ActionCommand]:
        """The actions whose line has come by ``t`` (none while a Link session's transport
        is stopped under start/stop sync)."""
        if isinstance(grid, LinkGrid) and grid.waiting:
            return []
        line, line_t = self._line(grid, t)
        ex = self.play.ex if self.settings.ex is None else self.settings.ex
        timing = self.play.timing if self.settings.timing is None else self.settings.timing
        out: list[ActionCommand] = []
        for column, (kind, action) in self._actions.passed(line):
            start = grid.line_time(column)
            when = line_t if start is None else start
            for lion in range(self.lions):
                out.append(
                    ActionCommand(when, lion, kind, action.code, grid.bpm(t), ex, timing, "play")
                )
        return out

    def sounds(
        self, grid: LiveGrid, t: float, notes: Mapping[str, int], channel: int
    ) -> list[tuple[float, tuple[int, ...]]]:
        """Note-ons (now) and note-offs (after each hit's sustain) of the beat hits whose
        line has come by ``t``, as ``(t, bytes)``."""
        if isinstance(grid, LinkGrid) and grid.waiting:
            return []
        line, _ = self._line(grid, t)
        step = grid.sixteenth(t)
        out: list[tuple[float, tuple[int, ...]]] = []
        for _, (track, hit) in self._beats.passed(line):
            note = notes.get(track)
            if note is None:
                continue
            velocity, length = hit_sound(hit, step)
            out.append((t, (0x90 | (channel - 1), note, velocity)))
            out.append((t + length, (0x80 | (channel - 1), note, 0)))
        return out
