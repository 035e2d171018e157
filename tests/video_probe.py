"""Reading videos back independently of our writer: ffmpeg's own view of a file's streams,
its frames and its soundtrack, and onsets found in audio (shared by the video tests)."""

from __future__ import annotations

import re
import subprocess
import wave
from pathlib import Path

import imageio_ffmpeg
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

FFMPEG = imageio_ffmpeg.get_ffmpeg_exe()


def decode(path: Path) -> tuple[tuple[int, int, float], list[NDArray[np.uint8]]]:
    """``((width, height, fps), frames)`` of ``path`` as ffmpeg decodes it to RGB.

    (Not ``imageio_ffmpeg.read_frames``: when ffmpeg has exited before the generator ends it
    leaves its pipes open, a ResourceWarning that ``filterwarnings = error`` turns into a
    failure.)
    """
    stream = re.search(r"Video: .*?, (\d+)x(\d+)\b.*?([\d.]+) fps", probe(path))
    assert stream, probe(path)
    width, height, fps = int(stream[1]), int(stream[2]), float(stream[3])
    cmd = [FFMPEG, "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    raw = subprocess.run(cmd, capture_output=True, check=True).stdout
    frames = np.frombuffer(raw, dtype=np.uint8).reshape(-1, height, width, 3)
    return (width, height, fps), list(frames)


def probe(path: Path) -> str:
    """What ``ffmpeg -i`` says about ``path`` (it exits 1: no output was asked for)."""
    result = subprocess.run([FFMPEG, "-hide_banner", "-i", str(path)], capture_output=True)
    return result.stderr.decode(errors="replace")


def onsets(mono: NDArray[np.float64], rate: int, floor: float) -> list[float]:
    """Onset times (s) in the audio: a 1 ms peak 3 times above the 12 ms before the previous
    millisecond that reaches ``floor`` of the track's peak within 20 ms (one per 50 ms), at
    the first sample rising 1.5 times above the level before (as in test_soundtrack)."""
    hop = rate // 1000
    frames = np.abs(mono[: mono.size // hop * hop]).reshape(-1, hop).max(axis=1)
    n = frames.size
    before = sliding_window_view(np.concatenate((np.zeros(13), frames)), 12)[:n].max(axis=1)
    after = sliding_window_view(np.concatenate((frames, np.zeros(20))), 20)[:n].max(axis=1)
    top = frames.max()
    found = (frames > 3.0 * before) & (frames > 0.02 * top) & (after > floor * top)
    out: list[float] = []
    for k in np.nonzero(found)[0]:
        if out and k / 1000.0 - out[-1] < 0.05:
            continue
        lo = max(0, (k - 1) * hop)
        level = max(1.5 * before[k], 0.1 * frames[k])
        out.append((lo + int(np.argmax(np.abs(mono[lo : (k + 1) * hop]) > level))) / rate)
    return out


def soundtrack_of(path: Path, wav_path: Path) -> tuple[int, int, NDArray[np.float64]]:
    """``(rate, channels, mono samples -1..1)`` of the first audio stream of ``path``, as
    ffmpeg decodes it (through the WAV file ``wav_path``)."""
    subprocess.run([FFMPEG, "-v", "error", "-i", str(path), "-map", "0:a:0", "-c:a", "pcm_s16le",
                    str(wav_path)], check=True, capture_output=True)  # fmt: skip
    with wave.open(str(wav_path), "rb") as wav:
        rate, channels = wav.getframerate(), wav.getnchannels()
        data = np.frombuffer(wav.readframes(wav.getnframes()), dtype="<i2")
    return rate, channels, data.reshape(-1, channels).mean(axis=1) / 32768.0
