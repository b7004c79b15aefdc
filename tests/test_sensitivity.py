"""The sensitivity stage: one parameter at a time scaled around the headline set, free
space beside its frozen twin, and a section with a table and a figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from letitroll.experiments import sensitivity
from letitroll.experiments.eras import is_twin, twin_key
from letitroll.experiments.paper import HEADLINE_SETTINGS, Experiment
from letitroll.experiments.results import CaseResult, Results


def test_each_setting_changes_one_parameter_of_the_headline_and_free_space_has_twins() -> None:
    cases = sensitivity.experiments(sensitivity.QUICK)
    by_key = {c.key: c for c in cases}
    assert HEADLINE_SETTINGS == {}  # the headline is the defaults: x1 scales nothing
    grid = sensitivity.settings_grid()
    assert len(grid) == len(set(grid)) == 1 + 4 * len(sensitivity.PARAMETERS)
    for parameter, factor in grid:
        _, _, section, field, headline = next(
            p for p in sensitivity.PARAMETERS if p[0] == parameter
        )
        for world, scene, _ in sensitivity.WORLDS:
            case = by_key[sensitivity.case_key(parameter, factor, world)]
            plain = Experiment(**{**case.model_dump(), "settings": {}, "judge": case.judge})
            mine, headline_config = case.config(3).model_dump(), plain.config(3).model_dump()
            assert mine[section][field] == headline * factor
            mine[section][field] = headline_config[section][field]
            assert mine == headline_config  # nothing else differs
            assert (twin_key(case.key) in by_key) == (scene == "plane")
    twins = [c for c in cases if is_twin(c)]
    assert len(twins) == len(grid) and all(c.config(0).controller.frozen for c in twins)


def run(key: str, seed: int, **summary: object) -> CaseResult:
    t = np.linspace(0.0, 60.0, 13)
    return CaseResult(key, seed, {"seconds": 60.0, **summary}, t, np.zeros((13, 3)), 0 * t)


def test_the_section_tabulates_every_setting_and_draws_the_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from letitroll.experiments import figure_file

    drawn = []
    save = figure_file.save_figure
    monkeypatch.setattr(
        figure_file, "save_figure", lambda f, p, dpi: (drawn.append(f), save(f, p, dpi))
    )
    results: Results = {}
    for parameter, factor in sensitivity.settings_grid():
        for world, _, _ in sensitivity.WORLDS:
            key = sensitivity.case_key(parameter, factor, world)
            results[key] = [
                run(key, s, mean_speed=2.0 * factor, emergence_time_s=10.0 + s,
                    longest_lap_run=3.0 if world == "corridor_ir" else 1.0)
                for s in range(2)
            ]  # fmt: skip
            results[twin_key(key)] = [run(key, s, mean_speed=1.1) for s in range(2)]
    lines = sensitivity.sensitivity_section(results, tmp_path, "1 CPU minute")
    assert (tmp_path / sensitivity.FIGURE).stat().st_size > 20_000
    (figure,) = drawn
    assert figure.get_suptitle().startswith("Sensitivity around the headline parameter set")
    bottom = [axis.get_xlabel() for axis in figure.axes[-len(sensitivity.PARAMETERS) :]]
    assert all("(headline " in label for label in bottom)
    rows = [line for line in lines if line.startswith("| eps_C |")]
    assert len(rows) == len(sensitivity.FACTORS)
    assert rows[0] == "| eps_C | 0.0075 | 0.50 | 1.10 | 10.5 (2/2) | - | - | 3.0 | 1.0 |"
    assert "| eps_C | 0.03 (headline) | 2.00 |" in rows[2]
    assert "Cost: 1 CPU minute." in "\n".join(lines)
