"""The core is pure: importing it loads no edge library, and it never reads a clock."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "rhycap_live"
CORE = PACKAGE / "core"
#: The pure layers: numpy and the standard library only, no clock, no I/O.
PURE = (CORE, PACKAGE / "scene")


def test_core_imports_no_edge_library() -> None:
    code = (
        "import sys, rhycap_live.core, rhycap_live.core.director, rhycap_live.formats.play, "
        "rhycap_live.scene.lion_model, rhycap_live.formats.gltf, rhycap_live.core.link_grid; "
        "print(','.join(m for m in ('mido', 'rtmidi', 'pyglet', 'OpenGL', 'link', '_link') "
        "if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == ""


def test_core_reads_no_clock_and_does_no_io() -> None:
    forbidden = re.compile(
        r"time\.(time|perf_counter|monotonic)\(|\bprint\(|\bopen\(|^import (time|os)\b"
    )
    for path in sorted(p for layer in PURE for p in layer.glob("*.py")):
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not forbidden.search(line), f"{path.name}:{n}: {line.strip()}"


def test_the_scene_is_drawn_by_the_show_not_the_other_way_round() -> None:
    for path in sorted((PACKAGE / "scene").glob("*.py")):
        text = path.read_text()
        assert "from ..show" not in text and "import pyglet" not in text, path.name
