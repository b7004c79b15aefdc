"""How much each claim's measure hangs on the one parameter set (paper.HEADLINE_SETTINGS):
the paper's rule with eps_C, eps_A, lambda (the ridge of Q), the update clip and the sensor
noise each scaled around its headline value, one at a time, a few seeds each.

The measures: free-space speed of learner and frozen twin, the rolling time against the
twin, Fig. 2's straight and curvy shares at the figure's scale, corridor laps in a row with
IR and axis sensors. ``reproduce`` runs it as a stage of its own (``QUICK`` sizes with
``--quick``); the report gets a table and a figure.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from ..core.config import SensorKind, SessionConfig
from ..core.controllers.homeokinetic import HomeokineticConfig
from .eras import twin_key, with_twins
from .figure_file import finish_figure
from .judges import figure_scale_shares
from .lazy_pyplot import plt
from .paper import Case, Experiment, comparison
from .results import CaseResult, Results, values

FIGURE = "sensitivity.png"
CLAIM = "(a sensitivity study around the headline parameter set)"  # what its cases stand for
FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)  # times the headline value, where the field allows
_RULE = HomeokineticConfig()
# (key, words, settings section, field, headline value)
PARAMETERS: tuple[tuple[str, str, str, str, float], ...] = (
    ("eps_c", "eps_C", "controller", "eps_c", _RULE.eps_c),
    ("eps_a", "eps_A", "controller", "eps_a", _RULE.eps_a),
    ("lambda", "lambda (ridge)", "controller", "regularization", _RULE.regularization),
    ("clip", "update clip", "controller", "update_clip", float(_RULE.update_clip or math.nan)),
    ("noise", "sensor noise (std)", "sensors", "noise", SessionConfig().sensors.noise),
)
# (world key, scene, sensors): free space gives speed, rolling and Fig. 2; the corridor laps
WORLDS: tuple[tuple[str, str, SensorKind], ...] = (
    ("free_axis", "plane", "axis"),
    ("corridor_ir", "corridor", "ir"),
    ("corridor_axis", "corridor", "axis"),
)


class Size(BaseModel):
    """How much the stage runs: seeds per setting and simulated seconds per world."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    seeds: int
    plane_seconds: float
    corridor_seconds: float


# At the defaults: 21 settings x 4 seeds x (20 min free space, learner and twin, + 2 x
# 10 min corridor) = 84 simulated hours; measured here (2026-12-17, 2 shared cores) at
# 1.0 ms of CPU per simulated second with the analysis, about 5 CPU minutes. Twenty
# minutes give paths of 2,000 to 5,000 d, enough for Fig. 2's scale of 1,000 d and more.
DEFAULT = Size(seeds=4, plane_seconds=20 * 60.0, corridor_seconds=10 * 60.0)
QUICK = Size(seeds=2, plane_seconds=60.0, corridor_seconds=60.0)


def valid_factors(section: str, field: str, headline: float) -> list[float]:
    """The FACTORS whose scaled value the field's bounds accept."""
    kept = []
    for factor in FACTORS:
        try:
            SessionConfig.model_validate({section: {field: headline * factor}})
        except ValidationError:
            continue
        kept.append(factor)
    return kept


def case_key(parameter: str, factor: float, world: str) -> str:
    return f"sensitivity/{parameter}/x{factor:g}/{world}"


def settings_of(parameter: str, factor: float) -> dict[str, Any]:
    """The SessionConfig values of one setting: the headline with one parameter scaled."""
    _, _, section, field, headline = next(p for p in PARAMETERS if p[0] == parameter)
    return {section: {field: headline * factor}}


def settings_grid() -> list[tuple[str, float]]:
    """(parameter, factor) of every setting; the headline (x1) once, under eps_c."""
    grid = []
    for key, _, section, field, headline in PARAMETERS:
        grid += [(key, f) for f in valid_factors(section, field, headline) if f != 1.0]
    return [("eps_c", 1.0), *grid]


def experiments(size: Size = DEFAULT) -> tuple[Experiment, ...]:
    """Every (setting, world) as an experiment, the free-space ones with their frozen twins."""
    cases = []
    for parameter, factor in settings_grid():
        for world, scene, sensors in WORLDS:
            seconds = size.plane_seconds if scene == "plane" else size.corridor_seconds
            title = f"{parameter} x{factor:g}, {world}"
            case = Case(case_key(parameter, factor, world), "Sensitivity", title, scene, sensors)
            settings = settings_of(parameter, factor)
            cases.append(comparison(case, settings, (seconds, seconds), CLAIM))
    free = [c for c in cases if c.key.endswith("/free_axis")]
    return (*cases, *with_twins(free)[len(free) :])


def simulated_seconds(size: Size = DEFAULT) -> float:
    """The stage's simulated seconds in all (learners and twins, every seed)."""
    return size.seeds * sum(e.seconds for e in experiments(size))


def _runs(results: Results, parameter: str, factor: float, world: str) -> list[CaseResult]:
    if factor == 1.0:
        parameter = "eps_c"  # the headline ran once
    return results.get(case_key(parameter, factor, world), [])


def measures(results: Results, parameter: str, factor: float) -> dict[str, float]:
    """Every measure of one setting (means over seeds; NaN where nothing ran)."""
    free = _runs(results, parameter, factor, "free_axis")
    twins = results.get(twin_key(case_key("eps_c" if factor == 1 else parameter, factor,
                                          "free_axis")), [])  # fmt: skip
    rolled = values(free, "emergence_time_s")

    def mean(runs: list[CaseResult], key: str) -> float:
        data = values(runs, key)
        return float(np.nanmean(data)) if np.isfinite(data).any() else math.nan

    _, straight, curvy, _ = figure_scale_shares(free) if free else (0, math.nan, math.nan, 0)
    return {
        "speed": mean(free, "mean_speed"),
        "twin_speed": mean(twins, "mean_speed"),
        "rolling_s": float(np.nanmedian(rolled)) if np.isfinite(rolled).any() else math.nan,
        "rolled": float(np.isfinite(rolled).sum()),
        "seeds": float(len(free)),
        "straight": straight,
        "curvy": curvy,
        "laps_ir": mean(_runs(results, parameter, factor, "corridor_ir"), "longest_lap_run"),
        "laps_axis": mean(_runs(results, parameter, factor, "corridor_axis"), "longest_lap_run"),
    }


def _number(value: float, digits: int = 2) -> str:
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


# (measures drawn in one panel row, the row's y label)
PANELS: tuple[tuple[tuple[tuple[str, str, str], ...], str], ...] = (
    ((("speed", "learner", "-o"), ("twin_speed", "frozen twin", "--s")), "speed (d/s)"),
    ((("rolling_s", "learner (median)", "-o"),), "rolling time (s)"),
    ((("straight", "straight", "-o"), ("curvy", "curvy", "--s")), "Fig. 2 share"),
    ((("laps_ir", "IR", "-o"), ("laps_axis", "axis", "--s")), "corridor laps in a row"),
)


def draw(path: Path, results: Results) -> None:
    """One column per parameter, one row per measure, against the parameter's value."""
    from matplotlib.ticker import NullLocator

    figure, axes = plt.subplots(
        len(PANELS), len(PARAMETERS), figsize=(3.2 * len(PARAMETERS), 2.6 * len(PANELS)),
        sharey="row", squeeze=False,
    )  # fmt: skip
    for column, (key, words, section, field, headline) in enumerate(PARAMETERS):
        factors = valid_factors(section, field, headline)
        readings = [measures(results, key, f) for f in factors]
        shown = [headline * f for f in factors]
        for row, (lines, label) in enumerate(PANELS):
            axis = axes[row, column]
            for measure, name, style in lines:
                axis.plot(shown, [r[measure] for r in readings], style, ms=4, label=name)
            if all(math.isnan(r[m]) for r in readings for m, _, _ in lines):
                axis.text(0.5, 0.5, "not measured (paths too short)", ha="center",
                          va="center", transform=axis.transAxes, fontsize=8)  # fmt: skip
            axis.axvline(headline, color="0.6", lw=0.8, ls=":")
            axis.set_xscale("log")
            axis.set_xticks(shown, [f"{v:g}" for v in shown])
            axis.xaxis.set_minor_locator(NullLocator())
            axis.set_xlim(min(shown) / 1.3, max(shown) * 1.3)
            axis.grid(alpha=0.3)
            if column == 0:
                axis.set_ylabel(label, fontsize=9)
                axis.legend(fontsize=7)
            if row == len(PANELS) - 1:
                axis.set_xlabel(f"{words} (headline {headline:g})", fontsize=9)
            axis.tick_params(labelsize=7)
    title = (
        "Sensitivity around the headline parameter set (the paper's rule at its defaults; "
        "dotted: the headline value), means over seeds"
    )
    finish_figure(figure, path, dpi=80, title=title)


def sensitivity_section(results: Results, out: Path, cost: str = "") -> list[str]:
    """The report's section: what ran, a table of every setting's measures, the figure."""
    headline = _runs(results, "eps_c", 1.0, "free_axis")
    if not headline:
        return []
    draw(out / FIGURE, results)
    minutes = headline[0].summary["seconds"] / 60
    corridor = _runs(results, "eps_c", 1.0, "corridor_ir")
    corridor_minutes = corridor[0].summary["seconds"] / 60 if corridor else math.nan
    lines = [
        "## Sensitivity around the headline parameter set",
        "",
        "The paper's rule at its defaults (paper.HEADLINE_SETTINGS) with one parameter at a "
        f"time scaled by {', '.join(f'x{f:g}' for f in FACTORS)} (where the field's bounds "
        f"allow): {', '.join(p[1] for p in PARAMETERS)}. {len(headline)} seeds per setting, "
        f"free space with axis sensors {minutes:.3g} min (each beside its frozen twin, "
        f"against which the rolling time is measured), the corridor {corridor_minutes:.3g} "
        "min with IR and with axis sensors. Fig. 2's shares are of the windows of 1,000 d of "
        "path or more, net/path above 0.9 (straight) and below 0.5 (curvy); laps: the "
        "longest run in one direction. Means over seeds; the rolling time is the median of "
        "the seeds that rolled (how many in brackets)." + (f" Cost: {cost}." if cost else ""),
        "",
        "| parameter | value | speed (d/s) | frozen twin (d/s) | rolling (s) | Fig. 2 straight "
        "| Fig. 2 curvy | corridor laps, IR | corridor laps, axis |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, words, section, field, headline_value in PARAMETERS:
        for factor in valid_factors(section, field, headline_value):
            m = measures(results, key, factor)
            mark = " (headline)" if factor == 1.0 else ""
            lines.append(
                f"| {words} | {headline_value * factor:g}{mark} | {_number(m['speed'])} | "
                f"{_number(m['twin_speed'])} | {_number(m['rolling_s'], 1)} "
                f"({m['rolled']:.0f}/{m['seeds']:.0f}) | {_number(m['straight'])} | "
                f"{_number(m['curvy'])} | {_number(m['laps_ir'], 1)} | "
                f"{_number(m['laps_axis'], 1)} |"
            )
    lines += ["", f"![Sensitivity around the headline parameter set]({FIGURE})", ""]
    return lines
