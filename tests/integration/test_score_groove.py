"""Issue 12, part 4: on the Groove MIDI Dataset sessions (Google Magenta, CC BY 4.0), each
replayed whole through the default mapping at 60 fps and scored as ``bench engine`` scores
them (``bench.score.groove_row``), the dance's beat alignment averages at least 0.9, no foot
skates and no limb is clamped."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from itertools import repeat
from pathlib import Path

import pytest

from rhycap_live.bench.accent import groove_sessions
from rhycap_live.bench.score import (
    TARGET_ALIGNMENT,
    TARGET_SKATE_MPS,
    alignment_mean,
    groove_row,
)

pytestmark = pytest.mark.integration

GROOVE = Path(__file__).resolve().parents[3] / "shared" / "data" / "groove"


def test_the_groove_sessions_dance_on_their_beats_without_skating_or_clamping(
    tmp_path: Path,
) -> None:
    sessions = groove_sessions(GROOVE)
    if not sessions:
        pytest.skip(f"the Groove MIDI excerpt is not beside the checkout ({GROOVE})")
    # the sessions are independent and deterministic: score them on every core
    with ProcessPoolExecutor(max_workers=max(1, min(len(sessions), os.cpu_count() or 1))) as pool:
        rows = list(pool.map(groove_row, sessions, repeat(tmp_path)))
    for r in rows:
        assert r["clamped_frames"] == 0, r["name"]
        assert r["foot_skate_mean_mps"] is None or r["foot_skate_mean_mps"] < TARGET_SKATE_MPS
        assert r["beat_alignment"] > r["beat_alignment_chance"], r["name"]
    mean = alignment_mean(rows)
    assert mean is not None and mean >= TARGET_ALIGNMENT, [
        (r["name"], r["beat_alignment"]) for r in rows
    ]
