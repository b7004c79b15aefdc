"""The reproduction report: for each declared experiment its verdict and figures, then a table.

Nothing here knows a particular experiment: claims, judges and figures come from paper.py.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from pydantic import BaseModel

from ..core.files import write_atomically
from . import lpz_measured
from .claims import claims_section, emergence_section
from .eras import (
    CONTROLLERS,
    ERA_LABELS,
    TWIN_TOO,
    TwinReading,
    judgement,
    matrix_section,
    own_condition,
    twin_reading,
)
from .eras import case_key as era_case_key
from .family import family_section
from .paper import HEADLINE_WORDS, Experiment, extra_experiments
from .results import Outcome, Results, values
from .sensitivity import sensitivity_section
from .studies import Study, study_section
from .survival import survival_section

QUICK_NOTE = " (quick smoke run: short runs, so the verdicts mean little)"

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


def metrics_table(results: Results, experiments: Sequence[Experiment]) -> list[str]:
    """Markdown rows: mean ± std over seeds of each metric per experiment."""
    titles = {e.key: e.title for e in experiments}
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
        lines.append(f"| {titles[key]} | " + " | ".join(cells) + " |")
    return lines


def verdict_section(experiment: Experiment, results: Results, quick: bool) -> list[str]:
    """One experiment's claim, settings, our numbers, verdict, and its figures (drawn already).

    Where the first table judged the claim under exactly this experiment's settings (its
    robot, rule, rates and noise), the verdict is that judgement (the same call), not a
    second one of other runs that could read otherwise; these runs then give the figures."""
    verdict, numbers = experiment.judge(results[experiment.key], results)
    twin = twin_reading(results, experiment.key, experiment.judge)
    settings = json.dumps(experiment.settings) if experiment.settings else "defaults"
    runs = results[experiment.key]
    minutes = runs[0].summary["seconds"] / 60 if runs else experiment.duration(quick) / 60
    measured = [f"- Measured: {numbers}."]
    if twin is not None:
        measured.append(twin_line(twin))
    condition = own_condition(experiment)  # the table's column running what this runs
    judged = results.get(era_case_key(*condition, experiment.key), []) if condition else []
    if condition and judged:
        case = era_case_key(*condition, experiment.key)
        twin = twin_reading(results, case, experiment.judge) or twin
        verdict, _, table_numbers = judgement(results, experiment, *condition)
        table_minutes = judged[0].summary["seconds"] / 60
        label = next(c[1] for c in CONTROLLERS if c[0] == condition[1])
        measured = [
            f"- Measured in these {len(runs)} seeds (the figures' runs): {numbers}.",
            *measured[1:],  # their frozen twins
            f"- Judged as in the first table ({label}, {ERA_LABELS[condition[0]]}; "
            f"{len(judged)} seeds x {table_minutes:.3g} min): {table_numbers}.",
        ]
    return [
        f"### {experiment.figure}: {experiment.title} ({minutes:g} min per seed)",
        "",
        f"- Paper: {experiment.claim}",
        f"- Settings: {experiment.scene}, {experiment.sensors} sensors, {settings}.",
        *measured,
        f"- Verdict: **{verdict}**"
        + (f" (with this experiment's own settings: {experiment.own})" if experiment.own else "")
        + learning_words(verdict, twin)
        + ".",
        *extra_rows(experiment, results),
        *([f"- Also tried: {lpz_measured.fill(experiment.tried)}"] if experiment.tried else []),
        "",
        *(f"![{experiment.title}]({name})" for name, _ in experiment.figures),
        "",
    ]


def twin_line(twin: TwinReading) -> str:
    """The frozen twins' verdict and numbers under the same judge, as a verdict's line."""
    values_words = f" ({twin.values_words()})" if twin.values_words() else ""
    return (
        f"- Frozen twin (the same seeds and settings, learning frozen){values_words}: "
        f"**{twin.verdict}**; {twin.numbers}."
    )


def learning_words(verdict: str, twin: TwinReading | None) -> str:
    """What the twin says of the verdict: learning's doing, or not evidence of learning."""
    if twin is None:
        return ""
    shown = f" ({twin.values_words()})" if twin.values_words() else ""
    if verdict not in ("reproduced", "partly reproduced"):
        return shown
    if twin.too:
        return f"; {TWIN_TOO}{shown}"
    return f"; the frozen twin does not ({twin.verdict}): a result of learning{shown}"


def extra_rows(experiment: Experiment, results: Results) -> list[str]:
    """The verdict of each of the experiment's own settings that ran, beside the headline's."""
    lines = []
    for (name, settings), row in zip(experiment.extra, extra_experiments(experiment), strict=True):
        if results.get(row.key):
            verdict, numbers = row.judge(results[row.key], results)
            shown = json.dumps(settings)
            shown = f": {shown}" if len(shown) <= 100 else ""  # a whole rule's set: its name
            twin = twin_reading(results, row.key, row.judge)
            twin_words = f"; frozen twin: {twin.verdict}; {twin.numbers}" if twin else ""
            lines.append(
                f"- Extra row, {name} (this experiment's own setting, not the headline's"
                f"{shown}): **{verdict}**{learning_words(verdict, twin)}; {numbers}{twin_words}."
            )
    return lines


def draw_figures(out: Path, experiment: Experiment, results: Results, quick: bool) -> None:
    """Draw every figure an experiment declares into ``out``."""
    outcome = Outcome(
        experiment.title,
        experiment.scene,
        experiment.duration(quick),
        results[experiment.key],
        results,
    )
    for name, draw in experiment.figures:
        draw(out / name, outcome)


def write_report(
    out: Path,
    results: Results,
    experiments: Sequence[Experiment],
    quick: bool,
    controller: BaseModel | None = None,
    studies: Sequence[Study] = (),
    family: bool = False,
    note: str = "",
    sensitivity_cost: str = "",
) -> Path:
    """Draw every figure into ``out`` and write ``out/report.md``; returns its path. With
    ``family`` the results hold the rule-family cases too, and their section is written;
    ``note`` says how this report's runs differ from ``reproduce``'s (a cut-down run);
    ``sensitivity_cost`` what the sensitivity stage cost, when it ran."""
    seeds = len(results[experiments[0].key]) if experiments else 0
    made = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Reproducing 'Let it roll'",
        "",
        f"{seeds} seeds per experiment{QUICK_NOTE if quick else ''}; made {made} by "
        f"`letitroll reproduce`. Every headline verdict uses one parameter set, {HEADLINE_WORDS}"
        "; an experiment's own settings appear only as extra rows, named; sphere diameter 1, "
        "lengths in diameters.",
        *(["", note] if note else []),
        *(
            [
                "",
                f"Every experiment ran with the controller `{controller.model_dump_json()}` "
                "in place of its own controller settings.",
            ]
            if controller is not None
            else []
        ),
        "",
    ]
    lines += matrix_section(results) + emergence_section(results)
    lines += survival_section(results, out)
    lines += ["## Verdicts", ""]
    for experiment in experiments:
        draw_figures(out, experiment, results, quick)
        lines += verdict_section(experiment, results, quick)
    lines += claims_section(results)
    if studies:
        lines += ["## Parameter studies", ""]
        for study in studies:
            lines += study_section(study, results)
    if family:
        lines += family_section(results, out, quick)
    lines += sensitivity_section(results, out, sensitivity_cost)
    claims = {e.key: results[e.key] for e in experiments if e.key in results}
    lines += ["## Metrics (mean ± std over seeds)", "", *metrics_table(claims, experiments), ""]
    report = out / "report.md"
    write_atomically(report, "\n".join(lines) + "\n")
    return report
