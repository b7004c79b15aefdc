"""What the lab draws: world meshes, the shaded terrain, plots and their bounded history."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser

from letitroll.app.history import History, ThinnedSeries
from letitroll.app.meshes import static_geom_meshes
from letitroll.app.plots import Plots
from letitroll.app.recording import RenderClock
from letitroll.app.scene_view import RELIEF_GRID_LIFT, relief_grid, terrain_mesh
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from letitroll.core.fields import field_range
from letitroll.core.loop.recorder import Trajectory
from letitroll.core.session.session import Session
from letitroll.core.world.terrain import HeightMap


def test_every_static_geom_becomes_a_world_mesh(all_geoms_scene: Path):
    session = Session(SessionConfig(scene=str(all_geoms_scene)))
    meshes = {m.name: m for m in static_geom_meshes(session.model)}
    # Robots, moving bodies and hidden groups are not terrain.
    assert set(meshes) == {"floor", "block", "ball", "pill", "can", "egg", "tetra", "bowl"}
    assert np.allclose(meshes["block"].mesh.bounds, [[2.5, -0.25, 0.0], [3.5, 0.25, 1.0]])
    assert meshes["block"].rgba == (1.0, 0.0, 0.0, 1.0)
    assert np.allclose(meshes["floor"].mesh.bounds, [[-10, -8, 0], [10, 8, 0]])
    assert meshes["floor"].is_plane and not meshes["block"].is_plane
    assert meshes["bowl"].kind == "hfield" and meshes["pill"].kind == "capsule"
    assert np.allclose(meshes["ball"].mesh.bounds, [[-3.4, -0.4, 0.6], [-2.6, 0.4, 1.4]], atol=1e-6)
    assert np.allclose(meshes["pill"].mesh.bounds[:, 2], [1 - 0.7, 1 + 0.7])
    assert np.allclose(meshes["can"].mesh.bounds[:, 2], [0.6, 1.4])
    assert np.allclose(meshes["egg"].mesh.bounds[1] - meshes["egg"].mesh.bounds[0], [0.6, 0.4, 0.2])
    assert len(meshes["tetra"].mesh.faces) == 4
    bowl = meshes["bowl"].mesh
    assert len(bowl.vertices) == 5 * 7 and len(bowl.faces) == 2 * 4 * 6
    assert np.allclose(bowl.bounds[:, :2], [[-4, -3], [4, 3]])
    assert np.allclose(bowl.bounds[:, 2], [-1.0, 1.0])  # elevation 0..1 times 2, at z = -1


def test_terrain_is_one_mesh_shaded_by_height(all_geoms_scene: Path):
    session = Session(SessionConfig(scene=str(all_geoms_scene)))
    meshes = [m for m in static_geom_meshes(session.model) if not m.is_plane]
    joined = terrain_mesh(meshes)
    assert len(joined.vertices) == sum(len(m.mesh.vertices) for m in meshes)
    bowl = next(m for m in meshes if m.kind == "hfield")
    start = sum(len(m.mesh.vertices) for m in meshes[: meshes.index(bowl)])
    colours = joined.visual.vertex_colors[start : start + len(bowl.mesh.vertices), :3]
    z = bowl.mesh.vertices[:, 2]
    assert colours[np.argmax(z)].sum() > colours[np.argmin(z)].sum()  # high is lighter
    block = meshes.index(next(m for m in meshes if m.name == "block"))
    first = sum(len(m.mesh.vertices) for m in meshes[:block])
    assert tuple(joined.visual.vertex_colors[first, :3]) == (255, 0, 0)


def test_the_basin_reads_as_a_bowl_from_close_by():
    """Colour by height from dark green at the bottom to light sand at the rim, and a grid
    that follows the surface: in a view of a few diameters the slope shows."""
    model = Session(SessionConfig(scene="basin")).model
    ground = [m for m in static_geom_meshes(model) if m.kind == "hfield"]
    joined = terrain_mesh(ground)
    z = joined.vertices[:, 2]
    brightness = joined.visual.vertex_colors[:, :3].astype(int).sum(axis=1)
    bottom, rim = brightness[z < 0.05], brightness[(z > 1.9) & (z < 2.1)]
    assert rim.min() > bottom.max() + 150
    near = np.hypot(joined.vertices[:, 0], joined.vertices[:, 1]) < 4  # a follow view's reach
    assert np.ptp(brightness[near]) > 40  # the slope shows even near the bottom
    relief = HeightMap.of(model)
    assert relief is not None
    grid = relief_grid(relief).reshape(-1, 3).astype(float)
    np.testing.assert_allclose(grid[:, 2] - RELIEF_GRID_LIFT, relief.at(grid[:, 0], grid[:, 1]),
                               atol=1e-5)  # fmt: skip
    assert grid[:, 0].min() == -12 and grid[:, 0].max() == 12  # over the whole field
    assert len(np.unique(grid[:, 0][grid[:, 0] == np.round(grid[:, 0])])) == 25  # every diameter


def test_the_render_status_says_how_long_is_left(monkeypatch: pytest.MonkeyPatch):
    now = [100.0]
    monkeypatch.setattr("letitroll.app.recording.time.perf_counter", lambda: now[0])
    clock = RenderClock(total=300, interval=2.0)
    now[0] += 1.0
    assert clock.tick(10) is None  # not every frame
    now[0] += 2.0
    assert clock.tick(100) == "rendering the video: 33%, about 6 s left"  # 3 s for 100 frames
    assert clock.tick(300) is None  # done: the next line says so


def test_thinned_series_stays_bounded_and_ordered():
    series = ThinnedSeries(width=2, window=10.0, capacity=50)
    for start in range(0, 1000, 7):  # 1000 s at 100 rows per second, in uneven chunks
        t = np.arange(start, start + 7, 0.01)
        series.extend(t, np.column_stack([t, -t]))
    t, values = series.arrays()
    assert len(t) == 50
    assert np.all(np.diff(t) > 0)
    assert t[-1] > 999.0 - 0.2 and t[0] > 989.0
    assert np.allclose(values[:, 0], t)


def test_history_speed_is_distance_over_time():
    history = History(robots=1, n_sensors=3, n_motors=3, diameter=1.0)
    session = Session(SessionConfig())
    t = np.arange(0.0, 20.0, 0.05)
    position = np.zeros((len(t), 1, 3))
    position[:, 0, 0] = 0.7 * t  # 0.7 diameters per second along x
    rows = Trajectory(t, position, np.zeros((len(t), 1, 3)), np.zeros((len(t), 1, 3)),
                      np.ones((len(t), 1)), np.ones((len(t), 1)),
                      np.zeros((len(t), 1, 3, 3)))  # fmt: skip
    history.feed(rows, dataclasses.replace(session.status(), emergence_s=(12.5,)))
    data = history.plot_data()
    assert np.allclose(data.speed[1:, 0], 0.7)
    assert history.emergence.times == [12.5]  # the session's, not the lab's own
    assert history.trail().shape[1:] == (1, 3)


def test_field_bounds_come_from_the_pydantic_constraints():
    assert field_range(HomeokineticConfig, "eps_c") == (0.0, 1.0)
    assert field_range(SessionConfig, "robots") == (1.0, 16.0)


def test_plots_never_send_an_empty_series():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        tabs = server.gui.add_tab_group()
        plots = Plots(server.gui, tabs.add_tab("Plots"), tabs.add_tab("C and A"))
        plots.build(robots=1, n_sensors=3, n_motors=3)
        assert all(len(h.data[0]) == 1 for h in plots.handles[:5])  # born with one point
        history = History(robots=1, n_sensors=3, n_motors=3, diameter=1.0)
        plots.show(history.plot_data(), robot=0)  # nothing recorded yet
        assert all(len(h.data[0]) == 1 for h in plots.handles[:5])
        session = Session(SessionConfig())
        session.advance(200)
        history.feed(session.recorder.take(), session.status())
        plots.show(history.plot_data(), robot=0)
        assert len(plots.c_plot.data) == 1 + 9 and len(plots.error_plot.data[0]) > 1
    finally:
        server.stop()


def test_an_infinite_floor_follows_the_sphere_in_whole_steps() -> None:
    """The plane's floor is infinite: its drawn piece and grid move under a far sphere.

    On a view of its own: a running lab moves the floor under its own sphere 30 times a
    second, which once put it back between this test's move and its reading."""
    from letitroll.app.scene_view import GROUND_STEP, SceneView

    session = Session(SessionConfig(seed=1))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = SceneView(server)
        view.build(session.world, session.config.robot.radius)
        assert view.ground_nodes, "the plane's floor and grid are marked as following"
        before = [tuple(node.position) for node in view.ground_nodes]
        view.keep_ground_under(np.array([123.0, -47.0]))
        after = [tuple(node.position) for node in view.ground_nodes]
    finally:
        server.stop()
    expected = np.round(np.array([123.0, -47.0]) / GROUND_STEP) * GROUND_STEP
    for (x0, y0, z0), (x1, y1, z1) in zip(before, after, strict=True):
        assert (x1 - x0, y1 - y0, z1) == (expected[0], expected[1], z0)


def test_record_news_is_news_and_its_failures_are_failures() -> None:
    """A recording stopped by a new world is news (blue); stopping with nothing recorded is
    a refusal (red)."""
    from letitroll.app.recording import FilmRecorder

    notes: list[tuple[str, str]] = []
    recorder = FilmRecorder(lambda message, kind: notes.append((kind, message)))
    first, second = Session(SessionConfig()).world, Session(SessionConfig()).world
    recorder.start(first, 0.5)
    recorder.add(second, np.zeros(first.model.nq))  # the world was rebuilt meanwhile
    recorder.stop(lambda name, data: None)
    assert [kind for kind, _ in notes] == ["info", "error"], notes
    assert "world was rebuilt" in notes[0][1] and notes[1][1] == "nothing recorded yet"


class ViserCamera:
    """viser's camera handle as the follow camera meets it: what the server sets is read
    back at once (viser keeps it as the state until the browser's next report); a report
    replaces the state and runs the ``on_update`` callbacks, as viser does."""

    def __init__(self, position: np.ndarray, look_at: np.ndarray) -> None:
        self.position, self.look_at = position.copy(), look_at.copy()
        self.callbacks: list[Callable[[ViserCamera], Any]] = []

    def on_update(self, callback: Callable[[ViserCamera], Any]) -> None:
        self.callbacks.append(callback)

    def report(self, position: np.ndarray, look_at: np.ndarray) -> None:
        """The browser says where its camera is."""
        self.position, self.look_at = position.copy(), look_at.copy()
        for callback in self.callbacks:
            if inspect.iscoroutinefunction(callback):  # viser awaits it on its event loop:
                run_to_its_end(callback(self))  # one may run already (playwright's)
            else:
                callback(self)


def run_to_its_end(coroutine: Coroutine[Any, Any, Any]) -> None:
    """Run a coroutine that waits on nothing to its end, on no event loop."""
    try:
        coroutine.send(None)
    except StopIteration:
        return
    coroutine.close()
    raise AssertionError("the callback waited on something")


class SlowClient:
    """A browser that draws a few frames a second, as viser's client does: the server's
    camera updates land between its frames, and a report may show the new position with the
    old look-at point (the look-at message not applied yet), or be older than both."""

    def __init__(self, position: np.ndarray, look_at: np.ndarray) -> None:
        self.camera = ViserCamera(position, look_at)
        self.shown = (position.copy(), look_at.copy())  # what the browser draws now

    def atomic(self):
        import contextlib

        return contextlib.nullcontext()

    def draw_a_frame(self, half_applied: bool) -> None:
        """The browser applies what the server set and reports its camera: whole, or caught
        between the position and the look-at message of one update."""
        position, look_at = self.camera.position.copy(), self.camera.look_at.copy()
        self.camera.report(position, self.shown[1] if half_applied else look_at)
        self.shown = (position, look_at)


def test_the_follow_camera_holds_its_distance_however_slowly_the_browser_draws() -> None:
    """The sphere rolls 1 m/s for 60 s while the server follows it at 30 Hz and the browser
    draws 4 frames a second, every report half applied: the camera stays at its distance
    (it drifted away by the sphere's travel between frames, report after report). Then the
    person zooms in: the new distance is kept from then on."""
    from letitroll.app.scene_view import FollowCameras

    following = FollowCameras()
    start, offset = np.zeros(3), np.array([-2.0, -3.0, 4.0])
    client = SlowClient(start + offset, start)
    following.place(0, client, start + offset, start)
    for tick in range(60 * 30):
        target = np.array([tick / 30.0, 0.0, 0.5])
        following.follow({0: client}, target, None)
        if tick % 8 == 0:
            client.draw_a_frame(half_applied=True)
        gap = np.linalg.norm(client.camera.position - target)
        assert gap == pytest.approx(np.linalg.norm(offset), abs=0.05), tick
    zoomed = client.camera.look_at + 0.5 * (client.camera.position - client.camera.look_at)
    client.camera.report(zoomed, client.camera.look_at)  # the person's wheel: never sent
    for tick in range(30):
        following.follow({0: client}, target + np.array([tick / 30.0, 0.0, 0.0]), None)
        client.draw_a_frame(half_applied=False)
    assert np.linalg.norm(client.camera.position - client.camera.look_at) == pytest.approx(
        0.5 * np.linalg.norm(offset), abs=0.05
    )


def test_the_lab_s_film_keeps_its_lit_floor_and_grid_far_from_the_origin() -> None:
    """Record's frames are posed as run --video's are (mj_forward): from the origin out to
    400 m the floor around the sphere is lit and its grid drawn. (Posed with mj_kinematics
    alone, the floor went dark far from the origin, unlike run --video's films.)"""
    import mujoco

    from letitroll.app.recording import pose
    from letitroll.core.video import FollowCamera, VideoSettings

    session = Session(SessionConfig(seed=1))
    session.advance(100)
    world, radius = session.world, session.config.robot.radius
    qpos = session.poses().qpos.copy()
    camera = FollowCamera(world.model, VideoSettings(), int(world.body_ids[0]), radius)
    try:
        looks = []
        for x in (0.0, 30.0, 80.0, 150.0, 400.0):
            data = mujoco.MjData(world.model)
            moved = qpos.copy()
            moved[:2] = x, x / 3
            pose(world.model, data, moved)
            camera.trail = []
            grey = camera.frame(data).astype(float).mean(axis=2)
            ground = grey[-grey.shape[0] // 3 :]  # the floor in front of the camera
            floor = float(np.median(ground))
            lines = float((np.abs(ground - floor) > 12).mean())
            looks.append((x, floor, lines))
        for x, floor, lines in looks:
            assert floor > 100, f"the floor is dark at x = {x}: {looks}"
            assert lines > 0.01, f"no grid at x = {x}: {looks}"
    finally:
        camera.close()


def test_record_s_progress_is_one_notice_that_updates() -> None:
    """Rendering a recording reports its progress through one updating notice (``progress``),
    closed at the end, not as a new notice each time; news and the result go to ``note``."""
    import time

    from letitroll.app.recording import FilmRecorder

    session = Session(SessionConfig(seed=1))
    notes: list[str] = []
    lines: list[str | None] = []
    recorder = FilmRecorder(lambda m, kind: notes.append(m), progress=lines.append)
    recorder.start(session.world, session.config.robot.radius)
    for _ in range(20):
        session.advance(3)
        recorder.add(session.world, session.poses().qpos)
    delivered: list[str] = []
    recorder.stop(lambda name, data: delivered.append(name))
    deadline = time.monotonic() + 120
    while recorder.rendering and time.monotonic() < deadline:
        time.sleep(0.05)
    assert delivered, notes
    assert lines[0] is not None and lines[0].startswith("rendering the video")
    assert lines[-1] is None and None not in lines[:-1]
    assert not any("rendering" in note for note in notes)
    assert any("is ready" in note for note in notes)


def test_the_overview_of_the_plane_shows_the_sphere_where_it_is() -> None:
    """On the plane (an infinite floor, nothing else) the overview frames the sphere where it
    has rolled to, and its recent path; it once framed the start, an empty stretch of grid."""
    from letitroll.app.meshes import static_geom_meshes
    from letitroll.app.scene_view import start_view

    session = Session(SessionConfig(scene="plane"))
    meshes = static_geom_meshes(session.model)
    path = np.array([[30.0, 5.0, 0.5], [36.0, 8.0, 0.5], [40.0, 10.0, 0.5]])
    position, look_at = start_view(session.world, meshes, path)
    assert np.linalg.norm(look_at[:2] - path[:, :2].mean(axis=0)) < 3.0
    for point in path:
        assert np.linalg.norm(position - point) < 60.0
        view = (look_at - position) / np.linalg.norm(look_at - position)
        to_point = (point - position) / np.linalg.norm(point - position)
        angle = np.degrees(np.arccos(np.clip(view @ to_point, -1, 1)))
        assert angle < 75.0 / 2  # inside viser's default field of view (75 degrees)
    start, _ = start_view(session.world, meshes)  # before any step: the start
    assert np.linalg.norm(start[:2] - position[:2]) > 20.0


CANVAS = (842, 1000)  # pixels: the 3D view between the two panels in a 1600 x 1000 window


def pixels_across(camera: object, centre: np.ndarray, radius: float) -> float:
    """How many pixels a sphere at ``centre`` spans in viser's 75 degree view from ``camera``
    (its position and look-at point) on CANVAS; 0 unless the sphere is wholly in the view."""
    position = np.asarray(camera.position, dtype=float)  # type: ignore[attr-defined]
    forward = np.asarray(camera.look_at, dtype=float) - position  # type: ignore[attr-defined]
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    focal = CANVAS[1] / 2 / np.tan(np.radians(75.0) / 2)
    for side in (right, -right, up, -up):  # the sphere's rim, as seen: all four sides inside
        point = centre + radius * side - position
        depth = float(point @ forward)
        x, y = focal * float(point @ right) / depth, focal * float(point @ up) / depth
        if depth <= 0 or abs(x) > CANVAS[0] / 2 or abs(y) > CANVAS[1] / 2:
            return 0.0
    return float(2 * radius * focal / np.linalg.norm(centre - position))


def test_a_start_camera_reported_again_before_the_lab_s_arrives_is_nobody_s_choice() -> None:
    """A new page reports viser's start camera, the server places it 6 diameters from the
    sphere, and the page (resized, or slow to apply) reports its start camera once more
    before it shows the server's: the camera stays 6 diameters off (taken as the person's
    orbit, that report put it at the start camera's 5.2 m), and a real orbit after the
    page has shown the server's camera is still the person's."""
    from letitroll.app.scene_view import FollowCameras

    following = FollowCameras()
    following.default = np.array([-2.7, -3.6, 4.5])  # 6 m south-west and above
    start_camera = (np.array([3.0, 3.0, 3.0]), np.zeros(3))  # viser's, from its look-at
    client = SlowClient(*start_camera)
    target = np.array([1.0, 0.0, 0.5])
    following.follow({0: client}, target, None)  # placed: the page has not drawn it yet
    for _ in range(3):
        client.camera.report(*start_camera)
        following.follow({0: client}, target, None)
        gap = np.linalg.norm(client.camera.position - target)
        assert gap == pytest.approx(np.linalg.norm(following.default))
    client.draw_a_frame(half_applied=False)  # the page shows the server's camera
    following.follow({0: client}, target, None)
    client.camera.report(target + np.array([0.0, -3.0, 0.0]), target)  # the person orbits
    following.follow({0: client}, target + np.array([0.5, 0.0, 0.0]), None)
    assert np.linalg.norm(client.camera.position - client.camera.look_at) == pytest.approx(3.0)


def test_a_start_camera_reported_after_the_lab_s_was_read_back_is_nobody_s_choice() -> None:
    """As in CI (the basin, 5.20 m off): the server places a new page's camera and, for a few
    frames, reads back what it set (viser keeps it until the page reports); then the page's
    first report arrives, still its start camera. The camera stays 6 diameters off: reading
    back the server's own setting is no sign that the page has shown it."""
    from letitroll.app.scene_view import FollowCameras

    following = FollowCameras()
    following.default = np.array([-2.7, -3.6, 4.5])  # 6 m south-west and above
    start_camera = (np.array([3.0, 3.0, 3.0]), np.zeros(3))  # viser's, from its look-at
    client = SlowClient(*start_camera)
    for tick in range(5):  # the sphere creeps; each frame the server reads back its own
        following.follow({0: client}, np.array([1.0 + tick / 300, 0.0, 0.5]), None)
    client.camera.report(*start_camera)  # the page's first report
    target = np.array([1.02, 0.0, 0.5])
    following.follow({0: client}, target, None)
    gap = np.linalg.norm(client.camera.position - target)
    assert gap == pytest.approx(np.linalg.norm(following.default))


def test_a_browser_seconds_behind_keeps_the_follow_distance() -> None:
    """A page loading on a slow machine shows the server's camera updates 10 s late, every
    report caught between one update's position and its look-at point: while the sphere
    rolls 1 m/s, the camera stays at its distance (with only the last 5 s of positions
    kept, each such report read as an orbit, and the distance drifted by the sphere's
    travel per update, report after report)."""
    from letitroll.app.scene_view import FollowCameras

    following = FollowCameras()
    offset = np.array([-2.7, -3.6, 4.5])
    client = SlowClient(offset, np.zeros(3))
    following.place(0, client, offset, np.zeros(3))
    client.draw_a_frame(half_applied=False)
    shown: list[tuple[np.ndarray, np.ndarray]] = []  # what the server set, tick by tick
    late = 10 * 30  # ticks of 30 Hz
    for tick in range(40 * 30):
        target = np.array([tick / 30.0, 0.0, 0.5])
        following.follow({0: client}, target, None)
        shown.append((client.camera.position.copy(), client.camera.look_at.copy()))
        if tick > late and tick % 8 == 0:  # the page reports, 10 s behind, half applied
            client.camera.report(shown[tick - late][0], shown[tick - late - 1][1])
            following.follow({0: client}, target, None)
        gap = np.linalg.norm(client.camera.position - target)  # (target + offset) - target:
        assert gap == pytest.approx(np.linalg.norm(offset), abs=1e-9), tick  # rounding only


def test_the_overview_of_the_plane_frames_the_learner_and_its_twin_as_drawn() -> None:
    """On the plane the twin is drawn 2.5 diameters aside; the overview frames both spheres
    where they are drawn, whole and large enough to see (the README's picture once showed
    the learner huge and cut off at a corner: a new browser's own start camera was taken as
    the person's choice, and the twin's real place was framed, not its drawn one)."""
    from letitroll.app.scene_view import CAMERA_DIRECTION, SceneView

    session = Session(SessionConfig(scene="plane", seed=3))
    radius = session.config.robot.radius
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = SceneView(server)
        view.build(session.world, radius, twins=1)
        at_start = np.array([[0.0, 0.0, radius], [0.0, 0.0, radius]])
        view.aim({}, follow=False, distance=6.0, spheres=view.drawn(at_start))
        client = SlowClient(np.array([3.0, 3.0, 3.0]), np.zeros(3))  # viser's start camera
        least = {(0.0, 0.0): 40.0, (1.0, 2.6): 40.0, (6.0, -4.0): 30.0, (25.0, 10.0): 12.0}
        for learner, fewest in least.items():  # pixels: far apart, both must fit, smaller
            real = np.array([[*learner, radius], [0.0, 0.0, radius]])
            drawn = view.drawn(real)
            assert drawn[1, 1] == pytest.approx(2.5 * 2 * radius)  # the twin's lane
            view.overview({0: client}, drawn)
            client.draw_a_frame(half_applied=False)
            camera = client.camera
            assert (camera.position - camera.look_at) @ CAMERA_DIRECTION > 0  # the lab's side
            for centre in drawn:
                assert fewest < pixels_across(camera, centre, radius) < 200.0, (learner, centre)
    finally:
        server.stop()


def test_the_follow_camera_at_its_default_distance_shows_the_learner_whole() -> None:
    """A browser opening the lab in follow mode sees the learner from FOLLOW_DISTANCE
    diameters, south-west and above, whole and large, not from its own start camera."""
    from letitroll.app.scene_view import FOLLOW_DISTANCE, SceneView

    session = Session(SessionConfig(scene="plane"))
    radius = session.config.robot.radius
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = SceneView(server)
        view.build(session.world, radius, twins=1)
        view.aim({}, follow=True, distance=FOLLOW_DISTANCE)
        client = SlowClient(np.array([3.0, 3.0, 3.0]), np.zeros(3))
        learner = session.world.start_positions[0] + np.array([2.0, 1.0, 0.0])
        view.follow({0: client}, learner)
        client.draw_a_frame(half_applied=False)
        gap = np.linalg.norm(client.camera.position - learner)
        assert gap == pytest.approx(FOLLOW_DISTANCE * 2 * radius)
        assert 60.0 < pixels_across(client.camera, learner, radius) < 300.0
    finally:
        server.stop()


def test_the_first_screen_says_what_the_lab_is_and_what_to_try() -> None:
    """The panel's welcome text, shown without hovering: what you see, what to try first."""
    from letitroll.app.gui import WELCOME

    for words in ("sphere", "masses", "knowing nothing", "roll", "Try first", "Push", "Scene"):
        assert words in WELCOME


def test_an_update_to_a_page_just_closed_is_no_warning_but_others_still_are() -> None:
    """viser warns of every message queued on a closed connection (a page closed between
    get_clients() and its camera update): nothing is lost, so the lab says nothing."""
    import warnings

    from letitroll.app.server import ignore_closed_connection_warnings

    said = (  # viser 1.1's words, as the suite's warnings summary printed them
        "Queued a SetCameraPositionMessage on a closed connection (e.g. via a handle owned "
        "by a disconnected client, or after the server stopped); it will never be delivered."
    )
    with warnings.catch_warnings(record=True) as seen:  # its filters go with it
        warnings.simplefilter("always")  # whatever ran before, every warning shows
        ignore_closed_connection_warnings()  # as every Lab does
        warnings.warn(said, UserWarning, stacklevel=1)
        warnings.warn("something else", UserWarning, stacklevel=1)
    assert [str(w.message) for w in seen] == ["something else"]
