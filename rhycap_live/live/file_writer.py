"""A file replaced atomically from a thread, so a show's frame loop never waits on the disk.

``submit`` hands over the file's next contents and returns at once; the writer thread
replaces the file with the newest contents it was given (``replace_file``: temporary file,
fsync, rename), one write at a time, so contents submitted while a write runs coalesce into
the next one. A failed write (disk full, folder removed) does not stop anything: it is
reported once in ``problems`` (and again when the reason changes), and the next submit
tries again; a success after failures is reported too.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

from ..formats.smf import replace_file


class FileWriter:
    """Replaces ``path`` with the contents last submitted, in a thread of its own."""

    def __init__(self, path: Path, write: Callable[[Path, bytes], None] = replace_file) -> None:
        self.path = path
        self._write = write
        self._ready = threading.Condition()
        self._next: bytes | None = None  # guarded by _ready, as are the three below
        self._closing = False
        self._failing: str | None = None  # the reason the last write failed, if it did
        self._problems: list[str] = []
        self._thread = threading.Thread(target=self._run, name=f"save {path.name}", daemon=True)
        self._thread.start()

    def submit(self, data: bytes) -> None:
        """Have the file replaced with ``data`` soon (replacing contents not written yet)."""
        with self._ready:
            self._next = data
            self._ready.notify()

    def problems(self) -> list[str]:
        """The problems (one line each) reported since the last call."""
        with self._ready:
            out, self._problems = self._problems, []
        return out

    def close(self) -> None:
        """Write the contents last submitted (if not written yet) and stop the thread."""
        with self._ready:
            self._closing = True
            self._ready.notify()
        self._thread.join()

    def _run(self) -> None:
        while True:
            with self._ready:
                while self._next is None and not self._closing:
                    self._ready.wait()
                data, self._next = self._next, None
            if data is None:
                return  # closing, all written
            try:
                self._write(self.path, data)
            except OSError as err:
                self._failed(err.strerror or str(err))
            else:
                self._failed(None)

    def _failed(self, reason: str | None) -> None:
        with self._ready:
            if reason != self._failing:
                if reason is not None:
                    self._problems.append(f"cannot save {self.path}: {reason}")
                else:
                    self._problems.append(f"{self.path} saved again")
            self._failing = reason
