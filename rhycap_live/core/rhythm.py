"""Rhythm: the three rhythmic parameters of RhyCAP (tempo, exaggeration, timing).

All times in seconds, tempo in quarter notes per minute (BPM), exaggeration and timing in
0..1. Functions take scalars or numpy arrays of any shape and broadcast.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import overload

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: The paper's constant C: a moderate action splits 50-50, a fully anticipated one 90-10.
TIMING_C = 0.4


def sixteenth_seconds(tempo_bpm: float) -> float:
    """Length of one sixteenth note, ``60 / (4 * tempo_bpm)`` seconds.

    (The paper prints the tempo factor upside down; a quarter lasts ``60 / tempo`` s.)
    """
    return 60.0 / (4.0 * tempo_bpm)


def action_seconds(sixteenths: int, tempo_bpm: float) -> float:
    """Duration ``T_A`` of an action of ``sixteenths`` notes at ``tempo_bpm``."""
    return sixteenths * sixteenth_seconds(tempo_bpm)


@overload
def anticipation_seconds(action_s: float, timing: float) -> float: ...
@overload
def anticipation_seconds(action_s: Array, timing: Array) -> Array: ...
def anticipation_seconds(action_s: float | Array, timing: float | Array) -> float | Array:
    """Anticipation phase ``(0.5 + 0.4 * timing) * T_A``; the action phase is the rest
    (seconds; of one action, or of ``(M,)`` actions)."""
    return (0.5 + TIMING_C * timing) * action_s


def effective_exaggeration(digit_ex: float | Array, run_ex: float | Array) -> Array:
    """Exaggeration ``e`` of an action whose script value is ``d`` under run-time ``R``.

    ``e = d * 2R`` for ``R <= 0.5`` and ``e = d + (1 - d)(2R - 1)`` above: R = 0.5 plays the
    script as written, R = 0 gives the moderate pose, R = 1 the full extreme.
    """
    d = np.asarray(digit_ex, dtype=np.float64)
    r = np.asarray(run_ex, dtype=np.float64)
    return np.where(r <= 0.5, d * 2.0 * r, d + (1.0 - d) * (2.0 * r - 1.0))


def key_times(
    phases: Sequence[str], start: float, action_s: float | Array, timing: float | Array
) -> Array:
    """Times ``(K + 1,)`` of the start pose and of the K key poses of an action, seconds;
    ``(M, K + 1)`` for ``M`` actions of the same phases starting together (``action_s`` and
    ``timing`` arrays ``(M,)``).

    Key poses whose poser is in the ``anticipation`` phase share the anticipation time evenly,
    the others share the action phase. A phase without posers holds the pose through its time
    (the start pose is then keyed at the split: a long hold before a sudden move is what full
    anticipation looks like).
    """
    length = np.asarray(action_s, dtype=np.float64)
    split = start + anticipation_seconds(length, np.asarray(timing, dtype=np.float64))
    end = start + length
    n_anti = sum(1 for p in phases if p == "anticipation")
    n_act = len(phases) - n_anti
    first = start if n_anti else split
    times: list[float | Array] = [first]
    times += [start + (split - start) * i / n_anti for i in range(1, n_anti + 1)]
    times += [split + (end - split) * i / n_act for i in range(1, n_act + 1)]
    columns = np.broadcast_arrays(*(np.asarray(c, dtype=np.float64) for c in times))
    return np.stack(columns, axis=-1)
