"""The control panel's pure parts: kept rates, matrix tables, the Status block's lines."""

from __future__ import annotations

import numpy as np

from letitroll.app.controller_tab import carried_rates
from letitroll.app.plots import matrix_table, path_svg
from letitroll.app.status_text import emergence_line
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from letitroll.core.controllers.registry import controller_config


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
