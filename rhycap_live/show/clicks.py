"""The calibration's click: one short rim stroke, the track of every click of a
calibration, and a WAV of it (to check what the window sounds, or to play it elsewhere).

Samples are float32 mono at ``RATE`` Hz, -1..1; a track's sample 0 is the calibration's
time 0.
"""

from __future__ import annotations

import wave
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..core.calibration import Phase
from .sounds import render
from .soundtrack import pcm16

RATE = 48000
#: The click: our rim stroke, hard and held this long, seconds.
CLICK_HOLD_S = 0.03


def click_sound(rate: int = RATE) -> NDArray[np.float32]:
    """One click ``(N,)``; sample 0 is its onset."""
    return render("strike", 1.0, CLICK_HOLD_S, rate)


def click_track(phases: Sequence[Phase], rate: int = RATE) -> NDArray[np.float32]:
    """Every click of the ``click`` phases at its time ``(S,)``, silence elsewhere, to the
    end of the last phase."""
    click = click_sound(rate)
    onsets = [round(t * rate) for p in phases if p.kind == "click" for t in p.times]
    last = phases[-1].times[-1] + phases[-1].period_s if phases else 0.0
    track = np.zeros(max(round(last * rate), max(onsets, default=0) + click.size), np.float32)
    for onset in onsets:
        track[onset : onset + click.size] += click
    return track


def write_wav(path: Path, samples: NDArray[np.float32], rate: int = RATE) -> None:
    """``samples`` as a 16-bit mono WAV at ``path`` (its folder made)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(rate)
        wav.writeframes(pcm16(samples).tobytes())
