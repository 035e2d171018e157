"""Record the bundled drum session ``sessions/courtyard_jam.mid`` through the live show.

A scripted drummer plays a ~30 second lion-dance groove at 96 BPM (General MIDI drums,
channel 10) into ``rhycap-live live --record`` over real virtual MIDI ports on a private
JACK server with the dummy driver, so the file is a genuine recording of the live pipeline
(ports, arrival stamps, the crash-safe recorder), not a file written by hand.

What the script does:

1. starts ``jackd -S -r -n <unique name> -d dummy -r 48000 -p 64`` and waits until a
   client can connect (``-S``, synchronous mode: in JACK2's default asynchronous mode, with
   the dummy driver and no realtime scheduling, a few per cent of the MIDI messages between
   two clients go missing when a client is late for its cycle; synchronous mode loses
   none);
2. starts ``python -m rhycap_live live --headless --midi-api jack --virtual courtyard-kit
   --record <tmp>/courtyard_jam.mid --stage plays/stages/courtyard.toml --tempo 96
   --seconds <N>`` (the recording goes to a temporary folder with its journal; only the
   ``.mid`` is copied to ``--out``);
3. opens the show's port with an rtmidi ``MidiOut`` and, once the show reports the port
   connected (its frames run), clicks the hi-hat pedal 16 times and reads the show's
   journal to learn where the clicks landed on the show's clock (the show's grid line 0 is
   its start), so the drummer plays on the show's sixteenth grid like a drummer who hears
   the click (and re-locks from the journal once a bar while playing);
4. plays the score in real time (absolute ``time.monotonic`` targets, note-on ``0x99`` and
   note-off ``0x89`` a few ms later), with deterministic seeded human timing and velocity;
5. stops the show with SIGINT a moment after the last note, checks that it exited with 0
   and that its journal holds every message sent, and stops ``jackd``;
6. keeps the take if every message left within 5 ms of its time, else tries again (a busy
   machine can hold the sender back; ``--takes``, default 3, then the cleanest is kept), and
   copies its ``.mid`` to ``--out``.

The score (bars of 4/4, 2.5 s each; bar 0 is the count-in):

* bar 0: four closed hi-hats and a hi-mid tom pickup (horse stance);
* bars 1-11: two-bar phrases, each opened by a crash (an accented step) and closed by a tom
  fill that picks the next phrase's stance: horse, cat, triangle step, bow-and-arrow, cross
  step, horse; kicks step on the beats (the second bar of a phrase syncopated: "1 2 3&"
  or "1 2& 4"); snare (aim) or side stick (pull back) on the backbeats; ride shakes, an
  open hi-hat (look left) and an electric-snare push-up now and then; a bongo and a conga
  move the goal so the lion wanders the courtyard; closed hi-hat eighths keep time;
* bar 12: the last crash and kick.

Re-record (needs ``jackd``; about 40 s a take)::

    .venv/bin/python sessions/perform_courtyard_jam.py [--out sessions/courtyard_jam.mid]

``--seed N`` changes the human feel; ``--takes N`` how many takes it may try;
``--trace FILE.jsonl`` also keeps the kept take's live motion trace (replaying the recording
gives the same actions).

The same seed gives the same performance up to the real-time scheduling (a JACK period,
1.3 ms, and the sender's wake-ups).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from rhycap_live.live.jack_server import JackStartError, dummy_server

REPO = Path(__file__).resolve().parents[1]
STAGE = REPO / "plays" / "stages" / "courtyard.toml"
PORT = "courtyard-kit"
BPM = 96.0
BEAT = 60.0 / BPM  # seconds
SIXTEENTH = BEAT / 4.0
BAR = 4.0 * BEAT
BARS = 12  # the count-in and eleven bars of groove; the last hit falls on bar 12's line
SEED = 1996
CHANNEL = 10
NOTE_OFF_AFTER = 0.006  # seconds from a note-on to its note-off
TAIL = 2.0  # seconds the show runs on after the last note before SIGINT
CLICKS = 16  # hi-hat pedal clicks before the count-in that lock the drummer onto the show
CLICK_VELOCITY = 40  # the clicks' velocities are 40, 41, ... (each one found in the journal)
CLEAN_TAKE = 0.005  # seconds: a take whose every message left within this of its time

# General MIDI drum notes (mappings/general_midi.toml says what each does)
KICK = 36  # step
SIDE_STICK = 37  # gesture 3: pull back
SNARE = 38  # gesture 1: aim, front
E_SNARE = 40  # gesture 2: push up
FLOOR_TOM_LOW = 41  # stance 4: triangle step
HAT_CLOSED = 42  # nothing: keeps time
FLOOR_TOM_HIGH = 43  # stance 3: cat stance
HAT_PEDAL = 44  # nothing: keeps time (the calibration click)
TOM_LOW = 45  # stance 2: bow-and-arrow
HAT_OPEN = 46  # gesture 1 left: look left
TOM_HIGH_MID = 48  # stance 1: horse stance
CRASH_1 = 49  # accent
TOM_HIGH = 50  # stance 5: cross step
RIDE = 51  # gesture 4: shake
RIDE_BELL = 53  # gesture 5 8: bow, two beats
CRASH_2 = 57  # accent
BONGO_HI = 60  # goal left
BONGO_LO = 61  # goal right
CONGA_MUTE = 62  # goal ahead

#: The stance of each two-bar phrase (first bar, form, the tom fill that leads into it).
PHRASES: list[tuple[int, str, tuple[int, ...]]] = [
    (1, "horse", (TOM_HIGH_MID,)),  # the count-in's pickup
    (3, "cat", (TOM_HIGH_MID, TOM_HIGH_MID, FLOOR_TOM_HIGH, FLOOR_TOM_HIGH)),
    (5, "triangle step", (FLOOR_TOM_HIGH, FLOOR_TOM_HIGH, FLOOR_TOM_LOW, FLOOR_TOM_LOW)),
    (7, "bow-and-arrow", (TOM_HIGH, TOM_HIGH_MID, TOM_LOW, TOM_LOW)),
    (9, "cross step", (TOM_LOW, TOM_HIGH_MID, TOM_HIGH, TOM_HIGH)),
    (11, "horse", (TOM_HIGH, TOM_HIGH, TOM_HIGH_MID, TOM_HIGH_MID)),
]

#: Kick patterns, sixteenth lines of a bar: on the beats, and two syncopated ones (a kick
#: never falls while the step of the one before is still going: that one would wait).
STRAIGHT = (0, 4, 8, 12)
THREE_AND = (0, 4, 10)  # "1 2 3&": the third step on the off-beat, a breath before 1
TWO_AND = (0, 6, 12)  # "1 2& 4"
KICKS = {2: THREE_AND, 4: TWO_AND, 6: THREE_AND, 8: STRAIGHT, 10: TWO_AND}

#: Goal pads: (bar, sixteenth line, note). The lion sets off north for the butterfly; the
#: drummer sends it wandering: the high bongo (ahead-left) takes it into the gap between
#: the well and the flower bed, the muted conga (ahead) on past the flower bed's east end,
#: and the conga again round the bed's north side to the butterfly after all. Each goal
#: is 2.5 m from where the lion will stand, so the pads fall where the lion is not starting
#: a step (a rest, or standing after arriving): a few ms of timing cannot change the goal.
GOALS: list[tuple[int, int, int]] = [
    (4, 11, BONGO_HI),
    (6, 9, CONGA_MUTE),
    (9, 2, CONGA_MUTE),
]

#: Per-pad feel, seconds: the kick and toms push a little, the backbeat lays back.
FEEL = {
    KICK: -0.002,
    SNARE: 0.004,
    SIDE_STICK: 0.004,
    FLOOR_TOM_LOW: -0.003,
    FLOOR_TOM_HIGH: -0.003,
    TOM_LOW: -0.003,
    TOM_HIGH_MID: -0.003,
    TOM_HIGH: -0.003,
}


@dataclass(frozen=True)
class Hit:
    """One stroke: ``t`` seconds from the count-in's first beat, a GM note, a velocity."""

    t: float
    note: int
    velocity: int


def score(seed: int = SEED) -> list[Hit]:
    """The performance, in time order (deterministic for a seed)."""
    rng = random.Random(seed)
    hits: list[Hit] = []

    def play(bar: int, line: float, note: int, velocity: int, at: float | None = None) -> float:
        """A stroke on sixteenth ``line`` of ``bar`` (or at ``at`` seconds), humanised."""
        if at is None:
            jitter = max(-0.008, min(0.008, rng.gauss(0.0, 0.003)))
            at = bar * BAR + line * SIXTEENTH + FEEL.get(note, 0.0) + jitter
        v = max(1, min(127, round(velocity + rng.gauss(0.0, 4.0))))
        hits.append(Hit(at, note, v))
        return at

    fills = {first - 1: toms for first, _, toms in PHRASES}
    starts = {first for first, _, _ in PHRASES}
    goals = {(bar, line): note for bar, line, note in GOALS}
    # the count-in: four closed hi-hats and a hi-mid tom pickup on the 4& (horse stance)
    for beat, v in enumerate((96, 70, 80, 72)):
        play(0, 4 * beat, HAT_CLOSED, v)
    play(0, 14, TOM_HIGH_MID, 92)

    for bar in range(1, BARS):
        fill = fills.get(bar)
        ride = bar in (2, 6, 10)  # the ride shakes on beat 3
        bell = bar == BARS - 1  # the last bar: a two-beat bow on the ride bell
        sneaky = bar in (3, 4, 9, 10)  # cat and cross step: side stick, not snare
        # kicks, the downbeat's with a crash at a phrase start (the crash first: accent)
        for line in KICKS.get(bar, STRAIGHT):
            kick_v = 114 if line == 0 else (104 if line % 4 else 92)
            t = play(bar, line, KICK, kick_v)
            if line == 0 and bar in starts:
                crash = CRASH_1 if bar % 4 == 1 else CRASH_2
                play(bar, line, crash, 118, at=t - 0.003 - abs(rng.gauss(0.0, 0.002)))
        # backbeats: beat 2 always, beat 4 unless the toms or the ride bell have it
        back = SIDE_STICK if sneaky else SNARE
        play(bar, 4, back, 84 if sneaky else 100)
        if fill is None and not bell:
            play(bar, 12, back, 88 if sneaky else 110)
        # gestures now and then on beat 3
        if ride:
            play(bar, 8, RIDE, 90)
        elif bell:
            play(bar, 8, RIDE_BELL, 104)
        elif bar == 5:
            play(bar, 8, E_SNARE, 106)  # the lion rears up as the triangle steps begin
        elif bar in (7, 9):
            play(bar, 8, HAT_OPEN, 92)  # looks left
        # a tom fill on beat 4 chooses the next phrase's stance (the last tom decides)
        if fill:
            for k, tom in enumerate(fill):
                play(bar, 12 + k, tom, 84 + 10 * k)
        # hi-hat eighths keep time where the hands are free
        for line in range(0, 16, 2):
            crash_here = line == 0 and bar in starts
            busy = (
                crash_here
                or (fill is not None and line >= 12)
                or ((ride or bell) and line in (8, 10))
                or (bar in (7, 9) and line == 8)
                or (bar, line) in goals
            )
            if not busy:
                play(bar, line, HAT_CLOSED, 78 if line % 4 == 0 else 56)
        for (goal_bar, line), note in goals.items():
            if goal_bar == bar:
                play(bar, line, note, 96)
    # the end: crash and kick on the last bar line
    t = play(BARS, 0, KICK, 120)
    play(BARS, 0, CRASH_1, 124, at=t - 0.003)
    hits.sort(key=lambda h: h.t)
    return hits


def messages(hits: list[Hit]) -> list[tuple[float, list[int]]]:
    """Note-ons and their note-offs on channel 10, in time order."""
    on, off = 0x90 | (CHANNEL - 1), 0x80 | (CHANNEL - 1)
    out = [(h.t, k, [on, h.note, h.velocity]) for k, h in enumerate(hits)]
    out += [(h.t + NOTE_OFF_AFTER, len(hits) + k, [off, h.note, 0]) for k, h in enumerate(hits)]
    out.sort(key=lambda m: (m[0], m[1]))
    return [(t, data) for t, _, data in out]


# -- the rig ---------------------------------------------------------------------------


def _rtmidi() -> Any:
    import rtmidi

    return rtmidi


def open_sender(port: str, timeout: float = 20.0) -> Any:
    """An rtmidi output connected to the show's virtual input ``port``."""
    rtmidi = _rtmidi()
    out = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, "courtyard-drummer")
    deadline = time.monotonic() + timeout
    while True:
        hits = [i for i, p in enumerate(out.get_ports()) if port in p]
        if hits:
            out.open_port(hits[0])
            return out
        if time.monotonic() > deadline:
            raise RuntimeError(f"the show's port {port} never appeared: {out.get_ports()}")
        time.sleep(0.01)


def wait_until(target: float) -> None:
    """Sleep to ``target`` (time.monotonic), the last 2 ms spinning."""
    while True:
        left = target - time.monotonic()
        if left <= 0:
            return
        time.sleep(left - 0.002 if left > 0.003 else 0)


def journal_messages(journal: Path) -> list[tuple[float, list[int]]]:
    """The messages of a recording's journal: ``(show time, bytes)``."""
    out = []
    for line in journal.read_text(encoding="utf-8").splitlines():
        try:
            obj = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line being written
        if "raw" in obj:
            out.append((float(obj["t"]), [int(b) for b in obj["raw"]]))
    return out


def journal_time(journal: Path, data: list[int], timeout: float = 3.0) -> float:
    """The show's stamp (seconds from its start) of the first message ``data`` in its
    recording journal."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if journal.exists():
            for t, raw in journal_messages(journal):
                if raw == data:
                    return t
        time.sleep(0.02)
    raise RuntimeError(f"the click {data} never reached the recording's journal {journal}")


def relock(journal: Path, log: list[tuple[float, list[int]]]) -> float | None:
    """``monotonic - show time`` from every message sent so far (``log``: send time and
    bytes, in order) and its stamp in the show's journal (the same order: JACK keeps it and
    the show's stamps never go back): the largest, the message that came out earliest on the
    show's clock, is the truest. None if the journal does not match the log."""
    got = journal_messages(journal)
    pairs = list(zip(log, got, strict=False))
    if not pairs or any(data != raw for (_, data), (_, raw) in pairs):
        return None
    return max(sent - stamp for (sent, _), (stamp, _) in pairs)


def perform(out: Any, journal: Path, hits: list[Hit], seed: int) -> tuple[float, float, float]:
    """Click, lock onto the show's clock, play ``hits``; returns the show time of the count-in,
    how late the latest message left (seconds past its target: the machine's share) and how
    far the lock moved while playing (seconds).

    The show stamps each message on its own clock (seconds from its start, where its grid's
    line 0 is), so the journal gives ``monotonic = show time + offset``. It stamps a port's
    first message when its frame drains the port (up to a frame late) and later ones by
    RtMidi's deltas, pulling the chain back whenever a message would be stamped after the
    frame that drained it: the chain starts late and settles. So the clicks come at
    irregular intervals (each at another phase of the show's frames), the earliest-stamped
    message sets the offset, and the drummer re-locks once a bar while playing.
    """
    rng = random.Random(f"clicks {seed}")
    log: list[tuple[float, list[int]]] = []

    def send(data: list[int]) -> None:
        out.send_message(data)
        log.append((time.monotonic(), data))

    for k in range(CLICKS):
        click = [0x90 | (CHANNEL - 1), HAT_PEDAL, CLICK_VELOCITY + k]
        sent = time.monotonic()
        send(click)
        send([0x80 | (CHANNEL - 1), HAT_PEDAL, 0])
        wait_until(sent + rng.uniform(0.09, 0.17))
    journal_time(journal, click)  # the last click is in
    locked = relock(journal, log)
    if locked is None:
        raise RuntimeError(f"the show's journal {journal} does not hold the clicks sent")
    offset = first = locked
    # the count-in starts on the first bar line of the show's grid at least a second ahead
    start = (int((time.monotonic() - offset + 1.0) / BAR) + 1) * BAR
    print(f"perform: locked onto the show's clock; count-in at show time {start:.3f} s", flush=True)
    late, checked = 0.0, start
    score_messages = messages(hits)
    for i, (t, data) in enumerate(score_messages):
        target = offset + start + t
        wait_until(target)
        send(data)
        late = max(late, time.monotonic() - target)
        following = score_messages[i + 1][0] if i + 1 < len(score_messages) else math.inf
        if t - (checked - start) >= BAR and following - t > 0.05:  # time to read the journal
            checked = start + t
            offset = max(offset, relock(journal, log) or offset)
    return start, late, offset - first


class TakeError(RuntimeError):
    """A take that failed (the server, the show, a lost message): one line for the user."""


@dataclass(frozen=True)
class Take:
    """A recorded take: where it is, the count-in's show time, the latest message's delay
    past its target and how far the lock moved while playing (seconds)."""

    path: Path
    start: float
    late: float
    moved: float


def record_take(jackd: str, hits: list[Hit], seed: int, folder: Path, trace: bool) -> Take:
    """One take in ``folder`` (the recording, its journal, the JACK log and with ``trace``
    the show's trace ``live.jsonl``): a fresh JACK server and show, the performance, the
    checks."""
    name = f"courtyard-jam-{os.getpid()}-{folder.name}"
    os.environ["JACK_DEFAULT_SERVER"] = name  # this process's rtmidi clients, and the show's
    os.environ["JACK_NO_START_SERVER"] = "1"
    record = folder / "courtyard_jam.mid"
    journal = folder / "courtyard_jam.mid.journal"
    seconds = BARS * BAR + 20.0  # the safety net: SIGINT normally ends the show first
    command = [
        sys.executable,
        "-m",
        "rhycap_live",
        "live",
        "--headless",
        "--midi-api",
        "jack",
        "--virtual",
        PORT,
        "--record",
        str(record),
        "--stage",
        str(STAGE),
        "--tempo",
        f"{BPM:g}",
        "--seconds",
        f"{seconds:g}",
    ]
    if trace:
        command += ["--trace", str(folder / "live.jsonl")]
    show: subprocess.Popen[str] | None = None
    with (folder / "jackd.log").open("w") as jack_log, contextlib.ExitStack() as stack:
        try:
            stack.enter_context(dummy_server(jackd, name, jack_log, attempts=(("-S", "-r"),)))
        except JackStartError as err:
            raise TakeError(str(err)) from None
        try:
            show = subprocess.Popen(
                command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            )
            running = threading.Event()
            lines: list[str] = []

            def watch(stream: IO[str]) -> None:
                """Keep the show's stderr; its first port report means its frames run."""
                for line in stream:
                    lines.append(line)
                    if f"port {PORT}: connected" in line:
                        running.set()

            assert show.stderr is not None and show.stdout is not None
            watcher = threading.Thread(target=watch, args=(show.stderr,), daemon=True)
            watcher.start()
            deadline = time.monotonic() + 60
            while not running.wait(timeout=0.1):
                if show.poll() is not None or time.monotonic() > deadline:
                    watcher.join(timeout=10)
                    raise TakeError(f"the show never started its frames: {''.join(lines)}")
            out = open_sender(PORT)
            try:
                time.sleep(0.5)
                start, late, moved = perform(out, journal, hits, seed)
            finally:
                out.close_port()
                out.delete()
            time.sleep(TAIL)
            show.send_signal(signal.SIGINT)
            show.wait(timeout=60)
            watcher.join(timeout=10)
            sys.stderr.write("".join(lines))
            sys.stdout.write(show.stdout.read())
            if show.returncode != 0:
                raise TakeError(f"the show exited with {show.returncode}")
            got = len(journal_messages(journal))
            sent = 2 * CLICKS + len(messages(hits))  # the clicks, their note-offs, the score
            if got != sent:
                raise TakeError(f"sent {sent} messages, the show recorded {got}")
            return Take(record, start, late, moved)
        finally:
            if show is not None and show.poll() is None:
                show.kill()
                show.wait(timeout=10)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=REPO / "sessions" / "courtyard_jam.mid",
        help="where the recording goes (default: sessions/courtyard_jam.mid)",
    )
    parser.add_argument("--seed", type=int, default=SEED, help="the human feel's seed")
    parser.add_argument(
        "--takes",
        type=int,
        default=3,
        help="takes to try at most: the first whose every message left within "
        f"{1000 * CLEAN_TAKE:g} ms of its time is kept, else the cleanest (default 3)",
    )
    parser.add_argument(
        "--trace", type=Path, help="also write the live show's motion trace (JSON Lines)"
    )
    args = parser.parse_args(argv)
    jackd = shutil.which("jackd")
    if jackd is None:
        print("perform: no jackd here (apt-get install jackd2)", file=sys.stderr)
        return 2
    hits = score(args.seed)
    sent = 2 * CLICKS + len(messages(hits))
    with tempfile.TemporaryDirectory(prefix="courtyard-jam-") as tmp_name:
        best: Take | None = None
        for k in range(1, max(1, args.takes) + 1):
            folder = Path(tmp_name) / f"take{k}"
            folder.mkdir()
            try:
                take = record_take(jackd, hits, args.seed, folder, args.trace is not None)
            except RuntimeError as err:  # a TakeError, or the port or journal failing
                print(f"perform: take {k}: {err}", file=sys.stderr)
                continue
            print(
                f"perform: take {k}: all {sent} messages recorded; the latest left "
                f"{1000 * take.late:.1f} ms after its time; the lock moved "
                f"{1000 * take.moved:.1f} ms while playing",
                flush=True,
            )
            if best is None or take.late < best.late:
                best = take
            if take.late <= CLEAN_TAKE:
                break
        if best is None:
            print("perform: no take succeeded; nothing written", file=sys.stderr)
            return 1
        args.out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(best.path, args.out)
        if args.trace is not None:
            args.trace.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(best.path.parent / "live.jsonl", args.trace)
        print(
            f"perform: {len(hits)} hits at {BPM:g} BPM, the count-in at show time "
            f"{best.start:.3f} s; wrote {best.path.parent.name} to {args.out}"
        )
        return 0


if __name__ == "__main__":
    sys.exit(main())
