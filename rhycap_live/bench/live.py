"""Benchmark of the live input path (``rhycap-live bench live``): drum hits through a
virtual MIDI port, to the first frame that shows them, and how many are lost.

It needs a running MIDI server (JACK, else the first MIDI API that works), which is why
``bench all`` leaves it out (``bench targets`` starts a JACK dummy server itself when none
runs). A python-rtmidi ``MidiOut`` sender in a process of its own
(:mod:`rhycap_live.bench.sender`: a kit is another device, and a sender thread would wait for
the GIL the frame loop holds) plays kick note-ons (note 36) into a virtual port, recording
:func:`time.monotonic` at each send; the send index is carried in the channel and velocity,
so every message received is matched to its send and every missing one counted.

- **latency** (:func:`bench_latency`), at 60 and at 120 fps: our
  :class:`~rhycap_live.live.ports.PortInput` (RtMidi's own C++ queue, drained every frame)
  in the frame loop of ``rhycap-live live`` (``run.loop.run_frames`` on the wall clock:
  prepare the frame while waiting for its time, then poll, ``Conductor.feed``,
  ``Conductor.due``, ``Director.schedule``, ``Director.advance``): a troupe of ``lions``
  lions on a stage
  (:func:`rhycap_live.bench.planner.troupe_stage`; lions 1.. walk
  ``plays/procession.toml``, lion 0 dances to the kit), the default mapping's conductor on a
  fixed 150 BPM grid. One kick every ``HIT_EVERY`` s at a random phase (lion 0 is free for
  each). Per kick: send -> RtMidi's arrival stamp, send -> the poll that drained it (it waits
  for the frame), send -> that frame ready (after its advance: the **raw** latency, what
  a frame can show at best), and send -> the first frame that **shows its effect**. The
  effect is pluggable (:class:`Effect`); :class:`ActionStart` (the step the kick triggers
  starts) is the default: a quantised step cannot start before its sixteenth line, so an
  early kick waits up to half a sixteenth for it (what the accent layer answers at once).
- **loss in the show** (:func:`bench_show_loss`): ``RATE`` kicks a second for a few
  seconds into ``rhycap-live live`` itself (a subprocess on the troupe stage with the
  procession, the trace on), counted in its trace's ``hit`` lines.
- **receivers** (:func:`bench_loss`), the measurement behind reading RtMidi's queue instead
  of a Python callback (with JACK, python-rtmidi calls a callback from JACK's realtime
  thread, which must take the GIL): the same kicks at ``RATE`` into a bare mido input whose
  callback only appends ``time.monotonic()``, once with the main thread idle and once busy
  running the troupe flat out; a python-rtmidi ``MidiIn`` with a trivial ``set_callback``
  under the busy loop; and our queue under the same busy loop. Messages lost, and
  send -> receipt.

Targets (``rhycap-live bench targets`` prints them with the others): hit -> first frame
that shows its effect, p99 within one frame period + 3 ms; no hit lost at 10,000 messages
a second. Missing a target is reported, not an error.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import mido
import numpy as np
import rtmidi

from ..app import build_director, load_phrases
from ..core.commands import Command, PlaySettings, script_commands
from ..core.conductor import Conductor, HitRecord
from ..core.director import Director, Frame
from ..core.remote import InputEvent
from ..core.stage import Stage
from ..formats.mapping import default_mapping
from ..formats.play import load_play
from ..live.ports import PortError, PortInput, pick_api
from ..run.clock import WallClock
from ..run.loop import Run, RunSummary, run_frames
from ..run.profile import Profile, StageTimes
from ..run.source import EventSource, PortEvents, Source, conductor_for
from .engine import DEFAULT_FPS, WARMUP_FRAMES, plays_dir
from .planner import PROCESSION, troupe_stage
from .report import banner, bench_parser, machine, parse, spread_ms, verdict, write_json
from .sender import INDEX_SPACE, KICK, SenderProcess

#: Frame rates of the latency runs.
FPS = (60.0, 120.0)
#: Kicks per latency run, full and ``--quick``.
HITS = 60
QUICK_HITS = 8
#: Seconds from one latency kick to the next, and the random delay added to each (the
#: step lasts 0.4 s and may wait 0.05 s for its line: the lion is free for every kick).
HIT_EVERY = 0.6
HIT_JITTER = 0.1
#: Messages a second of the loss runs, and their seconds (full, quick).
RATE = 10_000.0
LOSS_SECONDS = 5.0
QUICK_LOSS_SECONDS = 1.0
#: Kicks of the receivers' comparison (full, quick), at ``RATE``.
RECEIVER_HITS = 4000
QUICK_RECEIVER_HITS = 1000
#: The conductor's tempo (a fixed free grid), BPM: a sixteenth of 0.1 s, a step of 0.4 s.
BPM = 150.0
#: Seconds the sender waits before its first message.
LEAD = 0.3
#: Seconds the loop goes on after the last send (so every message can arrive).
TAIL = 0.3
#: Seconds to wait for the show's virtual port to appear (a subprocess that loads the
#: stage and plans first).
SHOW_STARTUP = 30.0
#: Seconds the show runs on after the last send of a loss run, before it is stopped.
DRAIN = 1.0
#: Target: hit -> shown, p99, this many milliseconds over one frame period.
SLACK_MS = 3.0
#: Seed of the latency kicks' phases.
SEED = 20062
#: mido's rtmidi backend names of our ``--midi-api`` names.
MIDO_APIS = {
    "jack": "UNIX_JACK",
    "alsa": "LINUX_ALSA",
    "coremidi": "MACOSX_CORE",
    "winmm": "WINDOWS_MM",
}

START_HINT = (
    "start a JACK server (README, 'Play live'): jackd -S -n show -d dummy -r 48000 "
    "-p 64 &  and  export JACK_DEFAULT_SERVER=show"
)


# ---------------------------------------------------------------- messages


def decode(status: int, velocity: int, last: int) -> int:
    """The send index of a note-on (its status byte and velocity): the first index after
    ``last`` with that code (so up to ``INDEX_SPACE - 1`` lost in a row are still told
    apart)."""
    code = (status & 0x0F) * 127 + velocity - 1
    return last + 1 + (code - (last + 1)) % INDEX_SPACE


def burst_targets(n: int, t0: float, rate: float = RATE) -> list[float]:
    """``n`` send times from ``t0`` at ``rate`` messages a second (the sender catches up
    in small bursts where a sleep overshoots)."""
    return [t0 + i / rate for i in range(n)]


# ---------------------------------------------------------------- ports


@contextmanager
def _no_autostart() -> Iterator[None]:
    """Probing for JACK must not start a server by surprise (libjack would)."""
    old = os.environ.get("JACK_NO_START_SERVER")
    os.environ["JACK_NO_START_SERVER"] = "1"
    try:
        yield
    finally:
        if old is None:
            del os.environ["JACK_NO_START_SERVER"]
        else:
            os.environ["JACK_NO_START_SERVER"] = old


def find_api() -> tuple[str, int] | None:
    """JACK, else the first MIDI API that opens a client here; None when none does."""
    with _no_autostart():
        try:
            return pick_api(None)
        except PortError:
            return None


_names = iter(range(1_000_000))


def port_name(what: str) -> str:
    """A port name unique to this process and call."""
    return f"rhycap-bench-{os.getpid()}-{next(_names)}-{what}"


# ---------------------------------------------------------------- troupe


@dataclass(frozen=True)
class Troupe:
    """The stage and the procession for lions 1.. (lion 0 is the kit's)."""

    stage: Stage
    commands: list[Command]

    @property
    def lions(self) -> int:
        return len(self.stage.lions)

    def director(self) -> Director:
        director = build_director(self.stage)
        director.schedule(self.commands)
        return director


def make_troupe(lions: int, seconds: float) -> Troupe:
    """``lions`` lions on the planner bench's troupe stage; the procession (repeated to cover
    ``seconds``) for every lion but lion 0. Warms the caches with a few frames."""
    stage = troupe_stage(lions)
    play = load_play(plays_dir() / PROCESSION)
    one = script_commands([play], [0], PlaySettings())[1]
    plays = [play] * max(1, math.ceil(seconds / one))
    commands = script_commands(plays, range(1, lions), PlaySettings())[0] if lions > 1 else []
    troupe = Troupe(stage, list(commands))
    warm = troupe.director()
    for k in range(WARMUP_FRAMES):
        warm.advance(k / DEFAULT_FPS)
    return troupe


def busy_loop(director: Director, sender: SenderProcess, drain: Callable[[], object] | None) -> int:
    """The troupe flat out (simulated time at 60 fps, no waiting) until the sender is done,
    draining ``drain`` before each frame; returns the frames run."""
    k = 0
    while not sender.finished():
        if drain is not None:
            drain()
        director.advance(k / DEFAULT_FPS)
        k += 1
    if drain is not None:
        drain()
    return k


# ---------------------------------------------------------------- stats


def stats_ms(seconds: Sequence[float] | np.ndarray) -> dict[str, float | int | None]:
    """p50, p99 and max in milliseconds of durations in seconds (``report.spread_ms``)."""
    return spread_ms(np.asarray(seconds, dtype=np.float64) * 1e3)


def _receipts(sent: np.ndarray, got: list[tuple[float, int, int]]) -> tuple[np.ndarray, int, int]:
    """Receipt time per send (NaN: lost), messages lost, and duplicates / strays."""
    at = np.full(sent.size, np.nan)
    last, strays = -1, 0
    for t, status, velocity in got:
        i = decode(status, velocity, last)
        if i >= sent.size or not math.isnan(at[i]):
            strays += 1
            continue
        at[i] = t
        last = i
    return at, int(np.isnan(at).sum()), strays


# ---------------------------------------------------------------- effects


class Effect(Protocol):
    """Which hits a frame shows the effect of: the pluggable half of the hit -> shown
    measure. The frame loop calls :meth:`shown` once per frame, in order, right after
    ``Director.advance``; ``fed`` are the kicks the conductor took before it (send index and
    hit record). It returns the send indices whose effect this frame is the first to show.
    (The accent layer's measure, the first frame whose head pose differs from the frame
    without the hit, is one more implementation.)"""

    #: What "shows its effect" means, for the report.
    label: str

    def shown(self, frame: Frame, fed: Sequence[tuple[int, HitRecord]]) -> list[int]: ...


#: Builds an :class:`Effect` for a run, from its director and conductor (before the first
#: frame).
EffectFactory = Callable[[Director, Conductor], Effect]


class ActionStart:
    """A hit shows when the step it triggers starts on lion 0 (its ``midi`` stance record).

    A step starts at ``max(line, hit, lion free)`` (``core.quantiser``): a late hit on a free
    lion starts at once, an early one waits for its sixteenth line. The step that starts at
    ``T`` belongs to the newest kick pending at or before ``T`` (the quantiser keeps the
    newest waiting hit); older pending kicks were replaced and never show. ``at_once`` holds
    the kicks whose step started at the kick's own time."""

    label = "its action starts"

    def __init__(self, director: Director, conductor: Conductor) -> None:
        self.pending: list[tuple[int, float]] = []
        self.at_once: set[int] = set()

    def shown(self, frame: Frame, fed: Sequence[tuple[int, HitRecord]]) -> list[int]:
        self.pending += [(i, h.t) for i, h in fed if h.command is not None]
        out = []
        for r in frame.actions:
            if r.dancer != 0 or r.kind != "stance" or r.source != "midi" or not self.pending:
                continue
            due = [p for p in self.pending if p[1] <= r.t_start + 1e-6] or self.pending[:1]
            index, t_hit = due[-1]
            out.append(index)
            if abs(t_hit - r.t_start) <= 1e-9:
                self.at_once.add(index)
            self.pending = [p for p in self.pending if p[1] > t_hit]
        return out


class HeadAccent:
    """A hit shows in the first frame whose lion head carries the hit's accent: lion 0's
    accent state (``Director.accents``) holds an accent started at the hit's time and the
    frame is at or after it. The accent layer never touches the timelines, so this is the
    first frame whose head pose differs from the same run without the hit; ``bench accent``
    checks that counterfactual itself, frame by frame, on the bundled and Groove sessions
    (there every hit's first differing frame is the first frame carrying its accent)."""

    label = "the lion head carries its accent"

    def __init__(self, director: Director, conductor: Conductor) -> None:
        self.accents = director.accents
        self.pending: list[tuple[int, float]] = []
        self.at_once: set[int] = set()

    def shown(self, frame: Frame, fed: Sequence[tuple[int, HitRecord]]) -> list[int]:
        self.pending += [(i, h.t) for i, h in fed if h.command is not None]
        started, amplitude = self.accents.start[0], self.accents.amplitude[0]
        out, waiting = [], []
        for index, t_hit in self.pending:
            carried = bool(np.any((np.abs(started - t_hit) <= 1e-9) & (amplitude > 0.0)))
            if carried and frame.t >= t_hit - 1e-9:
                out.append(index)
                self.at_once.add(index)  # an accent never waits for a grid line
            else:
                waiting.append((index, t_hit))
        self.pending = waiting
        return out


# ---------------------------------------------------------------- latency


def latency_targets(start: float, hits: int, rng: np.random.Generator) -> list[float]:
    """Send times (``time.monotonic()``): one kick every ``HIT_EVERY`` s, each up to
    ``HIT_JITTER`` s later at random (uniform over the grid and the frames), so every kick
    finds lion 0 free."""
    return [start + LEAD + i * HIT_EVERY + float(rng.uniform(0, HIT_JITTER)) for i in range(hits)]


class _Probe:
    """The benchmark's sink in the run's frame loop: per frame, when it was ready (the sink
    observes right after ``Director.advance``) and whether it replanned; per kick (its send
    index decoded from channel and velocity), its arrival stamp, the frame that took it and
    the first frame that shows its effect."""

    name = "probe"

    def __init__(self, effect: Effect, hits: int) -> None:
        self.effect = effect
        self.stamp = np.full(hits, np.nan)
        self.polled = np.full(hits, -1)  # the frame whose source handed the kick over
        self.shown = np.full(hits, -1)  # the first frame that shows its effect
        self.ready: list[float] = []  # time.monotonic() of each frame, advanced
        self.planned: list[bool] = []  # whether the frame (re)planned a path
        self.strays = 0
        self._last = -1

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.ready.append(time.monotonic())
        k = len(self.planned)
        self.planned.append(bool(frame.plans))
        fed: list[tuple[int, HitRecord]] = []
        for hit in hits:
            if hit.note != KICK:
                continue
            i = decode(0x90 | (hit.channel - 1), hit.velocity, self._last)
            if i >= self.stamp.size or not math.isnan(self.stamp[i]):
                self.strays += 1
                continue
            self._last, self.stamp[i], self.polled[i] = i, hit.t, k
            fed.append((i, hit))
        for i in self.effect.shown(frame, fed):
            if self.shown[i] < 0:
                self.shown[i] = k

    def close(self, failed: bool) -> None:
        pass


class _TimedEvents(PortEvents):
    """The ports' events as the show takes them (listening while it waits, too), with the
    wall time (``time.monotonic()``) of each frame's poll."""

    def __init__(self, ports: Sequence[EventSource]) -> None:
        super().__init__(ports)
        self.polls: list[float] = []

    def __call__(self, t: float) -> Sequence[InputEvent]:
        self.polls.append(time.monotonic())
        return super().__call__(t)


def bench_latency(
    api: int,
    troupe: Troupe,
    fps: float,
    hits: int,
    effect: EffectFactory = ActionStart,
    seed: int = SEED,
) -> dict[str, Any]:
    """Kicks through a virtual port into the frame loop of ``rhycap-live live``
    (``run.loop.run_frames`` on the wall clock, the port a ``run.source.PortEvents``; see
    the module's doc) at ``fps``; per kick, send -> the first frame that took it (ready:
    after its advance) and send -> the first frame that shows its effect."""
    mapping = default_mapping()
    director = troupe.director()
    conductor = conductor_for(director, mapping, BPM, "fixed", load_phrases(mapping))
    probe = _Probe(effect(director, conductor), hits)
    clock = WallClock()
    name = port_name(f"latency{fps:g}")
    port = PortInput(api, name, clock, virtual=True)
    try:
        sender = SenderProcess(api, name)
        clock.start()  # the show starts now: the port stamps arrivals on this clock
        start = clock.origin
        sender.start(latency_targets(start, hits, np.random.default_rng(seed)), TAIL)
        events = _TimedEvents([port])
        summary = RunSummary(profile=Profile())
        run = Run(director, Source(conductor, events), fps, None, [lambda: probe], clock)
        run.stop, run.summary = sender.finished, summary
        run_frames(run)
        sender.join()
    finally:
        port.close()

    sent = sender.sent
    frames = len(probe.ready)
    ready_at = np.asarray(probe.ready)
    poll_at = np.asarray(events.polls[:frames])
    woke = poll_at - start - np.arange(frames) / fps
    stamp, polled, shown = probe.stamp, probe.polled, probe.shown
    got = polled >= 0
    to_frame = np.where(got, ready_at[np.maximum(polled, 0)] - sent, np.nan)
    has = shown >= 0
    to_shown = np.where(has, ready_at[np.maximum(shown, 0)] - sent, np.nan)
    at_once = np.zeros(hits, dtype=bool)
    for i in getattr(probe.effect, "at_once", ()):
        at_once[i] = True
    planned = np.asarray(probe.planned, dtype=bool)
    # the first frame at or after a kick's arrival stamp: taken there, it waited no longer
    due = np.ceil(stamp * fps - 1e-9)
    assert summary.profile is not None
    stages = {s.stage: s for s in summary.profile.stages()}
    return {
        "fps": fps,
        "period_ms": 1e3 / fps,
        "hits": hits,
        "received": int(got.sum()),
        "lost": int((~got).sum()),
        "strays": probe.strays,
        "frames": frames,
        "late_frames": int(np.sum(woke > 1.0 / fps)),
        "polled_late": int(np.sum(got & (polled > due))),
        "effect": probe.effect.label,
        "shown": int(has.sum()),
        "never_shown": int(np.sum(got & ~has)),
        "at_once": int(at_once.sum()),
        "frame_work_ms": stats_ms(ready_at - poll_at),
        "woke_late_ms": stats_ms(woke),
        "prepare_ms": _stage_ms(stages["prepare"]),
        "poll_ms": _stage_ms(stages["poll/feed"]),
        "schedule_ms": _stage_ms(stages["schedule"]),
        "advance_ms": _stage_ms(stages["advance"]),
        "frames_planned": int(planned.sum()),
        "accents_ahead": director.accents_taken_ahead,
        "accents_ahead_ms": _stage_ms(stages["accents ahead"])
        if "accents ahead" in stages
        else stats_ms([]),
        "frame_work_unplanned_ms": stats_ms((ready_at - poll_at)[~planned]),
        "send_to_stamp_ms": stats_ms(start + stamp - sent),
        "send_to_poll_ms": stats_ms(np.where(got, poll_at[np.maximum(polled, 0)] - sent, np.nan)),
        "send_to_frame_ms": stats_ms(to_frame),
        "send_to_shown_ms": stats_ms(to_shown),
        "send_to_shown_at_once_ms": stats_ms(to_shown[at_once]),
        "send_to_shown_waited_ms": stats_ms(to_shown[has & ~at_once]),
    }


def _stage_ms(stage: StageTimes) -> dict[str, float | int | None]:
    """A ``--profile`` stage as :func:`stats_ms` gives numbers (its p50, p99 to 1 %)."""
    return {"n": stage.count, "p50": stage.p50_ms, "p99": stage.p99_ms, "max": stage.max_ms}


# ---------------------------------------------------------------- loss in the show


def live_command(port: str, api_name: str, trace: Path, seconds: float) -> list[str]:
    """``rhycap-live live`` headless on the virtual input ``port``: the troupe stage, every
    lion but the kit's walking the procession, the trace to ``trace``."""
    return [
        sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", api_name,
        "--virtual", port, "--stage", "troupe", "--play", "procession",
        "--seconds", f"{seconds:g}", "--trace", str(trace),
    ]  # fmt: skip


def trace_hits(trace: Path) -> list[tuple[int, int]]:
    """``(status byte, velocity)`` of every kick's ``hit`` line of a trace, in order."""
    out = []
    with trace.open(encoding="utf-8") as lines:
        for line in lines:
            if '"hit"' not in line:
                continue
            row = json.loads(line)
            if row.get("type") == "hit" and row["note"] == KICK:
                out.append((0x90 | (row["channel"] - 1), row["velocity"]))  # channels 1-16
    return out


def bench_show_loss(api_name: str, api: int, rate: float, seconds: float) -> dict[str, Any]:
    """``rate`` kicks a second for ``seconds`` from a sender process into ``rhycap-live live``
    (a subprocess: the real show, ports to trace, stopped by SIGINT once all is sent);
    counts the ``hit`` lines of its trace against the sends."""
    n = max(1, round(rate * seconds))
    name = port_name("show")
    with tempfile.TemporaryDirectory(prefix="rhycap-bench-") as tmp:
        trace = Path(tmp) / "live.jsonl"
        log = (Path(tmp) / "stderr.txt").open("w+", encoding="utf-8")
        show = subprocess.Popen(
            live_command(name, api_name, trace, SHOW_STARTUP + seconds + 60.0),
            stdout=subprocess.PIPE,
            stderr=log,
            text=True,
        )
        try:
            sender = SenderProcess(api, name, SHOW_STARTUP)
            sender.start(burst_targets(n, time.monotonic() + LEAD, rate), TAIL)
            while not sender.finished():
                time.sleep(0.05)
            sender.join()
            time.sleep(DRAIN)
            show.send_signal(signal.SIGINT)  # the show ends its frame, closes its trace
            stdout, _ = show.communicate(timeout=60)
        finally:
            if show.poll() is None:
                show.kill()
                show.wait()
            log.seek(0)
            stderr = log.read()
            log.close()
        if show.returncode != 0:
            raise RuntimeError(f"rhycap-live live failed ({show.returncode}): {stderr[-500:]}")
        got = trace_hits(trace)
    sent = sender.sent
    _, lost, strays = _receipts(sent, [(0.0, status, v) for status, v in got])
    span = float(sent[-1] - sent[0]) if n > 1 else 0.0
    return {
        "rate": rate,
        "seconds": seconds,
        "sent": n,
        "rate_sent": (n - 1) / span if span > 0 else None,
        "hits_in_trace": len(got),
        "lost": lost,
        "strays": strays,
        "summary": next((x for x in stdout.splitlines() if x.startswith("live:")), ""),
    }


# ---------------------------------------------------------------- loss


def bench_loss(api_name: str, api: int, troupe: Troupe, hits: int) -> list[dict[str, Any]]:
    """The same ``hits`` kicks into each receiver under an idle or a busy main thread."""
    rows = []
    for receiver, main in (
        ("queue", "busy"),
        ("mido", "idle"),
        ("mido", "busy"),
        ("rtmidi_callback", "busy"),
    ):
        rows.append(_loss_run(api_name, api, troupe, hits, receiver, main))
    return rows


def _loss_run(
    api_name: str, api: int, troupe: Troupe, hits: int, receiver: str, main: str
) -> dict[str, Any]:
    got: list[tuple[float, int, int]] = []
    name = port_name(receiver)
    close: Callable[[], None]
    drain: Callable[[], object] | None = None
    clock = time.monotonic
    if receiver == "mido":
        backend = mido.Backend(f"mido.backends.rtmidi/{MIDO_APIS[api_name]}")
        stamps: list[tuple[float, Any]] = []
        inp = backend.open_input(
            name, virtual=True, callback=lambda msg: stamps.append((clock(), msg))
        )
        close = inp.close
    elif receiver == "rtmidi_callback":
        raw: list[tuple[float, Any]] = []
        midi = rtmidi.MidiIn(api, "rhycap-live bench callback")
        midi.open_virtual_port(name)
        midi.set_callback(lambda message, data: raw.append((clock(), message)))

        def close() -> None:
            midi.cancel_callback()
            midi.close_port()
            midi.delete()

    else:
        origin = clock()
        port = PortInput(api, name, lambda: clock() - origin, virtual=True)
        close = port.close

        def drain() -> None:
            t = clock()
            for e in port.poll():
                if e.type == "note_on" and e.raw:
                    got.append((t, e.raw[0], e.velocity))

    try:
        sender = SenderProcess(api, name)
        director = troupe.director()
        sender.start(burst_targets(hits, clock() + LEAD), TAIL)
        frames = 0
        if main == "busy":
            frames = busy_loop(director, sender, drain)
        else:
            while not sender.finished():
                time.sleep(0.01)
        sender.join()
    finally:
        close()
    if receiver == "mido":
        got = [(t, m.bytes()[0], m.velocity) for t, m in stamps if m.type == "note_on"]
    elif receiver == "rtmidi_callback":
        got = [(t, m[0][0], m[0][2]) for t, m in raw if len(m[0]) == 3]
    at, lost, strays = _receipts(sender.sent, got)
    return {
        "receiver": receiver,
        "main": main,
        "sent": hits,
        "received": hits - lost,
        "lost": lost,
        "strays": strays,
        "busy_frames": frames,
        "send_to_receipt_ms": stats_ms(at - sender.sent),
    }


# ---------------------------------------------------------------- all


def target_ms(fps: float) -> float:
    """The hit -> shown target at ``fps``: one frame period + ``SLACK_MS``, milliseconds."""
    return 1e3 / fps + SLACK_MS


def bench_live(
    quick: bool = False,
    lions: int = 8,
    fps: Sequence[float] = FPS,
    effect: EffectFactory = ActionStart,
    receivers: bool = True,
) -> dict[str, Any]:
    """The live benchmark (see the module's doc): latency at each of ``fps``, loss in the
    show, and (``receivers``) the receivers side by side. ``quick``: few kicks, 1 s of loss.

    Returns ``{"available": False, "note": ...}`` when no MIDI API works here."""
    if lions < 1:
        raise ValueError("lions must be >= 1")
    found = find_api()
    if found is None:
        return {"available": False, "note": f"no MIDI system works here: {START_HINT}"}
    api_name, api = found
    hits = QUICK_HITS if quick else HITS
    seconds = LEAD + hits * HIT_EVERY + 2.0
    t0 = time.perf_counter()
    troupe = make_troupe(lions, max(seconds, 20.0))
    setup = time.perf_counter() - t0
    latency = [bench_latency(api, troupe, f, hits, effect) for f in fps]
    loss_s = QUICK_LOSS_SECONDS if quick else LOSS_SECONDS
    show = bench_show_loss(api_name, api, RATE, loss_s)
    rows = []
    if receivers:
        rows = bench_loss(api_name, api, troupe, QUICK_RECEIVER_HITS if quick else RECEIVER_HITS)
    targets = {}
    for run in latency:
        p99 = run["send_to_shown_ms"]["p99"]
        key = f"{run['fps']:g}"
        targets[f"shown_{key}_p99_ms"] = target_ms(run["fps"])
        targets[f"shown_{key}_pass"] = p99 is not None and p99 <= target_ms(run["fps"])
    targets["show_lost_pass"] = show["lost"] == 0
    return {
        "available": True,
        "api": api_name,
        "lions": lions,
        "dancers": 2 * lions,
        "bpm": BPM,
        "setup_s": setup,
        "latency": latency,
        "show_loss": show,
        "loss": rows,
        "targets": targets,
    }


# ---------------------------------------------------------------- report


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _stat_row(label: str, s: dict[str, Any]) -> str:
    return f"  {label:<40}  {_num(s['p50']):>8}  {_num(s['p99']):>8}  {_num(s['max']):>8}"


_RECEIVERS = {
    "queue": "ours: PortInput (RtMidi queue)",
    "mido": "mido input, bare callback",
    "rtmidi_callback": "python-rtmidi set_callback",
}
_MAINS = {"idle": "idle (sleeping)", "busy": "busy troupe loop"}


def latency_lines(run: dict[str, Any]) -> list[str]:
    """One latency run: the per-kick table and its verdict."""
    target = target_ms(run["fps"])
    p99 = run["send_to_shown_ms"]["p99"]
    return [
        f"  {run['fps']:g} fps (a frame is {run['period_ms']:.2f} ms): {run['received']}/"
        f"{run['hits']} kicks received, {run['frames']} frames, {run['late_frames']} started"
        f" over a frame late, {run['polled_late']} kicks polled after their frame",
        f"  {'per kick, ms':<40}  {'p50':>8}  {'p99':>8}  {'max':>8}",
        _stat_row("send -> RtMidi arrival stamp", run["send_to_stamp_ms"]),
        _stat_row("send -> poll (waits for the frame)", run["send_to_poll_ms"]),
        _stat_row("prepared ahead, while waiting (per frame)", run["prepare_ms"]),
        _stat_row(
            f"accents solved while waiting ({run['accents_ahead']} frames took them)",
            run["accents_ahead_ms"],
        ),
        _stat_row("frame work (poll..advance), per frame", run["frame_work_ms"]),
        _stat_row(
            f"  without the {run['frames_planned']} that replanned", run["frame_work_unplanned_ms"]
        ),
        _stat_row("  source: poll, conductor feed + due", run["poll_ms"]),
        _stat_row("  Director.schedule", run["schedule_ms"]),
        _stat_row("  Director.advance", run["advance_ms"]),
        _stat_row("frame woke after its time (sleep)", run["woke_late_ms"]),
        _stat_row("send -> next frame ready (raw)", run["send_to_frame_ms"]),
        _stat_row(f"send -> shown ({run['effect']})", run["send_to_shown_ms"]),
        _stat_row(f"  of them started at once ({run['at_once']})", run["send_to_shown_at_once_ms"]),
        _stat_row("  of them waited for their line", run["send_to_shown_waited_ms"]),
        f"  shown {run['shown']}, never {run['never_shown']}; target send -> shown p99 <="
        f" {target:.2f} ms: {verdict(p99 is not None and p99 <= target)}",
    ]


def report_lines(res: dict[str, Any]) -> list[str]:
    if not res.get("available"):
        return [f"live: skipped, {res['note']}"]
    show = res["show_loss"]
    rate = "-" if show["rate_sent"] is None else f"{show['rate_sent']:,.0f}"
    lines = [
        f"live: {res['api']} virtual port, kicks from a sender process into the frame loop of"
        f" `live`; {res['lions']} lions ({res['dancers']} dancers) on the troupe stage,"
        f" {res['bpm']:g} BPM grid; setup (troupe stage, plans) {res['setup_s']:.2f} s",
    ]
    for run in res["latency"]:
        lines += latency_lines(run)
    lines += [
        "",
        f"  loss in the show (`rhycap-live live`, troupe stage, procession): {show['sent']}"
        f" kicks in {show['seconds']:g} s ({rate} a second sent); {show['hits_in_trace']} hit"
        f" lines in the trace, {show['lost']} lost, {show['strays']} strays:"
        f" {verdict(show['lost'] == 0)}",
    ]
    if show["summary"]:
        lines.append(f"    ({show['summary']})")
    if not res["loss"]:
        return lines
    lines += [
        "",
        f"  receivers side by side: the same {res['loss'][0]['sent']} kicks at {RATE:,.0f}/s",
        f"  {'receiver':<32}  {'main thread':<16}  {'received':>9}  {'lost':>5}"
        f"  {'p50 ms':>7}  {'p99 ms':>7}  {'max ms':>7}",
    ]
    for row in res["loss"]:
        s = row["send_to_receipt_ms"]
        lines.append(
            f"  {_RECEIVERS[row['receiver']]:<32}  {_MAINS[row['main']]:<16}"
            f"  {row['received']:>9}  {row['lost']:>5}"
            f"  {_num(s['p50']):>7}  {_num(s['p99']):>7}  {_num(s['max']):>7}"
        )
    lines.append(
        "  (ms: send -> callback; for our queue send -> drained, which waits for the frame;"
        " the idle mido callback shows what JACK itself drops here, e.g. in xruns)"
    )
    return lines


def _parser() -> argparse.ArgumentParser:
    return bench_parser(
        "rhycap-live bench live",
        "Benchmark the live MIDI input path (needs a JACK server or ALSA).",
        f"{QUICK_HITS} kicks per frame rate, not {HITS}",
    )


def run(argv: Sequence[str] | None = None) -> int:
    """``python -m rhycap_live.bench.live [--quick] [--json FILE]``; prints the report.
    Returns 0 when it ran or was skipped for want of a MIDI system, 2 on bad arguments."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    m = machine()
    banner("live benchmark", args.quick, m)
    res = bench_live(args.quick)
    print()
    print("\n".join(report_lines(res)))
    write_json(args.json, {"machine": m, "quick": args.quick, "live": res})
    return 0


def main() -> None:
    """Entry point: ``python -m rhycap_live.bench.live [args]``."""
    sys.exit(run())


if __name__ == "__main__":
    main()
