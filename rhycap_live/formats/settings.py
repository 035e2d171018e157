"""The settings file: the latency offsets a show reads (``rhycap-live calibrate`` writes it).

A small TOML file, by default ``$XDG_CONFIG_HOME/rhycap-live/settings.toml`` (else
``~/.config/rhycap-live/settings.toml``); ``--settings FILE`` points elsewhere::

    # written by rhycap-live calibrate
    av_offset_ms    = 31.5    # the picture (and the window's sound) reaches the drummer late
    audio_offset_ms = 12.0    # the window's sound on its own (default: av_offset_ms)
    midi_offset_ms  = 0.0     # every port's hits arrive this late (a route may say its own)

Every key is optional. Offsets are milliseconds: ``av_offset_ms`` and ``audio_offset_ms``
in ``-AV_LIMIT_MS..AV_LIMIT_MS`` (negative: present late), ``midi_offset_ms`` in
``0..MIDI_LIMIT_MS`` (a port cannot deliver a hit before it is played). A bad file raises
:class:`SettingsError` naming the file, the line and what is wrong.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .errors import PlayError, UserInputError
from .play import parse_toml, read_text, type_name

#: The largest presentation offset, ms (half a second is more than any display lags).
AV_LIMIT_MS = 500.0
#: The largest MIDI offset, ms.
MIDI_LIMIT_MS = 500.0
#: key -> (lowest, highest) in ms.
KEYS: dict[str, tuple[float, float]] = {
    "av_offset_ms": (-AV_LIMIT_MS, AV_LIMIT_MS),
    "audio_offset_ms": (-AV_LIMIT_MS, AV_LIMIT_MS),
    "midi_offset_ms": (0.0, MIDI_LIMIT_MS),
}
APP_DIR = "rhycap-live"
FILE_NAME = "settings.toml"


class SettingsError(UserInputError):
    """A settings file that cannot be used."""

    kind = "settings"


@dataclass(frozen=True)
class Settings:
    """What a settings file says; None where it says nothing. Milliseconds."""

    av_offset_ms: float | None = None
    audio_offset_ms: float | None = None
    midi_offset_ms: float | None = None


def default_path(env: Mapping[str, str] | None = None) -> Path:
    """Where the settings live: ``$XDG_CONFIG_HOME/rhycap-live/settings.toml``, else
    ``$HOME/.config/rhycap-live/settings.toml`` (``env``: default ``os.environ``)."""
    env = os.environ if env is None else env
    config = env.get("XDG_CONFIG_HOME", "")
    if config and Path(config).is_absolute():  # the XDG spec ignores a relative one
        return Path(config) / APP_DIR / FILE_NAME
    home = env.get("HOME") or str(Path.home())
    return Path(home) / ".config" / APP_DIR / FILE_NAME


def load_settings(path: Path, required: bool) -> Settings:
    """The settings in ``path``; a missing file gives empty settings unless ``required``
    (``--settings FILE`` names it, so it must exist)."""
    source = str(path)
    if not required and not path.exists():
        return Settings()
    try:
        text = read_text(path, source, what="settings file")
        table = parse_toml(text, source)
    except PlayError as err:
        raise SettingsError(err.file, err.where, err.reason) from None
    return parse_settings(table, text, source)


def parse_settings(table: Mapping[str, object], text: str, source: str) -> Settings:
    """Settings from a parsed TOML ``table`` (``text`` to name the line of a bad key)."""
    values: dict[str, float] = {}
    for key, value in table.items():
        where = _line_of(key, text)
        if key not in KEYS:
            raise SettingsError(source, where, f"unknown key {key!r} (allowed: {', '.join(KEYS)})")
        low, high = KEYS[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            reason = f"{key} must be a number of milliseconds, found {type_name(value)}"
            raise SettingsError(source, where, reason)
        if not math.isfinite(value) or not low <= value <= high:
            raise SettingsError(
                source, where, f"{key} must be in {low:g}..{high:g} ms, found {value}"
            )
        values[key] = float(value)
    return Settings(**values)


def _line_of(key: str, text: str) -> str:
    """``line L`` of the line that sets ``key`` at the top level (empty if not found)."""
    pattern = re.compile(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=")
    for number, line in enumerate(text.splitlines(), 1):
        if pattern.match(line):
            return f"line {number}"
    return ""


def settings_text(settings: Settings, comments: list[str]) -> str:
    """The TOML of ``settings`` (keys that are None left out), ``comments`` on top."""
    lines = [f"# {c}" for c in comments]
    for key in KEYS:
        value = getattr(settings, key)
        if value is not None:
            lines.append(f"{key} = {value:.1f}")
    return "\n".join(lines) + "\n"


def write_settings(path: Path, settings: Settings, comments: list[str]) -> None:
    """Write ``settings`` to ``path`` (its folder made), replacing the file atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(settings_text(settings, comments), encoding="utf-8")
    temporary.replace(path)


@dataclass(frozen=True)
class Offsets:
    """A run's offsets, seconds: ``audio_s`` None where the sound goes with the picture."""

    av_s: float = 0.0
    audio_s: float | None = None
    midi_s: float = 0.0


def offsets_of(
    given: Path | None,
    presents: bool,
    live: bool,
    av_ms: float | None,
    audio_ms: float | None,
    midi_ms: float | None,
    env: Mapping[str, str] | None = None,
) -> Offsets:
    """A run's offsets: each command-line value (``*_ms``, None where not given) wins over
    the settings file's. The file is ``given`` (``--settings``, then it must exist and any
    run reads it), else the default one (``default_path``) but only for a run that
    ``presents`` (a window or a live show: a missing one is no error) and, for its MIDI
    offset, only ``live`` (a replay in the window gives the trace it gives headless)."""
    settings = Settings()
    if given is not None:
        settings = load_settings(given, required=True)
    elif presents:
        settings = load_settings(default_path(env), required=False)
    file_midi = settings.midi_offset_ms if (given is not None or live) else None
    av = _first(av_ms, settings.av_offset_ms)
    audio = _first(audio_ms, settings.audio_offset_ms)
    midi = _first(midi_ms, file_midi)
    return Offsets(
        (av or 0.0) / 1000.0,
        None if audio is None else audio / 1000.0,
        (midi or 0.0) / 1000.0,
    )


def _first(*values: float | None) -> float | None:
    return next((v for v in values if v is not None), None)
