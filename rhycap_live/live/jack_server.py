"""A JACK server with the dummy driver (for tests and recording rigs), and what jackd2 leaves
in its shared-memory folder.

jackd2 (1.9, Linux) keeps its files in ``/dev/shm``: per server ``jack_<name>_<uid>_<n>``
(the socket clients connect to) and ``jack_sem.<uid>_<name>_<client>`` (one semaphore per
client); per user the segments ``jack-<uid>-<index>`` (the engine's is about 100 MB), the
metadata folder ``jack_db-<uid>`` and the registry ``jack-shm-registry``. A server that stops
cleanly removes all but the registry and the semaphores of clients still connected. A killed
one leaves everything, and its slot in the
registry: the registry holds 8 servers, and jackd only reclaims a dead slot for a new server
of the same name, so after eight killed servers with distinct names every new one fails with
"Too many servers already active".

``remove_server`` removes what a stopped or killed server left: its files, its registry slot
and the segments it allocated (in the registry's own layout, read from its header), so a
cleaned-up server leaves what a clean stop leaves, the registry file alone (shared by every
server and client: it is never removed). ``remove_stale`` does so for every server of ours
whose name carries the pid of a process that has gone (a killed test run). ``dummy_server``
starts a server and always cleans up after it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

#: The server options of the servers we start: synchronous mode. In jackd2's default
#: (asynchronous) mode a client that has not finished a cycle in time loses that cycle's MIDI
#: ("ProcessGraphAsyncMaster: Process error" in the log); on a loaded 2-CPU machine under the
#: dummy driver that was 2 to 13 of every 600 notes sent at 100 a second, with ``-S`` none.
SERVER_OPTIONS = ("-S",)
#: The driver options of the servers we start: the dummy driver, 48 kHz, 64-frame periods.
DUMMY_DRIVER = ("-d", "dummy", "-r", "48000", "-p", "64")

#: Where jackd2 keeps its files on Linux (``jackd --version`` prints it as ``tmpdir``).
SHM_DIR = Path("/dev/shm")
REGISTRY = "jack-shm-registry"
#: Name prefixes of the servers our tests and rigs start: ``PREFIX<pid>[-...]``.
OUR_PREFIXES = ("rhycap-test-", "courtyard-jam-", "rhycap-bench-")

# The registry (jackd2's shm.h): a header (magic "JACK" little-endian, protocol, shm type,
# size, hdr_len, entry_len), MAX_SERVERS slots (pid, name[257] -> 264 bytes each), then
# entries of entry_len bytes (index, allocator pid, size, id[256]) from hdr_len on.
_MAGIC = 0x4A41434B
_HEADER = struct.Struct("<IHxxIIII")
_MAX_SERVERS = 8
_SLOT = 264
_NAME_SIZE = 257
_ENTRY_ID = 12


@dataclass(frozen=True)
class Slot:
    """A server registered in the registry: its slot, jackd's pid and its name."""

    index: int
    pid: int
    name: str


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (one of another user counts; a zombie does not)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    with contextlib.suppress(OSError, IndexError):  # Linux: "pid (comm) Z ..." is a zombie
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0] != "Z"
    return True


def _registry(shm_dir: Path) -> tuple[bytes, int, int] | None:
    """The registry's bytes, hdr_len and entry_len, or None when it is absent or not jackd2's
    layout (then nothing in it is touched)."""
    try:
        data = (shm_dir / REGISTRY).read_bytes()
    except OSError:
        return None
    if len(data) < _HEADER.size:
        return None
    magic, _protocol, _type, size, hdr_len, entry_len = _HEADER.unpack_from(data)
    if (
        magic != _MAGIC
        or size != len(data)
        or hdr_len != _HEADER.size + _MAX_SERVERS * _SLOT
        or entry_len <= _ENTRY_ID
    ):
        return None
    return data, hdr_len, entry_len


def _c_string(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("utf-8", "replace")


def registered(shm_dir: Path = SHM_DIR) -> list[Slot]:
    """The servers the registry holds (running or dead), with this user's name prefix
    ``jack-<uid>:NAME:`` taken off their names."""
    reg = _registry(shm_dir)
    if reg is None:
        return []
    data, _, _ = reg
    prefix = f"jack-{os.getuid()}:"
    out = []
    for i in range(_MAX_SERVERS):
        at = _HEADER.size + i * _SLOT
        (pid,) = struct.unpack_from("<i", data, at)
        name = _c_string(data[at + 4 : at + 4 + _NAME_SIZE])
        if pid and name.startswith(prefix):
            out.append(Slot(i, pid, name[len(prefix) :].rstrip(":")))
    return out


def running_servers(shm_dir: Path = SHM_DIR) -> list[str]:
    """Names of this user's JACK servers whose jackd runs (from the registry)."""
    return [slot.name for slot in registered(shm_dir) if alive(slot.pid)]


def server_files(name: str, shm_dir: Path = SHM_DIR) -> list[Path]:
    """The socket and semaphore files of server ``name``."""
    uid = os.getuid()
    if not shm_dir.is_dir():
        return []
    return sorted(
        [*shm_dir.glob(f"jack_{name}_{uid}_*"), *shm_dir.glob(f"jack_sem.{uid}_{name}_*")]
    )


def _entries(data: bytes, hdr_len: int, entry_len: int) -> Iterator[tuple[int, int, str]]:
    """The registry's segment entries: offset, allocator pid (0: free) and segment name."""
    for at in range(hdr_len, len(data) - entry_len + 1, entry_len):
        (allocator,) = struct.unpack_from("<i", data, at + 4)
        yield at, allocator, _c_string(data[at + _ENTRY_ID : at + entry_len]).lstrip("/")


def segments_of(pid: int, shm_dir: Path = SHM_DIR) -> list[str]:
    """The segment files the registry says process ``pid`` allocated (and that exist)."""
    reg = _registry(shm_dir)
    if reg is None:
        return []
    return [
        name
        for _, allocator, name in _entries(*reg)
        if allocator == pid and name and (shm_dir / name).exists()
    ]


def _release(shm_dir: Path, slot: Slot) -> list[str]:
    """Free a dead server's registry slot and unlink the segments its jackd allocated."""
    reg = _registry(shm_dir)
    if reg is None:
        return []
    _, _, entry_len = reg
    removed = []
    with (shm_dir / REGISTRY).open("r+b") as registry:
        for at, allocator, segment in _entries(*reg):
            if allocator != slot.pid:
                continue
            if segment.startswith("jack-"):
                with contextlib.suppress(FileNotFoundError):
                    (shm_dir / segment).unlink()
                    removed.append(segment)
            registry.seek(at + 4)  # allocator, size and id; the entry keeps its index
            registry.write(bytes(entry_len - 4))
        at = _HEADER.size + slot.index * _SLOT
        registry.seek(at + 4)  # the name first: a slot is free once its pid is 0
        registry.write(bytes(_NAME_SIZE))
        registry.flush()
        registry.seek(at)
        registry.write(bytes(4))
    return removed


def _jackd_runs() -> bool:
    """Whether any jackd process runs here (Linux: /proc; elsewhere assume one does)."""
    proc = Path("/proc")
    if not proc.is_dir():
        return True
    for comm in proc.glob("[0-9]*/comm"):
        with contextlib.suppress(OSError):
            if comm.read_text().strip() in ("jackd", "jackdbus"):
                return True
    return False


def _remove_metadata(shm_dir: Path) -> list[str]:
    """The per-user metadata folder, once no server is left at all (as the last server to stop
    cleanly does). The registry stays: a process whose libjack has mapped it keeps using that
    copy, so removing it would cut that process off from every later server (measured)."""
    reg = _registry(shm_dir)
    metadata = shm_dir / f"jack_db-{os.getuid()}"
    if reg is None or not metadata.is_dir():
        return []
    data = reg[0]
    slots = (_HEADER.size + i * _SLOT for i in range(_MAX_SERVERS))
    if any(struct.unpack_from("<i", data, at)[0] for at in slots) or any(
        allocator for _, allocator, _ in _entries(*reg)
    ):
        return []  # a server (of any user) or a segment is still registered
    if _jackd_runs():  # one starting now may not be registered yet
        return []
    for child in metadata.iterdir():
        with contextlib.suppress(OSError):
            child.unlink()
    with contextlib.suppress(OSError):
        metadata.rmdir()
        return [metadata.name]
    return []


def remove_server(name: str, shm_dir: Path = SHM_DIR) -> list[str]:
    """Remove what server ``name`` left once its jackd has gone: its socket and semaphores,
    its registry slot and segments, and the metadata folder when no other server is left.
    Nothing is touched while its jackd runs. Returns the names of what was removed."""
    slots = [slot for slot in registered(shm_dir) if slot.name == name]
    if any(alive(slot.pid) for slot in slots):
        return []
    removed = []
    for slot in slots:
        removed += _release(shm_dir, slot)
    for path in server_files(name, shm_dir):
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
            removed.append(path.name)
    return removed + _remove_metadata(shm_dir)


def _owner(name: str, prefixes: Sequence[str]) -> int | None:
    """The pid a server name of ours carries (``rhycap-test-123`` -> 123), else None."""
    for prefix in prefixes:
        if name.startswith(prefix):
            digits = name[len(prefix) :].split("-", 1)[0]
            return int(digits) if digits.isdigit() else None
    return None


def remove_stale(prefixes: Sequence[str] = OUR_PREFIXES, shm_dir: Path = SHM_DIR) -> list[str]:
    """``remove_server`` for every server of ours (a name with one of ``prefixes`` and a pid)
    whose owner process has gone: what killed test runs and rigs left. Returns what was
    removed."""
    uid = os.getuid()
    names = {slot.name for slot in registered(shm_dir)}
    if shm_dir.is_dir():
        for sem in shm_dir.glob(f"jack_sem.{uid}_*"):
            names.add(sem.name[len(f"jack_sem.{uid}_") :].rsplit("_", 1)[0])
        for socket in shm_dir.glob(f"jack_*_{uid}_*"):
            names.add(socket.name[len("jack_") :].rsplit(f"_{uid}_", 1)[0])
    removed = []
    for name in sorted(names):
        owner = _owner(name, prefixes)
        if owner is not None and not alive(owner):
            removed += remove_server(name, shm_dir)
    return removed


#: A JACK client that opens and closes (exit status 0 when the server answers).
_PROBE = "import rtmidi; rtmidi.MidiOut(rtmidi.API_UNIX_JACK, 'probe').delete()"


def jack_up(server: subprocess.Popen[Any], name: str, timeout: float = 10.0) -> bool:
    """Whether a client reaches server ``name`` within ``timeout`` seconds while it runs.

    The client runs in a child process: libjack cannot hold clients of two servers in one
    process (the second one crashes it, measured with jackd 1.9.21), and the caller may
    have a client of another server open.
    """
    env = {**os.environ, "JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and server.poll() is None:
        try:
            probe = subprocess.run(
                [sys.executable, "-c", _PROBE],
                env=env,
                capture_output=True,
                timeout=max(1.0, deadline - time.monotonic()),
            )
        except subprocess.TimeoutExpired:
            return False
        if probe.returncode == 0:
            return True
        time.sleep(0.2)
    return False


def die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that has Linux send the child SIGTERM when this process dies (so a
    killed test run's server still stops cleanly); None elsewhere."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    prctl = ctypes.CDLL(None, use_errno=True).prctl  # resolved before the fork
    pr_set_pdeathsig = 1

    def preexec() -> None:
        prctl(pr_set_pdeathsig, signal.SIGTERM)

    return preexec


class JackStartError(RuntimeError):
    """The JACK server did not start (the message ends with its log)."""


def stop(server: subprocess.Popen[Any]) -> None:
    """Stop a server: SIGTERM, and SIGKILL if it has not gone within 10 s."""
    if server.poll() is None:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=10)


@contextlib.contextmanager
def dummy_server(
    jackd: str,
    name: str,
    log: IO[Any],
    attempts: Sequence[Sequence[str]] = (SERVER_OPTIONS, (*SERVER_OPTIONS, "-r")),
    timeout: float = 10.0,
) -> Iterator[subprocess.Popen[bytes]]:
    """A running ``jackd -S -n NAME -d dummy -r 48000 -p 64`` (clients select it with
    ``JACK_DEFAULT_SERVER=NAME``; one process can hold clients of one server only).

    Stale files of earlier servers of ours go first. Each of ``attempts`` (extra jackd options,
    e.g. ``-r`` where realtime scheduling is refused) is tried until a client reaches the
    server within ``timeout`` seconds; none does -> ``JackStartError``. On leaving, the server
    is stopped and its files removed, whatever happened inside (the server also gets SIGTERM
    when this process dies). jackd writes to ``log``.
    """
    remove_stale()
    server = None
    try:
        for options in attempts:
            server = subprocess.Popen(
                [jackd, *options, "-n", name, *DUMMY_DRIVER],
                stdout=log,
                stderr=subprocess.STDOUT,
                preexec_fn=die_with_parent(),
            )
            if jack_up(server, name, timeout):
                break
            stop(server)
            remove_server(name)
        else:
            log.flush()
            tail = Path(log.name).read_text()[-300:] if isinstance(log.name, str) else ""
            raise JackStartError(f"the JACK server {name} did not start: {tail}")
        yield server
    finally:
        if server is not None:
            stop(server)
            remove_server(name)
