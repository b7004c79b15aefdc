"""Two rules side by side in one world, in a real browser: each sphere runs its own rule, the
Controller tab sets the sphere it targets, and the plots follow the shown sphere's rule."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from tests.lab_page import choose, control

if TYPE_CHECKING:
    from playwright.sync_api import Page

Wait = Callable[..., None]
ShowTab = Callable[["Page", str], None]


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    """Two spheres on the plane, both starting with the paper's rule."""
    return start_lab(SessionConfig(seed=4, robots=2))


def test_one_sphere_switches_rule_while_the_other_learns_on(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    wait_for(lambda: lab.session.time > 2.0, what="some learning first")
    choose(page, lab, "rule_target", "robot 1")
    choose(page, lab, "rule", "sox")
    config = lab.session.config
    wait_for(lambda: config.controller_of(1).rule == "sox", what="sphere 1 runs Sox")
    assert config.controller_of(0).rule == "homeokinetic"
    wait_for(lambda: "sense" in lab.controls.inputs, what="Sox's own parameters shown")
    status = page.get_by_text("speed target")
    wait_for(lambda: "robot 1 sox" in status.inner_text(), what="status names each rule")
    assert "robot 0 homeokinetic" in status.inner_text()
    # A rate typed for sphere 1 changes sphere 1 only.
    control(page, lab, "eps_c").fill("0.05")
    control(page, lab, "eps_c").press("Enter")
    wait_for(lambda: config.controller_of(1).eps_c == pytest.approx(0.05), what="sphere 1 eps_c")
    assert config.controller.eps_c == HomeokineticConfig().eps_c
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 2.0, what="both rules run")
    assert not np.allclose(lab.session.arrays.C[1], 1.0 * np.eye(3))  # Sox learnt
    assert np.isfinite(lab.session.arrays.C).all()


def test_plots_follow_the_shown_spheres_rule(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    lab.sim.submit(lambda session: session.set_controller("sox", robot=1), "sphere 1 on Sox")
    wait_for(lambda: lab.session.config.controller_of(1).rule == "sox", what="sphere 1 on Sox")
    lab.controls.robot_shown.value = 1  # as the View tab's "Robot shown" slider sets it
    show_tab(page, "Plots")
    charts = page.locator(".uplot")
    wait_for(lambda: charts.count() == 7, what="seven charts: Sox's S beside C and A")
    page.get_by_text("Eigenvalues of A C + S (sox)").wait_for(timeout=50_000)
    page.get_by_text("S (the world model's sensor branch)").wait_for(timeout=50_000)
    wait_for(lambda: lab.plots.extra_plot is not None and len(lab.plots.extra_plot.data[0]) > 3,
             what="points in the S plot")  # fmt: skip
    lab.controls.robot_shown.value = 0
    wait_for(lambda: charts.count() == 6, what="back to the paper rule's six charts")
    page.get_by_text("Eigenvalues of R = C A (homeokinetic)").wait_for(timeout=50_000)


def test_all_spheres_rule_replaces_each_spheres_own(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    choose(page, lab, "rule_target", "all robots")
    choose(page, lab, "rule", "dep")
    config = lab.session.config
    wait_for(lambda: [c.rule for c in config.robot_controllers()] == ["dep", "dep"], what="DEP")
    assert config.own_controllers == {}
    wait_for(lambda: "kappa" in lab.controls.inputs, what="DEP's parameters")


def test_a_frozen_twin_beside_the_learner_sets_its_emergence_threshold(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    """Tick `frozen` for sphere 1: its C, H, A, B stop changing, sphere 0 learns on, and the
    Status measures sphere 0's emergence against the frozen twin's speed."""
    show_tab(page, "Controller")
    choose(page, lab, "rule_target", "robot 1")
    controller = lab.controls.controller  # its controls are rebuilt for the sphere targeted
    wait_for(lambda: controller.shown[0] == 1, what="the controls of sphere 1's rule")
    wait_for(lambda: "frozen" in lab.controls.inputs, what="the frozen checkbox")
    control(page, lab, "frozen").click()
    config = lab.session.config
    wait_for(lambda: config.controller_of(1).frozen, what="sphere 1 frozen")
    assert not config.controller_of(0).frozen
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="a step with sphere 1 frozen")
    kept = lab.session.arrays.C[1].copy(), lab.session.arrays.C[0].copy()
    wait_for(lambda: lab.session.time > started + 3.0, what="more steps")
    assert np.array_equal(lab.session.arrays.C[1], kept[0])
    assert not np.array_equal(lab.session.arrays.C[0], kept[1])
    wait_for(lambda: lab.session.emergence.result(0).twin, what="sphere 0 judged by its twin")
    status = page.get_by_text("speed target")
    wait_for(lambda: "no frozen twin ran" not in status.inner_text(), what="the Status line")
