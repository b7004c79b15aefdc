"""What runs return (CaseResult) and the numbers over seeds that judges and the report read."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class CaseResult:
    """What one run returns to the parent process: its summary and a thinned trajectory."""

    experiment: str
    seed: int
    summary: dict[str, Any]
    t: np.ndarray
    position: np.ndarray  # (T, 3) of the first sphere
    max_eigenvalue: np.ndarray  # (T,) largest |eigenvalue| of R = C A


Results = dict[str, list[CaseResult]]  # every experiment's runs by key, seeds in order
Verdict = tuple[str, str]  # (verdict, our numbers in words)


@dataclass(frozen=True)
class Outcome:
    """One experiment after its runs: what its figures draw from."""

    title: str
    scene: str
    seconds: float  # simulated seconds per seed
    runs: list[CaseResult]
    results: Results  # every experiment's runs, for figures that compare two


def values(runs: list[CaseResult], key: str) -> np.ndarray:
    """One summary metric over the seeds (None as NaN)."""
    return np.array([np.nan if r.summary.get(key) is None else r.summary[key] for r in runs])


def spread(runs: list[CaseResult], key: str, digits: int = 2) -> str:
    """'mean ± std (min-max)' of a metric over the seeds."""
    v = values(runs, key)
    if np.isnan(v).all():
        return "never"
    finite = v[~np.isnan(v)]
    never = f", never in {np.isnan(v).sum()}" if np.isnan(v).any() else ""
    return (
        f"{finite.mean():.{digits}f} ± {finite.std():.{digits}f} "
        f"({finite.min():.{digits}f} to {finite.max():.{digits}f}{never})"
    )
