"""How the paper's claims are judged: each judge turns the runs into a verdict and our numbers.

A judge takes (runs of its experiment, every experiment's runs); judges that compare two
experiments get the other one's key as ``other``, bound where the experiment is declared.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..core.metrics_shape import CURVY, HEADING_STEP, SCALES, STRAIGHT
from .results import CaseResult, Results, Verdict, spread, values
from .statistics import compare

# Fig. 2 draws whole paths of 1,000 to 10,000 diameters: its straight passages and curves are
# features of that scale, so the judge reads net/path over windows of that much path.
FIGURE_SCALES = tuple(s for s in SCALES if 1000.0 <= s <= 10000.0)
MIN_SHARE = 0.05  # straight and curvy each in at least this share of the figure-scale windows


def window_ratios(runs: list[CaseResult], scale: float) -> np.ndarray:
    """Every run's net/path ratios over windows of ``scale`` diameters of path, pooled."""
    key = f"{scale:g}"
    pooled = [r.summary.get("tortuosity", {}).get(key, []) for r in runs]
    return np.concatenate([np.asarray(p, dtype=float) for p in pooled] or [np.zeros(0)])


def scale_profile(runs: list[CaseResult]) -> str:
    """'20 d 0.99, 100 d 0.95, ...': the median net/path at each scale some run reached."""
    parts = []
    for scale in SCALES:
        ratios = window_ratios(runs, scale)
        if len(ratios):
            parts.append(f"{scale:g} d {np.median(ratios):.2f} (n {len(ratios)})")
    return ", ".join(parts) or "no window"


def figure_scale_shares(runs: list[CaseResult]) -> tuple[int, float, float, float]:
    """(windows, straight share, curvy share, mean net/path) at Fig. 2's scale."""
    ratios = np.concatenate([window_ratios(runs, s) for s in FIGURE_SCALES])
    if not len(ratios):
        return 0, math.nan, math.nan, math.nan
    straight = float(np.mean(ratios > STRAIGHT))
    return len(ratios), straight, float(np.mean(ratios < CURVY)), float(np.mean(ratios))


def heading_words(runs: list[CaseResult]) -> str:
    """The heading statistics' medians over the seeds, in words."""
    stats = [r.summary.get("heading") or {} for r in runs]
    stats = [s for s in stats if s]
    if not stats:
        return "heading changes: no path"

    def median(key: str) -> float:
        return float(np.median([s[key] for s in stats]))

    return (
        f"heading change per {HEADING_STEP:g} d: median {median('median_deg'):.1f} deg, 90th "
        f"percentile {median('p90_deg'):.1f} deg; turning {median('deg_per_1000'):.0f} deg per "
        f"1,000 d, of it one way {median('one_way_share'):.2f}"
    )


def judge_straight_and_curvy(runs: list[CaseResult], results: Results) -> Verdict:
    """Rolling emerges in every seed, and the path has both straight passages and curves at
    the figure's scale (Fig. 2): net/path over 1,000-10,000 diameters of path."""
    emerged = int(np.sum(~np.isnan(values(runs, "emergence_time_s"))))
    windows, straight, curvy, mean = figure_scale_shares(runs)
    path = values(runs, "path_length")
    numbers = (
        f"rolling emerged in {emerged}/{len(runs)} seeds at "
        f"{spread(runs, 'emergence_time_s', 1)} s; path {spread(runs, 'path_length', 0)} d; "
        f"net/path by windows of path length (median): {scale_profile(runs)}; "
        f"{heading_words(runs)}"
    )
    if not windows:
        longest = np.nanmax(path) if len(path) and np.isfinite(path).any() else 0.0
        return (
            "not testable at the figure's scale",
            numbers + f"; the longest path ({longest:.0f} d) is shorter than the figure's "
            f"{FIGURE_SCALES[0]:,.0f} d",
        )
    numbers += (
        f"; at the figure's scale ({', '.join(f'{s:,.0f}' for s in FIGURE_SCALES)} d, "
        f"{windows} windows): straight (net/path > {STRAIGHT}) {straight:.2f}, curvy "
        f"(< {CURVY}) {curvy:.2f}, mean {mean:.2f}"
    )
    ok = emerged == len(runs) and straight >= MIN_SHARE and curvy >= MIN_SHARE
    if ok:
        return "reproduced", numbers
    partly = emerged == len(runs) and max(straight, curvy) >= MIN_SHARE and mean < STRAIGHT
    return ("partly reproduced" if partly else "not reproduced"), numbers


def judge_basin_circling(runs: list[CaseResult], results: Results) -> Verdict:
    """The sphere crosses the bottom of the bowl, then circles at a steady radius (Fig. 3)."""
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


def judge_straighter_than(runs: list[CaseResult], results: Results, *, other: str) -> Verdict:
    """Rolling emerges (all seeds but one) and is straighter than in ``other`` (Fig. 4), at
    Fig. 2's scale, and only where ``other`` curves at all there (a baseline at its ceiling
    cannot be beaten)."""
    axis = results.get(other, [])
    emerged = int(np.sum(~np.isnan(values(runs, "emergence_time_s"))))
    ir_windows, ir_straight, ir_curvy, ir_mean = figure_scale_shares(runs)
    axis_windows, axis_straight, axis_curvy, axis_mean = figure_scale_shares(axis)
    numbers = (
        f"rolling emerged in {emerged}/{len(runs)} seeds; net/path by path length, IR: "
        f"{scale_profile(runs)}; axis: {scale_profile(axis)}"
    )
    if not ir_windows or not axis_windows:
        return "not testable at the figure's scale", numbers + (
            f"; paths shorter than {FIGURE_SCALES[0]:,.0f} d"
        )
    numbers += (
        f"; at the figure's scale: IR mean net/path {ir_mean:.2f}, straight {ir_straight:.2f}, "
        f"curvy {ir_curvy:.2f} ({ir_windows} windows); axis mean {axis_mean:.2f}, "
        f"straight {axis_straight:.2f}, curvy {axis_curvy:.2f} ({axis_windows} windows)"
    )
    if axis_mean >= STRAIGHT and axis_curvy < MIN_SHARE:
        return "not testable: the axis baseline does not curve", numbers
    per_run = [figure_scale_shares([r])[3] for r in (*runs, *axis)]
    compared = compare(per_run[: len(runs)], per_run[len(runs) :])
    p = compared.p
    numbers += f"; per seed's mean net/path, IR against axis: {compared.words()}"
    ok = emerged >= len(runs) - 1 and ir_mean > axis_mean
    return ("reproduced" if ok and p < 0.05 else "partly reproduced" if ok else "not reproduced"), (
        numbers
    )


def judge_fewer_laps_than(runs: list[CaseResult], results: Results, *, other: str) -> Verdict:
    """``other`` goes round the corridor; this one much less (Fig. 5, top)."""
    ir = results.get(other, [])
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


def smoothness(runs: list[CaseResult]) -> tuple[float, float]:
    """(median wall contacts per lap, median speed variation) over the seeds."""
    per_lap = values(runs, "contacts_per_lap")
    variation = values(runs, "speed_variation")
    median = lambda v: float(np.nanmedian(v)) if np.isfinite(v).any() else math.nan  # noqa: E731
    return median(per_lap), median(variation)


def judge_laps_in_a_row(runs: list[CaseResult], results: Results, *, other: str) -> Verdict:
    """Most seeds go round the corridor twice or more in a row, and smoothly: fewer wall
    contacts per lap and a steadier speed than ``other`` (Fig. 5, bottom beside top)."""
    runs_of_laps = values(runs, "longest_lap_run")
    axis = results.get(other, [])
    ir_contacts, ir_variation = smoothness(runs)
    axis_contacts, axis_variation = smoothness(axis)
    numbers = (
        f"longest run of laps in one direction {spread(runs, 'longest_lap_run')}; net laps "
        f"{spread(runs, 'laps')}; "
        f"{int(np.sum(runs_of_laps >= 2))}/{len(runs)} seeds went round twice or more in a row; "
        f"smoothness (median over seeds), IR against axis: wall contacts per lap "
        f"{ir_contacts:.2f} against {axis_contacts:.2f}, speed variation (std/mean of the "
        f"1 s speeds) {ir_variation:.2f} against {axis_variation:.2f}"
    )
    several = np.sum(runs_of_laps >= 2)
    smoother = ir_contacts <= axis_contacts and ir_variation <= axis_variation
    if several > len(runs) / 2 and smoother:
        return "reproduced", numbers
    return ("partly reproduced" if several else "not reproduced"), numbers


def judge_wells_escaped(runs: list[CaseResult], results: Results) -> Verdict:
    """All seeds but one leave their first well in the hills (the abstract)."""
    escaped = values(runs, "wells_escaped")
    numbers = (
        f"wells escaped {spread(runs, 'wells_escaped', 1)}; "
        f"{int(np.sum(escaped > 0))}/{len(runs)} seeds left their first well"
    )
    ok = np.sum(escaped > 0) >= len(runs) - 1
    return ("reproduced" if ok else "not reproduced"), numbers


def judge_none(runs: list[CaseResult], results: Results) -> Verdict:
    """For cases judged elsewhere (a parameter study judges all its cases at once)."""
    return "see the study", ""


def _mean(runs: list[CaseResult], key: str) -> float:
    data = values(runs, key)
    return float(np.nanmean(data)) if np.isfinite(data).any() else math.nan


# Each judge's headline measure, read the same way from a learner's runs and from its frozen
# twin's, so a verdict can say "learner 0.57, frozen twin 0.12": (words, runs -> number).
KEY_MEASURES: dict[str, tuple[str, Callable[[list[CaseResult]], float]]] = {
    "judge_straight_and_curvy": (
        "curvy share at the figure's scale",
        lambda runs: figure_scale_shares(runs)[2],
    ),
    "judge_basin_circling": ("circling share", lambda runs: _mean(runs, "circling_share")),
    "judge_straighter_than": (
        "mean net/path at the figure's scale",
        lambda runs: figure_scale_shares(runs)[3],
    ),
    "judge_fewer_laps_than": ("laps in a row", lambda runs: _mean(runs, "longest_lap_run")),
    "judge_laps_in_a_row": ("laps in a row", lambda runs: _mean(runs, "longest_lap_run")),
    "judge_wells_escaped": ("wells escaped", lambda runs: _mean(runs, "wells_escaped")),
}


def key_measure(judge: Callable[..., Verdict], runs: list[CaseResult]) -> tuple[str, float]:
    """(words, value) of the judge's headline measure over ``runs`` (NaN where it has none)."""
    name = getattr(getattr(judge, "func", judge), "__name__", "")
    words, measure = KEY_MEASURES.get(name, ("", lambda runs: math.nan))
    return words, (measure(runs) if runs else math.nan)


def seed_measures(judge: Callable[..., Verdict], runs: list[CaseResult]) -> np.ndarray:
    """The judge's headline measure of each run alone (the per-seed sample a comparison
    between two experiments tests)."""
    return np.array([key_measure(judge, [run])[1] for run in runs])
