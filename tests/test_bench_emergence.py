"""`letitroll bench`'s emergence check: ours by the new definition (against each seed's
frozen twin) and by the earlier one, LpzRobots' stored numbers by the earlier one only,
every key naming its definition."""

from __future__ import annotations

import numpy as np
import pytest

from letitroll.core import metrics
from letitroll.experiments import benchmark, lpz_measured


def test_the_emergence_check_judges_ours_against_the_twin_and_labels_each_definition(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(benchmark, "EMERGENCE_SECONDS", 30.0)
    report = benchmark.emergence_check(1)
    assert "frozen twin" in report["emergence_definition"]
    assert "5 s windows" in report["emergence_earlier_definition"]
    assert report["emergence_lpz_measured_definition"].startswith("earlier")
    (threshold,) = report["emergence_twin_thresholds_dps"]
    assert threshold >= metrics.EMERGENCE_SPEED  # the twin's 99th percentile, at least 0.3
    assert len(report["emergence_times_s"]) == len(report["feedback_times_s"]) == 1
    assert len(report["emergence_earlier_definition_times_s"]) == 1
    # LpzRobots' stored numbers stay what they were measured as, by the earlier definition
    theirs = [t for t in lpz_measured.emergence_times().values() if t is not None]
    assert report["emergence_lpz_measured_median_s"] == round(float(np.median(theirs)), 2)
