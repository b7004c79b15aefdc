"""The report's statistics against values known by hand or from the textbooks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from letitroll.experiments import statistics


def test_mann_whitney_is_exact_for_small_samples() -> None:
    """Three against three, fully separated: 2 of the C(6, 3) = 20 orderings are as extreme."""
    assert statistics.mann_whitney_p([1, 2, 3], [4, 5, 6]) == pytest.approx(2 / 20)
    # four against four, separated: 2 / C(8, 4) = 2 / 70
    assert statistics.mann_whitney_p([1, 2, 3, 4], [5, 6, 7, 8]) == pytest.approx(2 / 70)
    # one swap (U = 1): orderings with U <= 1 are 2 of 70 per tail
    assert statistics.mann_whitney_p([1, 2, 3, 5], [4, 6, 7, 8]) == pytest.approx(4 / 70)


def test_mann_whitney_edge_cases() -> None:
    assert math.isnan(statistics.mann_whitney_p([], [1.0, 2.0]))
    assert math.isnan(statistics.mann_whitney_p([math.nan], [1.0]))
    assert statistics.mann_whitney_p([1.0, 1.0], [1.0, 1.0, 1.0]) == 1.0
    assert statistics.mann_whitney_p([1, 2, math.nan], [4, 5, 6]) == pytest.approx(2 / 10)


def test_cliffs_delta_counts_pairs() -> None:
    assert statistics.cliffs_delta(np.array([4.0, 5.0]), np.array([1.0, 2.0])) == 1.0
    assert statistics.cliffs_delta(np.array([1.0, 2.0]), np.array([4.0, 5.0])) == -1.0
    # pairs (a, b): (1,1) tie, (1,3) <, (3,1) >, (3,3) tie, (5,1) >, (5,3) >: (3 - 1) / 6
    delta = statistics.cliffs_delta(np.array([1.0, 3.0, 5.0]), np.array([1.0, 3.0]))
    assert delta == pytest.approx(2 / 6)


def test_compare_gives_seeded_intervals_around_the_estimates() -> None:
    rng = np.random.default_rng(5)
    a, b = rng.normal(2.0, 0.5, 10), rng.normal(0.0, 0.5, 10)
    first, again = statistics.compare(a, b), statistics.compare(a, b)
    assert first == again  # seeded: the same intervals every time
    assert first.delta == 1.0 and first.p < 0.001
    low, high = first.median_difference_ci
    assert low <= first.median_difference <= high and low > 0
    assert first.delta_ci[0] > 0
    text = first.words()
    assert text.startswith("p < 0.001; Cliff's delta 1.00") and "median difference" in text
    alike = statistics.compare(rng.normal(0, 1, 10), rng.normal(0, 1, 10))
    assert alike.delta_ci[0] < 0 < alike.delta_ci[1]
    small = statistics.compare([1.0], [2.0, 3.0])
    assert all(math.isnan(v) for v in small.delta_ci)


def test_kaplan_meier_against_the_hand_computed_curve() -> None:
    """Events at 2 and 4, seeds without one ended at 3 and 5: S(2) = 3/4, then one seed
    leaves unseen at 3, so S(4) = 3/4 * 1/2 = 3/8; the median is 4."""
    curve = statistics.kaplan_meier([2.0, None, 4.0, math.nan], [10.0, 3.0, 10.0, 5.0])
    np.testing.assert_allclose(curve.times, [2.0, 3.0, 4.0, 5.0])  # censoring times kept
    np.testing.assert_allclose(curve.surviving, [0.75, 0.75, 0.375, 0.375])
    assert curve.median == 4.0 and curve.events == 2 and curve.censored == 2
    assert curve.at(1.0) == 1.0 and curve.at(3.0) == 0.75 and curve.at(9.0) == 0.375
    assert np.all(curve.low <= curve.surviving) and np.all(curve.surviving <= curve.high)


def test_kaplan_meier_without_censoring_is_the_empirical_survival() -> None:
    curve = statistics.kaplan_meier([5.0, 1.0, 3.0, 2.0], 10.0)
    np.testing.assert_allclose(curve.surviving, [0.75, 0.5, 0.25, 0.0])
    assert curve.median == 2.0
    never = statistics.kaplan_meier([None, None], 60.0)
    assert never.median is None and never.censored == 2 and never.at(59.0) == 1.0
    with pytest.raises(ValueError):
        statistics.kaplan_meier([70.0], 60.0)
