"""Figures like the paper's, drawn with matplotlib (Agg) from an experiment's Outcome.

Every draw function takes (path, outcome); one that compares two experiments gets the other
one's key as ``other``, bound where the experiment is declared.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.files import save_figure
from ..core.world.scene import load_scene_info
from .lazy_pyplot import plt
from .results import Outcome

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def _grid(count: int) -> tuple[Figure, list[Axes]]:
    """Up to five panels a row, one per seed; the spare panels hidden."""
    columns = min(count, 5)
    rows = (count + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 3.4 * rows), squeeze=False)
    for axis in axes.flat[count:]:
        axis.set_visible(False)
    return figure, list(axes.flat)


def draw_trajectories(path: Path, outcome: Outcome) -> None:
    """x-y trajectories, one panel per seed (the paper's Figs. 2 and 4)."""
    from matplotlib.ticker import EngFormatter, MaxNLocator

    figure, axes = _grid(len(outcome.runs))
    for axis, run in zip(axes, outcome.runs, strict=False):
        axis.plot(run.position[:, 0], run.position[:, 1], lw=0.5)
        axis.plot(*run.position[0, :2], "go", ms=4)
        axis.set_aspect("equal", adjustable="datalim")
        axis.set_title(f"seed {run.seed}", fontsize=9)
        axis.tick_params(labelsize=7)
        for coordinate in (axis.xaxis, axis.yaxis):  # 12k, not 12500 run into its neighbour
            coordinate.set_major_locator(MaxNLocator(4))
            coordinate.set_major_formatter(EngFormatter(sep=""))
        axis.set_xlabel("x (diameters)", fontsize=8)
        axis.set_ylabel("y (diameters)", fontsize=8)
    figure.suptitle(outcome.title)
    figure.tight_layout()
    save_figure(figure, path, dpi=90)
    plt.close(figure)


def draw_feedback(path: Path, outcome: Outcome) -> None:
    """Largest |eigenvalue| of R = C A and the speed: rolling starts as the feedback grows."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for run in outcome.runs:
        keep = run.t <= 120
        top.plot(run.t[keep], run.max_eigenvalue[keep], lw=0.7, label=f"seed {run.seed}")
        step = np.linalg.norm(np.diff(run.position[:, :2], axis=0), axis=1) / np.diff(run.t)
        bottom.plot(run.t[1:][keep[1:]], step[keep[1:]], lw=0.4)
    top.set_ylabel("max |eig(C A)|")
    top.legend(fontsize=7)
    bottom.set_ylabel("speed (diameters/s)")
    bottom.set_xlabel("t (s)")
    figure.suptitle(f"{outcome.title}: feedback strength and speed, first 2 minutes")
    figure.tight_layout()
    save_figure(figure, path, dpi=80)
    plt.close(figure)


def draw_basin(path: Path, outcome: Outcome) -> None:
    """The basin: trajectory over the run (top), its first 45 s (middle), radius over time."""
    runs = outcome.runs
    figure, axes = plt.subplots(3, len(runs), figsize=(3.2 * len(runs), 9.6), squeeze=False)
    circle = np.linspace(0, 2 * np.pi, 200)
    for column, run in enumerate(runs):
        for row, until in enumerate((outcome.seconds, 45.0)):
            axis = axes[row, column]
            keep = run.t <= until
            axis.plot(run.position[keep, 0], run.position[keep, 1], lw=0.6)
            if row == 0:
                for radius in (2.5, 5, 7.5, 10):
                    axis.plot(radius * np.cos(circle), radius * np.sin(circle), "k", lw=0.2)
                axis.set_xlim(-10, 10)
                axis.set_ylim(-10, 10)
            axis.set_aspect("equal", adjustable="box")
            axis.set_title(f"seed {run.seed}: first {until:.0f} s", fontsize=9)
            axis.tick_params(labelsize=7)
        radius = np.hypot(run.position[:, 0], run.position[:, 1])
        axes[2, column].plot(run.t, radius, lw=0.6, label="radius")
        axes[2, column].plot(run.t, run.position[:, 2] - 0.5, lw=0.6, label="height")
        axes[2, column].set_xlabel("t (s)", fontsize=8)
        axes[2, column].tick_params(labelsize=7)
        axes[2, column].legend(fontsize=7)
    figure.suptitle("Basin (20 across, 2 deep), axis sensors; circles every 2.5")
    figure.tight_layout()
    save_figure(figure, path, dpi=80)
    plt.close(figure)


def draw_corridor(path: Path, outcome: Outcome, *, other: str) -> None:
    """x and y over time in the corridor (the paper's Fig. 5): these axis-sensor runs on top,
    the IR runs of ``other`` below, then the net turns of every seed."""
    axis_runs, ir_runs = outcome.runs, outcome.results[other]
    figure, axes = plt.subplots(3, 1, figsize=(11, 9))
    for axis, runs, label in ((axes[0], axis_runs, "axis"), (axes[1], ir_runs, "IR")):
        run = runs[0]
        axis.plot(run.t, run.position[:, 0], lw=0.6, label="x")
        axis.plot(run.t, run.position[:, 1], lw=0.6, label="y")
        axis.set_title(f"{label} sensors, seed {run.seed}", fontsize=10)
        axis.set_xlabel("t (s)")
        axis.set_ylabel("position (diameters)")
        axis.legend(fontsize=8, loc="upper right")
    for runs, style in ((axis_runs, "--"), (ir_runs, "-")):
        for run in runs:
            turns = np.unwrap(np.arctan2(run.position[:, 1], run.position[:, 0])) / (2 * np.pi)
            label = f"{'axis' if style == '--' else 'IR'} seed {run.seed}"
            axes[2].plot(run.t, turns - turns[0], style, lw=0.8, label=label)
    axes[2].set_ylabel("turns round the centre")
    axes[2].set_xlabel("t (s)")
    axes[2].legend(fontsize=7, ncol=2)
    figure.tight_layout()
    save_figure(figure, path, dpi=80)
    plt.close(figure)


def draw_hills(path: Path, outcome: Outcome) -> None:
    """Wells escaped over time for every seed, and the first seed's path over the wells."""
    info = load_scene_info(outcome.scene)
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 5))
    for run in outcome.runs:
        times = run.summary.get("well_escape_times_s", [])
        left.step(
            [0, *times, run.t[-1]], [0, *range(1, len(times) + 1), len(times)], where="post",
            label=f"seed {run.seed}",
        )  # fmt: skip
    left.set_xlabel("t (s)")
    left.set_ylabel("wells escaped")
    left.legend(fontsize=7, ncol=2)
    run = outcome.runs[0]
    wells = np.array(info.wells)
    right.plot(wells[:, 0], wells[:, 1], "kx", ms=5, label="well")
    right.plot(run.position[:, 0], run.position[:, 1], lw=0.5, label=f"path, seed {run.seed}")
    right.plot(*run.position[0, :2], "go", ms=4, label="start")
    right.set_aspect("equal")
    right.set_xlabel("x (diameters)")
    right.set_ylabel("y (diameters)")
    right.set_title(f"seed {run.seed}: its path over the wells", fontsize=10)
    right.legend(fontsize=7, loc="upper right")
    figure.tight_layout()
    save_figure(figure, path, dpi=80)
    plt.close(figure)
