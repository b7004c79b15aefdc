"""The report's statistics, from the field's library (scipy.stats), not written by hand.

- ``mann_whitney_p``: the two-sided Mann-Whitney U test, exact for small samples without
  ties (scipy's ``method="auto"``: exact below 8 values a side, the normal approximation
  with tie correction otherwise);
- ``compare``: that p with effect sizes and their bootstrap confidence intervals (Cliff's
  delta, which equals the rank-biserial correlation of U, and the difference of medians),
  seeded so the report is the same at every run;
- ``kaplan_meier``: the survival curve of a time over seeds (for instance the time until
  rolling emerges), a seed in which it never happened censored at the end of its run.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

BOOTSTRAP_SEED = 20070101  # any fixed number: the intervals do not change between reports
BOOTSTRAP_RESAMPLES = 9999
CONFIDENCE = 0.95


def _finite(values: Sequence[float] | Array) -> Array:
    array = np.asarray(values, dtype=np.float64).ravel()
    return array[np.isfinite(array)]


def mann_whitney_p(a: Sequence[float] | Array, b: Sequence[float] | Array) -> float:
    """Two-sided p of the Mann-Whitney U test between the finite values of ``a`` and ``b``
    (scipy.stats.mannwhitneyu, method "auto": exact for small samples); NaN when a side has
    none, 1 when every value is the same."""
    a, b = _finite(a), _finite(b)
    if not len(a) or not len(b):
        return math.nan
    pooled = np.concatenate([a, b])
    if np.all(pooled == pooled[0]):
        return 1.0
    from scipy import stats  # on first use: scipy.stats costs ~1.5 s, and the lab imports this

    return float(stats.mannwhitneyu(a, b, alternative="two-sided", method="auto").pvalue)


def describe_p(p: float) -> str:
    """A p value as the report prints it."""
    return "n/a" if math.isnan(p) else ("< 0.001" if p < 0.001 else f"{p:.3f}")


def cliffs_delta(a: Array, b: Array, axis: int = -1) -> Array | float:
    """P(a > b) - P(a < b) over all pairs, in [-1, 1] (the rank-biserial correlation of
    Mann-Whitney's U): 1 when every value of ``a`` exceeds every value of ``b``. Vectorised
    along ``axis`` for the bootstrap."""
    a, b = np.moveaxis(np.asarray(a), axis, -1), np.moveaxis(np.asarray(b), axis, -1)
    signs = np.sign(a[..., :, None] - b[..., None, :])
    return signs.mean(axis=(-2, -1))


def median_difference(a: Array, b: Array, axis: int = -1) -> Array | float:
    """median(a) - median(b), vectorised along ``axis`` for the bootstrap."""
    return np.median(a, axis=axis) - np.median(b, axis=axis)


@dataclass(frozen=True)
class Comparison:
    """Two samples compared: the p of Mann-Whitney's U and two effect sizes, each with its
    bootstrap confidence interval (NaN where a side has fewer than two values)."""

    n_a: int
    n_b: int
    p: float
    delta: float  # Cliff's delta, a over b
    delta_ci: tuple[float, float]
    median_difference: float  # median(a) - median(b)
    median_difference_ci: tuple[float, float]

    def words(self, digits: int = 2) -> str:
        """'p 0.012; Cliff's delta 0.64 [0.30, 0.90]; median difference 1.20 [0.40, 2.00]'."""

        def interval(ci: tuple[float, float]) -> str:
            if any(math.isnan(v) for v in ci):
                return ""
            return f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"

        return (
            f"p {describe_p(self.p)}; Cliff's delta {self.delta:.2f}{interval(self.delta_ci)}; "
            f"median difference {self.median_difference:.{digits}f}"
            f"{interval(self.median_difference_ci)}"
        )


def effect_cell(value: float, ci: tuple[float, float], digits: int = 2) -> str:
    """'0.64 [0.30, 0.90]' for a table cell; '-' for no value."""
    if math.isnan(value):
        return "-"
    if any(math.isnan(v) for v in ci):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def bootstrap_interval(
    a: Array, b: Array, statistic, seed: int = BOOTSTRAP_SEED
) -> tuple[float, float]:
    """The two-sided CONFIDENCE percentile interval of ``statistic(a, b, axis)`` over
    independent resamples of each side (scipy.stats.bootstrap, seeded); NaN with fewer than
    two values a side or when every resample gives the same value."""
    if len(a) < 2 or len(b) < 2:
        return math.nan, math.nan
    from scipy import stats

    result = stats.bootstrap(
        (a, b),
        statistic,
        n_resamples=BOOTSTRAP_RESAMPLES,
        vectorized=True,
        paired=False,
        confidence_level=CONFIDENCE,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    low, high = result.confidence_interval
    return float(low), float(high)


def compare(
    a: Sequence[float] | Array, b: Sequence[float] | Array, seed: int = BOOTSTRAP_SEED
) -> Comparison:
    """Mann-Whitney's p, Cliff's delta and the difference of medians of the finite values of
    ``a`` against ``b``, with seeded bootstrap intervals."""
    a, b = _finite(a), _finite(b)
    if not len(a) or not len(b):
        nan2 = (math.nan, math.nan)
        return Comparison(len(a), len(b), math.nan, math.nan, nan2, math.nan, nan2)
    return Comparison(
        n_a=len(a),
        n_b=len(b),
        p=mann_whitney_p(a, b),
        delta=float(cliffs_delta(a, b)),
        delta_ci=bootstrap_interval(a, b, cliffs_delta, seed),
        median_difference=float(median_difference(a, b)),
        median_difference_ci=bootstrap_interval(a, b, median_difference, seed),
    )


@dataclass(frozen=True)
class Survival:
    """A Kaplan-Meier curve: ``surviving[k]`` is the estimated probability that the event has
    not happened by ``times[k]`` (just after it), with a pointwise CONFIDENCE interval
    (``low``, ``high``); ``median`` is the first time the curve reaches 0.5 or below (None
    when it never does); ``events`` and ``censored`` count the seeds of each kind."""

    times: Array
    surviving: Array
    low: Array
    high: Array
    median: float | None
    events: int
    censored: int

    def at(self, time: float) -> float:
        """The probability that the event has not happened by ``time``."""
        passed = np.searchsorted(self.times, time, side="right")
        return 1.0 if passed == 0 else float(self.surviving[passed - 1])


def kaplan_meier(
    event_times: Sequence[float | None], observed_until: float | Sequence[float]
) -> Survival:
    """The Kaplan-Meier survival curve of a time over seeds (scipy.stats.ecdf on
    scipy.stats.CensoredData).

    ``event_times[i]``: when the event (for instance the emergence of rolling) happened in
    seed i, or None / NaN when it did not happen before that seed's run ended;
    ``observed_until``: each seed's end of observation (its run's length in the same units),
    or one number for all. A seed without the event is right-censored at its end, so a run
    that stopped early lowers the curve's confidence instead of counting as "never". Times
    after a seed's own end are an error."""
    count = len(event_times)
    ends = np.broadcast_to(np.asarray(observed_until, dtype=np.float64), (count,))
    raw = np.array([math.nan if t is None else float(t) for t in event_times], dtype=np.float64)
    happened = np.isfinite(raw)
    if np.any(raw[happened] > ends[happened]):
        raise ValueError("an event time lies after the end of its seed's run")
    if not count:
        empty = np.zeros(0)
        return Survival(empty, empty, empty, empty, None, 0, 0)
    if not happened.any():  # nothing to estimate: every seed survives to its end
        end = np.array([ends.max()])
        return Survival(end, np.ones(1), np.ones(1), np.ones(1), None, 0, count)
    from scipy import stats

    data = stats.CensoredData(uncensored=raw[happened], right=ends[~happened])
    curve = stats.ecdf(data).sf
    times = np.asarray(curve.quantiles, dtype=np.float64)
    surviving = np.asarray(curve.probabilities, dtype=np.float64)
    with warnings.catch_warnings():  # undefined where the curve reaches 0: taken as 0..1
        warnings.simplefilter("ignore", RuntimeWarning)
        interval = curve.confidence_interval(CONFIDENCE)
    low = np.nan_to_num(np.asarray(interval.low.probabilities, dtype=np.float64), nan=0.0)
    high = np.nan_to_num(np.asarray(interval.high.probabilities, dtype=np.float64), nan=1.0)
    reached = np.flatnonzero(surviving <= 0.5)
    median = float(times[reached[0]]) if len(reached) else None
    return Survival(
        times, surviving, low, high, median, int(happened.sum()), int((~happened).sum())
    )
