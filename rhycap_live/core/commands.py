"""Timed commands: everything that can happen to the troupe, stamped with its time.

A play script, a recorded MIDI file, a live drum kit and the keyboard all produce these;
only the clock that stamps them differs. Times are seconds from the start of the run.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .rhythm import action_seconds, sixteenth_seconds
from .script import ActionCode, ActionKind, Play


@dataclass(frozen=True)
class ActionCommand:
    """Start a stance or gesture action on lion ``lion`` at time ``t`` seconds.

    Attributes:
        tempo_bpm: the tempo the action's duration is counted in.
        ex: run-time exaggeration R (0..1) applied to the code's own value.
        timing: run-time timing R (0..1).
        source: who issued it (``play``, ``midi``, ``key``, ``finale``).
        length_s: how long the action really lasts, seconds, when it differs from the code's
            duration at the tempo (a late hit is compressed to end on its grid line).
    """

    t: float
    lion: int
    kind: ActionKind
    code: ActionCode
    tempo_bpm: float
    ex: float
    timing: float
    source: str = "play"
    length_s: float | None = None

    @property
    def seconds(self) -> float:
        """The action's length in seconds."""
        if self.length_s is not None:
            return self.length_s
        return action_seconds(self.code.duration, self.tempo_bpm)


@dataclass(frozen=True)
class PlaySettings:
    """Run-time overrides of a play's own tempo, exaggeration and timing (None keeps it)."""

    tempo_bpm: float | None = None
    ex: float | None = None
    timing: float | None = None
    #: ``--accent``: how big the drum hits' accents are, 0 (off) .. 1 (None: the default).
    accent: float | None = None


def play_seconds(play: Play, settings: PlaySettings) -> float:
    """Length of ``play`` in seconds under ``settings``."""
    return play.columns * sixteenth_seconds(settings.tempo_bpm or play.tempo_bpm)


def play_commands(
    play: Play,
    start: float,
    lions: Iterable[int],
    settings: PlaySettings,
    source: str = "play",
) -> list[ActionCommand]:
    """The action commands of ``play`` started at ``start`` seconds for each of ``lions``
    (``source`` says who started it: ``play``, or ``phrase`` for a drum pad)."""
    tempo = settings.tempo_bpm or play.tempo_bpm
    ex = play.ex if settings.ex is None else settings.ex
    timing = play.timing if settings.timing is None else settings.timing
    step = sixteenth_seconds(tempo)
    out: list[ActionCommand] = []
    for lion in lions:
        for kind, track in (("stance", play.stance), ("gesture", play.gesture)):
            for action in track:
                out.append(
                    ActionCommand(
                        t=start + action.column * step,
                        lion=lion,
                        kind=kind,  # type: ignore[arg-type]
                        code=action.code,
                        tempo_bpm=tempo,
                        ex=ex,
                        timing=timing,
                        source=source,
                    )
                )
    return out


def script_commands(
    plays: Iterable[Play], lions: Iterable[int], settings: PlaySettings
) -> tuple[list[ActionCommand], float]:
    """Commands of a listing of plays run one after another (the paper's script mode), and
    the total length in seconds."""
    lion_list = list(lions)
    t = 0.0
    out: list[ActionCommand] = []
    for play in plays:
        out.extend(play_commands(play, t, lion_list, settings))
        t += play_seconds(play, settings)
    return out, t


@dataclass(frozen=True)
class GoalCommand:
    """Send lion ``lion`` towards ``goal (x, z)`` metres from time ``t`` seconds (a stage's
    goal key, a mouse click), or, with ``goal`` None, in a ``direction`` relative to where
    it stands and faces (a drum pad: ``left``, ``right``, ``ahead``, ``home``)."""

    t: float
    lion: int
    goal: tuple[float, float] | None
    source: str = "stage"
    direction: str | None = None


@dataclass(frozen=True)
class AccentCommand:
    """A hit's accent on lion ``lion`` from time ``t`` seconds (the hit's own time, not
    its grid line): ``kind`` an index of ``core.accent.KINDS``, ``amplitude`` 0..1,
    lasting ``decay`` seconds; ``sign`` -1 mirrors it (left/right)."""

    t: float
    lion: int
    kind: int
    amplitude: float
    decay: float
    sign: float = 1.0
    source: str = "midi"


Command = ActionCommand | GoalCommand | AccentCommand


def beats_to_seconds(plays: Iterable[Play], settings: PlaySettings, beat: float) -> float:
    """Seconds from the start of a listing of plays at which ``beat`` quarter notes have
    passed (each play counts at its own tempo; past the last, its tempo goes on)."""
    t = 0.0
    remaining = beat
    tempo = settings.tempo_bpm or 100.0
    for play in plays:
        tempo = settings.tempo_bpm or play.tempo_bpm
        quarters = play.columns / 4.0
        if remaining <= quarters:
            return t + remaining * 60.0 / tempo
        remaining -= quarters
        t += quarters * 60.0 / tempo
    return t + remaining * 60.0 / tempo
