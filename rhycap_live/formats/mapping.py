"""MIDI mappings (``mappings/*.toml``) -> :class:`~rhycap_live.core.mapping.Mapping`.

A mapping is a TOML file (the format is documented in ``mappings/README.md``)::

    name      = "General MIDI drums"       # default: the file's stem
    reference = "GM Level 1 percussion key map"   # optional: the note map it follows
    curve     = "linear"                   # velocity curve: linear, soft, hard, fixed or [curves]
    [curves]                               # optional: curves of your own, as points
    gentle    = [[0, 0.0], [96, 0.5], [127, 1.0]]  # [velocity, exaggeration], ...
    [notes]                                # note number 0-127 -> command
    36 = "step"                            # kick: a stance step, 4 sixteenths
    38 = "gesture 1 left 4"                # snare: aim to the left, 4 sixteenths
    40 = { command = "gesture 2", accent = 0.5, accent_kind = "shake" }  # a pad's accent
    [controls]                             # controller (CC) number 0-127 -> command
    4  = "timing"                          # the hi-hat pedal
    [[route]]                              # optional, any number: events -> a lion
    port    = "TD-17"                      # a substring of the port's name, any case
    channel = 10                           # 1-16
    lion    = 1                            # default 0
    midi_offset_ms = 12                    # its hits arrive 12 ms late (a slow USB kit)
    [route.notes]                          # bindings for this route's events only
    38 = "gesture 4"
    [drums_out]                            # the notes that sound a play's beat tracks
    drum = 41
    strike = 37
    gong = 52
    cymbal = 49
    channel = 10

The command grammar is in :mod:`rhycap_live.core.mapping`. Anything wrong raises
:class:`MappingError` naming the file, the place (``[notes].38``, ``[[route]] 2.channel``,
``[[route]] 1.notes.38``, ``[curves].gentle point 2``, 1-based) and the reason. A
``phrase`` file is not looked for here: the live show reports a missing one on screen.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from collections.abc import Mapping as MappingABC
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rhycap_live.core.accent import KINDS as ACCENT_KINDS
from rhycap_live.core.mapping import (
    BUILTIN_CURVES,
    DEFAULT_CURVE,
    DEFAULT_DRUMS_OUT,
    DEFAULT_DRUMS_OUT_CHANNEL,
    Binding,
    CommandError,
    Curve,
    Input,
    Mapping,
    Route,
    parse_command,
)
from rhycap_live.core.script import BEAT_TRACKS
from rhycap_live.formats import bundled, play
from rhycap_live.formats.errors import MappingError, PlayError
from rhycap_live.formats.settings import MIDI_LIMIT_MS

__all__ = [
    "DEFAULT_MAPPING",
    "default_mapping",
    "load_mapping",
    "mapping_from_table",
    "parse_mapping",
    "shipped_mapping",
    "shipped_mappings",
]

DEFAULT_MAPPING = "general_midi"

TOP_KEYS = ("name", "reference", "curve", "curves", "notes", "controls", "route", "drums_out")
ROUTE_KEYS = ("port", "channel", "lion", "midi_offset_ms", "notes", "controls")
DRUMS_OUT_KEYS = (*BEAT_TRACKS, "channel")
PAD_KEYS = ("command", "accent", "accent_kind")  # a note bound as an inline table
TABLES = ("curves", "notes", "controls", "drums_out")
ARRAYS = ("route",)
MAX_LION = 1023  # lions are numbered 0.. on the stage; more than this is a typo
MAX_CURVE_POINTS = 128
_NUMBER_KEY_RE = re.compile(r"[0-9]{1,3}")
_CURVE_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")


# ---------------------------------------------------------------- entry points


def load_mapping(path: str | Path) -> Mapping:
    """Read and parse the mapping file at ``path``; raises :class:`MappingError` if bad."""
    source = str(path)
    with _as_mapping_error():
        text = play.read_text(Path(path), source, what="mapping file")
    return parse_mapping(text, source)


def parse_mapping(text: str, source: str) -> Mapping:
    """Parse mapping TOML ``text``; ``source`` names the file in messages and the name."""
    with _as_mapping_error():
        data = play.parse_toml(text, source)
    return mapping_from_table(data, source)


def default_mapping() -> Mapping:
    """The shipped General MIDI mapping (``mappings/general_midi.toml``)."""
    return load_mapping(shipped_mapping(DEFAULT_MAPPING))


def shipped_mappings() -> tuple[str, ...]:
    """The names (file stems) of the shipped mappings, sorted; () if the folder is gone."""
    return bundled.bundled_names(bundled.MAPPING)


def shipped_mapping(name: str) -> Path:
    """The file of the shipped mapping ``name`` (a file stem such as ``roland_td17``)."""
    return bundled.bundled_file(bundled.MAPPING, name)


def mapping_from_table(table: MappingABC[str, Any], source: str) -> Mapping:
    """A mapping from a parsed TOML ``table`` (a mapping file's top level)."""
    at = _Places(source)
    at.check_keys(table, TOP_KEYS, "top level")
    name = _name(table, at)
    reference = _text(table, "reference", at, required=False)
    curves = _curves(table, at)
    known = (*BUILTIN_CURVES, *curves)
    curve = _curve_name(table, known, at)
    context = _Context(at, curve, known)
    notes = _bindings(table, "notes", "note", context, "")
    controls = _bindings(table, "controls", "control", context, "")
    routes = _routes(table, context)
    if not notes and not controls and not any(r.notes or r.controls for r in routes):
        raise at.error("top level", "binds nothing: give a [notes] or [controls] table")
    drums_out, channel = _drums_out(table, at)
    return Mapping(
        name=name,
        source=source,
        reference=reference,
        curve=curve,
        curves=curves,
        notes=notes,
        controls=controls,
        routes=routes,
        drums_out=drums_out,
        drums_out_channel=channel,
    )


# ---------------------------------------------------------------- places and keys


@dataclass(frozen=True)
class _Places:
    """The file, for messages."""

    source: str

    def error(self, where: str, reason: str) -> MappingError:
        return MappingError(self.source, where, reason)

    def check_keys(self, table: MappingABC[str, Any], allowed: tuple[str, ...], where: str) -> None:
        for key, value in table.items():
            if key not in allowed:
                shown = ", ".join(
                    f"[[{k}]]" if k in ARRAYS else f"[{k}]" if k in TABLES else k for k in allowed
                )
                tables = isinstance(value, list) and bool(value)
                tables = tables and all(isinstance(v, dict) for v in value)
                what = "table" if isinstance(value, dict) or tables else "key"
                raise self.error(where, f"unknown {what} {key!r} (allowed: {shown})")


@dataclass(frozen=True)
class _Context:
    """What parsing a command needs: the places, the default curve, the known curves."""

    at: _Places
    curve: str
    curves: tuple[str, ...]


@contextmanager
def _as_mapping_error() -> Iterator[None]:
    """Re-raise the play module's errors (reading the file, TOML syntax) as MappingError."""
    try:
        yield
    except PlayError as err:
        raise MappingError(err.file, err.where, err.reason) from None


def _integer(value: object, low: int, high: int, at: _Places, where: str, what: str) -> int:
    """``value`` as an integer in ``low..high``; ``what`` names it in the reason."""
    if isinstance(value, bool) or not isinstance(value, int):
        found = play.type_name(value)
        raise at.error(where, f"{what} must be an integer {low}-{high}, found {found}")
    if not low <= value <= high:
        raise at.error(where, f"{what} must be {low}-{high}, found {value}")
    return value


def _table(
    table: MappingABC[str, Any], key: str, at: _Places, where: str
) -> MappingABC[str, Any] | None:
    if key not in table:
        return None
    value = table[key]
    if not isinstance(value, dict):
        raise at.error(where, f"must be a table, found {play.type_name(value)}")
    return value


def _text(table: MappingABC[str, Any], key: str, at: _Places, *, required: bool) -> str:
    if key not in table:
        return ""
    value = table[key]
    if not isinstance(value, str):
        raise at.error(key, f"must be a string, found {play.type_name(value)}")
    if required and not value.strip():
        raise at.error(key, "must not be empty")
    return value


def _name(table: MappingABC[str, Any], at: _Places) -> str:
    if "name" not in table:
        return Path(at.source).stem
    return _text(table, "name", at, required=True)


# ---------------------------------------------------------------- curves


def _curves(table: MappingABC[str, Any], at: _Places) -> dict[str, Curve]:
    curves = _table(table, "curves", at, "[curves]")
    if curves is None:
        return {}
    out: dict[str, Curve] = {}
    for name, points in curves.items():
        where = f"[curves].{name}"
        if not _CURVE_NAME_RE.fullmatch(name):
            reason = "a curve's name must be a word (letters, digits, '_', '-'; a letter first)"
            raise at.error(where, reason)
        if name in BUILTIN_CURVES:
            raise at.error(where, f"{name!r} is a built-in curve; give yours another name")
        out[name] = Curve(name, _points(points, at, where))
    return out


def _points(value: object, at: _Places, where: str) -> tuple[tuple[int, float], ...]:
    shape = "an array of [velocity, exaggeration] points such as [[0, 0.0], [127, 1.0]]"
    if not isinstance(value, list):
        raise at.error(where, f"must be {shape}, found {play.type_name(value)}")
    if not 2 <= len(value) <= MAX_CURVE_POINTS:
        raise at.error(where, f"must have 2-{MAX_CURVE_POINTS} points, found {len(value)}")
    points: list[tuple[int, float]] = []
    for i, point in enumerate(value, 1):
        here = f"{where} point {i}"
        if not isinstance(point, list) or len(point) != 2:
            found = f"{len(point)} numbers" if isinstance(point, list) else play.type_name(point)
            raise at.error(here, f"must be [velocity, exaggeration], found {found}")
        velocity = _integer(point[0], 0, 127, at, here, "the velocity")
        ex = point[1]
        if isinstance(ex, bool) or not isinstance(ex, int | float):
            reason = f"the exaggeration must be a number in 0..1, found {play.type_name(ex)}"
            raise at.error(here, reason)
        if math.isnan(ex) or not 0.0 <= ex <= 1.0:
            raise at.error(here, f"the exaggeration must be in 0..1, found {ex!r}")
        if points and velocity <= points[-1][0]:
            reason = f"velocities must increase: {velocity} after {points[-1][0]}"
            raise at.error(here, reason)
        points.append((velocity, float(ex)))
    return tuple(points)


def _curve_name(table: MappingABC[str, Any], known: tuple[str, ...], at: _Places) -> str:
    if "curve" not in table:
        return DEFAULT_CURVE
    value = table["curve"]
    if not isinstance(value, str):
        raise at.error("curve", f"must be a curve's name (a string), found {play.type_name(value)}")
    if value not in known:
        raise at.error("curve", f"unknown curve {value!r} (known: {', '.join(known)})")
    return value


# ---------------------------------------------------------------- bindings and routes


def _bindings(
    table: MappingABC[str, Any], key: str, on: Input, context: _Context, prefix: str
) -> dict[int, Binding]:
    """The ``notes`` / ``controls`` table ``key`` of ``table`` (a route's if ``prefix`` is
    ``[[route]] N``): number -> binding."""
    at = context.at
    head = f"{prefix}.{key}" if prefix else f"[{key}]"
    bindings = _table(table, key, at, head)
    if bindings is None:
        return {}
    what = "note" if on == "note" else "controller (CC)"
    seen: dict[int, str] = {}
    out: dict[int, Binding] = {}
    for number_key, text in bindings.items():
        where = f"{head}.{number_key}"
        if not _NUMBER_KEY_RE.fullmatch(number_key) or int(number_key) > 127:
            reason = f"a key must be a {what} number 0-127, found {number_key!r}"
            raise at.error(where, reason)
        number = int(number_key)
        if number in seen:
            raise at.error(where, f"{what} {number} is bound twice (also as {seen[number]})")
        seen[number] = where
        pad: MappingABC[str, Any] = {}
        if isinstance(text, dict) and on == "note":
            pad = text
            unknown = [key for key in pad if key not in PAD_KEYS]
            if unknown:
                reason = (
                    'must be a command such as "step 4" (a string), found a table with the key'
                    f" {unknown[0]!r} (a pad's table takes {', '.join(PAD_KEYS)})"
                )
                raise at.error(where, reason)
            if "command" not in pad:
                raise at.error(where, 'needs a command, such as { command = "step", accent = 0.5 }')
            text = pad["command"]
            where = f"{where}.command"
        if not isinstance(text, str):
            example = '"step 4"' if on == "note" else '"timing"'
            found = play.type_name(text)
            raise at.error(where, f"must be a command such as {example} (a string), found {found}")
        try:
            binding = parse_command(text, on, curve=context.curve, curves=context.curves)
        except CommandError as err:
            raise at.error(where, str(err)) from None
        out[number] = _pad_accent(binding, pad, at, f"{head}.{number_key}")
    return out


def _pad_accent(binding: Binding, pad: MappingABC[str, Any], at: _Places, where: str) -> Binding:
    """``binding`` with the pad's ``accent`` (0..1) and ``accent_kind``, where given."""
    accent, kind = binding.accent, binding.accent_kind
    if "accent" in pad:
        value = pad["accent"]
        if isinstance(value, bool) or not isinstance(value, int | float):
            found = play.type_name(value)
            raise at.error(f"{where}.accent", f"must be a number in 0..1, found {found}")
        if math.isnan(value) or not 0.0 <= value <= 1.0:
            raise at.error(f"{where}.accent", f"must be in 0..1 (0 turns it off), found {value!r}")
        accent = float(value)
    if "accent_kind" in pad:
        value = pad["accent_kind"]
        if not isinstance(value, str) or value.lower() not in ACCENT_KINDS:
            shown = repr(value) if isinstance(value, str) else play.type_name(value)
            reason = f"must be one of {', '.join(ACCENT_KINDS)}, found {shown}"
            raise at.error(f"{where}.accent_kind", reason)
        kind = value.lower()
    return replace(binding, accent=accent, accent_kind=kind)


def _routes(table: MappingABC[str, Any], context: _Context) -> tuple[Route, ...]:
    at = context.at
    if "route" not in table:
        return ()
    value = table["route"]
    if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
        if isinstance(value, dict):
            reason = "must be an array of tables: write [[route]] (not [route]) before each one"
        else:
            reason = f"must be an array of tables [[route]], found {play.type_name(value)}"
        raise at.error("[[route]]", reason)
    routes: list[Route] = []
    seen: dict[tuple[str | None, int | None], int] = {}
    for i, item in enumerate(value, 1):
        prefix = f"[[route]] {i}"
        at.check_keys(item, ROUTE_KEYS, prefix)
        port = None
        if "port" in item:
            port = item["port"]
            if not isinstance(port, str):
                raise at.error(f"{prefix}.port", f"must be a string, found {play.type_name(port)}")
            if not port.strip():
                raise at.error(f"{prefix}.port", "must not be empty (leave the key out instead)")
        channel = None
        if "channel" in item:
            channel = _integer(item["channel"], 1, 16, at, f"{prefix}.channel", "a channel")
        lion = _integer(item.get("lion", 0), 0, MAX_LION, at, f"{prefix}.lion", "a lion")
        match = (port.casefold() if port is not None else None, channel)
        if match in seen:
            reason = f"matches the same port and channel as [[route]] {seen[match]}"
            raise at.error(prefix, reason)
        seen[match] = i
        notes = _bindings(item, "notes", "note", context, prefix)
        controls = _bindings(item, "controls", "control", context, prefix)
        offset = _midi_offset(item, at, f"{prefix}.midi_offset_ms")
        routes.append(Route(port, channel, lion, notes, controls, offset))
    return tuple(routes)


def _midi_offset(item: MappingABC[str, Any], at: _Places, where: str) -> float | None:
    """A route's ``midi_offset_ms`` in seconds (None when it has none)."""
    if "midi_offset_ms" not in item:
        return None
    value = item["midi_offset_ms"]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise at.error(where, f"must be a number of milliseconds, found {play.type_name(value)}")
    if not math.isfinite(value) or not 0.0 <= value <= MIDI_LIMIT_MS:
        reason = f"must be in 0..{MIDI_LIMIT_MS:g} ms (a port cannot deliver early), found {value}"
        raise at.error(where, reason)
    return float(value) / 1000.0


def _drums_out(table: MappingABC[str, Any], at: _Places) -> tuple[dict[str, int], int]:
    drums = _table(table, "drums_out", at, "[drums_out]")
    notes = dict(DEFAULT_DRUMS_OUT)
    if drums is None:
        return notes, DEFAULT_DRUMS_OUT_CHANNEL
    at.check_keys(drums, DRUMS_OUT_KEYS, "[drums_out]")
    for track in BEAT_TRACKS:
        if track in drums:
            notes[track] = _integer(drums[track], 0, 127, at, f"[drums_out].{track}", "a note")
    channel = DEFAULT_DRUMS_OUT_CHANNEL
    if "channel" in drums:
        channel = _integer(drums["channel"], 1, 16, at, "[drums_out].channel", "a channel")
    return notes, channel
