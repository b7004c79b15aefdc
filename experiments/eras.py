"""Every claim of the paper under each condition that could be 'the authors' sphere': two eras
of LpzRobots' robot (today's and the paper's, ``robot_preset``) times three controllers (the
paper's rule, InvertMotorNStep with the 2006 simulation's set A and its noise, and its stock
set B), 10 seeds each. The report's first table reads from here where each claim holds.

Each condition runs every experiment of paper.py with the experiment's judge; an experiment's
own controller settings (the basin's and the hills' rates for the paper's rule) apply to the
paper's rule only, and its verdict line names them; InvertMotorNStep runs its set as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from ..core.controllers.registry import controller_config
from ..core.metrics import EMERGENCE_SPEED, Emergence, judge_emergence, window_times
from .judges import key_measure, seed_measures
from .paper import EXPERIMENTS, SET_A, SET_B, Experiment
from .results import Results, Verdict, values
from .statistics import describe_p, mann_whitney_p

SEEDS = 10
MAX_SECONDS = 20 * 60.0  # the 200 and 60 min free-space runs are cut to this here
# The 2006 simulation's noise: LpzRobots' coloured uniform noise at level 0.03, whose
# standard deviation is 0.41 x the level (level 0.1 gives 0.041, our default 0.04).
SET_A_NOISE = 0.012

# (key, label, controller settings or None for the experiment's own, sensor noise or None)
CONTROLLERS: tuple[tuple[str, str, dict[str, Any] | None, float | None], ...] = (
    ("homeokinetic", "paper's rule", None, None),
    ("set_a", "InvertMotorNStep set A", SET_A, SET_A_NOISE),
    ("set_b", "InvertMotorNStep set B", SET_B, None),
)
# The report's two eras, today's sphere first. The third robot preset, lpzrobots-ode (today's
# sphere with ODE's contact and step modelled), is not an era: it costs 2.4 times as much per
# step and the report was made without it; the Experiments tab and the command line run it.
ERAS = ("lpzrobots", "paper2006")
ERA_LABELS = {
    "lpzrobots": "today's sphere",
    "paper2006": "2006 sphere",
    "lpzrobots-ode": "today's sphere with ODE's contact",
}
# Claims that compare two experiments, with the experiment compared against: the comparison
# tests the judge's own headline measure per seed (judges.KEY_MEASURES: Fig. 4 the mean
# net/path at Fig. 2's scale, Fig. 5 top the longest run of laps), which way the judge says.
COMPARED: dict[str, str] = {
    "free_ir": "free_axis",  # IR straighter than axis
    "corridor_axis": "corridor_ir",  # axis fewer laps than IR
}


# The frozen twin of an experiment: the same seeds, starts and settings with learning frozen
# (``frozen`` on the rule), under the experiment's key with this suffix. It is not judged; the
# learner's emergence is measured against it, and the first table's first row compares them.
TWIN = "/frozen"
LEARNING_EXPERIMENT = "free_axis"  # where "rolling comes from learning" is judged
LEARNING_METRIC = ("mean_speed", "mean speed", "d/s")


def twin_key(key: str) -> str:
    return key + TWIN


def is_twin(experiment: Experiment) -> bool:
    return experiment.key.endswith(TWIN)


def not_judged(runs: Any, results: Any) -> tuple[str, str]:
    """A frozen twin's judge: the twin is a measure for its learner, not a claim."""
    return "not judged", "a frozen twin"


def twin_of(experiment: Experiment) -> Experiment:
    """The experiment with learning frozen: same scene, seeds, seconds and settings."""
    settings = dict(experiment.settings)
    settings["controller"] = {**settings.get("controller", {}), "frozen": True}

    return experiment.model_copy(
        update={
            "key": twin_key(experiment.key),
            "title": f"{experiment.title} (frozen twin)",
            "settings": settings,
            "judge": not_judged,
            "figures": (),
        }
    )


def with_twins(experiments: list[Experiment] | tuple[Experiment, ...]) -> tuple[Experiment, ...]:
    """The experiments, then each one's frozen twin."""
    return (*experiments, *(twin_of(e) for e in experiments if not is_twin(e)))


def judge_against_twins(results: Results) -> None:
    """Every learner's emergence measured against its frozen twins (all seeds of the twin
    experiment, pooled), in place of the fixed threshold its summary was made with."""
    for key, runs in results.items():
        twins = results.get(twin_key(key))
        if key.endswith(TWIN) or not twins:
            continue
        speeds = [np.array(r.summary.get("window_speeds_dps", [])) for r in twins]
        for run in runs:
            summary = run.summary
            if "window_speeds_dps" not in summary:
                continue
            speeds_here = np.array(summary["window_speeds_dps"])
            judged = judge_emergence(
                window_times(summary["window_first_row_s"] or 0.0, len(speeds_here)),
                speeds_here,
                summary.get("feedback_time_s"),
                float(summary["seconds"]),
                speeds,
            )
            summary.update(judged.fields())


TWIN_TOO = "the frozen twin does it too: not evidence of learning"


@dataclass(frozen=True)
class TwinReading:
    """A claim's judge applied to the frozen twins of its runs, beside the learners'."""

    verdict: str
    numbers: str
    measure: str  # the judge's headline measure, in words
    learner: float
    twin: float

    @property
    def too(self) -> bool:
        """The twin meets the judge as well: the claim is not evidence of learning."""
        return self.verdict == "reproduced"

    def values_words(self) -> str:
        """'laps in a row: learner 0.57, frozen twin 0.12' ('' without a measure)."""
        if not self.measure or (np.isnan(self.learner) and np.isnan(self.twin)):
            return ""
        return f"{self.measure}: learner {self.learner:.2f}, frozen twin {self.twin:.2f}"


def twin_judge(judge: Any, results: Results) -> Any:
    """The judge pointed at twins: one comparing with another experiment compares with that
    experiment's frozen twin (when it ran)."""
    if isinstance(judge, partial) and "other" in judge.keywords:
        other = twin_key(judge.keywords["other"])
        if other in results:
            return partial(judge.func, *judge.args, **{**judge.keywords, "other": other})
    return judge


def twin_reading(results: Results, key: str, judge: Any) -> TwinReading | None:
    """The judge's verdict and headline measure on the frozen twins of the runs under
    ``key``, beside the learners' measure; None when no twin ran."""
    runs, twins = results.get(key, []), results.get(twin_key(key), [])
    if not twins:
        return None
    verdict: Verdict = twin_judge(judge, results)(twins, results)
    measure, learner = key_measure(judge, runs)
    _, twin = key_measure(judge, twins)
    return TwinReading(verdict[0], verdict[1], measure, learner, twin)


def twin_emergence(runs: list[Any]) -> list[Emergence]:
    """The frozen twins' own emergence (against the fixed threshold), per seed."""
    judged = []
    for run in runs:
        speeds = np.array(run.summary.get("window_speeds_dps", []))
        first = run.summary.get("window_first_row_s") or 0.0
        judged.append(
            judge_emergence(
                window_times(first, len(speeds)),
                speeds,
                run.summary.get("feedback_time_s"),
                float(run.summary["seconds"]),
            )
        )
    return judged


def learning_cell(results: Results, era: str, controller: str) -> tuple[str, str]:
    """(verdict, cell) of "rolling comes from learning": the learner's mean speed in free
    space (axis sensors) against its frozen twin's, Mann-Whitney over seeds."""
    key = case_key(era, controller, LEARNING_EXPERIMENT)
    metric, name, unit = LEARNING_METRIC
    learner = values(results.get(key, []), metric)
    twin = values(results.get(twin_key(key), []), metric)
    if not len(learner) or not len(twin):
        return "not run", "not run"
    p = mann_whitney_p(learner, twin)
    means = f"{np.nanmean(learner):.2f} vs frozen twin {np.nanmean(twin):.2f} {unit}"
    numbers = f"{name} {means}, p {describe_p(p)}"
    if np.nanmean(learner) > np.nanmean(twin) and p < 0.05:
        verdict = "reproduced"
        text = "holds"
    else:
        verdict = "not reproduced"
        text = "fails"
    if np.nanmean(twin) >= EMERGENCE_SPEED:
        text += ", the frozen twin rolls too"
    return verdict, f"{text} ({numbers})"


def label_of(condition: tuple[str, str]) -> str:
    era, controller = condition
    return f"{next(c[1] for c in CONTROLLERS if c[0] == controller)}, {ERA_LABELS[era]}"


def condition_key(era: str, controller: str) -> str:
    return f"era/{era}/{controller}"


def case_key(era: str, controller: str, experiment: str) -> str:
    return f"{condition_key(era, controller)}/{experiment}"


def conditions() -> list[tuple[str, str]]:
    """(era, controller key) of every condition, today's sphere first."""
    return [(era, key) for era in ERAS for key, *_ in CONTROLLERS]


def _settings(experiment: Experiment, era: str, controller: str) -> dict[str, Any]:
    """The experiment's settings under a condition: the era's robot, the condition's rule."""
    _, _, rule, noise = next(c for c in CONTROLLERS if c[0] == controller)
    settings: dict[str, Any] = {"robot_preset": era}
    own = experiment.settings.get("controller")
    if rule is not None:
        settings["controller"] = dict(rule)
    elif own is not None and own.get("rule", "homeokinetic") == "homeokinetic":
        settings["controller"] = dict(own)  # the experiment's own rates for the paper's rule
    else:
        settings["controller"] = controller_config("homeokinetic").model_dump()
    if noise is not None:
        settings["sensors"] = {"noise": noise}
    return settings


def _rebound(experiment: Experiment, era: str, controller: str) -> Any:
    """The experiment's judge, a judge comparing with another experiment pointed at that
    experiment under the same condition."""
    judge = experiment.judge
    if isinstance(judge, partial) and "other" in judge.keywords:
        other = case_key(era, controller, judge.keywords["other"])
        return partial(judge.func, *judge.args, **{**judge.keywords, "other": other})
    return judge


def own_condition(experiment: Experiment) -> tuple[str, str] | None:
    """The first table's condition that runs exactly what the experiment itself runs (its
    robot, rule, rates and noise), if one does: there the claim has one judgement."""
    own = experiment.config(0)
    for era, controller in conditions():
        settings = _settings(experiment, era, controller)
        if experiment.model_copy(update={"settings": settings}).config(0) == own:
            return era, controller
    return None


def era_experiments(experiments: tuple[Experiment, ...] = EXPERIMENTS) -> list[Experiment]:
    """Every experiment under every condition, as experiments the runner knows how to run
    (``with_twins`` adds their frozen twins)."""
    cases = []
    for era, controller in conditions():
        for experiment in experiments:
            label = next(c[1] for c in CONTROLLERS if c[0] == controller)
            cases.append(
                experiment.model_copy(
                    update={
                        "key": case_key(era, controller, experiment.key),
                        "title": f"{experiment.title} ({ERA_LABELS[era]}, {label})",
                        "seconds": min(experiment.seconds, MAX_SECONDS),
                        "settings": _settings(experiment, era, controller),
                        "judge": _rebound(experiment, era, controller),
                        "figures": (),
                    }
                )
            )
    return cases


def compared_samples(
    results: Results, experiment: Experiment, era: str, controller: str
) -> tuple[np.ndarray, np.ndarray] | None:
    """The per-seed headline measures of a comparing claim and of the experiment it compares
    against, under one condition (None for a claim that compares nothing or did not run)."""
    if experiment.key not in COMPARED:
        return None
    runs = results.get(case_key(era, controller, experiment.key), [])
    others = results.get(case_key(era, controller, COMPARED[experiment.key]), [])
    if not runs or not others:
        return None
    return seed_measures(experiment.judge, runs), seed_measures(experiment.judge, others)


def comparison(results: Results, experiment: Experiment, era: str, controller: str) -> str:
    """'measure a vs b, p x' for a claim that compares two experiments, else ''."""
    samples = compared_samples(results, experiment, era, controller)
    if samples is None:
        return ""
    a, b = samples
    if not np.isfinite(a).any() or not np.isfinite(b).any():
        return ""
    words, _ = key_measure(experiment.judge, [])
    p = mann_whitney_p(a, b)
    return f"{words} {np.nanmean(a):.2f} vs {np.nanmean(b):.2f}, p {describe_p(p)}"


def verdict_cell(
    results: Results, experiment: Experiment, era: str, controller: str
) -> tuple[str, str]:
    """(verdict, short cell text) of one claim under one condition."""
    verdict, text, _ = judgement(results, experiment, era, controller)
    return verdict, text


def judgement(
    results: Results, experiment: Experiment, era: str, controller: str
) -> tuple[str, str, str]:
    """(verdict, short cell text, the judge's numbers) of one claim under one condition: the
    one call behind both the first table's cell and the claim's verdict in the report."""
    key = case_key(era, controller, experiment.key)
    runs = results.get(key, [])
    if not runs:
        return "not run", "not run", ""
    judge = _rebound(experiment, era, controller)
    verdict, numbers = judge(runs, results)
    compared = comparison(results, experiment, era, controller)
    samples = compared_samples(results, experiment, era, controller)
    # a comparison only holds when the difference is significant (p < 0.05) as well
    if samples is not None and verdict == "reproduced" and not mann_whitney_p(*samples) < 0.05:
        verdict = "partly reproduced"
    short = {"reproduced": "holds", "partly reproduced": "partly", "not reproduced": "fails"}
    text = short.get(verdict, verdict) + (f" ({compared})" if compared else "")
    twin = twin_reading(results, key, judge)
    if twin is not None:
        if compared and not np.isnan(twin.twin):
            text += f"; frozen twin {twin.twin:.2f}"
        else:
            text += f"; {twin.values_words() or 'frozen twin ' + twin.verdict}"
        if twin.too and verdict in ("reproduced", "partly reproduced"):
            text += f"; {TWIN_TOO}"
        numbers += f"; frozen twin (same seeds, learning frozen): {twin.verdict}; {twin.numbers}"
    return verdict, text, numbers


def settings_words(case: Experiment) -> str:
    """A case's settings in a few words: robot, rule and rates, noise, seeds' length."""
    config = case.config(0)
    rule = config.controller
    rates = ", ".join(
        f"{name} {getattr(rule, field):g}"
        for name, field in (("eps_C", "eps_c"), ("eps_A", "eps_a"))
        if isinstance(getattr(rule, field, None), float)
    )
    return (
        f"{config.robot_preset}, {rule.rule} {rates}, noise {config.sensors.noise:g}, "
        f"{case.sensors} sensors"
    )


def matrix_section(
    results: Results, experiments: tuple[Experiment, ...] = EXPERIMENTS
) -> list[str]:
    """The report's first table: each claim under each condition, then per claim the
    conditions under which it holds and fails, and which era reproduces more."""
    present = [c for c in conditions() if any(k.startswith(condition_key(*c)) for k in results)]
    if not present:
        return []
    first = results.get(case_key(*present[0], experiments[0].key), [])
    seeds = len(first)
    minutes = {}
    for e in experiments:  # as the runs ran (a quick run is shorter)
        runs = results.get(case_key(*present[0], e.key), [])
        minutes[e.key] = runs[0].summary["seconds"] / 60 if runs else min(e.seconds, MAX_SECONDS)
    header = " | ".join(
        f"{next(c[1] for c in CONTROLLERS if c[0] == k)}, {ERA_LABELS[era]}" for era, k in present
    )
    lines = [
        "## Where each claim holds",
        "",
        f"Each claim of the paper judged by its experiment's judge (below) under six "
        f"conditions: today's sphere (LpzRobots since 2007) and the 2006 sphere (`--robot "
        f"paper2006`, DESIGN.md), each with the paper's rule, InvertMotorNStep set A (the 2006 "
        f"simulation's parameters and its noise, std {SET_A_NOISE}; that simulation, "
        "db9f607f's `simulations/sphericalrobot/main.cpp`, ran on the plane with axis sensors "
        "only, so set A's cells with IR sensors, in the basin, the corridor and the hills are "
        "an extension of it) and set B (stock); "
        f"{seeds} seeds per cell, free space cut to {MAX_SECONDS / 60:g} min. A claim that "
        "compares two groups gives their means and the two-sided Mann-Whitney p over seeds "
        "and holds only at p < 0.05. The paper's rule runs every claim at the same rates "
        "(paper.py's HEADLINE_SETTINGS); InvertMotorNStep runs its sets unchanged. Every cell "
        "also ran its frozen twin: the same seeds, starts and settings with learning frozen "
        "(eps 0 for C, H, A, B; `--frozen`). The "
        f"first row, rolling comes from learning, compares the {LEARNING_METRIC[1]} of "
        f"learner and twin in free space with axis sensors ({LEARNING_EXPERIMENT}): it holds "
        "when the learner is faster at p < 0.05, and says so when the twin rolls too (at "
        f"{EMERGENCE_SPEED:g} d/s or faster). Each cell ends with its settings in brackets "
        "(robot, rule and rates, sensor noise, sensors) and gives the frozen twin's value of "
        "the judge's headline measure beside the learner's; a claim the twin meets too says "
        f"'{TWIN_TOO}'. The comparing claims (Fig. 4, Fig. 5 top) test that headline measure "
        "per seed (Fig. 4: mean net/path at Fig. 2's scale, windows of 1,000 d of path or "
        "more; Fig. 5 top: the longest run of laps), as their judges do.",
        "",
        f"| claim | {header} |",
        "|---|" + "---|" * len(present),
    ]
    learning = [learning_cell(results, era, controller) for era, controller in present]
    free = {c.key: c for c in era_experiments(tuple(e for e in EXPERIMENTS
                                                    if e.key == LEARNING_EXPERIMENT))}  # fmt: skip
    learning_cells = [
        f"{cell} [{settings_words(free[case_key(*c, LEARNING_EXPERIMENT)])}]"
        if verdict != "not run" else cell
        for c, (verdict, cell) in zip(present, learning, strict=True)
    ]  # fmt: skip
    lines.append("| rolling comes from learning | " + " | ".join(learning_cells) + " |")
    holds_by_era: dict[str, int] = {}
    summary_lines = [
        "- Rolling comes from learning: holds under "
        + ("; ".join(label_of(c) for c, (v, _) in zip(present, learning, strict=True)
                     if v == "reproduced") or "none")
        + "; fails under "
        + ("; ".join(label_of(c) for c, (v, _) in zip(present, learning, strict=True)
                     if v == "not reproduced") or "none")
        + "."
    ]  # fmt: skip
    cases = {c.key: c for c in era_experiments(experiments)}
    for experiment in experiments:
        cells, holds, fails = [], [], []
        for era, controller in present:
            verdict, text = verdict_cell(results, experiment, era, controller)
            case = cases[case_key(era, controller, experiment.key)]
            cells.append(f"{text} [{settings_words(case)}]" if verdict != "not run" else text)
            label = f"{next(c[1] for c in CONTROLLERS if c[0] == controller)}, {ERA_LABELS[era]}"
            if verdict == "reproduced":
                holds.append(label)
                holds_by_era[era] = holds_by_era.get(era, 0) + 1
            elif verdict == "not reproduced":
                fails.append(label)
        title = f"{experiment.figure}: {experiment.title} ({minutes[experiment.key]:.3g} min)"
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
        summary_lines.append(
            f"- {experiment.figure}, {experiment.title}: holds under "
            f"{'; '.join(holds) or 'none'}; fails under {'; '.join(fails) or 'none'}."
        )
    lines += ["", *summary_lines, ""]
    eras = [era for era in ERAS if any(c[0] == era for c in present)]
    counts = ", ".join(f"{ERA_LABELS[e]} {holds_by_era.get(e, 0)}" for e in eras)
    total = len(experiments) * len(CONTROLLERS)
    lines += [f"Claims that hold, of {total} (claim, controller) cells per era: {counts}."]
    if len(eras) == 2:
        today, era = (holds_by_era.get(e, 0) for e in eras)
        lines += [
            f"The 2006 sphere reproduces {'more' if era > today else 'no more'} of the "
            f"paper's claims than today's; "
            + (
                "it would be the better default."
                if era > today
                else "today's sphere stays the default."
            )
        ]
    lines += [""]
    return lines
