"""The paper's claims that its figures do not carry alone, judged from the era runs (eras.py):
emergence against LpzRobots', Fig. 6's balancing at the corridor's wall, the two rolling
modes and the jumps of free space, the basin's explanation, and 'high velocity, large
distances'. Each reads the details ``reproduce.motion_details`` adds to a run's summary.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.metrics import (
    EMERGENCE_SPEED,
    EMERGENCE_STEP,
    EMERGENCE_SUSTAIN_S,
    MODE_WINDOW,
    ROLL_WINDOW,
    TWIN_PERCENTILE,
    Emergence,
)
from ..core.metrics_shape import (
    INVOLVED_COMPONENT,
    JUMP_LEAD,
    JUMP_LIFT,
    JUMP_SHIFT,
    KEPT_AXIS_SHARE,
    ONE_AXIS_DEGREES,
    SYNCHRONY,
)
from . import lpz_measured
from .eras import (
    CONTROLLERS,
    ERA_LABELS,
    TWIN_TOO,
    case_key,
    conditions,
    twin_emergence,
    twin_key,
)
from .results import CaseResult, Results, values
from .statistics import compare, describe_p, effect_cell


def _label(era: str, controller: str) -> str:
    return f"{next(c[1] for c in CONTROLLERS if c[0] == controller)}, {ERA_LABELS[era]}"


def _runs(results: Results, era: str, controller: str, experiment: str) -> list[CaseResult]:
    return results.get(case_key(era, controller, experiment), [])


def _twins(results: Results, era: str, controller: str, experiment: str) -> list[CaseResult]:
    return results.get(twin_key(case_key(era, controller, experiment)), [])


def _with_twin(ok: bool, twin_ok: bool | None) -> str:
    """A row's verdict beside its frozen twin's: the twin meeting the claim too is said."""
    if not ok:
        return "fails"
    if twin_ok is None:
        return "holds (no frozen twin ran)"
    return f"holds; {TWIN_TOO}" if twin_ok else "holds; the frozen twin does not"


def _present(results: Results) -> list[tuple[str, str]]:
    return [c for c in conditions() if _runs(results, *c, "free_axis")]


def quartiles(data: np.ndarray) -> str:
    """'median [Q1-Q3], range a-b' of the finite values."""
    finite = data[np.isfinite(data)]
    if not len(finite):
        return "never"
    q1, median, q3 = np.percentile(finite, [25, 50, 75])
    return f"{median:.1f} [{q1:.1f}-{q3:.1f}], {finite.min():.1f}-{finite.max():.1f}"


def _times(judged: list[Emergence], which: str) -> np.ndarray:
    return np.array([np.nan if getattr(e, which) is None else getattr(e, which) for e in judged])


def emergence_section(results: Results) -> list[str]:
    """When rolling and the feedback emerged in free space (axis sensors), per condition, for
    the learner (against its frozen twin) and for the twin itself, beside LpzRobots'."""
    present = _present(results)
    if not present:
        return []
    theirs = np.array([np.nan if t is None else t for t in lpz_measured.emergence_times().values()])
    steady_theirs = np.array([v or np.nan for v in lpz_measured.steady_speeds().values()])
    lines = [
        "## When rolling emerges",
        "",
        f"Emergence is measured against the frozen twin (core/metrics.py): rolling emerged "
        f"at the first time the speed over a {ROLL_WINDOW:g} s window (read every "
        f"{EMERGENCE_STEP:g} s) rose above the frozen twins' {TWIN_PERCENTILE:g}th percentile "
        f"(all seeds pooled, at least {EMERGENCE_SPEED:g} d/s) and stayed above it for "
        f"{EMERGENCE_SUSTAIN_S:g} s, after a reading below it; the feedback emerged when the "
        f"spectral radius of R = C A rose above 1 and stayed above it for "
        f"{EMERGENCE_SUSTAIN_S:g} s; the lag is rolling minus feedback. The twin's own times "
        f"are against {EMERGENCE_SPEED:g} d/s. 'twin rolls' counts the learners that did "
        "not emerge while their frozen twin rolls too. LpzRobots' times are the earlier "
        "definition (the first two 5 s windows at half the run's steady speed) on its "
        f"sphere's 5 s window speeds: {lpz_measured.EMERGENCE_COMMAND}, "
        f"{lpz_measured.provenance()}; they cannot be re-judged at this resolution.",
        "",
        "| condition | threshold (d/s) | learner: rolled | rolling (s) | feedback (s) | "
        "lag (s) | twin rolls | twin: rolled | twin rolling (s) | twin feedback (s) | "
        "steady speed (d/s), learner / twin |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for era, controller in present:
        runs = _runs(results, era, controller, "free_axis")
        twins = results.get(twin_key(case_key(era, controller, "free_axis")), [])
        times, feedback = values(runs, "emergence_time_s"), values(runs, "feedback_time_s")
        lag = values(runs, "emergence_lag_s")
        threshold = values(runs, "emergence_threshold_dps")
        rolls_too = sum(
            r.summary.get("emergence", "").startswith("the frozen twin rolls too") for r in runs
        )
        judged = twin_emergence(twins)
        twin_times, twin_feedback = _times(judged, "rolling_s"), _times(judged, "feedback_s")
        steady, twin_steady = values(runs, "steady_speed"), values(twins, "steady_speed")
        lines.append(
            f"| {_label(era, controller)} | {np.nanmedian(threshold):.2f} | "
            f"{int(np.isfinite(times).sum())}/{len(runs)} | {quartiles(times)} | "
            f"{quartiles(feedback)} | {quartiles(lag)} | {rolls_too}/{len(runs)} | "
            f"{int(np.isfinite(twin_times).sum())}/{len(judged)} | {quartiles(twin_times)} | "
            f"{quartiles(twin_feedback)} | {_median(steady)} / {_median(twin_steady)} |"
        )
    lines.append(
        f"| *LpzRobots' measurement*, InvertMotorNStep (2006 settings, cInit 0.01), earlier "
        f"definition | | {int(np.isfinite(theirs).sum())}/{len(theirs)} | {quartiles(theirs)} "
        f"| | | | | | | {np.nanmedian(steady_theirs):.2f} |"
    )
    lines += [""]
    return lines


def _median(data: np.ndarray) -> str:
    finite = data[np.isfinite(data)]
    return f"{np.median(finite):.2f}" if len(finite) else "-"


def _pooled(results: Results, conditions_: list[tuple[str, str]], experiment: str, key: str):
    return np.concatenate(
        [values(_runs(results, *c, experiment), key) for c in conditions_] or [np.zeros(0)]
    )


def balancing_section(results: Results) -> list[str]:
    """Fig. 6: rolling along the corridor's wall about one kept axis, IR against axis."""
    present = _present(results)
    if not present:
        return []
    lines = [
        "### Fig. 6: balancing at the curved wall, the rotation axis kept",
        "",
        "- Paper: the IR sphere balances carefully at the wall so that the rotation about one "
        "axis is preserved; much better with IR than with axis sensors.",
        f"- Measured as: consecutive {MODE_WINDOW:g} s windows touching a wall most of the "
        "time, rolling about one body axis (the axis the shell turns about, read from its "
        f"angular velocity in its own frame, kept and within {ONE_AXIS_DEGREES:g} degrees of a "
        "body axis) and the same axis as the window before; share of the run so spent, and "
        "the stretches of 10 s or more.",
        "",
        "| condition | IR: share | IR: stretches >= 10 s per 10 min, longest (s) | axis: "
        "share | axis: stretches, longest | p (share) | Cliff's delta [95 %] | frozen twin: "
        "IR / axis share, p | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    holds = []
    for era, controller in present:
        cells, shares = [], []
        for experiment in ("corridor_ir", "corridor_axis"):
            runs = _runs(results, era, controller, experiment)
            share = values(runs, "balancing_share")
            long = [d for r in runs for d in r.summary.get("balancing_s", []) if d >= 10]
            minutes = sum(r.summary["seconds"] for r in runs) / 60 or math.nan
            cells += [
                f"{np.nanmean(share):.3f}",
                f"{10 * len(long) / minutes:.2f}, {max(long, default=0):.0f}",
            ]
            shares.append(share)
        compared = compare(*shares)
        p = compared.p
        ok = np.nanmean(shares[0]) > np.nanmean(shares[1]) and p < 0.05
        twin_shares = [
            values(_twins(results, era, controller, e), "balancing_share")
            for e in ("corridor_ir", "corridor_axis")
        ]
        twin_ok = None
        twin_cell = "-"
        if all(len(t) for t in twin_shares):
            twin_p = compare(twin_shares[0], twin_shares[1]).p
            twin_ok = bool(
                np.nanmean(twin_shares[0]) > np.nanmean(twin_shares[1]) and twin_p < 0.05
            )
            twin_cell = (
                f"{np.nanmean(twin_shares[0]):.3f} / {np.nanmean(twin_shares[1]):.3f}, p "
                f"{describe_p(twin_p)}"
            )
        if ok:
            holds.append(_label(era, controller) + (" (the frozen twin too)" if twin_ok else ""))
        lines.append(
            f"| {_label(era, controller)} | {' | '.join(cells)} | {describe_p(p)} | "
            f"{effect_cell(compared.delta, compared.delta_ci)} | {twin_cell} | "
            f"{_with_twin(ok, twin_ok)} |"
        )
    lines += ["", f"- Verdict: holds under {'; '.join(holds) or 'none'}.", ""]
    return lines


def _modes_reading(runs: list[CaseResult]) -> tuple[list[str], bool]:
    """A modes row's cells (one axis, two, equal footing, not kept, axis changes, airborne
    and jumps per 10 min, jump heights) and whether the claim holds in these runs."""
    shares = {
        key: np.nanmean(values(runs, key))
        for key in ("one_axis_share", "two_axis_share", "three_axis_share")
    }
    wandering = np.nanmean(values(runs, "wandering_share"))
    switch = np.nanmean(values(runs, "axis_switch_rate"))
    heights = np.array([h for r in runs for h in r.summary.get("jump_heights", [])])
    airborne = sum(r.summary.get("airborne_count", 0) for r in runs)
    minutes = sum(r.summary["seconds"] for r in runs) / 60 or math.nan
    jumped = sum(bool(r.summary.get("jump_count")) for r in runs)
    one, three = shares["one_axis_share"], shares["three_axis_share"]
    ok = bool(one >= 0.05 and three >= 0.05 and jumped >= len(runs) / 2)
    height = f"{np.median(heights):.2f}, {heights.max():.2f}" if len(heights) else "-"
    cells = [
        f"{one:.2f}",
        f"{shares['two_axis_share']:.2f}",
        f"{three:.2f}",
        f"{wandering:.2f}",
        f"{switch:.2f}",
        f"{10 * airborne / minutes:.1f}",
        f"{10 * len(heights) / minutes:.1f}",
        height,
    ]
    return cells, ok


def modes_section(results: Results) -> list[str]:
    """Free space: the rolling modes (from the body's rotation) and the jumps, per condition
    and sensor kind."""
    present = _present(results)
    if not present:
        return []
    lines = [
        "### Free space: two rolling modes and the jumps",
        "",
        "- Paper: the sphere rolls about one body axis with that axis's mass steering, "
        "repeatedly, and alternatively with all three masses shifting on an equal footing; "
        "occasionally it jumps (a sudden synchronous vertical motion of the masses).",
        f"- Measured as: in each {MODE_WINDOW:g} s window of rolling, the axis the shell turns "
        "about in its own frame (the leading eigenvector of the mean of w w^T, w its "
        "body-frame angular velocity), kept when it carries "
        f"{KEPT_AXIS_SHARE:g} of the rotation; one axis: within {ONE_AXIS_DEGREES:g} degrees "
        f"of a body axis; two or three axes (equal footing): body axes with a component over "
        f"{INVOLVED_COMPONENT:.2f}. The detector names the modes of open-loop sine drives "
        "(tests/test_metrics_shape.py). A jump: the shell off the floor (no contact) within "
        f"{JUMP_LEAD:g} s after the masses moved vertically together (changes of one sign, "
        f"synchrony {SYNCHRONY:g}, by {JUMP_SHIFT:g} travels on average), the centre "
        f"{JUMP_LIFT:g} d or more above its resting height; airborne: any stretch off the "
        "floor, in the rows recorded (20 a second).",
        "",
        "| condition | sensors | one axis | two axes | equal footing | axis not kept | "
        "one-axis axis changes per window | airborne per 10 min | jumps per 10 min | jump "
        "height (d): median, max | frozen twin: one axis, equal footing, jumps per 10 min | "
        "verdict |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    holds = []
    for era, controller in present:
        for experiment, sensors in (("free_axis", "axis"), ("free_ir", "ir")):
            runs = _runs(results, era, controller, experiment)
            cells, ok = _modes_reading(runs)
            twins = _twins(results, era, controller, experiment)
            twin_cells, twin_ok = _modes_reading(twins) if twins else ([], None)
            twin_cell = f"{twin_cells[0]}, {twin_cells[2]}, {twin_cells[6]}" if twin_cells else "-"
            if ok:
                holds.append(
                    f"{_label(era, controller)} ({sensors})"
                    + (" (the frozen twin too)" if twin_ok else "")
                )
            lines.append(
                f"| {_label(era, controller)} | {sensors} | {' | '.join(cells)} | {twin_cell} | "
                f"{_with_twin(ok, twin_ok)} |"
            )
    lines += [
        "",
        "- Verdict (one-axis rolling and equal footing in at least 5 % of the rolling each, "
        f"jumps in half the seeds or more): holds under {'; '.join(holds) or 'none'}.",
        "",
    ]
    return lines


def _basin_reading(runs: list[CaseResult]) -> tuple[list[str], bool]:
    """A basin row's cells (seeds that circled, ratio, mode shares) and whether it holds."""
    ratio = values(runs, "centrifugal_ratio")
    finite = ratio[np.isfinite(ratio)]
    one = np.nanmean(values(runs, "one_axis_share"))
    three = np.nanmean(values(runs, "three_axis_share"))
    mixed = np.nanmean(values(runs, "two_axis_share"))
    ok = bool(len(finite) > 0 and np.mean(finite) < 0.5 and three + mixed > one)
    spread = f"{finite.mean():.2f} ({finite.min():.2f}-{finite.max():.2f})" if len(finite) else "-"
    return [f"{len(finite)}/{len(runs)}", spread, f"{one:.2f}", f"{three:.2f}", f"{mixed:.2f}"], ok


def basin_section(results: Results) -> list[str]:
    """The basin's explanation: not centrifugal, all three axes involved."""
    present = _present(results)
    if not present:
        return []
    lines = [
        "### Fig. 3: why the sphere circles in the basin",
        "",
        "- Paper: circling at a constant height on the steep side is not an effect of "
        "centrifugal forces (the sphere is too slow); it is a regime of shifting the masses in "
        "which all three axes are involved, not the one-axis mode.",
        "- Measured as: over the 10 s stretches spent circling, v^2/r over g times the "
        "floor's slope at r (the slope from the run's own heights), and the shares of the "
        "rolling modes (from the body's rotation, as above) in the basin runs. A ball "
        "rolling round passively, held up by its speed alone, has m / (m + I/r^2): about "
        "0.83 for this sphere (mass 4, the shell's "
        "I = 0.1 and the masses' about 0.1); the claim holds where the ratio is well below "
        "that (under 0.5).",
        "",
        "| condition | seeds that circled | centrifugal ratio: mean (range) | one axis | "
        "equal footing | two axes | frozen twin: seeds that circled, ratio | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    holds = []
    for era, controller in present:
        cells, ok = _basin_reading(_runs(results, era, controller, "basin_axis"))
        twins = _twins(results, era, controller, "basin_axis")
        twin_cells, twin_ok = _basin_reading(twins) if twins else ([], None)
        twin_cell = f"{twin_cells[0]}, {twin_cells[1]}" if twin_cells else "-"
        if ok:
            holds.append(_label(era, controller) + (" (the frozen twin too)" if twin_ok else ""))
        verdict = _with_twin(ok, twin_ok) if cells[0][0] != "0" else "-"
        lines.append(
            f"| {_label(era, controller)} | {' | '.join(cells)} | {twin_cell} | {verdict} |"
        )
    lines += [
        "",
        "- Verdict (circling seeds with a mean ratio under 0.5, and more rolling with several "
        f"masses than about one axis): holds under {'; '.join(holds) or 'none'}.",
        "",
    ]
    return lines


def speed_section(results: Results) -> list[str]:
    """'Systematic rolling movements covering large distances with high velocity'."""
    present = _present(results)
    if not present:
        return []
    low, high = lpz_measured.plane_speeds()  # the Fig. 4 study's entries: sets A, B, IR, axis
    theirs = np.array([v or np.nan for v in lpz_measured.steady_speeds().values()])
    lpz_family = lpz_measured.family()
    lines = [
        "### Abstract: large distances with high velocity",
        "",
        "- Paper: after a short time the robot rolls systematically, covering large distances "
        "with high velocity (it gives no numbers).",
        f"- LpzRobots' sphere (*their measurement*, {lpz_measured.provenance()}): mean speed "
        f"{low:.2f}-{high:.2f} d/s with InvertMotorNStep sets A and B (10 seeds x 20 min, the "
        "fig4_study entries of experiments/lpz_measured.py); steady speed "
        f"{np.nanmedian(theirs):.2f} d/s (median) in the emergence runs above; DEP "
        f"{lpz_family[('plane', 'axis', 'dep')]['mean_speed']:.2f}, Sox "
        f"{lpz_family[('plane', 'axis', 'sox')]['mean_speed']:.2f} (axis sensors, family table).",
        "",
        "| condition | sensors | mean speed (d/s) | frozen twin (d/s) | p | Cliff's delta "
        "[95 %] | fastest second (d/s) | path (d) | net displacement (d) | minutes | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    holds = []
    for era, controller in present:
        for experiment, sensors in (("free_axis", "axis"), ("free_ir", "ir")):
            runs = _runs(results, era, controller, experiment)
            speed = values(runs, "mean_speed")
            twin_speed = values(_twins(results, era, controller, experiment), "mean_speed")
            compared = compare(speed, twin_speed)
            fast = bool(np.nanmedian(speed) >= low)
            above_twin = bool(
                len(twin_speed) and np.nanmedian(speed) > np.nanmedian(twin_speed)
                and compared.p < 0.05
            )  # fmt: skip
            ok = fast and above_twin
            if ok:
                holds.append(f"{_label(era, controller)} ({sensors})")
            verdict = (
                "holds"
                if ok
                else "fails: not faster than the frozen twin at p < 0.05"
                if fast and len(twin_speed)
                else "fails"
            )
            twin_cell = f"{np.nanmean(twin_speed):.2f}" if len(twin_speed) else "-"
            lines.append(
                f"| {_label(era, controller)} | {sensors} | {np.nanmean(speed):.2f} | "
                f"{twin_cell} | {describe_p(compared.p)} | "
                f"{effect_cell(compared.delta, compared.delta_ci)} | "
                f"{np.nanmean(values(runs, 'max_speed_1s')):.2f} | "
                f"{np.nanmean(values(runs, 'path_length')):.0f} | "
                f"{np.nanmean(values(runs, 'net_displacement')):.0f} | "
                f"{runs[0].summary['seconds'] / 60:.3g} | {verdict} |"
            )
    lines += [
        "",
        f"- Verdict (median speed at least LpzRobots' lowest, {low:.2f} d/s, and above the frozen "
        "twins' median, Mann-Whitney p < 0.05 over seeds; Cliff's delta of learner over twin "
        "with its 95 % bootstrap interval): holds under "
        f"{'; '.join(holds) or 'none'}.",
        "",
    ]
    return lines


def claims_section(results: Results) -> list[str]:
    """Every section above, under one heading (empty without era runs)."""
    parts = balancing_section(results) + modes_section(results)
    parts += basin_section(results) + speed_section(results)
    if not parts:
        return []
    return ["## Claims beyond the figures", "", *parts]
