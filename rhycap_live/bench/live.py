"""Benchmark of the live input path (``rhycap-live bench live``): drum hits through a
virtual MIDI port into the director, beside a bare mido callback.

Everything runs in one process on the JACK API (else the first MIDI API that works; it needs a
running server, which is why ``bench all`` leaves this one out). A python-rtmidi ``MidiOut``
sender in its own thread plays kick note-ons (note 36) into a virtual port, recording
:func:`time.monotonic` at each send; the send index is carried in the channel and velocity,
so every message received is matched to its send and every missing one counted.

- **ours**: our :class:`~rhycap_live.live.ports.PortInput` (RtMidi's own C++ queue, drained
  every frame) in the real frame loop of ``rhycap-live live`` in the main thread: a troupe of
  ``lions`` lions on a stage (:func:`rhycap_live.bench.planner.troupe_stage`; lions 1.. walk
  ``plays/procession.toml``, lion 0 dances to the kit), the default mapping's conductor, the
  wall clock at 60 fps. First a few hits aimed just after grid lines, a step apart (so the
  lion is free for each), then ``hits`` kicks ~2 ms apart. Per hit: send -> RtMidi's arrival
  stamp (as ``PortInput`` rebuilds it), send -> drained (the frame's poll that got it: this
  waits for the frame, so up to one frame), drained -> scheduled (``Conductor.feed`` of the
  frame's events, ``Conductor.due``, ``Director.schedule``: our processing), and for every
  hit that starts at once (on or after its grid line, lion 0 free), whether the frame at or
  next after its arrival shows its action (the action's start is at or before that frame's
  time). In the burst the lion is busy with a step: those hits wait for it to end (the
  newest waiting hit wins), so the check is about the grid hits and any burst hit that
  happens to start at once.
- **loss**, the measurement behind reading RtMidi's queue instead of a Python callback (with
  JACK, python-rtmidi calls a callback from JACK's realtime thread, which must take the GIL):
  the same ``hits`` kicks into a bare mido input whose callback only appends
  ``time.monotonic()`` (with the message, to match it; the rtmidi backend on the same API),
  once with the main thread idle (sleeping) and once busy running the same troupe flat out
  (``Director.advance`` frame after frame); a python-rtmidi ``MidiIn`` with a trivial
  ``set_callback`` under the same busy loop; and our queue under the same busy loop.
  Messages lost, and send -> receipt.

Targets: drained -> scheduled p99 under 1 ms, and every hit on or after its grid line shows
in the next frame. Missing a target is reported, not an error.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mido
import numpy as np
import rtmidi

from ..app import build_director, load_phrases
from ..core.commands import Command, PlaySettings, script_commands
from ..core.conductor import Conductor
from ..core.director import Director
from ..core.events import MidiEvent
from ..core.stage import Stage
from ..formats.mapping import default_mapping
from ..formats.play import load_play
from ..live.ports import PortError, PortInput, find_port, pick_api
from .engine import DEFAULT_FPS, WARMUP_FRAMES, plays_dir
from .planner import PROCESSION, troupe_stage
from .report import banner, machine, parse, write_json

#: The kick: ``step`` in the default (General MIDI) mapping.
KICK = 36
#: Hits of a full run, and of ``--quick``.
HITS = 1000
QUICK_HITS = 200
#: Seconds between the kicks of the burst.
SPACING = 0.002
#: The grid check's hits (aimed just after a line, a step apart), full and quick.
GRID_HITS = 12
QUICK_GRID_HITS = 3
#: The conductor's tempo (a fixed free grid), BPM: a sixteenth of 0.1 s, a step of 0.4 s.
BPM = 150.0
#: Sixteenths from one grid-check hit's line to the next (the step lasts 4).
GRID_EVERY = 5
#: Grid-check hits land this far after their line, at most (fraction of a sixteenth).
GRID_LATE = 0.3
#: Seconds the sender waits before its first message, and after the grid hits.
LEAD = 0.3
GAP = 0.2
#: Seconds the loop goes on after the last send (so every message can arrive).
TAIL = 0.3
#: Seconds to wait for a virtual port to appear in the port list.
CONNECT_TIMEOUT = 5.0
#: Messages a channel-and-velocity index tells apart (16 channels x velocities 1-127).
INDEX_SPACE = 16 * 127
#: Target: drained -> scheduled, p99, milliseconds.
TARGET_MS = 1.0
#: Seed of the grid hits' offsets.
SEED = 20062
#: mido's rtmidi backend names of our ``--midi-api`` names.
MIDO_APIS = {
    "jack": "UNIX_JACK",
    "alsa": "LINUX_ALSA",
    "coremidi": "MACOSX_CORE",
    "winmm": "WINDOWS_MM",
}

START_HINT = (
    "start a JACK server (README, 'Play live'): jackd -n show -d dummy -r 48000 "
    "-p 64 &  and  export JACK_DEFAULT_SERVER=show"
)


# ---------------------------------------------------------------- messages


def note_on(index: int) -> list[int]:
    """The kick note-on that carries send ``index`` (channel and velocity, cyclic)."""
    code = index % INDEX_SPACE
    return [0x90 | (code // 127), KICK, 1 + code % 127]


def decode(status: int, velocity: int, last: int) -> int:
    """The send index of a note-on (its status byte and velocity): the first index after
    ``last`` with that code (so up to ``INDEX_SPACE - 1`` lost in a row are still told
    apart)."""
    code = (status & 0x0F) * 127 + velocity - 1
    return last + 1 + (code - (last + 1)) % INDEX_SPACE


class Sender(threading.Thread):
    """Sends ``messages`` at ``targets`` (``time.monotonic()`` seconds), stamping each send."""

    def __init__(self, out: rtmidi.MidiOut, messages: list[list[int]], targets: list[float]):
        super().__init__(name="rhycap-live bench sender", daemon=True)
        self.out = out
        self.messages = messages
        self.targets = targets
        self.sent = np.full(len(messages), np.nan)
        self.done = threading.Event()

    def run(self) -> None:
        clock = time.monotonic
        try:
            for i, (message, target) in enumerate(zip(self.messages, self.targets, strict=True)):
                wait = target - clock()
                if wait > 0:
                    time.sleep(wait)
                self.sent[i] = clock()
                self.out.send_message(message)
        finally:
            self.done.set()

    def finished(self) -> bool:
        """The last message went out at least ``TAIL`` seconds ago."""
        return self.done.is_set() and time.monotonic() > float(np.nanmax(self.sent)) + TAIL


def burst_targets(n: int, t0: float) -> list[float]:
    return [t0 + i * SPACING for i in range(n)]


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


def connect(api: int, port: str) -> rtmidi.MidiOut:
    """A sender connected to the virtual input ``port`` (waits for it to appear)."""
    out = rtmidi.MidiOut(api, "rhycap-live bench sender")
    deadline = time.monotonic() + CONNECT_TIMEOUT
    while True:
        index = find_port(out.get_ports(), port)
        if index is not None:
            out.open_port(index, "out")
            return out
        if time.monotonic() > deadline:
            out.delete()
            raise RuntimeError(f"the virtual port {port!r} did not appear")
        time.sleep(0.01)


def close_out(out: rtmidi.MidiOut) -> None:
    out.close_port()
    out.delete()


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


def busy_loop(director: Director, sender: Sender, drain: Callable[[], object] | None) -> int:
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
    """p50, p99 and max in milliseconds (None when there is nothing to measure)."""
    a = np.asarray(seconds, dtype=np.float64)
    a = a[np.isfinite(a)] * 1e3
    if not a.size:
        return {"n": 0, "p50": None, "p99": None, "max": None}
    return {
        "n": int(a.size),
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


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


# ---------------------------------------------------------------- ours, live


def bench_ours(api: int, troupe: Troupe, hits: int, grid_hits: int) -> dict[str, Any]:
    """Our PortInput in the live frame loop (see the module's doc)."""
    fps = DEFAULT_FPS
    mapping = default_mapping()
    director = troupe.director()
    conductor = Conductor(mapping, director.lions, BPM, "fixed", load_phrases(mapping))
    conductor.busy = director.busy_until
    start = time.monotonic()

    def now() -> float:
        return time.monotonic() - start

    name = port_name("ours")
    port = PortInput(api, name, now, virtual=True)
    out = connect(api, name)
    try:
        start = time.monotonic()  # the show starts now (the clock `now` reads this)
        rng = np.random.default_rng(SEED)
        first = math.ceil(LEAD / conductor.free.sixteenth(0.0)) + 1
        lines = [first + GRID_EVERY * j for j in range(grid_hits)]
        step = conductor.free.sixteenth(0.0)
        grid_targets = [
            start + conductor.free.line_time(m) + rng.uniform(0, GRID_LATE) * step for m in lines
        ]
        t_burst = (grid_targets[-1] + GAP) if grid_targets else start + LEAD
        targets = grid_targets + burst_targets(hits, t_burst)
        sender = Sender(out, [note_on(i) for i in range(len(targets))], targets)
        n = len(targets)
        stamp = np.full(n, np.nan)
        drained = np.full(n, np.nan)
        scheduled = np.full(n, np.nan)
        eligible = np.zeros(n, dtype=bool)
        started: dict[float, tuple[int, float]] = {}  # lion 0's midi steps: start -> frame
        frame_ms: list[float] = []
        late_frames = 0
        last, strays, k = -1, 0, 0
        sender.start()
        while not sender.finished():
            t = k / fps
            wait = t - now()
            if wait > 0:
                time.sleep(wait)
            elif wait < -1.0 / fps:
                late_frames += 1
            events = port.poll()
            t_drained = time.monotonic()
            mine: list[int] = []
            for event in events:
                i = -1
                if event.type == "note_on" and event.note == KICK and event.raw:
                    i = decode(event.raw[0], event.velocity, last)
                    if i >= n or not math.isnan(stamp[i]):
                        strays, i = strays + 1, -1
                    else:
                        last = i
                        mine.append(i)
                        stamp[i] = event.t
                conductor.feed(event)
                if i >= 0:  # (a dict look-up and a compare: inside the timed span)
                    eligible[i] = _starts_at_hit(conductor, event)
            director.schedule(conductor.due(t))
            t_scheduled = time.monotonic()
            frame = director.advance(t)
            t_shown = time.monotonic()
            frame_ms.append((t_shown - t_drained) * 1e3)
            drained[mine] = t_drained
            scheduled[mine] = t_scheduled
            for r in frame.actions:
                if r.dancer == 0 and r.kind == "stance" and r.source == "midi":
                    started[r.t_start] = (k, t_shown)
            conductor.messages.clear()
            k += 1
        sender.join()
    finally:
        port.close()
        close_out(out)

    sent = sender.sent
    burst = slice(grid_hits, n)
    lost = int(np.isnan(stamp).sum())
    check = _grid_check(stamp, eligible, started, sent, fps)
    return {
        "api_port": name,
        "hits": hits,
        "grid_hits": grid_hits,
        "sent": n,
        "received": n - lost,
        "lost": lost,
        "strays": strays,
        "frames": k,
        "late_frames": late_frames,
        "frame_ms": stats_ms(np.asarray(frame_ms) / 1e3),
        "send_to_stamp_ms": stats_ms((start + stamp - sent)[burst]),
        "send_to_drained_ms": stats_ms((drained - sent)[burst]),
        "drained_to_scheduled_ms": stats_ms((scheduled - drained)[burst]),
        "next_frame": check,
    }


def _starts_at_hit(conductor: Conductor, event: MidiEvent) -> bool:
    """Whether the kick just fed starts its step at once: on or after its grid line, with
    lion 0 free (neither the director nor the quantiser has a step running then); a hit
    that waits (for its line or the lion) is the conductor's ``waiting`` action."""
    waiting = conductor.waiting(0, "stance")
    return waiting is None or waiting.t != event.t


def _grid_check(
    stamp: np.ndarray,
    eligible: np.ndarray,
    started: dict[float, tuple[int, float]],
    sent: np.ndarray,
    fps: float,
) -> dict[str, Any]:
    """For every hit that starts at once (on or after its line, lion 0 free): the frame its
    action starts in against the first frame at or after its arrival, ``ceil(t * fps)``
    (its start ``t`` is then at or before that frame's time)."""
    shown_next = later = missing = 0
    to_shown: list[float] = []
    late_by: list[int] = []
    for i in np.flatnonzero(eligible):
        t = float(stamp[i])
        got = started.get(t)
        if got is None:
            missing += 1
            continue
        k, t_shown = got
        due = math.ceil(t * fps - 1e-9)
        to_shown.append(t_shown - float(sent[i]))
        if k <= due:
            shown_next += 1
        else:
            later += 1
            late_by.append(k - due)
    return {
        "eligible": int(eligible.sum()),
        "shown_next_frame": shown_next,
        "shown_later": later,
        "frames_late_max": max(late_by, default=0),
        "missing": missing,
        "send_to_shown_ms": stats_ms(to_shown),
        "pass": shown_next > 0 and later == 0 and missing == 0,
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
        out = connect(api, name)
        director = troupe.director()
        sender = Sender(out, [note_on(i) for i in range(hits)], burst_targets(hits, clock() + LEAD))
        sender.start()
        frames = 0
        if main == "busy":
            frames = busy_loop(director, sender, drain)
        else:
            while not sender.finished():
                time.sleep(0.01)
        sender.join()
        close_out(out)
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


def bench_live(hits: int = HITS, lions: int = 8, quick: bool = False) -> dict[str, Any]:
    """The live benchmark (see the module's doc). ``quick``: fewer grid-check hits.

    Returns ``{"available": False, "note": ...}`` when no MIDI API works here."""
    if hits < 1 or lions < 1:
        raise ValueError("hits and lions must be >= 1")
    found = find_api()
    if found is None:
        return {"available": False, "note": f"no MIDI system works here: {START_HINT}"}
    api_name, api = found
    grid_hits = QUICK_GRID_HITS if quick else GRID_HITS
    seconds = LEAD + grid_hits * GRID_EVERY * 60.0 / (4 * BPM) + GAP + hits * SPACING + 2.0
    t0 = time.perf_counter()
    troupe = make_troupe(lions, max(seconds, 20.0))
    setup = time.perf_counter() - t0
    ours = bench_ours(api, troupe, hits, grid_hits)
    loss = bench_loss(api_name, api, troupe, hits)
    p99 = ours["drained_to_scheduled_ms"]["p99"]
    return {
        "available": True,
        "api": api_name,
        "hits": hits,
        "lions": lions,
        "dancers": 2 * lions,
        "fps": DEFAULT_FPS,
        "bpm": BPM,
        "spacing_ms": SPACING * 1e3,
        "setup_s": setup,
        "ours": ours,
        "loss": loss,
        "targets": {
            "scheduled_p99_ms": TARGET_MS,
            "scheduled_pass": p99 is not None and p99 < TARGET_MS and ours["lost"] == 0,
            "next_frame_pass": bool(ours["next_frame"]["pass"]),
        },
    }


# ---------------------------------------------------------------- report


def _pf(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _stat_row(label: str, s: dict[str, Any]) -> str:
    return f"  {label:<34}  {_num(s['p50']):>8}  {_num(s['p99']):>8}  {_num(s['max']):>8}"


_RECEIVERS = {
    "queue": "ours: PortInput (RtMidi queue)",
    "mido": "mido input, bare callback",
    "rtmidi_callback": "python-rtmidi set_callback",
}
_MAINS = {"idle": "idle (sleeping)", "busy": "busy troupe loop"}


def report_lines(res: dict[str, Any]) -> list[str]:
    if not res.get("available"):
        return [f"live: skipped, {res['note']}"]
    ours = res["ours"]
    grid = ours["next_frame"]
    lines = [
        f"live: {res['api']} virtual port, {res['hits']} kicks {res['spacing_ms']:g} ms apart"
        f" from a sender thread; {res['lions']} lions ({res['dancers']} dancers),"
        f" {res['fps']:g} fps wall clock, {res['bpm']:g} BPM grid",
        f"  ours in the live frame loop: {ours['received']}/{ours['sent']} received"
        f" ({ours['lost']} lost; {ours['grid_hits']} of them the grid check's),"
        f" {ours['frames']} frames, {ours['late_frames']} started over a frame late",
        f"  frame work (poll..advance) ms p50 {_num(ours['frame_ms']['p50'])}"
        f" p99 {_num(ours['frame_ms']['p99'])} max {_num(ours['frame_ms']['max'])}"
        f"; setup (troupe stage, plans) {res['setup_s']:.2f} s",
        f"  {'per hit, ms':<34}  {'p50':>8}  {'p99':>8}  {'max':>8}",
        _stat_row("send -> RtMidi arrival stamp", ours["send_to_stamp_ms"]),
        _stat_row("send -> drained (waits for frame)", ours["send_to_drained_ms"]),
        _stat_row("drained -> scheduled (ours)", ours["drained_to_scheduled_ms"]),
        _stat_row("send -> shown (on/after-line hits)", grid["send_to_shown_ms"]),
        f"  target drained -> scheduled p99 < {TARGET_MS:g} ms:"
        f" {_pf(res['targets']['scheduled_pass'])}",
        f"  hits on/after their line on a free lion (start at once): {grid['eligible']};"
        f" shown in the next frame {grid['shown_next_frame']}, later {grid['shown_later']},"
        f" never {grid['missing']}: {_pf(res['targets']['next_frame_pass'])}",
        "",
        f"  loss: the same {res['hits']} kicks, receivers side by side",
        f"  {'receiver':<32}  {'main thread':<16}  {'received':>9}  {'lost':>5}"
        f"  {'p50 ms':>7}  {'p99 ms':>7}  {'max ms':>7}",
        f"  {_RECEIVERS['queue']:<32}  {'live frame loop':<16}"
        f"  {ours['received']:>9}  {ours['lost']:>5}"
        f"  {_num(ours['send_to_drained_ms']['p50']):>7}"
        f"  {_num(ours['send_to_drained_ms']['p99']):>7}"
        f"  {_num(ours['send_to_drained_ms']['max']):>7}",
    ]
    for row in res["loss"]:
        s = row["send_to_receipt_ms"]
        lines.append(
            f"  {_RECEIVERS[row['receiver']]:<32}  {_MAINS[row['main']]:<16}"
            f"  {row['received']:>9}  {row['lost']:>5}"
            f"  {_num(s['p50']):>7}  {_num(s['p99']):>7}  {_num(s['max']):>7}"
        )
    lost = {(r["receiver"], r["main"]): r["lost"] for r in res["loss"]}
    lines += [
        "  (ms: send -> callback; for our queue send -> drained, which waits for the frame)",
        f"  busy troupe loop: our queue lost {lost[('queue', 'busy')]}, the mido callback"
        f" {lost[('mido', 'busy')]}, the python-rtmidi callback"
        f" {lost[('rtmidi_callback', 'busy')]}; idle mido callback {lost[('mido', 'idle')]}"
        " (no GIL contention: what JACK itself drops here, e.g. in xruns)",
    ]
    return lines


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rhycap-live bench live",
        description="Benchmark the live MIDI input path (needs a JACK server or ALSA).",
    )
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_HITS} hits, not {HITS}")
    parser.add_argument("--json", metavar="FILE", type=Path, help="also write the numbers here")
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """``python -m rhycap_live.bench.live [--quick] [--json FILE]``; prints the report.
    Returns 0 when it ran or was skipped for want of a MIDI system, 2 on bad arguments."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    m = machine()
    banner("live benchmark", args.quick, m)
    res = bench_live(QUICK_HITS if args.quick else HITS, quick=args.quick)
    print()
    print("\n".join(report_lines(res)))
    write_json(args.json, {"machine": m, "quick": args.quick, "live": res})
    return 0


def main() -> None:
    """Entry point: ``python -m rhycap_live.bench.live [args]``."""
    sys.exit(run())


if __name__ == "__main__":
    main()
