"""A claim judged once: the report's first table and its verdicts say the same of it."""

from __future__ import annotations

import numpy as np

from letitroll.experiments.eras import case_key, conditions, matrix_section, own_condition
from letitroll.experiments.paper import EXPERIMENTS
from letitroll.experiments.report import verdict_section
from letitroll.experiments.results import CaseResult, Results


def hills_runs(key: str, escaped: list[int]) -> list[CaseResult]:
    t = np.linspace(0.0, 60.0, 13)
    position = np.zeros((len(t), 3))
    return [
        CaseResult(key, seed, {"wells_escaped": n, "seconds": 60.0}, t, position, 0 * t)
        for seed, n in enumerate(escaped)
    ]


def test_the_hills_verdict_is_the_first_table_s_judgement() -> None:
    """`reproduce --quick` read "holds" for the hills in the first table and "not reproduced"
    in its verdict: two judges of two sets of runs under one condition."""
    hills = next(e for e in EXPERIMENTS if e.key == "hills_axis")
    era, controller = conditions()[0]  # today's sphere with the paper's rule: the hills' own
    table_key = case_key(era, controller, hills.key)
    results: Results = {
        hills.key: hills_runs(hills.key, [0, 0, 1, 0, 0]),  # 1 of 5 left its well: fails
        table_key: hills_runs(table_key, [1, 2]),  # both left theirs: holds
    }
    table = matrix_section(results, (hills,))
    row = next(line for line in table if line.startswith(f"| {hills.figure}: {hills.title}"))
    assert row.split("|")[2].strip().startswith("holds [lpzrobots, homeokinetic eps_C 0.03")
    section = "\n".join(verdict_section(hills, results, quick=True))
    assert "- Verdict: **reproduced**" in section, section
    assert "2/2 seeds left their first well" in section  # the judged runs' own numbers
    assert "1/5 seeds left their first well" in section  # the figures' runs, named as such


def test_without_the_first_table_the_verdict_judges_the_experiment_s_runs() -> None:
    hills = next(e for e in EXPERIMENTS if e.key == "hills_axis")
    results: Results = {hills.key: hills_runs(hills.key, [0, 0, 1, 0, 0])}
    section = "\n".join(verdict_section(hills, results, quick=True))
    assert "- Verdict: **not reproduced**" in section


def test_a_claim_s_own_condition_is_the_column_that_runs_its_settings() -> None:
    """Every claim's headline runs the one parameter set (the paper's rule at its defaults,
    paper.HEADLINE_SETTINGS): its verdict is the first column's, today's sphere with the
    paper's rule; the experiments' own rates are extra rows, not another column."""
    by_key = {e.key: own_condition(e) for e in EXPERIMENTS}
    assert set(by_key.values()) == {conditions()[0]} == {("lpzrobots", "homeokinetic")}
