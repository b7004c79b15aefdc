"""Height shows in the basin everywhere a user looks at it, in a real browser: the lab's
follow view, the MP4 that Record downloads and the replay page that plays without a server
all show the bowl's bottom darker than its slopes, with grid lines on the surface."""

from __future__ import annotations

import io
from collections.abc import Callable
from typing import TYPE_CHECKING

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from tests.lab_page import open_replay, record_film_and_replay

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

Wait = Callable[..., None]


def greens(pixels: np.ndarray) -> np.ndarray:
    """Brightness (sum of RGB) of the pixels where green leads: the relief."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    terrain = (g > r + 10) & (g > b + 5)
    return pixels[terrain].sum(axis=1)


def relief_problem(pixels: np.ndarray, where: str) -> str | None:
    """What keeps ``pixels`` from showing the relief, or None when it shows."""
    shades = greens(pixels.astype(int))
    if len(shades) <= 0.3 * pixels.shape[0] * pixels.shape[1]:
        return f"{where}: the terrain fills it"
    low, middle, high = np.percentile(shades, [5, 50, 95])
    if high - low <= 60:
        return f"{where}: one flat green ({low:.0f} to {high:.0f})"
    if middle <= 200:
        return f"{where}: lit, not dusk ({middle:.0f})"
    return None


def assert_relief_shows(pixels: np.ndarray, where: str) -> None:
    problem = relief_problem(pixels, where)
    assert problem is None, problem


def screenshot(page: Page) -> np.ndarray:
    image = Image.open(io.BytesIO(page.locator("canvas").first.screenshot())).convert("RGB")
    return np.asarray(image)


@pytest.mark.slow
def test_the_basin_shows_its_slope_in_the_lab_the_mp4_and_the_replay(
    browser: Browser,
    start_lab: Callable[[SessionConfig], Lab],
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
    tmp_path,
) -> None:
    lab = start_lab(SessionConfig(scene="basin", seed=1))
    page = open_lab(lab)
    wait_for(lambda: lab.session.time > 2.0, what="the sphere under way")
    assert_relief_shows(screenshot(page), "the lab")
    film_path, replay_path = record_film_and_replay(page, lab, tmp_path, wait_for)
    reader = imageio_ffmpeg.read_frames(str(film_path))
    width, height = next(reader)["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(height, width, 3) for f in reader]
    for index in (0, len(frames) // 2, len(frames) - 1):
        assert_relief_shows(frames[index], f"frame {index} of the MP4")
    lab.stop()
    player = open_replay(browser, replay_path)
    # The software renderer draws the first frames a while after the canvas is there.
    wait_for(lambda: relief_problem(screenshot(player), "the replay") is None, 120, "the replay")
    pixels = screenshot(player)
    Image.fromarray(pixels).save(tmp_path / "replay.png")
    assert_relief_shows(pixels, "the replay")
    player.close()
    page.close()
