"""The frame budget's targets in one table: ``rhycap-live bench targets`` (and the end of
``rhycap-live bench``), each row measured, against its target, PASS or FAIL.

=====================================================  ==============================
what                                                   target (60 fps)
=====================================================  ==============================
frame work, 32 lions on the troupe stage, replans      p99 <= 4 ms, max <= 12 ms
100 lions, no stage (``Director.advance``)             max <= 12 ms
hit -> first frame that shows its effect, 8 lions      p99 <= one frame period + 3 ms
loss at 10,000 messages a second                       0 hits lost
=====================================================  ==============================

The hit rows are measured at 60 and at 120 fps (:mod:`rhycap_live.bench.live`); what "shows
its effect" means is :data:`HIT_EFFECT` (the lion head carries the hit's accent; the raw
rows give the first frame that polled the kick, the best any effect can do). The loop
prepares each frame while it waits for the frame's time (``Director.prepare``), so the work
between the poll and the frame is the hits' accents only; the frame-work rows count all of
a frame's work, prepared ahead or not. The live rows
need a MIDI system: when none runs and ``jackd`` is installed, a JACK server with the dummy
driver is started for them (and stopped after). Timings depend on the machine and on what
else runs on it: the table reports, it does not test.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..run.loop import AHEAD_BUDGET_S
from . import engine
from .live import EffectFactory, HeadAccent
from .report import spread_text, verdict

#: The frame rate of the targets (the hit rows are also run at 120 fps).
FPS = 60.0
#: Frame work budget of a 32-lion troupe and of 100 lions, milliseconds.
P99_MS = 4.0
MAX_MS = 12.0
#: The troupe of the planning row, and of the hit rows.
PLANNING_LIONS = 32
HIT_LIONS = 8
#: Seconds of the 32-lion run (full, quick) and of the 100-lion run in quick mode.
PLANNING_SECONDS = (10.0, 1.0)
QUICK_ENGINE_SECONDS = 1.0
#: Name prefix of a JACK server this benchmark starts (``live.jack_server`` removes what
#: a killed run left).
SERVER_PREFIX = "rhycap-bench-"


# ---------------------------------------------------------------- rows


@dataclass(frozen=True)
class Limit:
    """``stat`` (``p99``, ``max`` in ms, or ``lost`` hits) must be at most ``at_most``."""

    stat: str
    at_most: float

    def text(self) -> str:
        if self.stat == "lost":
            return f"{self.at_most:g} lost"
        return f"{self.stat} <= {self.at_most:.4g} ms"

    def met(self, measured: Mapping[str, float | None]) -> bool:
        value = measured.get(self.stat)
        return value is not None and math.isfinite(value) and value <= self.at_most


@dataclass(frozen=True)
class Row:
    """One line of the table: what was measured (``p50``/``p99``/``max`` ms, or ``lost``
    and ``sent``; None: not measured, ``note`` says why), against ``limits``."""

    what: str
    limits: tuple[Limit, ...]
    measured: Mapping[str, float | None] | None
    note: str = ""

    @property
    def verdict(self) -> str:
        """``PASS``, ``FAIL``, or ``n/a`` when it was not measured."""
        if self.measured is None:
            return "n/a"
        return verdict(all(limit.met(self.measured) for limit in self.limits))

    def as_json(self) -> dict[str, Any]:
        return {
            "what": self.what,
            "measured": None if self.measured is None else dict(self.measured),
            "target": ", ".join(limit.text() for limit in self.limits),
            "limits": [{"stat": lim.stat, "at_most": lim.at_most} for lim in self.limits],
            "verdict": self.verdict,
            "note": self.note,
        }


def stats(ms: Mapping[str, Any] | None) -> dict[str, float | None] | None:
    """``{"p50", "p99", "max"}`` of a benchmark's stats (ms), or None when there are none."""
    if ms is None or ms.get("p99") is None:
        return None
    return {key: ms.get(key) for key in ("p50", "p99", "max")}


def _cell(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


WHAT_WIDTH = 58


def table_lines(rows: Sequence[Row]) -> list[str]:
    """The table: what, measured p50/p99/max (or hits lost of sent), target, verdict; notes
    (numbered) under it."""
    lines = [
        f"targets (issue 10, one frame budget): {sum(r.verdict == 'PASS' for r in rows)} of"
        f" {len(rows)} pass",
        f"  {'what':<{WHAT_WIDTH}}  {'p50':>7}  {'p99':>7}  {'max':>7}  {'target':<26}  verdict",
    ]
    notes: list[str] = []
    for row in rows:
        m = row.measured
        if m is None:
            cells = f"{'not measured':>25}"
        elif "lost" in m:
            lost = f"lost {m['lost'] or 0:.0f} of {m.get('sent') or 0:,.0f}"
            cells = f"{lost:>25}"
        else:
            cells = f"{_cell(m.get('p50')):>7}  {_cell(m.get('p99')):>7}  {_cell(m.get('max')):>7}"
        target = ", ".join(limit.text() for limit in row.limits)
        mark = ""
        if row.note:
            notes.append(row.note)
            mark = f" [{len(notes)}]"
        lines.append(f"  {row.what + mark:<{WHAT_WIDTH}}  {cells}  {target:<26}  {row.verdict}")
    lines += [f"  [{i}] {note}" for i, note in enumerate(notes, 1)]
    return lines


# ---------------------------------------------------------------- measurements


def planning_row(quick: bool) -> Row:
    """Frame work of 32 lions on the troupe stage with moving goals, replans included: the
    planner benchmark's ``troupe_frame_work`` (``Director.advance`` and the work ahead in
    the wait after it, as the live loop does them, timed frame by frame walking the
    procession; a quick run is too short to reach the goal keys). The note gives the same
    frames without working ahead, measured in the same run."""
    from . import planner as planner_bench

    limits = (Limit("p99", P99_MS), Limit("max", MAX_MS))
    what = f"frame work, {PLANNING_LIONS} lions, troupe stage, replans incl."
    seconds = PLANNING_SECONDS[1] if quick else PLANNING_SECONDS[0]
    r = planner_bench.troupe_frame_work(PLANNING_LIONS, seconds)
    measured = {"p50": r["p50_ms"], "p99": r["p99_ms"], "max": r["max_ms"]}
    ahead, bare = r["ahead_ms"], r["without_ahead"]
    note = (
        f"Director.advance and the work ahead in the wait after it (at most"
        f" {AHEAD_BUDGET_S * 1e3:g} ms: the next instant's steps and plans, taken over by its"
        f" frame {r['taken_ahead']} times; work ahead alone {spread_text(ahead)}),"
        f" {seconds:g} s of the procession with moving goals; replans"
        f" {100 * r['plan_share']:.0f}% of the frame time; the poses of"
        f" {r['poses_from_worker']} of {r['frames']} frames solved by the pose process while"
        " the loop waited (the others in the frame). The same frames without working"
        f" ahead and without the processes (paced the same): {spread_text(bare)}"
    )
    return Row(what, limits, measured, note)


def engine_row(quick: bool, measured: Sequence[Mapping[str, Any]] | None = None) -> Row:
    """100 lions without a stage, working ahead as the live loop does (counted in the
    frame); the note gives the engine benchmark's row without it (``measured``: its rows,
    when ``bench all`` has run them already; else measured here too)."""
    lions = engine.TARGET_LIONS
    seconds = QUICK_ENGINE_SECONDS if quick else engine.script_seconds()
    res = engine.bench_engine(lions, seconds, ahead=True)
    bare = next((r for r in measured or () if r["lions"] == lions), None)
    if bare is None:
        bare = engine.bench_engine(lions, seconds)
    without = {"p50": bare["ms_median"], "p99": bare.get("ms_p99"), "max": bare["ms_max"]}
    m = {"p50": res["ms_median"], "p99": res.get("ms_p99"), "max": res["ms_max"]}
    note = (
        f"Director.advance and the work ahead after it (at most {AHEAD_BUDGET_S * 1e3:g} ms;"
        f" instants taken over by their frame: {res['taken_ahead']}), {res['frames']} frames"
        f" of the bundled plays, back to back. Without working ahead: {spread_text(without)}"
    )
    return Row(f"{lions} lions, no stage", (Limit("max", MAX_MS),), m, note)


#: What "the first frame that shows its effect" of a hit means (a ``bench.live.Effect``
#: factory): the first frame whose lion head carries the hit's accent (``ActionStart``, the
#: step the kick triggers, is reported by ``bench live`` beside it).
HIT_EFFECT: EffectFactory = HeadAccent


def live_rows(res: Mapping[str, Any]) -> list[Row]:
    """The hit rows (per frame rate: shown, and raw) and the loss row of a live benchmark
    result (``bench.live.bench_live``); rows not measured say why."""
    from .live import RATE, target_ms

    loss_what = f"loss at {RATE:,.0f} messages a second"
    if not res.get("available"):
        note = str(res.get("note", "no MIDI system"))
        rows = [
            Row(f"hit -> shown, {HIT_LIONS} lions, {fps:g} fps", (Limit("p99", target_ms(fps)),),
                None, note)
            for fps in (FPS, 2 * FPS)
        ]  # fmt: skip
        return [*rows, Row(loss_what, (Limit("lost", 0),), None, note)]
    rows = []
    for run in res["latency"]:
        fps, limit = run["fps"], (Limit("p99", target_ms(run["fps"])),)
        shown = stats(run["send_to_shown_ms"])
        waited = run["shown"] - run["at_once"]
        when = "all at once" if waited == 0 else f"{waited} waited for their sixteenth line"
        note = (
            f"send -> first frame ready where {run['effect']}: {run['shown']} of"
            f" {run['hits']} kicks ({when}); frame work after the poll p99"
            f" {_cell(run['frame_work_ms']['p99'])} ms, prepared ahead while waiting p99"
            f" {_cell(run['prepare_ms']['p99'])} ms ({run['frames_planned']} frames replanned);"
            f" {run['accents_ahead']} frames took the accents of their hits as solved in the"
            " wait before them (the loop polls the port every 2 ms while it waits)"
        )
        rows.append(Row(f"hit -> shown, {res['lions']} lions, {fps:g} fps", limit, shown, note))
        rows.append(
            Row(
                f"  raw: hit -> next frame ready, {fps:g} fps",
                limit,
                stats(run["send_to_frame_ms"]),
                "send -> the first frame that polled the kick, ready (the best any effect,"
                " e.g. an accent, can do)"
                if fps == FPS
                else "",
            )
        )
    show = res["show_loss"]
    rate = "-" if show["rate_sent"] is None else f"{show['rate_sent']:,.0f}"
    note = (
        f"{show['sent']:,} kicks in {show['seconds']:g} s ({rate}/s sent) into `rhycap-live live`"
        f" (troupe stage, procession), counted in its trace: {show['hits_in_trace']:,} hit lines"
    )
    measured = {"lost": float(show["lost"]), "sent": float(show["sent"])}
    rows.append(Row(loss_what, (Limit("lost", 0),), measured, note))
    return rows


@contextlib.contextmanager
def midi_system() -> Iterator[str | None]:
    """Yields None when a MIDI system works here; else starts a JACK dummy server for the
    block (this process's clients and its children select it) and yields its name; yields
    ``"none"`` when neither is possible."""
    from ..live.jack_server import JackStartError, dummy_server
    from .live import find_api

    if find_api() is not None:
        yield None
        return
    jackd = shutil.which("jackd")
    if jackd is None:
        yield "none"
        return
    name = f"{SERVER_PREFIX}{os.getpid()}"
    keys = ("JACK_DEFAULT_SERVER", "JACK_NO_START_SERVER")
    saved = {key: os.environ.get(key) for key in keys}
    with contextlib.ExitStack() as stack:
        log = stack.enter_context(tempfile.TemporaryFile("w+"))
        try:
            stack.enter_context(dummy_server(jackd, name, log))
        except JackStartError:
            yield "none"
            return
        os.environ.update({"JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"})
        try:
            yield name
        finally:
            for key, value in saved.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value


def bench_targets(
    quick: bool = False, engine_rows: Sequence[Mapping[str, Any]] | None = None
) -> tuple[list[Row], dict[str, Any]]:
    """Measure every row (see the module's doc); ``engine_rows``: the engine benchmark's
    rows when they were run already. Returns the rows and the live benchmark's result."""
    from . import live

    rows = [planning_row(quick), engine_row(quick, engine_rows)]
    with midi_system() as server:
        if server == "none":
            res: dict[str, Any] = {
                "available": False,
                "note": "no MIDI system works here and no JACK server could start: "
                + live.START_HINT,
            }
        else:
            res = live.bench_live(quick, HIT_LIONS, effect=HIT_EFFECT, receivers=False)
            res["jack_server_started"] = server
    return [*rows, *live_rows(res)], res
