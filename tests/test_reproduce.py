"""`letitroll reproduce --quick` end to end: runs, figures, report."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

from core.experiments.reproduce import EXPERIMENTS

Cli = Callable[..., subprocess.CompletedProcess[str]]


def test_quick_reproduction_writes_report_and_figures(letitroll: Cli, tmp_path: Path) -> None:
    out = tmp_path / "repro"
    result = letitroll("reproduce", "--quick", "--seeds", "2", "--out", str(out), timeout=600)
    assert result.returncode == 0, result.stderr
    report = (out / "report.md").read_text()
    for experiment in EXPERIMENTS:
        assert experiment.title in report
    assert report.count("- Verdict: **") == len(EXPERIMENTS)
    figures = sorted(out.glob("*.png"))
    assert len(figures) >= 6
    for figure in figures:
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert figure.stat().st_size > 10_000, f"{figure.name} looks empty"
        assert f"({figure.name})" in report


def test_experiment_settings_build_valid_configs():
    for experiment in EXPERIMENTS:
        config = experiment.config(seed=3)
        assert config.seed == 3 and config.scene == experiment.scene
        assert config.sensors.kind == experiment.sensors
