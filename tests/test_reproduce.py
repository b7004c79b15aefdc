"""`letitroll reproduce --quick` end to end: runs, figures, report; and the declarations."""

from __future__ import annotations

import pickle
import subprocess
from collections.abc import Callable
from functools import partial
from pathlib import Path

import pytest

from letitroll.experiments.paper import EXPERIMENTS

Cli = Callable[..., subprocess.CompletedProcess[str]]


@pytest.mark.slow
def test_quick_reproduction_writes_report_and_figures(letitroll: Cli, tmp_path: Path) -> None:
    out = tmp_path / "repro"
    result = letitroll("reproduce", "--quick", "--seeds", "2", "--out", str(out), timeout=600)
    assert result.returncode == 0, result.stderr
    report = (out / "report.md").read_text()
    for experiment in EXPERIMENTS:
        assert experiment.title in report
    assert report.count("- Verdict: **") == len(EXPERIMENTS)
    assert "## The family of rules" in report
    for rule in ("homeokinetic", "invertmotornstep", "sox", "dep"):
        assert f"| corridor (ir) | {rule} |" in report and f"| hills (axis) | {rule} |" in report
    for world in ("plane", "basin", "corridor", "hills"):
        assert (out / f"family_{world}.png").exists()
    figures = sorted(out.glob("*.png"))
    assert len(figures) >= 10
    for figure in figures:
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert figure.stat().st_size > 10_000, f"{figure.name} looks empty"
        assert f"({figure.name})" in report


def test_experiment_settings_build_valid_configs():
    for experiment in EXPERIMENTS:
        config = experiment.config(seed=3)
        assert config.seed == 3 and config.scene == experiment.scene
        assert config.sensors.kind == experiment.sensors


def test_experiments_are_declared_once_and_consistently():
    keys = [e.key for e in EXPERIMENTS]
    assert len(set(keys)) == len(keys)
    names = [name for e in EXPERIMENTS for name, _ in e.figures]
    assert len(set(names)) == len(names)
    for experiment in EXPERIMENTS:  # a judge or figure comparing two names an existing one
        for function in (experiment.judge, *(draw for _, draw in experiment.figures)):
            if isinstance(function, partial) and "other" in function.keywords:
                assert function.keywords["other"] in keys


def test_experiments_pickle_for_worker_processes():
    for experiment in EXPERIMENTS:
        copy = pickle.loads(pickle.dumps(experiment))
        assert copy.key == experiment.key and copy.settings == experiment.settings
        assert [name for name, _ in copy.figures] == [name for name, _ in experiment.figures]


def test_study_verdict_says_where_ours_and_lpzrobots_agree():
    from letitroll.experiments.results import CaseResult
    from letitroll.experiments.studies import STUDIES, Variant, study_section

    study = STUDIES[0].model_copy(
        update={
            "variants": (
                Variant(label="agrees", settings={}, reference={"ir": 10.0, "axis": 5.0}),
                Variant(label="differs", settings={}, reference={"ir": 9.0, "axis": 9.5}),
            )
        }
    )
    runs = {"ir": [6.0, 7.0, 8.0, 9.0], "axis": [1.0, 2.0, 2.5, 3.0]}  # IR ahead in both
    results = {
        study.case_key(variant, sensors): [
            CaseResult(study.key, seed, {study.metric: v, "seconds": 60.0}, *([None] * 3))
            for seed, v in enumerate(laps)
        ]
        for variant in study.variants
        for sensors, laps in runs.items()
    }
    text = "\n".join(study_section(study, results))
    assert (
        "IR leads or trails as in LpzRobots for 1 of 2 settings measured there; not for differs"
        in text
    )
    assert "| agrees | 7.50 ± 1.12 | 2.12 ± 0.74 | 3.53 |" in text
