"""tools/system-parts.sh: each system part is installed only where it is missing, and one that
cannot be installed is reported and never stops the run (make demo / make test go on).

The script runs with a PATH of stand-in commands (``id``, ``apt-get``, ``node``, ...) so each
machine the issue describes can be built here: a NodeSource Node.js (npm built in, Debian's npm
package refused), no root, an apt-get that fails.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "tools" / "system-parts.sh"


def _machine(tmp_path: Path, *, uid: int = 0, apt_ok: bool = False, have: tuple[str, ...] = ()):
    """A bin folder of stand-ins: ``id -u`` prints uid, apt-get logs its arguments and
    succeeds or fails, each name in ``have`` is a command that exists."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "apt.log"

    def command(name: str, body: str) -> None:
        path = bin_dir / name
        path.write_text(f"#!/bin/sh\n{body}\n")
        path.chmod(0o755)

    command("id", f"echo {uid}")
    command("apt-get", f'echo "$@" >> {log}\nexit {0 if apt_ok else 100}')
    for name in have:
        command(name, "exit 0")
    return bin_dir, log


def _run(bin_dir: Path, *parts: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PATH": str(bin_dir)}
    return subprocess.run(
        ["/bin/sh", str(SCRIPT), *parts], env=env, capture_output=True, text=True, timeout=60
    )


def test_nodesource_node_with_npm_built_in_asks_apt_for_nothing(tmp_path: Path) -> None:
    bin_dir, log = _machine(tmp_path, have=("node", "npm", "jackd"))
    done = _run(bin_dir, "node", "jack")
    assert done.returncode == 0
    assert done.stdout == ""
    assert not log.exists()


def test_only_the_missing_half_of_node_is_asked_for(tmp_path: Path) -> None:
    bin_dir, log = _machine(tmp_path, apt_ok=True, have=("node",))
    done = _run(bin_dir, "node")
    assert done.returncode == 0
    install_lines = [line for line in log.read_text().splitlines() if "install" in line]
    assert install_lines and all(line.split()[-1] == "npm" for line in install_lines)
    assert not any("nodejs" in line for line in install_lines)


def test_a_part_that_cannot_be_installed_is_reported_and_the_run_goes_on(tmp_path: Path) -> None:
    bin_dir, log = _machine(tmp_path, apt_ok=False, have=("node", "npm"))
    done = _run(bin_dir, "jack", "node")
    assert done.returncode == 0
    assert "could not install jack (apt-get install jackd2)" in done.stdout
    assert "will skip" in done.stdout
    assert "jackd2" in log.read_text()
    # the failed install is retried once after a package-list update, no more
    assert log.read_text().count("update") == 1


def test_without_root_nothing_is_installed_and_the_command_is_named(tmp_path: Path) -> None:
    bin_dir, log = _machine(tmp_path, uid=1000)
    done = _run(bin_dir, "jack")
    assert done.returncode == 0
    assert "no root/apt-get" in done.stdout and "apt-get install jackd2" in done.stdout
    assert not log.exists()


@pytest.mark.parametrize("part", ["gl", "fonts", "osc"])
def test_every_part_names_its_debian_packages(tmp_path: Path, part: str) -> None:
    bin_dir, _ = _machine(tmp_path, uid=1000)
    done = _run(bin_dir, part)
    assert done.returncode == 0
    assert "apt-get install " in done.stdout
