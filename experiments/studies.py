"""Parameter studies beside the paper's claims: one metric, IR against axis sensors, over
controller settings, each next to what the authors' own simulator gave for the same setting.

A study is declared once (``STUDIES``); ``reproduce`` runs its cases as it runs the
experiments (each case is an ``Experiment`` made from the study), and the report renders
per-seed tables, a two-sided Mann-Whitney p per setting and a verdict on where the claim holds.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..core.config import SensorKind
from . import lpz_measured
from .eras import twin_key
from .paper import SET_A, SET_B, Case, Experiment, comparison
from .results import Results, values
from .statistics import compare, describe_p, effect_cell


class Variant(BaseModel):
    """One controller setting of a study, with the authors' simulator's result for it."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str
    settings: dict[str, Any] = Field(description="SessionConfig values on top of the study's.")
    reference: dict[str, float] = Field(
        default_factory=dict, description="LpzRobots' mean of the metric by sensor kind."
    )
    lpz_entry: str = Field(
        default="",
        description="Where the reference is read instead: lpz_measured.TABLE's entries "
        "'<lpz_entry>/<sensors>' (stored, or measured now with reproduce --peer).",
    )


class Study(BaseModel):
    """A claim 'IR beats axis on <metric>' measured over several settings."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    key: str
    figure: str
    title: str
    claim: str
    scene: str
    metric: str
    metric_label: str
    seconds: float = Field(
        default=20 * 60.0, gt=0, description="Simulated seconds per seed, as LpzRobots' runs."
    )
    quick_seconds: float = Field(default=60.0, gt=0, description="Per seed of a quick run.")
    seeds: int = Field(
        default=10, ge=2, description="Seeds per setting and sensor kind (at least 10)."
    )
    variants: tuple[Variant, ...]
    reference_note: str = ""
    sensors: tuple[SensorKind, SensorKind] = ("ir", "axis")

    def case_key(self, variant: Variant, sensors: str) -> str:
        return f"{self.key}/{variant.label}/{sensors}"

    def experiments(self) -> list[Experiment]:
        """Every case of the study as an experiment the runner knows how to run."""
        cases = []
        for variant in self.variants:
            for sensors in self.sensors:
                title = f"{self.title}: {variant.label}, {sensors}"
                case = Case(
                    self.case_key(variant, sensors), self.figure, title, self.scene, sensors
                )
                seconds = (self.seconds, self.quick_seconds)
                cases.append(comparison(case, dict(variant.settings), seconds, self.claim))
        return cases


def study_section(study: Study, results: Results) -> list[str]:
    """The study's table (ours beside LpzRobots'), per-seed values and the verdict."""
    first, second = study.sensors
    seeds = len(results[study.case_key(study.variants[0], first)])
    minutes = results[study.case_key(study.variants[0], first)][0].summary["seconds"] / 60
    lines = [
        f"### {study.figure}: {study.title} ({minutes:g} min, {seeds} seeds)",
        "",
        f"- Paper: {study.claim}",
        f"- Metric: {study.metric_label}; p: two-sided Mann-Whitney U over seeds (exact for "
        "small samples, scipy.stats); effect: Cliff's delta of the first sensors over the "
        "second (1: every seed ahead) and the difference of medians, each with a 95 % "
        "bootstrap interval (seeded).",
        "- Settings: the defaults, with each row's controller. Every case also ran its "
        "frozen twin (the same seeds and settings, learning frozen): its mean ± std stands "
        "beside ours, and its seeds below ours. InvertMotorNStep set A is an extension here "
        "(on both simulators): its source, the 2006 simulation, ran on the plane with axis "
        "sensors only.",
        "",
        f"| setting | ours, {first} | ours, {second} | {first}/{second} | p | Cliff's delta "
        f"[95 %] | median difference [95 %] | frozen twin, {first} | frozen twin, {second} | "
        f"LpzRobots, {first} | LpzRobots, {second} |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    holds, flips, neither = [], [], []
    agree, disagree = [], []  # does IR lead or trail here as it does in LpzRobots?
    for variant in study.variants:
        a = values(results[study.case_key(variant, first)], study.metric)
        b = values(results[study.case_key(variant, second)], study.metric)
        compared = compare(a, b)
        p = compared.p
        ratio = np.nanmean(a) / np.nanmean(b) if np.nanmean(b) > 0 else math.inf
        entry = variant.lpz_entry
        ref = lpz_measured.by_sensors(entry, study.metric) if entry else variant.reference
        ours = (
            f"{np.nanmean(a):.2f} ± {np.nanstd(a):.2f} | {np.nanmean(b):.2f} ± {np.nanstd(b):.2f}"
        )
        theirs = " | ".join(f"{ref[s]:.2f}" if s in ref else "" for s in (first, second))
        effects = f"{effect_cell(compared.delta, compared.delta_ci)} | " + effect_cell(
            compared.median_difference, compared.median_difference_ci
        )
        twins = " | ".join(
            twin_cell(results, study.case_key(variant, s), study.metric) for s in (first, second)
        )
        lines.append(
            f"| {variant.label} | {ours} | {ratio:.2f} | {describe_p(p)} | {effects} | {twins} | "
            f"{theirs} |"
        )
        if first in ref and second in ref and ref[second] > 0:
            same_side = (ratio > 1) == (ref[first] / ref[second] > 1)
            (agree if same_side else disagree).append(variant.label)
        significant = not math.isnan(p) and p < 0.05
        (holds if significant and ratio > 1 else flips if significant else neither).append(
            variant.label
        )
    lines += ["", f"Per seed ({study.metric_label}):", ""]
    lines += ["| setting | sensors | " + " | ".join(f"{s}" for s in range(seeds)) + " |"]
    lines += ["|---|---|" + "---|" * seeds]
    for variant in study.variants:
        for sensors in study.sensors:
            row = values(results[study.case_key(variant, sensors)], study.metric)
            cells = " | ".join(f"{v:.2f}" for v in row)
            lines.append(f"| {variant.label} | {sensors} | {cells} |")
            twins = results.get(twin_key(study.case_key(variant, sensors)), [])
            if twins:
                cells = " | ".join(f"{v:.2f}" for v in values(twins, study.metric))
                lines.append(f"| {variant.label} | {sensors}, frozen twin | {cells} |")
    verdict = (
        f"in our simulator the claim holds (IR significantly ahead) for "
        f"{', '.join(holds) or 'no setting'}; it flips (axis significantly ahead) for "
        f"{', '.join(flips) or 'no setting'}; no significant difference for "
        f"{', '.join(neither) or 'no setting'}"
    )
    if agree or disagree:
        verdict += (
            f". {first.upper()} leads or trails as in LpzRobots for {len(agree)} of "
            f"{len(agree) + len(disagree)} settings measured there"
            + (f"; not for {', '.join(disagree)}" if disagree else "")
        )
    lines += ["", f"- Verdict: {verdict}.", f"- LpzRobots: {study.reference_note}"]
    return [*lines, f"- LpzRobots' seeds ({lpz_measured.provenance()}): {lpz_reading(study)}", ""]


def lpz_reading(study: Study) -> str:
    """What LpzRobots' own seeds say of the claim: each setting's p (the same test as ours,
    over their seeds) and, on the plane, their moving share and mean speed."""
    first, second = study.sensors
    holds, flips, neither, cells = [], [], [], []
    names = []
    for variant in study.variants:
        if not variant.lpz_entry:
            continue
        pair = [f"{variant.lpz_entry}/{sensors}" for sensors in (first, second)]
        names += pair
        a, b = (lpz_measured.seed_values(name, study.metric) for name in pair)
        p = compare(a, b).p
        cells.append(f"{variant.label} p {describe_p(p)}")
        ahead = np.mean(a) > np.mean(b)
        (holds if p < 0.05 and ahead else flips if p < 0.05 else neither).append(variant.label)
    if not names:
        return "no setting of this study was measured there"
    reading = (
        f"{first} against {second}, two-sided Mann-Whitney over their seeds: "
        f"{'; '.join(cells)}. There the claim holds for {', '.join(holds) or 'no setting'}, "
        f"flips for {', '.join(flips) or 'no setting'}, no significant difference for "
        f"{', '.join(neither) or 'no setting'}"
    )
    if all("mean_speed" in lpz_measured.ENTRIES[name].keys for name in names):
        moving = [lpz_measured.number(name, "moving_share") for name in names]
        speed = [lpz_measured.number(name, "mean_speed") for name in names]
        reading += (
            f"; moving {min(moving):.2f}-{max(moving):.2f} of the time and "
            f"{min(speed):.2f}-{max(speed):.2f} d/s in all {len(names)}"
        )
    return reading + "."


def twin_cell(results: Results, key: str, metric: str) -> str:
    """'mean ± std' of the metric over the frozen twins of the case ``key`` ('-' if none ran)."""
    twins = values(results.get(twin_key(key), []), metric)
    if not np.isfinite(twins).any():
        return "-"
    return f"{np.nanmean(twins):.2f} ± {np.nanstd(twins):.2f}"


def lpz_variant(label: str, controller: dict[str, Any], entry: str) -> Variant:
    """A controller setting beside LpzRobots' result for it (lpz_measured's ``entry``)."""
    return Variant(label=label, settings={"controller": controller}, lpz_entry=entry)


def rule_variants(study: str) -> tuple[Variant, ...]:
    """The paper's rule and the authors' controller at sets A and B, beside LpzRobots' results
    for the two sets (by sensor kind)."""
    return (
        Variant(label="homeokinetic (the paper's rule)", settings={}),
        lpz_variant("InvertMotorNStep set A", SET_A, f"{study}/set_a"),
        lpz_variant("InvertMotorNStep set B", SET_B, f"{study}/set_b"),
    )


STUDIES: tuple[Study, ...] = (
    Study(
        key="fig5_study",
        figure="Fig. 5, parameter study",
        title="Circular corridor, IR against axis sensors",
        claim="With IR sensors the sphere goes round the corridor smoothly, with axis sensors "
        "much less successfully.",
        scene="corridor",
        metric="longest_lap_run",
        metric_label="longest run of laps in one direction (a 0.25 rad turn back ends a run)",
        variants=(
            *rule_variants("fig5_study"),
            lpz_variant(
                "set B, epsA 0.005", SET_B | {"eps_a": 0.005}, "fig5_study/set_b_eps_a_0.005"
            ),
            lpz_variant(
                "set B, epsC 0.01 adapted",
                SET_B | {"eps_c": 0.01, "adapt_rate": 0.001},
                "fig5_study/set_b_eps_c_0.01_adapted",
            ),
            lpz_variant("set B, rootE 3", SET_B | {"root_e": 3}, "fig5_study/set_b_root_e_3"),
            lpz_variant("set B, steps 2", SET_B | {"steps": 2}, "fig5_study/set_b_steps_2"),
        ),
        reference_note="the LpzRobots columns are means over 20 seeds x 20 min per setting in "
        "the same corridor (wall faces at radius 9 and 11), the fig5_study entries of "
        "experiments/lpz_measured.py.",
    ),
    Study(
        key="fig4_study",
        figure="Fig. 4, both controllers",
        title="Free space, straightness of IR against axis sensors",
        claim="With IR sensors the sphere rolls straighter than with axis sensors.",
        scene="plane",
        metric="straightness",
        metric_label="net distance over path in 30 s stretches, averaged",
        variants=rule_variants("fig4_study"),
        reference_note="the LpzRobots columns are means over 10 seeds x 20 min on their plane, "
        "the fig4_study entries of experiments/lpz_measured.py.",
    ),
)
