"""OSC out (``--osc-out HOST:PORT``): what the show does, as OSC messages over UDP.

A sink of the frame loop. Each frame sends one bundle per target, time-tagged for the
frame's own time, holding what happened by then: the hits it took, the actions it started,
the sixteenth lines of the grid it crossed as beats and bars, the tempo when it changed,
and, ``rate`` times a second, each lion's place. The addresses and their arguments are in
``docs/osc.md`` (``ADDRESSES`` here). A target that cannot be reached is told once; the show
goes on.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable, Sequence

from pythonosc.osc_bundle_builder import OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

from ..core.conductor import Conductor, HitRecord
from ..core.director import Frame
from ..core.forms import GESTURES, STANCES
from ..core.rotations import yaw_of
from ..run.clock import Clock, WallClock
from .endpoint import Target, parse_target

__all__ = [
    "ADDRESSES",
    "DEFAULT_RATE",
    "OscOut",
    "Target",
    "action_name",
    "parse_target",
    "run_unix_time",
]

#: Every address we send, with its arguments (``docs/osc.md`` is this table, in words).
ADDRESSES = {
    "/rhycap/hit": "t:f port:s channel:i note:i velocity:i command:s",
    "/rhycap/action": "lion:i dancer:i kind:s code:s name:s t:f",
    "/rhycap/beat": "beat:i t:f",
    "/rhycap/bar": "bar:i t:f",
    "/rhycap/tempo": "bpm:f source:s",
    "/rhycap/lion": "lion:i x:f z:f heading:f",
}
#: Lions' places a second, by default (``--osc-rate``).
DEFAULT_RATE = 30.0
#: Sixteenths a beat and beats a bar (the grid is 4/4).
LINES_PER_BEAT = 4
BEATS_PER_BAR = 4


def _message(address: str, *args: float | int | str) -> OscMessageBuilder:
    msg = OscMessageBuilder(address=address)
    for arg in args:
        kind = "s" if isinstance(arg, str) else ("i" if isinstance(arg, int) else "f")
        msg.add_arg(arg, kind)
    return msg


def action_name(kind: str, code: str) -> str:
    """The stance's or the gesture's name of an action code (its first digit)."""
    forms = STANCES if kind == "stance" else GESTURES
    form = forms.get(int(code[0])) if code[:1].isdigit() else None
    return form.name if form is not None else ""


class OscOut:
    """The OSC-out sink: ``targets`` get a bundle a frame of what ``conductor``'s show did.

    Args:
        unix_time: the run time ``t`` (seconds) as Unix time, for the bundles' time tags
            (the live loop's wall clock; on file time, from the run's start).
        rate: lions' places sent a second.
    """

    name = "OSC out"

    def __init__(
        self,
        targets: Sequence[Target],
        conductor: Conductor,
        unix_time: Callable[[float], float],
        rate: float = DEFAULT_RATE,
    ) -> None:
        self.targets = list(targets)
        self.conductor = conductor
        self.unix_time = unix_time
        self.period = 1.0 / rate if rate > 0 else float("inf")
        self.sent = 0
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._addresses = [self._resolve(t) for t in self.targets]
        self._last_line: int | None = None
        self._tempo: tuple[float, str] | None = None
        self._next_place = 0.0

    def _resolve(self, target: Target) -> tuple[str, int] | None:
        try:
            return socket.gethostbyname(target.host), target.port
        except OSError as err:
            self.conductor.tell(f"OSC out {target.text}: {err}")
            return None

    def frame_messages(
        self, frame: Frame, hits: Sequence[HitRecord]
    ) -> list[tuple[float, OscMessageBuilder]]:
        """What ``frame`` sends, each with the run time it happened at, in this order:
        hits, actions, beat and bar (at their grid line), tempo and places (at the frame)."""
        t = frame.t
        out = [
            (h.t, _message("/rhycap/hit", h.t, h.port, h.channel, h.note, h.velocity,
                           h.command or ""))
            for h in hits
            if h.source == "midi"  # a remote's command is not a hit
        ]  # fmt: skip
        for a in frame.actions:
            name = action_name(a.kind, a.code)
            msg = _message("/rhycap/action", a.dancer // 2, a.dancer, a.kind, a.code, name,
                           a.t_start)  # fmt: skip
            out.append((a.t_start, msg))
        grid = self.conductor.grid
        line, line_t = grid.nearest_line(t)
        if line_t > t:  # the last line crossed is the one before
            line, line_t = grid.nearest_line(line_t - grid.sixteenth(line_t))
        if self._last_line is None or line > self._last_line:
            if self._last_line is not None and line % LINES_PER_BEAT == 0:
                beat = line // LINES_PER_BEAT
                out.append((line_t, _message("/rhycap/beat", beat, line_t)))
                if beat % BEATS_PER_BAR == 0:
                    bar = beat // BEATS_PER_BAR + 1
                    out.append((line_t, _message("/rhycap/bar", bar, line_t)))
            self._last_line = line
        tempo = (round(grid.bpm(t), 3), self.conductor.tempo_source)
        if tempo != self._tempo:
            self._tempo = tempo
            out.append((t, _message("/rhycap/tempo", tempo[0], tempo[1])))
        if t >= self._next_place:
            self._next_place = t + self.period
            heads = frame.poses.root[0::2]
            headings = yaw_of(frame.facing[0::2])
            for lion, ((x, _, z), heading) in enumerate(zip(heads, headings, strict=True)):
                msg = _message("/rhycap/lion", lion, float(x), float(z), float(heading))
                out.append((t, msg))
        return out

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        """Send what ``frame`` did: one bundle per moment, time-tagged for it."""
        by_time: dict[float, list[OscMessageBuilder]] = {}
        for when, msg in self.frame_messages(frame, hits):
            by_time.setdefault(when, []).append(msg)
        for when, messages in sorted(by_time.items()):
            # Unix seconds: python-osc writes them as an NTP time tag (its hint says int)
            bundle = OscBundleBuilder(self.unix_time(when))  # type: ignore[arg-type]
            for msg in messages:
                bundle.add_content(msg.build())
            self._send(bundle.build().dgram, len(messages))

    def _send(self, data: bytes, count: int) -> None:
        for target, address in zip(self.targets, self._addresses, strict=True):
            if address is None:
                continue
            try:
                self._sock.sendto(data, address)
                self.sent += count
            except OSError as err:  # nobody listening, a pulled cable: told once
                self.conductor.tell(f"OSC out {target.text}: {err}")

    def close(self, failed: bool) -> None:
        self._sock.close()


def run_unix_time(clock: Clock | object) -> Callable[[float], float]:
    """Run time -> Unix time on ``clock``: on the wall clock from its origin (run time 0);
    on file time from the moment the first frame is sent (so a replay's bundles keep the
    file's spacing). The wall clock's own ``time`` is read beside ``time.time`` (a show on
    Ableton Link's clock does not count on ``time.monotonic``)."""
    offset = time.time() - (clock.time() if isinstance(clock, WallClock) else time.monotonic())
    start: list[float] = []

    def unix(t: float) -> float:
        if isinstance(clock, WallClock):
            return offset + clock.origin + t
        if not start:
            start.append(time.time() - t)
        return start[0] + t

    return unix
