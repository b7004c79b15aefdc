"""`letitroll reproduce --quick` end to end: runs, figures, report."""

import subprocess
import sys

from core.experiments.reproduce import EXPERIMENTS


def test_quick_reproduction_writes_report_and_figures(tmp_path):
    out = tmp_path / "repro"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "core.cli",
            "reproduce",
            "--quick",
            "--seeds",
            "2",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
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
