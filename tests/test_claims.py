"""The measures behind the report's new claims, on synthetic runs whose answers are known,
and the era conditions the first table is made of."""

from __future__ import annotations

import pickle
from functools import partial

import numpy as np
import pytest

from letitroll.core import metrics
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from letitroll.experiments import eras
from letitroll.experiments.paper import EXPERIMENTS
from letitroll.experiments.results import CaseResult

T = np.arange(0, 60.0, 0.05)


def rolling_line(speed: float = 2.0) -> np.ndarray:
    return np.column_stack([speed * T, np.zeros_like(T)])


def test_hops_are_excursions_above_the_resting_height():
    z = np.full(len(T), 0.49)
    z[100:110] = 0.49 + np.array([0.02, 0.06, 0.1, 0.12, 0.1, 0.06, 0.02, 0.0, 0.0, 0.0])
    z[500:503] = 0.49 + 0.3
    heights = metrics.hops(z)
    np.testing.assert_allclose(heights, [0.12, 0.3])
    assert len(metrics.hops(np.full(len(T), 0.49))) == 0


def test_the_centrifugal_ratio_of_a_circle_on_a_bowl():
    """Circling at r = 5 on z = 0.02 r^2 at v = 1: v^2/r over g dz/dr = 0.2 / (9.81 * 0.2)."""
    r, v, b = 5.0, 1.0, 0.02
    angle = v * T / r
    xy = r * np.column_stack([np.cos(angle), np.sin(angle)])
    wobble = r + 0.3 * np.sin(0.5 * T)  # some spread of radius, to fit the bowl's shape by
    xy = xy * (wobble / r)[:, None]
    z = b * wobble**2 + 0.5
    ratio = metrics.centrifugal_ratio(T, xy, z, (0.0, 0.0))
    assert ratio == pytest.approx((v**2 / r) / (9.81 * 2 * b * r), rel=0.1)
    assert metrics.centrifugal_ratio(T, rolling_line(), 0.5 + 0 * T, (0.0, 0.0)) is None


def test_every_claim_runs_under_six_conditions_with_its_judge_pointed_within_it():
    cases = eras.era_experiments()
    assert len(cases) == 6 * len(EXPERIMENTS)
    keys = {c.key for c in cases}
    assert len(keys) == len(cases)
    for case in cases:
        judge = case.judge
        if isinstance(judge, partial) and "other" in judge.keywords:
            assert judge.keywords["other"] in keys
            assert judge.keywords["other"].rsplit("/", 1)[0] == case.key.rsplit("/", 1)[0]
        config = case.config(seed=1)
        era, controller = case.key.split("/")[1:3]
        assert config.robot_preset == era
        assert config.robot.servo_kind == ("pid2005" if era == "paper2006" else "pid2007")
        assert config.controller.rule == (
            "homeokinetic" if controller == "homeokinetic" else "invertmotornstep"
        )
        assert (config.sensors.noise == eras.SET_A_NOISE) == (controller == "set_a")
    basin = next(c for c in cases if c.key == "era/paper2006/homeokinetic/basin_axis")
    # one parameter set: the basin's own eps_C 0.1 is an extra row, not the headline
    assert basin.config(0).controller.eps_c == HomeokineticConfig().eps_c
    corridor = next(c for c in cases if c.key == "era/lpzrobots/homeokinetic/corridor_ir")
    assert corridor.config(0).controller.rule == "homeokinetic"  # not the experiment's set B


def test_every_headline_uses_one_parameter_set_and_own_settings_are_named_rows():
    from letitroll.experiments.paper import EXTRA_EXPERIMENTS, HEADLINE_SETTINGS, extra_key

    assert all(e.settings == HEADLINE_SETTINGS for e in EXPERIMENTS)
    assert all(e.config(0).controller == HomeokineticConfig() for e in EXPERIMENTS)
    keys = {e.key for e in EXTRA_EXPERIMENTS}
    assert extra_key("basin_axis", "the paper's rule at eps_C 0.1") in keys
    for row in EXTRA_EXPERIMENTS:
        judge = row.judge
        if isinstance(judge, partial) and "other" in judge.keywords:
            assert judge.keywords["other"] in keys  # set B compared with set B
        assert not row.figures and row.config(0).controller != HomeokineticConfig()


def test_every_case_has_a_frozen_twin_with_the_same_settings_but_learning() -> None:
    cases = eras.with_twins(eras.era_experiments())
    by_key = {c.key: c for c in cases}
    learners = [c for c in cases if not eras.is_twin(c)]
    assert len(cases) == 2 * len(learners)
    for case in learners:
        twin = by_key[eras.twin_key(case.key)]
        assert twin.seconds == case.seconds and twin.scene == case.scene
        mine, theirs = case.config(seed=4), twin.config(seed=4)
        assert theirs.controller.frozen and not mine.controller.frozen
        assert theirs.controller.model_copy(update={"frozen": False}) == mine.controller
        assert theirs.model_copy(update={"controller": mine.controller}) == mine
        assert pickle.loads(pickle.dumps(twin)).key == twin.key


def _case(key: str, seed: int, speeds: list[float], mean: float) -> CaseResult:
    summary = {"mean_speed": mean, "window_speeds_dps": speeds, "window_first_row_s": 0.05,
               "seconds": 0.5 * len(speeds) + 2.0, "feedback_time_s": 3.0}  # fmt: skip
    return CaseResult(key, seed, summary, np.zeros(1), np.zeros((1, 3)), np.zeros(1))


def test_rolling_comes_from_learning_and_emergence_against_the_twin() -> None:
    """Learners that start still and roll at 2 d/s from 20 s beside twins at 1.1 d/s from
    5 s: the row holds, says the twin rolls too, and emergence is measured above 1.1 d/s."""
    key = eras.case_key("lpzrobots", "homeokinetic", "free_axis")
    learner = [0.0] * 40 + [2.0] * 80
    twin = [0.0] * 10 + [1.1] * 110
    results = {
        key: [_case(key, s, learner, 1.5 + 0.01 * s) for s in range(5)],
        eras.twin_key(key): [_case(eras.twin_key(key), s, twin, 1.0 + 0.01 * s) for s in range(5)],
    }
    eras.judge_against_twins(results)
    summary = results[key][0].summary
    assert summary["emergence_threshold_dps"] == pytest.approx(1.1)
    # the 41st reading, the window (19.05, 20.05] ending 20.5 s after the first row
    assert summary["emergence_time_s"] == pytest.approx(metrics.window_times(0.05, 41)[40])
    assert summary["emergence_time_s"] == pytest.approx(0.05 + 41 * 0.5 - 1.0)
    assert summary["emergence_lag_s"] == pytest.approx(summary["emergence_time_s"] - 3.0)
    verdict, cell = eras.learning_cell(results, "lpzrobots", "homeokinetic")
    assert verdict == "reproduced" and "the frozen twin rolls too" in cell
    table = eras.matrix_section(results)
    assert any(line.startswith("| rolling comes from learning | holds") for line in table)
    # the twins as fast as the learners: it fails, and emergence says the twin rolls too
    results[eras.twin_key(key)] = [_case(eras.twin_key(key), s, learner, 1.5 + 0.01 * s)
                                   for s in range(5)]  # fmt: skip
    eras.judge_against_twins(results)
    assert eras.learning_cell(results, "lpzrobots", "homeokinetic")[0] == "not reproduced"
    assert results[key][0].summary["emergence"].startswith("the frozen twin rolls too")
