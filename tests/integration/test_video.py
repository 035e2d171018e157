"""Video files (``rhycap_live.show.video``): H.264 + AAC MP4s that ffmpeg reads back as
written, frames, colours, length and the drum onsets of the soundtrack."""

from __future__ import annotations

import re
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from numpy.typing import NDArray
from video_probe import decode, onsets, probe, soundtrack_of

from rhycap_live.core.commands import PlaySettings
from rhycap_live.core.rhythm import sixteenth_seconds
from rhycap_live.formats.play import load_play
from rhycap_live.show.soundtrack import mix, play_sounds
from rhycap_live.show.video import VideoError, VideoWriter

pytestmark = pytest.mark.integration

PLAYS = Path(__file__).resolve().parents[2] / "plays"
RATE = 48000
W, H, FPS, FRAMES = 96, 64, 24, 48


def colour(i: int) -> tuple[int, int, int]:
    """The colour of synthetic frame ``i`` (each frame differs)."""
    return (16 + 4 * i, 220 - 3 * i, 60 + (i * 37) % 140)


def frame(i: int, width: int = W, height: int = H) -> NDArray[np.uint8]:
    rgb = np.empty((height, width, 3), dtype=np.uint8)
    rgb[:] = colour(i)
    rgb[: height // 4, : width // 4] = (255, 255, 255)  # a white top-left corner: which way up
    return rgb


@pytest.fixture(scope="module")
def drum_video(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[float]]:
    """A 2 s video of changing colours with the Sneaking Lion's drum track; the B times."""
    play = load_play(PLAYS / "sneaking_lion.toml")
    step = sixteenth_seconds(play.tempo_bpm)
    drums = [s for s in play_sounds([play], PlaySettings()) if s.instrument == "drum"]
    audio = mix(drums, FRAMES / FPS, RATE)
    path = tmp_path_factory.mktemp("video") / "lion.mp4"
    with VideoWriter(path, (W, H), FPS, audio, RATE) as video:
        for i in range(FRAMES):
            video.add(frame(i))
    b_times = [h.column * step for h in play.beats["drum"] if not h.muted]
    return path, [t for t in b_times if t < FRAMES / FPS - 0.1]


def test_the_video_has_every_frame_at_its_rate(drum_video: tuple[Path, list[float]]) -> None:
    path, _ = drum_video
    count, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert count == FRAMES
    assert seconds == pytest.approx(FRAMES / FPS, abs=0.05)
    meta, frames = decode(path)
    assert meta == (W, H, FPS)
    assert len(frames) == FRAMES
    for i in (0, 17, FRAMES - 1):
        body = frames[i][H // 2 :, W // 2 :].reshape(-1, 3).mean(axis=0)
        assert np.all(np.abs(body - colour(i)) < 6), (i, body, colour(i))
        corner = frames[i][2 : H // 4 - 2, 2 : W // 4 - 2].reshape(-1, 3).mean(axis=0)
        assert np.all(corner > 245)  # the top row came first: the corner is at the top left


def test_the_streams_are_h264_and_aac(drum_video: tuple[Path, list[float]]) -> None:
    path, _ = drum_video
    info = probe(path)
    video = re.search(r"Stream #0:\d.*?: Video: h264\b.*?yuv420p.*?(\d+)x(\d+).*?(\d+) fps", info)
    audio = re.search(r"Stream #0:\d.*?: Audio: aac\b.*?(\d+) Hz, stereo", info)
    assert video and audio, info
    assert (int(video[1]), int(video[2]), int(video[3])) == (W, H, FPS)
    assert int(audio[1]) == RATE
    assert re.search(r"Duration: 00:00:0(1\.9\d|2\.0\d)", info), info
    data = path.read_bytes()
    assert 0 < data.find(b"moov") < data.find(b"mdat")  # faststart: the index comes first


def test_the_soundtrack_onsets_are_on_the_b_columns(
    drum_video: tuple[Path, list[float]], tmp_path: Path
) -> None:
    path, b_times = drum_video
    rate, channels, samples = soundtrack_of(path, tmp_path / "sound.wav")
    assert rate == RATE and channels == 2
    assert samples.size == pytest.approx(FRAMES / FPS * RATE, abs=2048)  # AAC frames of 1024
    found = onsets(samples, rate, floor=0.5)
    assert len(b_times) == 2 and len(found) == len(b_times), (found, b_times)
    # AAC's encoder delay is undone by the MP4 edit list; allow 15 ms for what is left
    assert np.max(np.abs(np.array(found) - b_times)) < 0.015


def test_odd_sizes_are_padded_to_even(tmp_path: Path) -> None:
    path = tmp_path / "odd.mp4"
    with VideoWriter(path, (33, 21), 10.0) as video:
        assert video.frame_size == (34, 22)
        for i in range(5):
            video.add(frame(i, 33, 21))
    meta, frames = decode(path)
    assert meta[:2] == (34, 22) and len(frames) == 5
    edge = frames[3][8:, -1].reshape(-1, 3).mean(axis=0)  # the repeated last column
    assert np.all(np.abs(edge - colour(3)) < 8)
    assert "Audio" not in probe(path)


def test_an_exception_inside_the_with_leaves_no_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.mp4"
    with (
        pytest.raises(RuntimeError, match="render failed"),
        VideoWriter(path, (W, H), FPS) as video,
    ):
        for i in range(5):
            video.add(frame(i))
        raise RuntimeError("render failed")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_render_keeps_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "old.mp4"
    path.write_bytes(b"the previous render")
    with pytest.raises(KeyboardInterrupt), VideoWriter(path, (W, H), FPS) as video:
        video.add(frame(0))
        raise KeyboardInterrupt
    assert path.read_bytes() == b"the previous render"
    assert sorted(tmp_path.iterdir()) == [path]
    with pytest.raises(VideoError, match="no frames"), VideoWriter(path, (W, H), FPS):
        pass
    assert path.read_bytes() == b"the previous render"


def test_ffmpeg_errors_carry_its_words_and_stay_off_the_terminal(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "clip.notavideoformat"
    with pytest.raises(VideoError) as failure, VideoWriter(path, (W, H), FPS) as video:
        for i in range(3):
            video.add(frame(i))
    assert "ffmpeg" in str(failure.value)
    assert re.search(r"(?i)output format|unable to find|invalid argument", str(failure.value))
    assert list(tmp_path.iterdir()) == []
    ok = tmp_path / "ok.mp4"
    with VideoWriter(ok, (W, H), FPS, np.zeros((RATE, 2), dtype=np.float32)) as video:
        video.add(frame(0))
    out, err = capfd.readouterr()
    assert out == "" and err == ""  # nothing from ffmpeg reached the terminal
    assert ok.exists()


def test_bad_frames_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.mp4"
    with VideoWriter(path, (W, H), FPS) as video:
        with pytest.raises(ValueError, match=r"\(64, 96, 3\) uint8"):
            video.add(np.zeros((W, H, 3), dtype=np.uint8))
        with pytest.raises(ValueError, match="uint8"):
            video.add(np.zeros((H, W, 3), dtype=np.float32))
        video.add(frame(0))
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == 1
    with pytest.raises(ValueError, match="closed"):
        video.add(frame(1))
    with pytest.raises(ValueError, match="size"):
        VideoWriter(tmp_path / "x.mp4", (0, 10), FPS)
