"""Offline rendering to a video file: H.264 frames and an AAC soundtrack in an MP4.

Frames are RGB ``(height, width, 3)`` uint8 arrays, top row first, at exactly ``fps``
frames per second (frame ``i`` shows time ``i / fps`` seconds). The soundtrack is float
samples at ``rate`` Hz, ``(S,)`` mono or ``(S, C)``, amplitude -1..1; it is cut or padded
with silence to the video's length, ``frames / fps`` seconds.

The encoder is the ffmpeg that imageio-ffmpeg bundles (libx264, yuv420p, CRF ``crf``,
``-movflags +faststart``). Frames go through a pipe to one ffmpeg process; at ``close()``
a second one muxes the soundtrack as AAC (the video stream is copied, not re-encoded).
Everything is written to temporary files beside ``path`` (``.NAME.*.part*``) and renamed to
``path`` only when all went well, so a failed or interrupted render never leaves a half
file at ``path`` (an old file there stays until the new one replaces it). ffmpeg's output
goes to a log file, never to the terminal; when ffmpeg fails, the ``VideoError`` carries the
last lines of it.

H.264 in yuv420p needs an even width and height: an odd frame is padded by repeating its
last column or row, so the video is ``frame_size`` (the size rounded up to even).

We run ffmpeg ourselves (``subprocess``, no shell) rather than through
``imageio_ffmpeg.write_frames``, which lets ffmpeg write on our stderr and so can neither
keep the terminal clean nor report ffmpeg's error.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path
from types import TracebackType
from typing import IO

import imageio_ffmpeg
import numpy as np
from numpy.typing import NDArray

#: x264's constant rate factor: 18 looks lossless for this kind of picture.
CRF = 18
PRESET = "medium"
AUDIO_BITRATE = "192k"
#: Lines of ffmpeg's log an error message quotes.
LOG_LINES = 12


class VideoError(RuntimeError):
    """ffmpeg could not write the video (the message ends with ffmpeg's last log lines)."""


class VideoWriter:
    """Writes frames (and a soundtrack) to an H.264 MP4 at ``path``.

    ``size`` is ``(width, height)`` of the frames ``add`` takes; ``fps`` may be any positive
    rational (24, 30000/1001 as a float or ``Fraction``); ``audio`` is the whole soundtrack
    (see the module docstring) or None for a silent video. Use as a context manager: leaving
    the ``with`` normally closes (finishes) the file, an exception aborts it.
    """

    def __init__(
        self,
        path: Path,
        size: tuple[int, int],
        fps: float | Fraction,
        audio: NDArray[np.float32] | None = None,
        rate: int = 48000,
        crf: int = CRF,
        preset: str = PRESET,
    ) -> None:
        width, height = (int(x) for x in size)
        if width <= 0 or height <= 0:
            raise ValueError(f"video size must be positive, not {width}x{height}")
        if not fps or fps <= 0:
            raise ValueError(f"fps must be positive, not {fps}")
        if rate <= 0:
            raise ValueError(f"audio rate must be positive, not {rate}")
        self.path = Path(path)
        self.size = (width, height)
        #: The encoded size: ``size`` rounded up to even (odd frames are padded).
        self.frame_size = (width + width % 2, height + height % 2)
        self.fps = Fraction(fps).limit_denominator(1_000_000)
        self.rate = rate
        self.audio = None if audio is None else _as_channels(audio)
        self.frames = 0
        self.closed = False
        self._ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
        self._temps: list[Path] = []
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: IO[bytes] = tempfile.TemporaryFile()  # noqa: SIM115 (closed by _cleanup)
        try:
            self._video = self._temp(".video.part" + self.path.suffix)
            self._start(crf, preset)
        except BaseException:
            self._abort()
            raise

    # -------------------------------------------------------------- context manager

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self._abort()

    # -------------------------------------------------------------- frames

    def add(self, rgb: NDArray[np.uint8]) -> None:
        """Append one frame: ``(height, width, 3)`` uint8 RGB, top row first."""
        if self.closed or self._proc is None or self._proc.stdin is None:
            raise ValueError(f"{self.path}: the video writer is closed")
        width, height = self.size
        frame = np.asarray(rgb)
        if frame.shape != (height, width, 3) or frame.dtype != np.uint8:
            raise ValueError(
                f"a frame must be ({height}, {width}, 3) uint8 (height, width, RGB), "
                f"not {frame.shape} {frame.dtype}"
            )
        pad_w, pad_h = self.frame_size[0] - width, self.frame_size[1] - height
        if pad_w or pad_h:
            frame = np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)), mode="edge")
        try:
            self._proc.stdin.write(np.ascontiguousarray(frame).data)
        except (BrokenPipeError, ValueError) as err:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self._proc.wait(timeout=10)
            message = self._failure("ffmpeg stopped taking frames")
            self._abort()
            raise VideoError(message) from err
        self.frames += 1

    def close(self) -> None:
        """Finish the video (and mux the soundtrack) and move it to ``path``.

        Raises ``VideoError`` (and leaves nothing at ``path``) when no frame was added or
        ffmpeg fails.
        """
        if self.closed:
            return
        try:
            if self.frames == 0:
                raise VideoError(f"{self.path}: no frames were added, no video written")
            proc = self._proc
            assert proc is not None and proc.stdin is not None
            with contextlib.suppress(BrokenPipeError):
                proc.stdin.close()
            if proc.wait() != 0:
                raise VideoError(
                    self._failure(f"ffmpeg could not encode the video ({proc.returncode})")
                )
            result = self._video
            if self.audio is not None:
                result = self._temp(".part" + self.path.suffix)
                self._mux(result)
            os.replace(result, self.path)
        except BaseException:
            self._abort()
            raise
        self._cleanup()

    # -------------------------------------------------------------- ffmpeg

    def _start(self, crf: int, preset: str) -> None:
        width, height = self.frame_size
        cmd = [
            *self._base(),
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
            "-framerate", str(self.fps), "-i", "pipe:0",
            "-an", "-c:v", "libx264", "-preset", preset, "-crf", str(crf),
            "-pix_fmt", "yuv420p", "-r", str(self.fps),
            # the moov atom in front (streamable); with a soundtrack the mux does it
            *([] if self.audio is not None else ["-movflags", "+faststart"]),
            str(self._video),
        ]  # fmt: skip
        self._proc = subprocess.Popen(
            cmd,
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=self._log,
            start_new_session=True,  # Ctrl-C reaches us, and we stop ffmpeg ourselves
        )

    def _mux(self, out: Path) -> None:
        assert self.audio is not None
        samples = round(self.frames / self.fps * self.rate)
        channels = self.audio.shape[1]
        track = np.zeros((samples, channels), dtype="<f4")
        n = min(samples, self.audio.shape[0])
        track[:n] = self.audio[:n]
        raw = self._temp(".audio.part.f32")
        track.tofile(raw)
        cmd = [
            *self._base(),
            "-i", str(self._video),
            "-f", "f32le", "-ar", str(self.rate), "-ac", str(channels), "-i", str(raw),
            "-map", "0:v:0", "-map", "1:a:0",
            "-c:v", "copy", "-c:a", "aac", "-b:a", AUDIO_BITRATE,
            "-movflags", "+faststart",
            str(out),
        ]  # fmt: skip
        code = subprocess.run(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._log
        ).returncode
        if code != 0:
            raise VideoError(self._failure(f"ffmpeg could not add the soundtrack ({code})"))

    def _base(self) -> list[str]:
        return [self._ffmpeg, "-hide_banner", "-nostats", "-loglevel", "warning", "-y"]

    def _temp(self, suffix: str) -> Path:
        """A fresh name beside ``path`` (the file is made by whoever writes it, with the
        usual permissions); ``_cleanup`` removes it."""
        temp = self.path.parent / f".{self.path.name}.{os.getpid()}-{secrets.token_hex(4)}{suffix}"
        self._temps.append(temp)
        return temp

    def _failure(self, what: str) -> str:
        """``what`` and the last lines of ffmpeg's log."""
        self._log.seek(0)
        lines = self._log.read().decode(errors="replace").strip().splitlines()
        tail = "\n".join(lines[-LOG_LINES:]) or "(ffmpeg said nothing)"
        return f"{self.path}: {what}:\n{tail}"

    def _abort(self) -> None:
        """Stop ffmpeg and remove every temporary file; ``path`` is not touched."""
        proc = self._proc
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        if proc is not None and proc.stdin is not None:
            with contextlib.suppress(OSError):
                proc.stdin.close()
        self._cleanup()

    def _cleanup(self) -> None:
        self.closed = True
        for temp in self._temps:
            with contextlib.suppress(FileNotFoundError):
                temp.unlink()
        self._temps.clear()
        self._log.close()


def _as_channels(audio: NDArray[np.float32]) -> NDArray[np.float32]:
    """``audio`` as ``(S, C)`` float32 (a mono ``(S,)`` track becomes ``(S, 1)``)."""
    data = np.asarray(audio, dtype=np.float32)
    if data.ndim == 1:
        data = data[:, None]
    if data.ndim != 2 or not 1 <= data.shape[1] <= 8:
        raise ValueError(f"audio must be (S,) or (S, C) samples, not {data.shape}")
    return data
