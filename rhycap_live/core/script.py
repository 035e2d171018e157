"""Play scripts as data: action codes, tracks and whole plays (parsed in ``formats.play``).

Time in a play is counted in sixteenth notes ("columns"), 0-based; seconds come only when a
tempo is applied (see ``core.rhythm``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    from .stage import Stage

ActionKind = Literal["stance", "gesture"]
BEAT_TRACKS: tuple[str, ...] = ("drum", "strike", "gong", "cymbal")

DEFAULT_TEMPO_BPM = 100.0
DEFAULT_EX = 0.5
DEFAULT_TIMING = 0.5


@dataclass(frozen=True)
class ActionCode:
    """A four-digit action code such as ``4164``.

    Attributes:
        form: destination martial form, 1-5 (AS1..AS5 or AG1..AG5).
        side: for stances the stance leg (1 right, 2 left); for gestures the facing
            (1 front, 2 left, 3 right, 4 up, 5 down).
        ex_digit: default exaggeration in tenths, 0-9.
        duration: length of the action in sixteenths, 1-9.
    """

    form: int
    side: int
    ex_digit: int
    duration: int

    @cached_property
    def text(self) -> str:  # (cached: a troupe's every action record names its code)
        return f"{self.form}{self.side}{self.ex_digit}{self.duration}"

    @property
    def default_ex(self) -> float:
        """The script's exaggeration for this action, 0.0-0.9."""
        return self.ex_digit / 10.0


@dataclass(frozen=True)
class ScriptAction:
    """An action code placed at a 0-based sixteenth ``column`` of a track."""

    column: int
    code: ActionCode


@dataclass(frozen=True)
class BeatHit:
    """One sound of a beat track: starts at ``column``, sounds for ``length`` sixteenths."""

    column: int
    length: int
    muted: bool


@dataclass(frozen=True)
class Play:
    """A parsed play script.

    Attributes:
        title: the play's title.
        tempo_bpm: quarter notes per minute.
        ex: run-time exaggeration R, 0..1.
        timing: run-time timing R, 0..1.
        columns: length of every track in sixteenths.
        stance, gesture: the action tracks, in column order.
        beats: beat track name -> its hits, for the tracks the play has.
        source: where the play came from (a file path), for messages.
        stage: the play's own ``[stage]`` table, if it has one.
    """

    title: str
    tempo_bpm: float
    ex: float
    timing: float
    columns: int
    stance: tuple[ScriptAction, ...]
    gesture: tuple[ScriptAction, ...]
    beats: dict[str, tuple[BeatHit, ...]] = field(default_factory=dict)
    source: str = "<play>"
    stage: Stage | None = None
