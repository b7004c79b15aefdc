"""The lab without a browser: world meshes, session read-outs, bounded history, the sim thread."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request

import numpy as np
import pytest
import viser

from app.gui import field_bounds
from app.history import History, ThinnedSeries
from app.meshes import static_geom_meshes
from app.plots import Plots
from app.scene_view import terrain_mesh
from app.sim_thread import SimulationThread
from core.config import ControllerConfig, SessionConfig
from core.loop.readout import PUSH_SPEED
from core.loop.recorder import Trajectory
from core.loop.session import Session

ALL_GEOMS_SCENE = """
<mujoco>
  <asset>
    <hfield name="bowl" nrow="5" ncol="7" size="4 3 2 0.5" elevation="
      0.00 0.03 0.06 0.09 0.12 0.15 0.18
      0.21 0.24 0.26 0.29 0.32 0.35 0.38
      0.41 0.44 0.47 0.50 0.53 0.56 0.59
      0.62 0.65 0.68 0.71 0.74 0.76 0.79
      0.82 0.85 0.88 0.91 0.94 0.97 1.00"/>
    <mesh name="tetra" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="10 8 0.1"/>
    <geom name="block" type="box" pos="3 0 0.5" size="0.5 0.25 0.5" rgba="1 0 0 1"/>
    <geom name="ball" type="sphere" pos="-3 0 1" size="0.4"/>
    <geom name="pill" type="capsule" pos="0 3 1" size="0.2 0.5"/>
    <geom name="can" type="cylinder" pos="0 -3 1" size="0.3 0.4"/>
    <geom name="egg" type="ellipsoid" pos="5 5 1" size="0.3 0.2 0.1"/>
    <geom name="tetra" type="mesh" mesh="tetra" pos="-5 -5 0"/>
    <geom name="bowl" type="hfield" hfield="bowl" pos="0 0 -1"/>
    <geom name="hidden" type="box" size="1 1 1" group="4"/>
    <body name="loose" pos="8 8 1"><freejoint/><geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "all_geoms.xml"
    path.write_text(ALL_GEOMS_SCENE)
    return path


def test_every_static_geom_becomes_a_world_mesh(scene_file):
    session = Session(SessionConfig(scene=str(scene_file)))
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


def test_poses_status_and_push():
    session = Session(SessionConfig(robots=2, seed=5))
    session.advance(200)
    poses = session.poses()
    assert poses.centre.shape == (2, 3) and poses.masses.shape == (2, 3, 3)
    assert np.allclose(np.linalg.norm(poses.wxyz, axis=1), 1.0)
    offsets = np.linalg.norm(poses.masses - poses.centre[:, None], axis=2)
    assert np.all(offsets <= session.config.robot.travel + 1e-3)
    status = session.status()
    for r, controller in enumerate(session.controllers):
        expected = sorted(controller.response_eigenvalues(), key=lambda v: -abs(v))
        assert np.allclose(np.abs(status.eigenvalues[r]), np.abs(expected))
        assert np.array_equal(status.C[r], controller.C)
    status.C[0, 0, 0] = 99.0  # a copy: the session is unchanged
    assert session.arrays.C[0, 0, 0] != 99.0
    before = session.status().speed
    session.push()
    session.advance(1)
    assert np.all(session.status().speed > before + 0.5 * PUSH_SPEED)


def test_push_is_reproducible_from_the_seed_and_time():
    runs = []
    for _ in range(2):
        session = Session(SessionConfig(seed=8))
        session.advance(50)
        session.push()
        session.advance(50)
        runs.append(session.positions())
    assert np.array_equal(runs[0], runs[1])


def test_recorder_take_hands_out_rows_once():
    session = Session(SessionConfig())
    session.advance(100)
    first = session.recorder.take()
    assert len(first.t) > 0
    assert len(session.recorder.take().t) == 0
    session.advance(100)
    assert session.recorder.take().t[0] > first.t[-1]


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
    history.feed(rows, session.status())
    data = history.plot_data()
    assert np.allclose(data.speed[1:, 0], 0.7)
    assert history.emergence.times[0] == pytest.approx(0.0)
    assert history.trail().shape[1:] == (1, 3)


def test_field_bounds_come_from_the_pydantic_constraints():
    assert field_bounds(ControllerConfig, "eps_c") == (0.0, 1.0)
    assert field_bounds(SessionConfig, "robots") == (1.0, 16.0)


def wait_until(condition, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return False


@pytest.fixture
def sim():
    messages: list[str] = []
    sim = SimulationThread(SessionConfig(seed=2), on_message=messages.append)
    sim.messages = messages
    sim.start()
    yield sim
    sim.stop()
    sim.join(timeout=5)


def test_sim_thread_keeps_real_time_and_pauses(sim):
    time.sleep(1.0)
    assert 0.6 < sim.session.time < 1.4
    sim.set_playing(False)
    assert wait_until(lambda: not sim.frame.playing)
    paused_at = sim.session.time
    time.sleep(0.3)
    assert sim.session.time == paused_at
    sim.step_once()
    assert wait_until(lambda: sim.session.time > paused_at)
    assert sim.session.step_count == round(paused_at / sim.session.config.control_dt) + 1


def test_sim_thread_rejects_bad_values_and_keeps_running(sim):
    def bad(session: Session) -> None:
        session.config.controller.eps_c = 5.0

    sim.submit(bad, "eps_C")
    assert wait_until(lambda: sim.messages)
    assert "eps_C failed" in sim.messages[0] and "less than or equal to 1" in sim.messages[0]
    assert sim.session.config.controller.eps_c == 0.1
    sim.rebuild(scene="no-such-scene")
    assert wait_until(lambda: len(sim.messages) == 2)
    assert "unknown scene" in sim.messages[1]
    running_at = sim.session.time
    assert wait_until(lambda: sim.session.time > running_at + 0.1)


def test_an_exception_in_a_step_pauses_and_is_shown(sim):
    def break_the_model(session: Session) -> None:
        session.config.controller.regularization = 0.0
        session.set_sensors("axis+ir")  # more sensors than motors: advance refuses lambda = 0

    sim.submit(break_the_model, "break")
    assert wait_until(lambda: sim.frame.error is not None)
    assert "regularization" in sim.frame.error and not sim.frame.playing
    assert any("stopped" in m for m in sim.messages)

    def repair(session: Session) -> None:
        session.config.controller.regularization = 1e-3

    sim.submit(repair, "repair")
    sim.reset()
    sim.set_playing(True)
    assert wait_until(lambda: sim.frame.error is None and sim.frame.playing)
    assert wait_until(lambda: sim.session.time > 0.2)


def test_rebuild_makes_a_new_world(sim):
    world = sim.frame.layout.world_version
    sim.rebuild(robots=3)
    assert wait_until(lambda: sim.frame.layout.robot_count == 3)
    assert sim.frame.layout.world_version == world + 1
    assert sim.frame.poses.centre.shape == (3, 3)


def test_rebuild_requests_queued_together_build_one_world(sim):
    release = threading.Event()
    sim.submit(lambda session: release.wait(5), "hold")  # the requests below queue up behind
    world = sim.frame.layout.world_version
    for robots in range(2, 9):  # a slider dragged from 2 to 8
        sim.rebuild(robots=robots)
    release.set()
    assert wait_until(lambda: sim.frame.layout.robot_count == 8)
    time.sleep(0.3)
    assert sim.frame.layout.world_version == world + 1


def test_serve_moves_off_a_taken_port_and_stops_on_ctrl_c():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        process = subprocess.Popen(
            [sys.executable, "-m", "core.cli", "serve", "--port", str(port)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            lines = []
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not any("the lab is at" in s for s in lines):
                lines.append(process.stdout.readline())
            text = "".join(lines)
            assert f"port {port} is in use" in text
            assert "the lab is at http://127.0.0.1:" in text
            served = int(text.split("the lab is at http://127.0.0.1:")[1].split(";")[0])
            assert served != port
            with urllib.request.urlopen(f"http://127.0.0.1:{served}", timeout=10) as page:
                assert b"<html" in page.read().lower()
        finally:
            process.send_signal(signal.SIGINT)
            _, stderr = process.communicate(timeout=20)
    assert process.returncode == 0
    assert "stopped" in stderr and "Traceback" not in stderr


def test_serve_rejects_a_bad_port_in_one_line():
    result = subprocess.run(
        [sys.executable, "-m", "core.cli", "serve", "--port", "70000"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == "letitroll serve: --port 70000: must be between 1 and 65535"


def test_terrain_is_one_mesh_shaded_by_height(scene_file):
    session = Session(SessionConfig(scene=str(scene_file)))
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
