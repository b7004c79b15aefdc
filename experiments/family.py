"""The family of self-organising rules side by side: every rule in every paper world.

The paper's rule, the authors' InvertMotorNStep and its successors Sox and DEP each run from
'know nothing' on the plane, in the basin, in the corridor and in the hills, over the same
seeds; the report shows one metrics table and one figure per world with the rules side by
side. No claim is judged here: it is a comparison, and the table says what each rule does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.config import SensorKind
from ..core.controllers.registry import LEARNING_RULE_NAMES as RULE_NAMES
from ..core.controllers.registry import controller_config
from ..core.files import save_figure
from . import lpz_measured
from .eras import twin_key
from .lazy_pyplot import plt
from .paper import Case, Experiment, comparison
from .results import Results, values

SEEDS = 5
SECONDS = 10 * 60.0
QUICK_SECONDS = 60.0
CLAIM = "(a comparison of rules, not a claim of the paper)"  # what its cases stand for
# Each world with the sensors the paper uses there, and both kinds where LpzRobots' family
# was measured (plane and corridor), with the minutes it ran there.
WORLDS: tuple[tuple[str, SensorKind], ...] = (
    ("plane", "axis"),
    ("plane", "ir"),
    ("basin", "axis"),
    ("corridor", "ir"),
    ("corridor", "axis"),
    ("hills", "axis"),
)
WORLD_SECONDS = {"corridor": 20 * 60.0}  # as LpzRobots' corridor runs; others SECONDS
# The table's columns: summary key, header, number format; a blank cell where a world has none.
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("emergence_time_s", "emergence (s)", "{:.1f}"),
    ("mean_speed", "mean speed (d/s)", "{:.2f}"),
    ("moving_share", "moving", "{:.2f}"),
    ("straightness", "straightness", "{:.2f}"),
    ("longest_lap_run", "longest lap run", "{:.2f}"),
    ("circling_share", "circling (basin)", "{:.2f}"),
    ("wells_escaped", "wells escaped", "{:.1f}"),
    ("reinitialisations", "re-inits", "{:.1f}"),
)


def case_key(scene: str, rule: str, sensors: str = "") -> str:
    """A world's key; the paper's sensors for the world keep the key they always had."""
    paper_sensors = {"plane": "axis", "basin": "axis", "corridor": "ir", "hills": "axis"}
    if sensors and sensors != paper_sensors.get(scene):
        return f"family/{scene}-{sensors}/{rule}"
    return f"family/{scene}/{rule}"


def family_case(scene: str, sensors: SensorKind, rule: str) -> Experiment:
    """One rule in one world, at the rule's default parameters."""
    title = f"{scene}, {sensors} sensors: {rule}"
    case = Case(case_key(scene, rule, sensors), "Rule family", title, scene, sensors)
    settings = {"controller": controller_config(rule).model_dump()}
    return comparison(case, settings, (WORLD_SECONDS.get(scene, SECONDS), QUICK_SECONDS), CLAIM)


def family_experiments() -> list[Experiment]:
    """Every (world, rule) as an experiment the runner knows how to run."""
    return [family_case(scene, sensors, rule) for scene, sensors in WORLDS for rule in RULE_NAMES]


def cell(runs: list, key: str, form: str) -> str:
    """Mean ± std of one metric over the seeds; emergence also says how many seeds rolled."""
    data = values(runs, key)
    finite = data[np.isfinite(data)]
    if not len(finite):
        return "never" if key == "emergence_time_s" and runs else ""
    text = form.format(finite.mean())
    if len(finite) > 1:
        text += " ± " + form.format(finite.std())
    if key == "emergence_time_s" and len(finite) < len(data):
        text += f" ({len(finite)}/{len(data)} rolled)"
    return text


def family_section(results: Results, out: Path, quick: bool) -> list[str]:
    """The report's section: one table over every world and rule, one figure per world."""
    seeds = len(results.get(case_key(WORLDS[0][0], RULE_NAMES[0]), []))
    seconds = QUICK_SECONDS if quick else SECONDS
    corridor = QUICK_SECONDS if quick else WORLD_SECONDS["corridor"]
    lines = [
        "## The family of rules",
        "",
        f"Every rule from 'know nothing', {seeds} seeds x {seconds / 60:g} min per world "
        f"({corridor / 60:g} min in the corridor), with "
        "each rule's default parameters (`homeokinetic` is the paper's rule, `invertmotornstep` "
        "the authors' LpzRobots controller at its stock set B, `sox` its successor from 'The "
        "Playful Machine', `dep` differential extrinsic plasticity). Mean ± std over seeds; "
        "lengths in diameters; a blank cell is a metric the world does not have. Each rule's "
        "row is followed by its frozen twin's (the same seeds and settings, learning frozen), "
        "and the learners' emergence is measured against their twins. Rows "
        "marked *LpzRobots' measurement* are the authors' simulator, not ours: "
        f"{lpz_measured.FAMILY_COMMAND}, {lpz_measured.provenance()} (medians over their "
        "seeds; InvertMotorNStep set B there from the Fig. 5 study's 20 seeds).",
        "",
        "| world | rule | " + " | ".join(header for _, header, _ in COLUMNS) + " |",
        "|" + "---|" * (2 + len(COLUMNS)),
    ]
    for scene, sensors in WORLDS:
        for rule in RULE_NAMES:
            runs = results.get(case_key(scene, rule, sensors), [])
            cells = " | ".join(cell(runs, key, form) for key, _, form in COLUMNS)
            lines.append(f"| {scene} ({sensors}) | {rule} | {cells} |")
            twins = results.get(twin_key(case_key(scene, rule, sensors)), [])
            if twins:
                cells = " | ".join(cell(twins, key, form) for key, _, form in COLUMNS)
                lines.append(f"| {scene} ({sensors}) | {rule}, frozen twin | {cells} |")
            theirs = lpz_measured.family().get((scene, sensors, rule))
            if theirs:
                marks = " | ".join(
                    form.format(theirs[key]) if key in theirs else "" for key, _, form in COLUMNS
                )
                lines.append(
                    f"| {scene} ({sensors}) | *LpzRobots' measurement*, {rule} | {marks} |"
                )
        name = f"family_{world_name(scene, sensors)}.png"
        draw_world(out / name, scene, sensors, results)
    lines += [""]
    lines += [
        f"![{scene}, {sensors}: every rule](family_{world_name(scene, sensors)}.png)"
        for scene, sensors in WORLDS
    ]
    lines += [""]
    return lines


def world_name(scene: str, sensors: str) -> str:
    """The figure's name: the world, with the sensors where they are not the paper's."""
    return case_key(scene, "", sensors).split("/")[1]


def draw_world(path: Path, scene: str, sensors: str, results: Results) -> None:
    """One panel per rule: every seed's x-y path in this world, on shared axes."""
    figure, axes = plt.subplots(
        1, len(RULE_NAMES), figsize=(3.6 * len(RULE_NAMES), 4.3), sharex=True, sharey=True
    )
    for axis, rule in zip(np.atleast_1d(axes), RULE_NAMES, strict=True):
        for run in results.get(case_key(scene, rule, sensors), []):
            axis.plot(run.position[:, 0], run.position[:, 1], lw=0.5, label=f"seed {run.seed}")
            axis.plot(*run.position[0, :2], "go", ms=3)
        axis.set_title(rule, fontsize=10)
        axis.set_aspect("equal", adjustable="box")
        axis.tick_params(labelsize=7)
        axis.set_xlabel("x (diameters)", fontsize=8)
        if axis.lines:
            axis.legend(fontsize=6, loc="upper right")
    np.atleast_1d(axes)[0].set_ylabel("y (diameters)", fontsize=8)
    figure.suptitle(f"{scene}, {sensors} sensors: x-y paths of every rule (green dot: start)")
    figure.tight_layout()
    save_figure(figure, path, dpi=85)
    plt.close(figure)
