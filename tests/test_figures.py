"""The report's and the sweep's figures say what they show: colour bars over each measure's own
range, cell labels readable on every cell, true medians, legends and axis labels with units."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from letitroll.experiments.results import CaseResult, Outcome, Results


def sweep_rows(times: dict[tuple[str, float], list[float | None]]) -> list[dict[str, str]]:
    """runs.csv rows: per (eps_c, noise) cell, one row per seed with its emergence time."""
    rows = []
    for (eps_c, noise), cell in times.items():
        for seed, time in enumerate(cell):
            rows.append({
                "status": "finished", "controller": "homeokinetic", "sensors": "axis",
                "eps_c": eps_c, "noise": str(noise), "seed": str(seed), "seconds": "120",
                "emergence_time_s": "" if time is None else str(time),
            })  # fmt: skip
    return rows


def test_the_median_emergence_time_of_two_seeds_is_their_mean() -> None:
    """10.05 and 5.05 showed 10 (the upper median), not 7.55."""
    from letitroll.experiments.sweep import cell_statistics

    cells = cell_statistics(sweep_rows({("0.03", 0.04): [10.05, 5.05, None]}))
    cell = cells[("homeokinetic axis", "0.03", 0.04)]
    assert cell["median_emergence"] == pytest.approx(7.55)
    assert cell["share_rolled"] == pytest.approx(2 / 3)


def test_the_phase_diagram_s_colours_span_each_measure_s_range(tmp_path: Path) -> None:
    """Every cell rolled: the share's colour bar ran from 0.9 to 1.1 and the white labels
    vanished on the pale cells."""
    from letitroll.experiments.sweep import draw_phase_diagram, label_colour

    rows = sweep_rows({("0.03", 0.0): [5.05, 5.05], ("0.1", 0.0): [100.0, 110.0]})
    figure = draw_phase_diagram(rows, tmp_path / "phase.png")
    assert (tmp_path / "phase.png").is_file()
    share, median = (axis.images[0] for axis in figure.axes if axis.images)
    assert share.get_clim() == (0.0, 1.0)  # a share, whatever the cells hold
    assert median.get_clim() == (0.0, 120.0)  # a time, 0 to the run's length
    for image in (share, median):
        axis = image.axes
        for text in axis.texts:
            value = float(text.get_text())
            background = image.to_rgba(value)
            assert text.get_color() == label_colour(background), text.get_text()
    pale, dark = share.to_rgba(1.0), share.to_rgba(0.0)  # viridis: yellow and deep purple
    assert label_colour(pale) == "k" and label_colour(dark) == "w"
    assert {t.get_color() for t in share.axes.texts} == {"k"}, "every cell is pale (1.0)"


def runs_of(experiment: str, seeds: int, scene: str = "plane", **summary: Any) -> list:
    """Short synthetic runs: a circle of radius 9 round the origin, one per seed."""
    t = np.linspace(0.0, 60.0, 301)
    runs = []
    for seed in range(seeds):
        angle = (seed + 1) * 0.05 * t
        position = np.stack([9 * np.cos(angle), 9 * np.sin(angle), 0.5 + 0 * t], axis=1)
        runs.append(CaseResult(experiment, seed, dict(summary), t, position, np.ones_like(t)))
    return runs


def captured(monkeypatch, module: Any) -> list:
    """The figures ``module`` saves (still drawn to their files)."""
    figures: list = []
    save = module.save_figure

    def keep(figure: Any, path: Path, dpi: int) -> None:
        figures.append(figure)
        save(figure, path, dpi)

    monkeypatch.setattr(module, "save_figure", keep)
    return figures


def assert_says_what_it_shows(figure: Any) -> None:
    """Every panel with data: both axes labelled with a unit or a count, and a legend
    whenever it draws more than one labelled line."""
    for axis in figure.axes:
        if not axis.get_visible() or not axis.lines:
            continue
        assert axis.get_xlabel(), axis.get_title()
        labelled = [line for line in axis.lines if not line.get_label().startswith("_")]
        if len(axis.lines) > 1:
            assert axis.get_legend() is not None and labelled, axis.get_title()
    for axis in figure.axes:
        if axis.get_visible() and axis.lines and "(" not in axis.get_xlabel():
            pytest.fail(f"{axis.get_title()}: x label without unit: {axis.get_xlabel()!r}")


def test_the_family_figure_has_a_legend_and_axes_in_diameters(monkeypatch, tmp_path) -> None:
    from letitroll.core.controllers.registry import RULE_NAMES
    from letitroll.experiments import family

    figures = captured(monkeypatch, family)
    results: Results = {
        family.case_key("plane", rule, "axis"): runs_of(rule, 3) for rule in RULE_NAMES
    }
    family.draw_world(tmp_path / "family_plane.png", "plane", "axis", results)
    (figure,) = figures
    assert_says_what_it_shows(figure)
    panels = [axis for axis in figure.axes if axis.lines]
    assert all(axis.get_xlabel() == "x (diameters)" for axis in panels)
    assert panels[0].get_ylabel() == "y (diameters)"
    legend = [text.get_text() for text in panels[0].get_legend().get_texts()]
    assert legend == ["seed 0", "seed 1", "seed 2"]


def test_the_hills_and_corridor_figures_label_their_panels(monkeypatch, tmp_path) -> None:
    from letitroll.experiments import figures

    drawn = captured(monkeypatch, figures)
    hills = runs_of("hills", 3, "hills", well_escape_times_s=[10.0, 30.0])
    figures.draw_hills(tmp_path / "hills.png", Outcome("hills", "hills", 60.0, hills, {}))
    axis_runs, ir_runs = runs_of("corridor_axis", 2), runs_of("corridor_ir", 2)
    outcome = Outcome("corridor", "corridor", 60.0, axis_runs, {"corridor_ir": ir_runs})
    figures.draw_corridor(tmp_path / "fig5_corridor.png", outcome, other="corridor_ir")
    hills_figure, corridor_figure = drawn
    for figure in drawn:
        assert_says_what_it_shows(figure)
    left, right = hills_figure.axes
    assert [t.get_text() for t in left.get_legend().get_texts()] == ["seed 0", "seed 1", "seed 2"]
    assert (right.get_xlabel(), right.get_ylabel()) == ("x (diameters)", "y (diameters)")
    for top in corridor_figure.axes[:2]:
        assert (top.get_xlabel(), top.get_ylabel()) == ("t (s)", "position (diameters)")


def test_the_survival_figure_is_titled_and_labelled(monkeypatch, tmp_path) -> None:
    """Kaplan-Meier curves of both emergence times, one line per condition, the figure's
    title a sentence (finish_figure's), the seeds that emerged counted in the legend."""
    from letitroll.experiments import figure_file, survival
    from letitroll.experiments.eras import LEARNING_EXPERIMENT, case_key

    figures = captured(monkeypatch, figure_file)
    times = [(4.5, 6.0), (None, 9.5), (12.0, None)]  # rolling, feedback; None: never
    results: Results = {
        case_key("lpzrobots", "homeokinetic", LEARNING_EXPERIMENT): [
            CaseResult(
                LEARNING_EXPERIMENT,
                seed,
                {"emergence_time_s": rolling, "feedback_time_s": feedback, "seconds": 60.0},
                np.zeros(1),
                np.zeros((1, 3)),
                np.zeros(1),
            )
            for seed, (rolling, feedback) in enumerate(times)
        ]
    }
    assert survival.draw_survival(tmp_path / survival.FIGURE, results)
    (figure,) = figures
    title = figure.get_suptitle()
    assert isinstance(title, str) and title.startswith("Free space, axis sensors")
    left, right = figure.axes
    assert left.get_xlabel() == "time since the know-nothing start (s)"
    assert "Kaplan-Meier" in left.get_ylabel()
    legend = [text.get_text() for text in left.get_legend().get_texts()]
    assert len(legend) == 1 and legend[0].endswith("(2/3 seeds)")
    assert [axis.get_title() for axis in (left, right)] == [t for _, t in survival.TIMES]
    assert (tmp_path / survival.FIGURE).stat().st_size > 0
