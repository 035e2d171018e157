"""``rhycap-live score``: how musical a run's dance is, from its trace (``docs/score.md``).

Wiring only: the trace is read by ``formats.trace_reader``, the measures are
``core.score``'s, and the music beats of a play run are the beat tracks' hit times exactly as
``show.soundtrack.play_sounds`` sounds them (the plays named in the trace's header, loaded
again). This module picks the music, the grid anchors and the actions, and reports.

- **music**: a play run's beat tracks (the header names its plays); else a replay's (or a
  live run's) mapped hits, the hit lines with a command, at the time they sounded.
  ``music="plays"`` or ``"hits"`` asks for one; ``"auto"`` takes the plays when the header
  names any (keys pressed in a play's window are not its music).
- **the grid**: sixteenth lines at each action's own ``tempo_bpm``, through the latest grid
  anchor before its accent: the start of each play, the ``grid_t`` of every hit, and 0.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .core import score
from .core.commands import PlaySettings, play_seconds
from .core.rhythm import sixteenth_seconds
from .core.script import Play
from .formats import bundled
from .formats.errors import UserInputError
from .formats.play import load_play
from .formats.trace_reader import RunTrace, TraceError, read_run

Array = NDArray[np.float64]

MUSIC_CHOICES = ("auto", "plays", "hits")
#: Times closer than this are one music beat (two tracks struck together), seconds.
SAME_BEAT_S = 1e-6


@dataclass(frozen=True)
class Score:
    """The measures of one run (times in seconds, speeds in m/s)."""

    trace: str
    frames: int
    fps: float
    seconds: float
    music: str
    music_beats: int
    motion_beats: int
    beat_alignment: float
    beat_alignment_chance: float
    beat_distance_median_s: float
    actions: int
    actions_on_grid: int
    actions_unknown: int
    on_grid_share: float
    foot_skate_mean_mps: float
    foot_skate_max_mps: float
    planted_share: float
    clamped_frames: int
    clamped_share: float

    def as_json(self) -> dict[str, Any]:
        """The numbers as a JSON object (NaN as null)."""
        return {k: None if isinstance(v, float) and math.isnan(v) else v
                for k, v in asdict(self).items()}  # fmt: skip

    def lines(self) -> list[str]:
        """The report ``rhycap-live score`` prints."""
        music = "the plays' beat tracks" if self.music == "plays" else "the mapped hits"
        skate = (
            "no foot planted"
            if math.isnan(self.foot_skate_mean_mps)
            else f"{self.foot_skate_mean_mps:.3f} m/s mean, {self.foot_skate_max_mps:.3f} m/s"
            f" worst, while planted ({self.planted_share:.0%} of foot-frames planted)"
        )
        unknown = (
            f"; {self.actions_unknown} of unknown shape left out" if self.actions_unknown else ""
        )
        return [
            f"score: {self.trace}: {self.frames} frames at {self.fps:g} fps ({self.seconds:.2f} s);"
            f" music: {music}, {self.music_beats} beats",
            f"  beat alignment    {_num(self.beat_alignment)}   (sigma 50 ms; {self.motion_beats}"
            f" motion beats; by chance {_num(self.beat_alignment_chance)};"
            f" median distance {_ms(self.beat_distance_median_s)})",
            f"  accents on grid   {_num(self.on_grid_share)}   ({self.actions_on_grid} of"
            f" {self.actions} actions' landing or apex within 10 ms of a sixteenth line{unknown})",
            f"  foot skating      {skate}",
            f"  clamped frames    {_num(self.clamped_share)}   ({self.clamped_frames} of"
            f" {self.frames} frames had a limb target out of reach)",
        ]


def _num(x: float) -> str:
    return "  -  " if math.isnan(x) else f"{x:.3f}"


def _ms(x: float) -> str:
    return "-" if math.isnan(x) else f"{x * 1e3:.1f} ms"


# ---------------------------------------------------------------- music


def header_plays(run: RunTrace) -> list[Play]:
    """The plays the header names (``plays[].source``), loaded again and checked against
    the header's tempo and columns (a play edited since the run no longer matches it)."""
    out = []
    for entry in run.header.get("plays") or []:
        source = entry.get("source") if isinstance(entry, dict) else None
        if not isinstance(source, str):
            raise TraceError(str(run.path), "line 1", "a play in the header has no 'source'")
        try:
            play = load_play(bundled.resolve(bundled.PLAY, Path(source)))
        except UserInputError as err:
            raise TraceError(
                str(run.path), "line 1", f"the play it names cannot be read: {err}"
            ) from None
        if play.columns != entry.get("columns") or play.tempo_bpm != entry.get("tempo_bpm"):
            raise TraceError(
                str(run.path), "line 1", f"the play {source} has changed since the run"
            )
        out.append(play)
    return out


def run_settings(run: RunTrace, plays: list[Play]) -> PlaySettings:
    """The ``--tempo`` a play run was made with (the header keeps each play's own tempo):
    each play's tempo in force is that of the first play action at or after its start; when
    they all differ from the plays' own, they are one ``--tempo``."""
    starts = sorted((a.t_start, a.tempo_bpm) for a in run.actions if a.source == "play")
    t, tempos = 0.0, []
    for play in plays:
        tempo = next((bpm for when, bpm in starts if when >= t - 1e-5), play.tempo_bpm)
        tempos.append(tempo)
        t += play.columns * sixteenth_seconds(tempo)
    if all(tempo == play.tempo_bpm for tempo, play in zip(tempos, plays, strict=True)):
        return PlaySettings()
    if len(set(tempos)) == 1:
        return PlaySettings(tempo_bpm=tempos[0])
    raise TraceError(
        str(run.path), "", "its play actions' tempos match neither the plays' nor one --tempo"
    )


def _unique(times: Array) -> Array:
    t = np.sort(np.asarray(times, dtype=np.float64))
    if t.size == 0:
        return t
    keep = np.concatenate(([True], np.diff(t) > SAME_BEAT_S))
    out: Array = t[keep]
    return out


def play_beats(plays: list[Play], settings: PlaySettings) -> Array:
    """Times ``(M,)`` of the beat tracks' hits (all tracks, ``B`` and ``M`` alike; tracks
    struck together are one beat), as ``show.soundtrack.play_sounds`` sounds them."""
    from .show.soundtrack import play_sounds  # numpy only; the show package draws nothing

    return _unique(np.array([s.t for s in play_sounds(plays, settings)]))


def play_starts(plays: list[Play], settings: PlaySettings) -> Array:
    """When each play starts ``(P,)``, seconds (one after another, as ``script_commands``)."""
    lengths = [play_seconds(p, settings) for p in plays]
    return np.concatenate(([0.0], np.cumsum(lengths)[:-1])) if plays else np.zeros(0)


# ---------------------------------------------------------------- the measures


def score_run(run: RunTrace, music: str = "auto") -> Score:
    """Every measure of ``run`` (see the module's docstring for the music and the grid)."""
    if music not in MUSIC_CHOICES:
        raise ValueError(f"music must be one of {MUSIC_CHOICES}, got {music!r}")
    plays = header_plays(run)
    settings = run_settings(run, plays)
    hit_times = np.array([h.t for h in run.hits if h.command is not None])
    use = ("plays" if plays else "hits") if music == "auto" else music
    if use == "plays" and not plays:
        raise TraceError(str(run.path), "", "it names no plays (a replay: score its hits)")
    first, last = float(run.times[0]), float(run.times[-1])
    beats = play_beats(plays, settings) if use == "plays" else _unique(hit_times)
    beats = beats[(beats >= first - SAME_BEAT_S) & (beats <= last + SAME_BEAT_S)]

    speeds, at = score.segment_speeds(run.times, run.joints)
    motion = score.motion_beats(speeds, at)
    distances = score.nearest_distances(beats, motion)
    duration = max(last - first, 1e-9)

    accents = _accents(run, np.concatenate(([0.0], play_starts(plays, settings))))
    names = run.joint_names
    ankles = run.joints[:, :, [names.index("l_ankle"), names.index("r_ankle")]]
    skate = score.foot_skate(run.times, ankles)
    clamped = int(run.clamped.sum())
    return Score(
        trace=str(run.path),
        frames=int(run.times.size),
        fps=float(run.header["fps"]),
        seconds=duration,
        music=use,
        music_beats=int(beats.size),
        motion_beats=int(motion.size),
        beat_alignment=score.beat_alignment(beats, motion),
        beat_alignment_chance=score.chance_alignment(motion.size / duration),
        beat_distance_median_s=float(np.median(distances)) if beats.size else math.nan,
        actions=accents[0],
        actions_on_grid=accents[1],
        actions_unknown=accents[2],
        on_grid_share=accents[1] / accents[0] if accents[0] else math.nan,
        foot_skate_mean_mps=skate.mean_speed,
        foot_skate_max_mps=skate.max_speed,
        planted_share=skate.planted_share,
        clamped_frames=clamped,
        clamped_share=clamped / run.times.size,
    )


def _accents(run: RunTrace, anchors: Array) -> tuple[int, int, int]:
    """How many actions have a key accent within the run, how many of them lie on the
    grid, and how many action lines have a poser sequence the graphs do not compose. A
    stance is counted once a lion (the head dancer's line; the tail's has the same times)."""
    roles = {d.get("id"): d.get("role") for d in run.header["dancers"] if isinstance(d, dict)}
    grid = np.concatenate([anchors, [h.grid_t for h in run.hits if h.grid_t is not None]])
    groups: dict[score.ActionShape, list[tuple[float, float, float, float]]] = {}
    unknown = 0
    for a in run.actions:
        if a.kind == "stance" and roles.get(a.dancer) == "tail":
            continue
        shape = score.action_shape(a.kind, a.posers)
        if shape is None:
            unknown += 1
            continue
        groups.setdefault(shape, []).append((a.t_start, a.t_end, a.timing, a.tempo_bpm))
    total = on_grid = 0
    for shape, rows in groups.items():
        start, end, timing, tempo = np.array(rows).T
        when = score.accent_times(shape, start, end, timing)
        inside = when <= run.times[-1] + 1e-9
        sixteenth = np.array([sixteenth_seconds(bpm) for bpm in tempo[inside]])
        d = score.grid_distances(when[inside], sixteenth, grid)
        total += int(inside.sum())
        on_grid += int(np.sum(d <= score.GRID_TOLERANCE_S + 1e-9))
    return total, on_grid, unknown


def score_trace(path: str | Path, music: str = "auto") -> Score:
    """:func:`score_run` of the trace at ``path`` (raises ``TraceError`` on a bad file)."""
    return score_run(read_run(path), music)


def write_json(path: Path, scores: list[Score]) -> None:
    """``--json``: one score as an object, several as a list."""
    data: Any = scores[0].as_json() if len(scores) == 1 else [s.as_json() for s in scores]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
