"""Every world watchable, in a real browser: in the corridor and the basin as on the plane the
camera follows the sphere from a few diameters (through see-through walls), so a rolling
sphere changes a visible share of the 3D view; the Plots panel draws the paper's pictures
(the x-y path, x(t) and y(t))."""

from __future__ import annotations

import io
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pytest
from PIL import Image

from letitroll.app.scene_view import FOLLOW_DISTANCE
from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from tests.lab_page import open_replay, record_film_and_replay

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

Wait = Callable[..., None]
ROLLING = 0.5  # diameters per second
MIN_CHANGED_SHARE = 0.004  # of the 3D view's pixels, in 2 s


def camera_gap(lab: Lab) -> float:
    """How far the browser says its camera is from the followed sphere, in metres."""
    clients = list(lab.server.get_clients().values())
    if not clients:
        return float("inf")
    return float(np.linalg.norm(clients[0].camera.position - lab.sim.frame.poses.centre[0]))


def canvas_pixels(page: Page) -> np.ndarray:
    image = Image.open(io.BytesIO(page.locator("canvas").first.screenshot())).convert("RGB")
    return np.asarray(image).astype(int)


@pytest.mark.parametrize("scene", ["corridor", "basin", "plane"])
def test_a_rolling_sphere_is_watchable_in_every_world(
    start_lab: Callable[[SessionConfig], Lab],
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
    scene: str,
) -> None:
    lab = start_lab(SessionConfig(scene=scene, seed=1))
    page = open_lab(lab)
    page.get_by_text("speed target").wait_for()
    assert lab.controls.view["camera"] == "follow"  # the default in every world
    page.locator("canvas").first.wait_for()
    wanted = FOLLOW_DISTANCE * 2 * lab.session.config.robot.radius  # not the browser's own
    # Paused, the sphere stands still, so the browser's reports, however late, settle where
    # the camera is (rolling, a report 0.3 s old is 0.3 m off); a start camera read as an
    # orbit left it 4.9 to 5.2 m off.
    lab.sim.set_playing(False)
    wait_for(
        lambda: abs(camera_gap(lab) - wanted) < 0.1,
        what=lambda: f"the camera {wanted} m off (it is {camera_gap(lab):.2f} m)",
    )
    lab.sim.set_playing(True)
    lab.sim.submit(lambda session: session.push(), "push")  # so that it surely rolls
    wait_for(lambda: lab.sim.frame.status.speed[0] > ROLLING, what="the sphere rolls")
    before, rolled_from = canvas_pixels(page), lab.session.time

    def changed() -> float:
        return float((np.abs(before - canvas_pixels(page)).max(axis=2) > 16).mean())

    # a share of the view changes once the sphere has rolled 2 s (simulated), however slowly
    # the page draws
    wait_for(lambda: lab.session.time > rolled_from + 2.0, what="2 s of rolling")
    wait_for(lambda: changed() >= MIN_CHANGED_SHARE, what=f"{scene}: the view to change")
    page.close()


def test_the_plots_draw_the_x_y_path_and_x_and_y_over_time(
    start_lab: Callable[[SessionConfig], Lab],
    open_lab: Callable[[Lab], Page],
    show_tab: Callable[[Page, str], None],
    wait_for: Wait,
) -> None:
    lab = start_lab(SessionConfig(seed=2, robots=2))
    lab.sim.set_speed(20.0)
    wait_for(lambda: lab.session.time > 30.0, timeout=30.0, what="a path to draw")
    lab.sim.set_speed(1.0)
    page = open_lab(lab)
    show_tab(page, "Plots")
    page.get_by_text("x(t) solid, y(t) dashed").wait_for(timeout=75_000)
    page.get_by_text("x-y path, last 3 minutes").wait_for(timeout=75_000)
    paths = page.locator("svg polyline")
    wait_for(lambda: paths.count() == 4, what="one path per sphere, and per twin sphere")
    assert paths.nth(2).get_attribute("stroke-dasharray")  # the frozen twin's, dashed grey
    points = paths.first.get_attribute("points") or ""
    assert len(points.split()) > 20
    wait_for(lambda: len(lab.plots.position_plot.data[0]) > 20, what="x(t) points")
    page.close()


def test_record_offers_a_replay_page_and_an_mp4(
    browser: Browser,
    start_lab: Callable[[SessionConfig], Lab],
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
    tmp_path,
) -> None:
    """Record, wait, stop: the MP4 downloads once rendered; "Save replay" then gives a
    self-contained page that plays the stretch in a browser from the file alone, with
    play/pause and a time slider."""
    import imageio_ffmpeg

    lab = start_lab(SessionConfig(seed=3))
    page = open_lab(lab)
    film_path, replay_path = record_film_and_replay(page, lab, tmp_path, wait_for)
    reader = imageio_ffmpeg.read_frames(str(film_path))
    meta = next(reader)
    assert meta["codec"].startswith("h264") and meta["size"] == (640, 480)
    assert sum(1 for _ in reader) >= 60  # at least the three seconds, at 30 frames a second
    lab.stop()  # the replay must play with no server at all
    player = open_replay(browser, replay_path)
    assert player.locator("canvas").first.screenshot()  # it draws
    player.close()
    page.close()


def test_matrix_tables_stay_readable_and_lighting_is_plain_by_default(
    start_lab: Callable[[SessionConfig], Lab],
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
) -> None:
    """The strongest cells of the C and A tables are dark, so their numbers are white; the
    default rendering is the cheap one (studio lighting is opt-in)."""
    lab = start_lab(SessionConfig(seed=4))
    assert lab.controls.studio_lighting.value is False
    page = open_lab(lab)
    page.get_by_role("tab", name="C and A").first.click()
    cells = page.locator("td[style*='background']")  # our tables' cells
    wait_for(lambda: cells.count() >= 18, what="the C and A tables")

    def brightness(css: str) -> float:
        r, g, b = (float(v) for v in css[css.index("(") + 1 : css.index(")")].split(",")[:3])
        return 0.299 * r + 0.587 * g + 0.114 * b

    def readable() -> bool:
        """Every cell's text far from its background in brightness, some text white (the
        tables are redrawn at 2 Hz: a cell read mid-redraw has no style yet)."""
        colours = cells.evaluate_all(
            "cells => cells.map(c => [getComputedStyle(c).color,"
            " getComputedStyle(c).backgroundColor])"
        )
        styled = [(i, b) for i, b in colours if "(" in i and "(" in b]
        if len(styled) < 18:
            return False
        assert all(abs(brightness(i) - brightness(b)) > 90 for i, b in styled), styled
        return any(brightness(i) > 200 for i, _ in styled)

    wait_for(readable, what="readable cells, white text on the dark ones")
    page.close()
