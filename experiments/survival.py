"""Kaplan-Meier curves of the emergence times over seeds, drawn for the report: how long
each condition's learners went without sustained rolling (against their frozen twins) and
without the feedback C A above 1, a seed that never got there censored at its run's end.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .eras import LEARNING_EXPERIMENT, case_key, conditions, label_of
from .figure_file import finish_figure
from .lazy_pyplot import plt
from .results import CaseResult, Results, values
from .statistics import Survival, kaplan_meier

FIGURE = "emergence_survival.png"
# (summary key, panel title) of each time drawn
TIMES = (
    ("emergence_time_s", "rolling (above the frozen twins, sustained 10 s)"),
    ("feedback_time_s", "feedback (spectral radius of C A above 1, sustained 10 s)"),
)


def survival(runs: list[CaseResult], key: str) -> Survival:
    """The Kaplan-Meier curve of one time over the runs, censored at each run's end."""
    times = [None if np.isnan(t) else float(t) for t in values(runs, key)]
    return kaplan_meier(times, [float(r.summary["seconds"]) for r in runs])


def present(results: Results) -> list[tuple[str, str]]:
    """The conditions whose free-space learners ran."""
    return [c for c in conditions() if results.get(case_key(*c, LEARNING_EXPERIMENT))]


def draw_survival(path: Path, results: Results) -> bool:
    """Both times' curves, one line per condition (the 95 % bands are left out: six of them
    hide each other); False (nothing drawn) without free-space runs."""
    shown = present(results)
    if not shown:
        return False
    figure, axes = plt.subplots(1, len(TIMES), figsize=(13, 4.8), sharey=True)
    for axis, (key, title) in zip(np.atleast_1d(axes), TIMES, strict=True):
        for condition in shown:
            runs = results[case_key(*condition, LEARNING_EXPERIMENT)]
            curve = survival(runs, key)
            end = max(float(r.summary["seconds"]) for r in runs)
            times = np.concatenate([[0.0], curve.times, [end]])
            surviving = np.concatenate([[1.0], curve.surviving, curve.surviving[-1:]])
            label = f"{label_of(condition)} ({curve.events}/{len(runs)} seeds)"
            axis.step(times, surviving, where="post", lw=1.4, label=label)
        axis.set_xscale("symlog", linthresh=10.0)
        axis.set_xlabel("time since the know-nothing start (s)")
        axis.set_title(title, fontsize=10)
        axis.set_ylim(-0.02, 1.02)
        axis.grid(alpha=0.3)
    first = np.atleast_1d(axes)[0]
    first.set_ylabel("share of seeds not yet emerged (Kaplan-Meier)")
    first.legend(fontsize=7, loc="lower left")
    title = (
        "Free space, axis sensors: emergence over seeds (a seed that never emerged is "
        "censored at its run's end)"
    )
    finish_figure(figure, path, dpi=85, title=title)
    return True


def survival_section(results: Results, out: Path) -> list[str]:
    """The figure, drawn into ``out``, and each curve's median in a table."""
    if not draw_survival(out / FIGURE, results):
        return []
    lines = [
        "### Emergence over seeds: Kaplan-Meier curves",
        "",
        "The learners' rolling and feedback times in free space with axis sensors, per "
        "condition, as survival curves over seeds (scipy.stats.ecdf on censored data): a "
        "seed in which the time never came is censored at its run's end, not dropped.",
        "",
        "| condition | rolling: seeds emerged, median (s) | feedback: seeds emerged, median (s) |",
        "|---|---|---|",
    ]
    for condition in present(results):
        runs = results[case_key(*condition, LEARNING_EXPERIMENT)]
        cells = []
        for key, _ in TIMES:
            curve = survival(runs, key)
            median = "not reached" if curve.median is None else f"{curve.median:.1f}"
            cells.append(f"{curve.events}/{len(runs)}, {median}")
        lines.append(f"| {label_of(condition)} | {' | '.join(cells)} |")
    lines += ["", f"![Kaplan-Meier curves of the emergence times]({FIGURE})", ""]
    return lines
