"""The judges at the paper's scale, on runs whose summaries are made to order."""

from __future__ import annotations

import numpy as np

from letitroll.core import metrics_shape as shape
from letitroll.experiments import judges
from letitroll.experiments.results import CaseResult


def run(key: str, seed: int, xy: np.ndarray | None = None, **summary) -> CaseResult:
    """A finished run with ``summary``; a path ``xy`` (diameters) adds its shape."""
    details = dict(summary)
    if xy is not None:
        t = np.arange(len(xy)) * 0.5
        details |= shape.path_shape(t, xy)
        details["path_length"] = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
    details.setdefault("seconds", 600.0)
    return CaseResult(key, seed, details, np.zeros(1), np.zeros((1, 3)), np.zeros(1))


def straight_then_circles(length: float = 20000.0) -> np.ndarray:
    """Half straight, half round a circle of radius 200: straight and curvy at 1,000 d."""
    s = np.arange(0.0, length / 2, 2.0)
    line = np.column_stack([s, np.zeros_like(s)])
    circle = 200.0 * np.column_stack([np.sin(s / 200.0), 1.0 - np.cos(s / 200.0)])
    return np.vstack([line, line[-1] + circle])


def straight(length: float = 20000.0) -> np.ndarray:
    s = np.arange(0.0, length, 2.0)
    return np.column_stack([s, 0.3 * s])


def test_fig2_is_judged_at_the_figures_scale() -> None:
    runs = [run("f", k, straight_then_circles(), emergence_time_s=5.0) for k in range(3)]
    verdict, numbers = judges.judge_straight_and_curvy(runs, {})
    assert verdict == "reproduced", numbers
    assert "at the figure's scale (1,000, 2,000, 5,000 d" in numbers
    assert "20 d 1.00" in numbers  # at small scales even the circle is straight
    lines = [run("f", k, straight(), emergence_time_s=5.0) for k in range(3)]
    assert judges.judge_straight_and_curvy(lines, {})[0] == "not reproduced"
    short = [run("f", 0, straight(300.0), emergence_time_s=5.0)]
    verdict, numbers = judges.judge_straight_and_curvy(short, {})
    assert verdict == "not testable at the figure's scale" and "(311 d)" in numbers


def test_fig4_needs_an_axis_baseline_that_curves() -> None:
    ir = [run("ir", k, straight(), emergence_time_s=5.0) for k in range(4)]
    flat = {"axis": [run("axis", k, straight()) for k in range(4)]}
    verdict, _ = judges.judge_straighter_than(ir, flat, other="axis")
    assert verdict == "not testable: the axis baseline does not curve"
    curving = {"axis": [run("axis", k, straight_then_circles()) for k in range(4)]}
    verdict, numbers = judges.judge_straighter_than(ir, curving, other="axis")
    assert verdict == "reproduced" and "Cliff's delta 1.00" in numbers, numbers


def test_fig5_bottom_asks_for_smoothness_beside_the_axis_sphere() -> None:
    def corridor(key: str, k: int, per_lap: float, variation: float) -> CaseResult:
        return run(
            key, k, longest_lap_run=3.0, laps=3.0, contacts_per_lap=per_lap,
            speed_variation=variation,
        )  # fmt: skip

    smooth = [corridor("ir", k, 0.5, 0.1) for k in range(3)]
    rough = {"axis": [corridor("axis", k, 2.0, 0.4) for k in range(3)]}
    verdict, numbers = judges.judge_laps_in_a_row(smooth, rough, other="axis")
    assert verdict == "reproduced" and "wall contacts per lap 0.50 against 2.00" in numbers
    bumpy = [corridor("ir", k, 3.0, 0.1) for k in range(3)]
    assert judges.judge_laps_in_a_row(bumpy, rough, other="axis")[0] == "partly reproduced"
