"""Every verdict beside its frozen twin's: the twin's value in the first table's cell and in
the claim's verdict, and a claim the twin meets too is not called a result of learning."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from letitroll.experiments import eras, family
from letitroll.experiments.claims import modes_section, speed_section
from letitroll.experiments.paper import EXPERIMENTS, EXTRA_EXPERIMENTS
from letitroll.experiments.report import extra_rows, verdict_section
from letitroll.experiments.results import CaseResult, Results
from letitroll.experiments.studies import STUDIES, study_section
from letitroll.experiments.survival import FIGURE, survival, survival_section

ERA, RULE = eras.conditions()[0]  # today's sphere, the paper's rule: the headline's column
HILLS = next(e for e in EXPERIMENTS if e.key == "hills_axis")
FREE_IR = next(e for e in EXPERIMENTS if e.key == "free_ir")
MOVED = {"max_speed_1s": 4.0, "path_length": 180.0, "net_displacement": 150.0}


def run(key: str, seed: int, **summary: object) -> CaseResult:
    t = np.linspace(0.0, 60.0, 13)
    return CaseResult(key, seed, {"seconds": 60.0, **summary}, t, np.zeros((13, 3)), 0 * t)


def hills(escaped: list[int], twin_escaped: list[int]) -> Results:
    key = eras.case_key(ERA, RULE, HILLS.key)
    twin = eras.twin_key(key)
    return {
        key: [run(key, s, wells_escaped=n) for s, n in enumerate(escaped)],
        twin: [run(twin, s, wells_escaped=n) for s, n in enumerate(twin_escaped)],
        HILLS.key: [run(HILLS.key, s, wells_escaped=n) for s, n in enumerate(escaped)],
    }


def hills_row(results: Results) -> str:
    table = eras.matrix_section(results, (HILLS,))
    return next(line for line in table if line.startswith(f"| {HILLS.figure}: {HILLS.title}"))


def test_a_claim_the_twin_does_not_meet_is_learning_s_and_shows_the_twin_s_value() -> None:
    results = hills([1, 2, 1, 1], [0, 0, 0, 0])
    cell = hills_row(results).split("|")[2]
    assert "holds" in cell and "wells escaped: learner 1.25, frozen twin 0.00" in cell
    assert eras.TWIN_TOO not in cell
    section = "\n".join(verdict_section(HILLS, results, quick=True))
    assert "- Verdict: **reproduced**; the frozen twin does not (not reproduced)" in section
    assert "0/4 seeds left their first well" in section  # the twin's own numbers


def test_a_claim_the_frozen_twin_meets_too_says_it_is_not_evidence_of_learning() -> None:
    results = hills([1, 2, 1, 1], [1, 1, 1, 1])
    cell = hills_row(results).split("|")[2]
    assert "frozen twin 1.00" in cell and eras.TWIN_TOO in cell
    section = "\n".join(verdict_section(HILLS, results, quick=True))
    assert f"- Verdict: **reproduced**; {eras.TWIN_TOO} (wells escaped: learner 1.25, " in section


def straightness_runs(key: str, ratios: list[float]) -> list[CaseResult]:
    """Runs whose windows of 1,000 d of path have the given net/path each (one per seed)."""
    return [
        run(key, s, emergence_time_s=5.0, tortuosity={"1000": [r, r]}, path_length=3000.0)
        for s, r in enumerate(ratios)
    ]


def test_the_fig4_cell_compares_net_path_at_the_figure_s_scale_with_the_twin_s() -> None:
    ir, axis = (eras.case_key(ERA, RULE, k) for k in ("free_ir", "free_axis"))
    results: Results = {
        ir: straightness_runs(ir, [0.8, 0.82, 0.84, 0.86, 0.88]),
        axis: straightness_runs(axis, [0.3, 0.32, 0.34, 0.36, 0.38]),
        eras.twin_key(ir): straightness_runs(eras.twin_key(ir), [0.5] * 5),
        eras.twin_key(axis): straightness_runs(eras.twin_key(axis), [0.5] * 5),
    }
    verdict, cell, numbers = eras.judgement(results, FREE_IR, ERA, RULE)
    assert verdict == "reproduced"
    assert "mean net/path at the figure's scale 0.84 vs 0.34, p 0.008" in cell
    assert "p 0.008); frozen twin 0.50" in cell
    assert "frozen twin (same seeds, learning frozen): not reproduced" in numbers


def test_high_velocity_holds_only_above_the_frozen_twin() -> None:
    results: Results = {}
    for experiment in ("free_axis", "free_ir"):
        key = eras.case_key(ERA, RULE, experiment)
        results[key] = [run(key, s, mean_speed=3.0 + 0.1 * s, **MOVED) for s in range(5)]
        twin = eras.twin_key(key)
        results[twin] = [run(twin, s, mean_speed=1.1 + 0.01 * s) for s in range(5)]
    rows = [line for line in speed_section(results) if line.startswith("| paper's rule, today's")]
    assert len(rows) == 2 and all(r.endswith("| holds |") for r in rows)
    assert "| 3.20 | 1.12 | 0.008 | 1.00" in rows[0]
    for experiment in ("free_axis", "free_ir"):  # twins as fast: high velocity, not learning's
        twin = eras.twin_key(eras.case_key(ERA, RULE, experiment))
        results[twin] = [run(twin, s, mean_speed=3.0 + 0.1 * s) for s in range(5)]
    rows = [line for line in speed_section(results) if line.startswith("| paper's rule, today's")]
    assert all(r.endswith("| fails: not faster than the frozen twin at p < 0.05 |") for r in rows)


def test_the_survival_curves_censor_seeds_that_never_emerged_and_are_drawn(
    tmp_path: Path,
) -> None:
    key = eras.case_key(ERA, RULE, "free_axis")
    times = [10.0, 20.0, None, 40.0]
    results: Results = {
        key: [run(key, s, emergence_time_s=t, feedback_time_s=None) for s, t in enumerate(times)]
    }
    curve = survival(results[key], "emergence_time_s")
    assert (curve.events, curve.censored) == (3, 1)
    assert curve.at(15.0) == 0.75 and curve.at(45.0) == 0.25  # 3/4, x 2/3 at 20 s, x 1/2 at 40
    lines = survival_section(results, tmp_path)
    assert (tmp_path / FIGURE).stat().st_size > 10_000
    row = next(line for line in lines if line.startswith("| paper's rule, today's sphere"))
    assert row == "| paper's rule, today's sphere | 3/4, 20.0 | 0/4, not reached |"


def test_the_studies_and_the_family_show_each_case_beside_its_frozen_twin(
    tmp_path: Path,
) -> None:
    study = STUDIES[0]
    results: Results = {}
    for variant in study.variants:
        for sensors in study.sensors:
            key = study.case_key(variant, sensors)
            results[key] = [run(key, s, longest_lap_run=4.0 + s) for s in range(3)]
            results[eras.twin_key(key)] = [run(key, s, longest_lap_run=0.5) for s in range(3)]
    lines = study_section(study, results)
    row = next(line for line in lines if line.startswith(f"| {study.variants[0].label} | 5.00"))
    assert "| 0.50 ± 0.00 | 0.50 ± 0.00 |" in row  # both sensors' twins
    assert any(
        line.startswith(f"| {study.variants[0].label} | ir, frozen twin | 0.50") for line in lines
    )

    results = {}
    for scene, sensors in family.WORLDS:
        for rule in family.RULE_NAMES:
            key = family.case_key(scene, rule, sensors)
            results[key] = [run(key, s, mean_speed=3.0) for s in range(2)]
            results[eras.twin_key(key)] = [run(key, s, mean_speed=1.1) for s in range(2)]
    lines = family.family_section(results, tmp_path, quick=True)
    assert "| plane (axis) | sox, frozen twin | never | 1.10 ± 0.00 |" in "\n".join(lines)
    assert {f.name for f in tmp_path.iterdir()} >= {"family_plane.png", "family_hills.png"}


def test_an_extra_row_is_judged_beside_its_own_frozen_twin() -> None:
    row = next(e for e in EXTRA_EXPERIMENTS if e.key.startswith("hills_axis+"))
    results: Results = {
        row.key: [run(row.key, s, wells_escaped=2) for s in range(4)],
        eras.twin_key(row.key): [run(row.key, s, wells_escaped=0) for s in range(4)],
    }
    lines = [line for line in extra_rows(HILLS, results) if line.startswith("- Extra row")]
    assert len(lines) == 1
    assert (
        "**reproduced**; the frozen twin does not (not reproduced): a result of learning"
        in lines[0]
    )
    assert "frozen twin: not reproduced; wells escaped 0.0" in lines[0]


def test_a_mode_the_frozen_twin_shows_too_is_not_called_learning_s() -> None:
    modes = {"one_axis_share": 0.3, "two_axis_share": 0.3, "three_axis_share": 0.2,
             "jump_count": 2, "jump_heights": [0.1, 0.2], "wandering_share": 0.1,
             "axis_switch_rate": 0.1}  # fmt: skip
    results: Results = {}
    for experiment in ("free_axis", "free_ir"):
        key = eras.case_key(ERA, RULE, experiment)
        results[key] = [run(key, s, **modes) for s in range(2)]
        results[eras.twin_key(key)] = [run(key, s, **modes) for s in range(2)]
    lines = modes_section(results)
    rows = [line for line in lines if line.startswith("| paper's rule, today's sphere")]
    assert len(rows) == 2 and all(r.endswith(f"| holds; {eras.TWIN_TOO} |") for r in rows)
    assert "0.30, 0.20, 20.0 |" in rows[0]  # the twin's one axis, equal footing, jumps
    assert "today's sphere (axis) (the frozen twin too)" in lines[-2]
    for experiment in ("free_axis", "free_ir"):  # the twin rolls about one axis only
        twin = eras.twin_key(eras.case_key(ERA, RULE, experiment))
        alone = modes | {"one_axis_share": 1.0, "three_axis_share": 0.0}
        results[twin] = [run(twin, s, **alone) for s in range(2)]
    rows = [line for line in modes_section(results) if line.startswith("| paper's rule, today's")]
    assert all(r.endswith("| holds; the frozen twin does not |") for r in rows)
