"""The reproduction report: figures like the paper's, a metrics table and a verdict per claim."""

from __future__ import annotations

import json
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from core.experiments.reproduce import CaseResult, Experiment
from core.world.scene import load_scene_info

Results = dict[str, list[CaseResult]]
QUICK_NOTE = " (quick smoke run: short runs, so the verdicts mean little)"


def values(runs: list[CaseResult], key: str) -> np.ndarray:
    """One summary metric over the seeds (None as NaN)."""
    return np.array([np.nan if r.summary.get(key) is None else r.summary[key] for r in runs])


def spread(runs: list[CaseResult], key: str, digits: int = 2) -> str:
    """'mean ± std (min-max)' of a metric over the seeds."""
    v = values(runs, key)
    if np.isnan(v).all():
        return "never"
    finite = v[~np.isnan(v)]
    never = f", never in {np.isnan(v).sum()}" if np.isnan(v).any() else ""
    return (
        f"{finite.mean():.{digits}f} ± {finite.std():.{digits}f} "
        f"({finite.min():.{digits}f} to {finite.max():.{digits}f}{never})"
    )


def _grid(count: int) -> tuple[plt.Figure, np.ndarray]:
    columns = min(count, 5)
    rows = (count + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 3.4 * rows), squeeze=False)
    for axis in axes.flat[count:]:
        axis.set_visible(False)
    return figure, axes.flat


def draw_trajectories(path: Path, runs: list[CaseResult], title: str, until: float | None = None):
    """x-y trajectories, one panel per seed (the paper's Figs. 2 and 4)."""
    figure, axes = _grid(len(runs))
    for axis, run in zip(axes, runs, strict=False):
        rows = run.t <= until if until else slice(None)
        axis.plot(run.position[rows, 0], run.position[rows, 1], lw=0.5)
        axis.plot(*run.position[0, :2], "go", ms=4)
        axis.set_aspect("equal", adjustable="datalim")
        axis.set_title(f"seed {run.seed}", fontsize=9)
        axis.tick_params(labelsize=7)
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)


def draw_basin(path: Path, runs: list[CaseResult], seconds: float) -> None:
    """The basin: trajectory over the run (top), its first 45 s (middle), radius over time."""
    figure, axes = plt.subplots(3, len(runs), figsize=(3.2 * len(runs), 9.6), squeeze=False)
    circle = np.linspace(0, 2 * np.pi, 200)
    for column, run in enumerate(runs):
        for row, until in enumerate((seconds, 45.0)):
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
    figure.savefig(path, dpi=80)
    plt.close(figure)


def draw_corridor(path: Path, axis_runs: list[CaseResult], ir_runs: list[CaseResult]) -> None:
    """x and y over time in the corridor (the paper's Fig. 5), axis on top, IR below, plus the
    net turns of every seed."""
    figure, axes = plt.subplots(3, 1, figsize=(11, 9))
    for axis, runs, label in ((axes[0], axis_runs, "axis"), (axes[1], ir_runs, "IR")):
        run = runs[0]
        axis.plot(run.t, run.position[:, 0], lw=0.6, label="x")
        axis.plot(run.t, run.position[:, 1], lw=0.6, label="y")
        axis.set_title(f"{label} sensors, seed {run.seed}", fontsize=10)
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
    figure.savefig(path, dpi=80)
    plt.close(figure)


def draw_hills(path: Path, runs: list[CaseResult], scene: str) -> None:
    """Wells escaped over time for every seed, and the first seed's path over the wells."""
    info = load_scene_info(scene)
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 5))
    for run in runs:
        times = run.summary.get("well_escape_times_s", [])
        left.step([0, *times, run.t[-1]], [0, *range(1, len(times) + 1), len(times)], where="post")
    left.set_xlabel("t (s)")
    left.set_ylabel("wells escaped")
    run = runs[0]
    wells = np.array(info.wells)
    right.plot(wells[:, 0], wells[:, 1], "kx", ms=5)
    right.plot(run.position[:, 0], run.position[:, 1], lw=0.5)
    right.set_aspect("equal")
    right.set_title(f"seed {run.seed}; x marks the wells", fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)


def draw_feedback(path: Path, runs: list[CaseResult]) -> None:
    """Largest |eigenvalue| of R = C A and the speed: rolling starts as the feedback grows."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for run in runs:
        keep = run.t <= 120
        top.plot(run.t[keep], run.max_eigenvalue[keep], lw=0.7, label=f"seed {run.seed}")
        step = np.linalg.norm(np.diff(run.position[:, :2], axis=0), axis=1) / np.diff(run.t)
        bottom.plot(run.t[1:][keep[1:]], step[keep[1:]], lw=0.4)
    top.set_ylabel("max |eig(C A)|")
    top.legend(fontsize=7)
    bottom.set_ylabel("speed (diameters/s)")
    bottom.set_xlabel("t (s)")
    figure.suptitle("Free space, axis sensors: feedback strength and speed, first 2 minutes")
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)


Verdict = tuple[str, str]  # (verdict, our numbers in words)


def judge_free_axis(runs: list[CaseResult], results: Results) -> Verdict:
    emerged = int(np.sum(~np.isnan(values(runs, "emergence_time_s"))))
    numbers = (
        f"rolling emerged in {emerged}/{len(runs)} seeds at "
        f"{spread(runs, 'emergence_time_s', 1)} s; rolling share {spread(runs, 'rolling_share')}; "
        f"of the 30 s stretches, straight (net/path > 0.9) {spread(runs, 'straight_share')}, "
        f"curvy (< 0.5) {spread(runs, 'curvy_share')}"
    )
    straight = np.nanmean(values(runs, "straight_share"))
    curvy = np.nanmean(values(runs, "curvy_share"))
    ok = emerged == len(runs) and straight >= 0.05 and curvy >= 0.05
    return ("reproduced" if ok else "not reproduced"), numbers


def judge_basin(runs: list[CaseResult], results: Results) -> Verdict:
    crossed = 0
    for run in runs:  # crossing the bottom: back near the centre after having left it
        radius = np.hypot(run.position[:, 0], run.position[:, 1])
        left = np.flatnonzero(radius > 2.0)
        crossed += bool(len(left) and np.any(radius[left[0] :] < 0.75))
    numbers = (
        f"{crossed}/{len(runs)} seeds crossed the bottom after leaving it; share of 10 s "
        f"stretches circling at a steady radius {spread(runs, 'circling_share')}; mean radius "
        f"{spread(runs, 'mean_radius')}, mean height {spread(runs, 'mean_height')}; "
        f"emergence {spread(runs, 'emergence_time_s', 1)} s"
    )
    circling = np.nanmean(values(runs, "circling_share"))
    if circling >= 0.3 and crossed >= len(runs) / 2:
        return "reproduced", numbers
    return ("partly reproduced" if circling >= 0.1 else "not reproduced"), numbers


def judge_free_ir(runs: list[CaseResult], results: Results) -> Verdict:
    axis = results.get("free_axis", [])
    ir_straight = np.mean(values(runs, "straightness"))
    axis_straight = np.mean(values(axis, "straightness")) if axis else np.nan
    emerged = int(np.sum(~np.isnan(values(runs, "emergence_time_s"))))
    numbers = (
        f"rolling emerged in {emerged}/{len(runs)} seeds; straightness IR "
        f"{spread(runs, 'straightness')} against axis {spread(axis, 'straightness')}"
    )
    ok = emerged >= len(runs) - 1 and ir_straight > axis_straight
    return ("reproduced" if ok else "not reproduced"), numbers


def judge_corridor_axis(runs: list[CaseResult], results: Results) -> Verdict:
    ir = results.get("corridor_ir", [])
    numbers = (
        f"longest run of laps axis {spread(runs, 'longest_lap_run')} against IR "
        f"{spread(ir, 'longest_lap_run')}; wall contacts per minute "
        f"{spread(runs, 'wall_contacts_per_minute', 1)}"
    )
    axis_laps = np.mean(values(runs, "longest_lap_run"))
    ir_laps = np.mean(values(ir, "longest_lap_run")) if ir else np.nan
    if ir_laps >= 1.0 and axis_laps < 0.5 * ir_laps:  # IR goes round; axis much less
        return "reproduced", numbers
    return ("partly reproduced" if axis_laps < ir_laps else "not reproduced"), numbers


def judge_corridor_ir(runs: list[CaseResult], results: Results) -> Verdict:
    runs_of_laps = values(runs, "longest_lap_run")
    numbers = (
        f"longest run of laps in one direction {spread(runs, 'longest_lap_run')}; net laps "
        f"{spread(runs, 'laps')}; wall contacts per minute "
        f"{spread(runs, 'wall_contacts_per_minute', 1)}; "
        f"{int(np.sum(runs_of_laps >= 2))}/{len(runs)} seeds went round twice or more in a row"
    )
    several = np.sum(runs_of_laps >= 2)
    if several > len(runs) / 2:
        return "reproduced", numbers
    return ("partly reproduced" if several else "not reproduced"), numbers


def judge_hills(runs: list[CaseResult], results: Results) -> Verdict:
    escaped = values(runs, "wells_escaped")
    numbers = (
        f"wells escaped {spread(runs, 'wells_escaped', 1)}; "
        f"{int(np.sum(escaped > 0))}/{len(runs)} seeds left their first well"
    )
    ok = np.sum(escaped > 0) >= len(runs) - 1
    return ("reproduced" if ok else "not reproduced"), numbers


JUDGES: dict[str, Callable[[list[CaseResult], Results], Verdict]] = {
    "free_axis": judge_free_axis,
    "basin_axis": judge_basin,
    "free_ir": judge_free_ir,
    "corridor_axis": judge_corridor_axis,
    "corridor_ir": judge_corridor_ir,
    "hills_axis": judge_hills,
}

TABLE_METRICS = (
    ("emergence_time_s", "emergence (s)", 1),
    ("mean_speed", "mean speed (d/s)", 2),
    ("rolling_share", "rolling share", 2),
    ("straightness", "straightness", 2),
    ("circling_share", "circling share", 2),
    ("longest_lap_run", "laps in a row", 1),
    ("wall_contacts_per_minute", "wall contacts/min", 1),
    ("wells_escaped", "wells escaped", 1),
)


def metrics_table(results: Results, experiments: dict[str, Experiment]) -> list[str]:
    """Markdown rows: mean ± std over seeds of each metric per experiment."""
    header = "| experiment | " + " | ".join(label for _, label, _ in TABLE_METRICS) + " |"
    lines = [header, "|" + "---|" * (len(TABLE_METRICS) + 1)]
    for key, runs in results.items():
        cells = []
        for metric, _, digits in TABLE_METRICS:
            v = values(runs, metric)
            if metric not in runs[0].summary and metric != "emergence_time_s":
                cells.append("")
            elif np.isnan(v).all():
                cells.append("never")
            else:
                finite = v[~np.isnan(v)]
                cells.append(f"{finite.mean():.{digits}f} ± {finite.std():.{digits}f}")
        lines.append(f"| {experiments[key].title} | " + " | ".join(cells) + " |")
    return lines


def write_report(
    out: Path, results: Results, experiments: dict[str, Experiment], quick: bool
) -> Path:
    """Draw every figure into ``out`` and write ``out/report.md``; returns its path."""
    seeds = len(next(iter(results.values())))
    seconds = {k: (e.quick_seconds if quick else e.seconds) for k, e in experiments.items()}
    draw_trajectories(out / "fig2_free_axis.png", results["free_axis"], "Free space, axis sensors")
    draw_feedback(out / "feedback_free_axis.png", results["free_axis"])
    draw_basin(out / "fig3_basin.png", results["basin_axis"], seconds["basin_axis"])
    draw_trajectories(out / "fig4_free_ir.png", results["free_ir"], "Free space, IR sensors")
    draw_corridor(out / "fig5_corridor.png", results["corridor_axis"], results["corridor_ir"])
    draw_hills(out / "hills.png", results["hills_axis"], experiments["hills_axis"].scene)
    figures = {
        "free_axis": ["fig2_free_axis.png", "feedback_free_axis.png"],
        "basin_axis": ["fig3_basin.png"],
        "free_ir": ["fig4_free_ir.png"],
        "corridor_axis": ["fig5_corridor.png"],
        "corridor_ir": [],
        "hills_axis": ["hills.png"],
    }
    made = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Reproducing 'Let it roll'",
        "",
        f"{seeds} seeds per experiment{QUICK_NOTE if quick else ''}; made {made} by "
        "`letitroll reproduce`. Default settings except where an experiment says otherwise "
        "(its `settings`, shown below); sphere diameter 1, lengths in diameters.",
        "",
        "## Verdicts",
        "",
    ]
    for key, experiment in experiments.items():
        verdict, numbers = JUDGES[key](results[key], results)
        settings = json.dumps(experiment.settings) if experiment.settings else "defaults"
        lines += [
            f"### {experiment.figure}: {experiment.title} ({seconds[key] / 60:g} min per seed)",
            "",
            f"- Paper: {experiment.claim}",
            f"- Settings: {experiment.scene}, {experiment.sensors} sensors, {settings}.",
            f"- Measured: {numbers}.",
            f"- Verdict: **{verdict}**.",
            *([f"- Also tried: {experiment.tried}"] if experiment.tried else []),
            "",
        ]
        lines += [f"![{experiment.title}]({name})" for name in figures[key]]
        lines.append("")
    lines += ["## Metrics (mean ± std over seeds)", "", *metrics_table(results, experiments), ""]
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
