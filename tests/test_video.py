"""Videos: `run --video` writes an H.264 MP4 of the world with the camera on the sphere,
headless (MuJoCo's offscreen renderer through EGL, on the CPU here); without a renderer the
command says in one line what to install."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from letitroll.core import video

Cli = Callable[..., subprocess.CompletedProcess[str]]


def frames_of(path: Path) -> tuple[dict, list[np.ndarray]]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(height, width, 3) for f in reader]
    return meta, frames


def test_run_films_the_rolling_sphere_as_h264(letitroll: Cli, tmp_path: Path) -> None:
    result = letitroll(
        "run", "--seconds", "4", "--seed", "1", "--out", "out", "--video", "film.mp4",
        "--video-fps", "25", "--video-size", "320x240",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    path = tmp_path / "film.mp4"
    assert path.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    meta, frames = frames_of(path)
    assert meta["size"] == (320, 240) and meta["codec"].startswith("h264")
    assert len(frames) == 100  # 4 s at 25 frames a second
    first, last = frames[0].astype(int), frames[-1].astype(int)
    assert first.std() > 5  # a picture, not a blank frame
    assert np.abs(first - last).mean() > 1  # the sphere and its path moved
    assert not list(tmp_path.glob("*.part*")), "no temporary file left"


@pytest.mark.parametrize(
    "args",
    [("--video", "film.avi"), ("--video", "/proc/no/such/folder/film.mp4"),
     ("--video", "film.mp4", "--video-size", "321x240"),
     ("--video", "film.mp4", "--video-fps", "0")],
)  # fmt: skip
def test_bad_video_options_give_one_line(letitroll: Cli, args: tuple[str, ...]) -> None:
    result = letitroll("run", "--seconds", "1", "--out", "out", *args)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_without_a_renderer_the_message_names_what_to_install(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "mujoco.egl", None)  # importing either now fails
    monkeypatch.setitem(sys.modules, "mujoco.osmesa", None)
    with pytest.raises(video.VideoError, match="libegl1 and libgl1-mesa-dri"):
        video.gl_context(64, 48)


@pytest.mark.slow  # its processes start in helpers, or it films: not derived
def test_bench_reports_the_film_as_ratios_over_simulated_time() -> None:
    from letitroll.experiments.benchmark import measure_video

    result = measure_video(seconds=1.0)
    assert result["video_settings"] == "640x480, 25 frames/s"
    for scene in ("plane", "corridor"):
        for kind in ("wall", "cpu"):
            assert result[f"film_{kind}_over_simulated_ratio_{scene}"] > 0  # measured, any speed


def test_progress_says_how_long_is_left(capsys: pytest.CaptureFixture[str]) -> None:
    from letitroll.cli.run import Progress

    progress = Progress(interval=0.0)
    progress.started -= 10.0  # ten wall seconds for the first 20 simulated: half real time
    progress(20.0, 60.0)
    progress(60.0, 60.0)
    first, last = capsys.readouterr().err.strip().splitlines()
    assert first.startswith("letitroll: 20/60 simulated s (") and first.endswith(
        "real time, about 20 s left)"
    )
    assert "left" not in last
