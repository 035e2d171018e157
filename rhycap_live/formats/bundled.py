"""Where the bundled files are, and what a name or path given by a user means.

The shipped mappings, plays, stages and the demo session are kept once, in the top-level
``mappings/``, ``plays/`` (with ``plays/stages/``) and ``sessions/`` folders of the source
tree. A built package (wheel, ``pip install .``, ``pipx install .``) carries them in its
``rhycap_live/bundled/`` folder, copied in by the build (``setup.py``); git holds no second
copy. A source checkout or an editable install reads the top-level folders.

A user names a bundled file by its stem (``--mapping roland_td17``, ``play sneaking_lion``,
``--stage courtyard``) or by its path in the source tree (``plays/sneaking_lion.toml``),
from any working folder; a file that exists at the given path always wins.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import rhycap_live
from rhycap_live.formats.errors import (
    MappingError,
    MidiFileError,
    PlayError,
    StageError,
    UserInputError,
)

__all__ = [
    "DATA_DIR",
    "MAPPING",
    "PLAY",
    "SESSION",
    "STAGE",
    "Kind",
    "bundled_file",
    "bundled_names",
    "folder",
    "resolve",
    "root",
]

#: The folder inside the installed package that the build fills.
DATA_DIR = "bundled"


@dataclass(frozen=True)
class Kind:
    """A kind of bundled file: what it is called in messages, its folder under the root
    (``/``-separated), its suffix and the error a bad name raises."""

    name: str
    folder: str
    suffix: str
    error: type[UserInputError]


MAPPING = Kind("mapping", "mappings", ".toml", MappingError)
PLAY = Kind("play", "plays", ".toml", PlayError)
STAGE = Kind("stage", "plays/stages", ".toml", StageError)
SESSION = Kind("session", "sessions", ".mid", MidiFileError)


def root() -> Path | None:
    """The folder that holds ``mappings/``, ``plays/`` and ``sessions/``: the installed
    package's ``bundled/`` folder, else the source tree the package is imported from; None
    when neither has them."""
    packaged = files(rhycap_live) / DATA_DIR
    if packaged.is_dir():
        return Path(str(packaged))  # pip installs packages as folders, never zipped
    checkout = Path(rhycap_live.__file__).resolve().parent.parent
    if (checkout / "mappings").is_dir() and (checkout / "plays").is_dir():
        return checkout
    return None


def folder(kind: Kind) -> Path | None:
    """The folder of the bundled files of ``kind``; None when they are missing."""
    base = root()
    return None if base is None else base.joinpath(*kind.folder.split("/"))


def bundled_names(kind: Kind) -> tuple[str, ...]:
    """The names (file stems) of the bundled files of ``kind``, sorted; () if none."""
    where = folder(kind)
    if where is None or not where.is_dir():
        return ()
    return tuple(sorted(p.stem for p in where.glob(f"*{kind.suffix}") if p.is_file()))


def bundled_file(kind: Kind, name: str) -> Path:
    """The bundled file of ``kind`` called ``name`` (its stem; the suffix is optional).

    Raises ``kind.error`` naming the bundled files (or saying they are missing)."""
    found = _bundled(kind, name)
    if found is None:
        raise kind.error(name, "", f"no bundled {kind.name} of that name ({_listing(kind)})")
    return found


def resolve(kind: Kind, given: str | Path) -> Path:
    """The file a user means by ``given``: the file at that path if there is one, else the
    bundled file at that path in the source tree (``plays/sneaking_lion.toml``) or of that
    name (``sneaking_lion``), else whatever else is at that path (a folder: the loader says
    what is wrong with it).

    Raises ``kind.error`` naming ``given`` and listing the bundled files of ``kind``."""
    path = Path(given)
    if path.is_file():
        return path
    found = None
    # a bare name, or a path into this kind's own folder (plays/x.toml for a play)
    if not path.is_absolute() and path.parent.as_posix() in (".", kind.folder):
        found = _bundled(kind, path.name)
    if found is None and path.exists():
        return path  # a folder, say: its loader says what is wrong with it
    if found is None:
        reason = f"no such file, nor a bundled {kind.name} of that name ({_listing(kind)})"
        raise kind.error(str(given), "", reason)
    return found


def _bundled(kind: Kind, name: str) -> Path | None:
    stem = name.removesuffix(kind.suffix)
    where = folder(kind)
    if not stem or "/" in stem or "\\" in stem or where is None:
        return None
    path = where / f"{stem}{kind.suffix}"
    return path if path.is_file() else None


def _listing(kind: Kind) -> str:
    """What is bundled of ``kind``, for a message."""
    names = bundled_names(kind)
    if names:
        return f"bundled {kind.name}s: {', '.join(names)}"
    return (
        f"the bundled {kind.name}s are missing: this rhycap_live was installed without its "
        f"{kind.folder}/ folder; reinstall it from the source tree or give a file"
    )
