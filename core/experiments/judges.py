"""How the paper's claims are judged: each judge turns the runs into a verdict and our numbers.

A judge takes (runs of its experiment, every experiment's runs); judges that compare two
experiments get the other one's key as ``other``, bound where the experiment is declared.
"""

from __future__ import annotations

import numpy as np

from letitroll.core.experiments.results import CaseResult, Results, Verdict, spread, values


def judge_straight_and_curvy(runs: list[CaseResult], results: Results) -> Verdict:
    """Rolling emerges in every seed, with both straight and curvy stretches (Fig. 2)."""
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
    """Rolling emerges (all seeds but one) and is straighter than in ``other`` (Fig. 4)."""
    axis = results.get(other, [])
    ir_straight = np.mean(values(runs, "straightness"))
    axis_straight = np.mean(values(axis, "straightness")) if axis else np.nan
    emerged = int(np.sum(~np.isnan(values(runs, "emergence_time_s"))))
    numbers = (
        f"rolling emerged in {emerged}/{len(runs)} seeds; straightness IR "
        f"{spread(runs, 'straightness')} against axis {spread(axis, 'straightness')}"
    )
    ok = emerged >= len(runs) - 1 and ir_straight > axis_straight
    return ("reproduced" if ok else "not reproduced"), numbers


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


def judge_laps_in_a_row(runs: list[CaseResult], results: Results) -> Verdict:
    """Most seeds go round the corridor twice or more in a row (Fig. 5, bottom)."""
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
