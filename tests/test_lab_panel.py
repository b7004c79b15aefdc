"""The control panel's pure parts: kept rates, matrix tables, the Status block's lines."""

from __future__ import annotations

import numpy as np

from letitroll.app.controller_tab import carried_rates
from letitroll.app.plots import matrix_table, path_svg
from letitroll.app.status_text import emergence_line
from letitroll.core.config import SensorConfig, SessionConfig
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from letitroll.core.controllers.registry import controller_config
from letitroll.core.session.session import Session


def test_a_rule_switch_keeps_only_the_rates_someone_set_inside_the_new_bounds() -> None:
    assert carried_rates(HomeokineticConfig(), "sox") == {}  # the rule's own: sox's own apply
    assert carried_rates(HomeokineticConfig(eps_c=0.05), "sox") == {"eps_c": 0.05}
    assert carried_rates(HomeokineticConfig(eps_c=0.05), "dep") == {}  # DEP has no eps_C
    sox = controller_config("sox").model_copy(update={"eps_c": 4.0, "eps_a": 0.3})
    assert carried_rates(sox, "homeokinetic") == {"eps_c": 1.0, "eps_a": 0.3}  # up to 1


def test_a_small_matrix_states_its_scale_and_its_cells_show_their_values() -> None:
    table = matrix_table("C_u", np.array([[0.0032, -0.0011], [0.0, 0.0004]]), "y", "x")
    assert "colour scale ±0.0032" in table and "±0.00)" not in table
    assert "+0.0032" in table and "-0.0011" in table
    assert "all zero" in matrix_table("C_u", np.zeros((2, 2)), "y", "x")
    assert "colour scale ±1.5" in matrix_table("C", np.array([[1.5, -0.2]]), "y", "x")


def test_the_x_y_path_measures_in_diameters() -> None:
    t = np.linspace(0.0, 1.0, 50)
    svg = path_svg(np.outer(30 * t, [1.0]), np.outer(5 * t, [1.0]))
    assert "10 diameters</text>" in svg and " m</text>" not in svg


def test_emergence_reads_not_yet_until_there_is_a_time() -> None:
    assert emergence_line(None) == "rolling has not emerged yet"
    assert emergence_line(12.34) == "rolling emerged at t = 12.3 s"


def test_the_status_says_what_the_session_knows_of_emergence() -> None:
    """The lab's line is the session's own message (too short to tell, not yet, emerged,
    the frozen twin rolls too), the same as `run` prints; a time alone only without one."""
    said = ("too short to tell (needs at least 11 s, has 3.0 s)", "learning frozen: not yet")
    assert emergence_line(None, said, 0) == said[0]
    assert emergence_line(5.0, said, 1) == said[1]
    assert emergence_line(5.0, said, 2) == "rolling emerged at t = 5.0 s"


def test_the_status_says_what_differs_from_the_scene_s_settings() -> None:
    """eps_C and the noise changed on the plane: the status names both, with the scene's
    values (it once said the plane "runs its experiment's settings", comparing only the
    fields the scene's sidecar names)."""
    from letitroll.app.sim_thread import SimulationThread
    from letitroll.app.status_text import scene_line

    sim = SimulationThread(SessionConfig(scene="plane"))
    assert "runs its experiment's settings" in (scene_line(sim.frame) or "")

    def change(session: Session) -> None:
        session.config.controller.eps_c = 0.3
        session.config.sensors.noise = 0.5

    sim.submit(change, "change")
    sim._apply_commands(0.0)
    sim._config = sim.session.config.model_copy(deep=True)
    sim._publish()
    line = scene_line(sim.frame) or ""
    assert "runs its experiment's settings" not in line
    assert "controller.eps_c = 0.3 (scene: 0.03)" in line
    assert f"sensors.noise = 0.5 (scene: {SensorConfig().noise})" in line


def test_single_step_changes_the_time_the_status_shows() -> None:
    """Single step advances one control step (0.01 s): the paused status shows it."""
    from letitroll.app.sim_thread import SimulationThread
    from letitroll.app.status_text import status_text

    sim = SimulationThread(SessionConfig(scene="plane"))
    sim.playing = False
    before = status_text(sim.frame, 0, None, "").split("**")[1]
    for _ in range(2):
        sim.step_once()
        sim._apply_commands(0.0)
        sim._publish()
        after = status_text(sim.frame, 0, None, "").split("**")[1]
        assert after != before and after.startswith("t = ")
        before = after
