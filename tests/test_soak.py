"""A short `bench --soak`: the lab at full speed with several reading viewers and one that
never reads, on 127.0.0.1 and bounded in time. The 30-minute figure is a benchmark."""

from __future__ import annotations

import json
import subprocess
import sys


def test_a_short_soak_keeps_every_viewer_served_without_errors(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "letitroll.cli", "bench", "--soak", "0.25", "--clients", "3"],
        cwd=tmp_path, capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["errors"] == 0, result.stderr
    assert report["min_updates_per_second"] > 0  # every viewer kept being served
    assert report["longest_gap_s"] <= 2.0  # a stall, on any machine: poses go at ~30 Hz
    assert report["simulated_seconds"] > 0
    assert report["rss_end_mb"] - report["rss_start_mb"] < 50.0


def test_soak_refuses_a_bad_duration(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "letitroll.cli", "bench", "--soak", "-1"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
