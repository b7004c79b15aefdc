"""``letitroll reproduce``: the paper's experiments over several seeds, in parallel.

Every experiment's settings live in one ``Experiment`` model below. Each run is a plain
headless session; the figures and the report are drawn from what the runs return.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from core import metrics
from core.config import SensorKind, SessionConfig
from core.experiments.headless_run import summarise
from core.experiments.parallel import process_pool
from core.loop.session import Session


class Experiment(BaseModel):
    """One experiment of the paper: world, sensors, duration, settings and the claim."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    key: str
    figure: str
    title: str
    scene: str
    sensors: SensorKind
    seconds: float = Field(gt=0)
    quick_seconds: float = Field(gt=0)
    claim: str
    settings: dict[str, Any] = Field(
        default_factory=dict, description="SessionConfig values on top of the defaults."
    )
    tried: str = Field("", description="What else was tried for this claim, and what it gave.")

    def config(self, seed: int) -> SessionConfig:
        """The session config of this experiment for ``seed``."""
        base = SessionConfig(scene=self.scene, seed=seed).model_dump()
        base["sensors"]["kind"] = self.sensors
        for key, value in self.settings.items():
            if isinstance(value, dict):
                base[key] |= value
            else:
                base[key] = value
        return SessionConfig.model_validate(base)


# The controller at 50 Hz in the corridor, for both kinds of sensor: at 100 Hz the sphere mostly
# pressed against a wall (longest run of laps 1.0 +- 0.2 with IR over three seeds, 20 min),
# at 50 Hz it went round (2.5 +- 2.2 with IR over five seeds, see the report).
CORRIDOR_SETTINGS: dict[str, Any] = {"control_every": 2}
# A faster world model in free space: with eps_A 0.1 long runs drift from rolling into
# dithering; with 0.5 five 200 min runs kept rolling with straight passages (see the report).
FREE_SPACE_SETTINGS: dict[str, Any] = {"controller": {"eps_a": 0.5}}

EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        key="free_axis",
        figure="Fig. 2",
        title="Free space, axis sensors",
        scene="plane",
        sensors="axis",
        seconds=200 * 60.0,
        quick_seconds=90.0,
        claim="Rolling emerges from 'do nothing, know nothing'; the trajectories show passages "
        "of straight rolling as well as curvy behaviour.",
        tried="Over 3 to 5 seeds of 20 to 200 min: regularization 1e-3 / 3e-3 / 1e-2 / 5e-2, "
        "eps_A 0.03 / 0.1 / 0.3 / 0.5, eps_C 0.1 / 0.03, C/H update clip 0.0005 to 0.003, "
        "controller at 100 / 50 / 25 Hz. With the defaults (eps_A 0.1) long straight runs come "
        "mostly in the first minutes, then the sphere curves or dithers (rolling share 0.53, "
        "1 to 4% of stretches straight over 200 min). A larger regularization keeps it rolling "
        "but delays emergence (300 to 1100 s at 5e-2). A faster world model (eps_A 0.5) keeps it "
        "rolling with straight passages (16 to 23% of stretches) and is used here; its "
        "emergence is less regular (0 to 90 s).",
        settings=FREE_SPACE_SETTINGS,
    ),
    Experiment(
        key="basin_axis",
        figure="Fig. 3",
        title="Basin, axis sensors",
        scene="basin",
        sensors="axis",
        seconds=4 * 60.0,
        quick_seconds=90.0,
        claim="After noise-driven random movement the sphere starts rolling, first crossing "
        "the bottom of the basin, later repeatedly circling at a roughly constant height.",
        tried="eps_C 0.1 / 0.03 with eps_A 0.1 / 0.03, regularization 1e-3 / 3e-3, controller at "
        "100 / 50 / 25 Hz: circling share 0.18 (defaults), 0.50 (eps_C 0.03), 0.15 (3e-3). The "
        "circles are at radius 2.5 to 3 (height about 0.15), where the bowl is gentle.",
        # A slower controller lets the rolling mode settle on the bowl's slope: the circling
        # share over five seeds was 0.18 at the default eps_C 0.1 and 0.50 at 0.03.
        settings={"controller": {"eps_c": 0.03}},
    ),
    Experiment(
        key="free_ir",
        figure="Fig. 4",
        title="Free space, IR sensors",
        scene="plane",
        sensors="ir",
        seconds=60 * 60.0,
        quick_seconds=90.0,
        claim="Rolling emerges with IR sensors too; the sphere rolls straighter than with "
        "axis sensors.",
        tried="Noise 0.02 / 0.05, regularization 1e-3 / 1e-2, eps_A 0.03 / 0.1 / 0.5, eps_C 0.1 / "
        "0.03, controller at 100 / 50 / 25 Hz, and counting only stretches that rolled 3, 10 or "
        "20 diameters: IR straightness stayed 0.15 to 0.4 against 0.5 to 0.9 for axis sensors. "
        "The IR sphere rolls fast in tight curves. Same settings as Fig. 2, for a fair match.",
        settings=FREE_SPACE_SETTINGS,
    ),
    Experiment(
        key="corridor_axis",
        figure="Fig. 5 (top)",
        title="Circular corridor, axis sensors",
        scene="corridor",
        sensors="axis",
        seconds=20 * 60.0,
        quick_seconds=90.0,
        claim="With axis sensors the sphere is much less successful at going round.",
        tried="Controller at 100 / 50 / 25 Hz, eps_C 0.1 / 0.03, noise 0.05 / 0.1, wall friction "
        "1 / 0.2, regularization 1e-3 / 3e-3. At 100 Hz both kinds mostly pressed against a wall; "
        "with regularization 3e-3 an axis-sensor sphere found a mode going round 30 times.",
        settings=CORRIDOR_SETTINGS,
    ),
    Experiment(
        key="corridor_ir",
        figure="Fig. 5 (bottom)",
        title="Circular corridor, IR sensors",
        scene="corridor",
        sensors="ir",
        seconds=20 * 60.0,
        quick_seconds=90.0,
        claim="With IR sensors the sphere follows the corridor, passing several rounds in a "
        "row smoothly.",
        tried="As for the axis sensors; noise 0.1 gave the IR sphere slightly longer runs of "
        "laps (3.3 against 2.8 on average) but made the axis-sensor comparison noisier.",
        settings=CORRIDOR_SETTINGS,
    ),
    Experiment(
        key="hills_axis",
        figure="Abstract",
        title="Hilly landscape, axis sensors",
        scene="hills",
        sensors="axis",
        seconds=10 * 60.0,
        quick_seconds=90.0,
        claim="In a hilly landscape the sphere is capable of maneuvering out of the wells.",
        tried="Wells 0.7 deep from saddle to bottom (slopes up to 12 degrees) held the sphere "
        "for minutes; at 0.4 deep (7 degrees, what the masses can climb) it travels between wells.",
    ),
)


@dataclass
class CaseResult:
    """What one run returns to the parent process: its summary and a thinned trajectory."""

    experiment: str
    seed: int
    summary: dict[str, Any]
    t: np.ndarray
    position: np.ndarray  # (T, 3) of the first sphere
    max_eigenvalue: np.ndarray  # (T,) largest |eigenvalue| of R = C A


FIGURE_RATE = 5.0  # trajectory rows per simulated second kept for the figures


def run_case(experiment: Experiment, seed: int, quick: bool) -> CaseResult:
    """Run one experiment for one seed headless (in a worker process)."""
    seconds = experiment.quick_seconds if quick else experiment.seconds
    session = Session(experiment.config(seed))
    trajectory = session.run(seconds)
    summary = summarise(session, trajectory, seconds)
    step = max(1, round(session.config.record_hz / FIGURE_RATE))
    rows = slice(None, None, step)
    eigen = np.abs(np.linalg.eigvals(trajectory.response[rows, 0])).max(axis=1)
    xy = trajectory.position[:, 0, :2]
    ratios = metrics.straightness(trajectory.t, xy)
    summary["straightness"] = float(ratios.mean()) if len(ratios) else None
    summary["straight_share"] = float(np.mean(ratios > 0.9)) if len(ratios) else 0.0
    summary["curvy_share"] = float(np.mean(ratios < 0.5)) if len(ratios) else 0.0
    return CaseResult(
        experiment.key, seed, summary, trajectory.t[rows], trajectory.position[rows, 0], eigen
    )


def run_all(
    seeds: int,
    quick: bool,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, list[CaseResult]]:
    """Every experiment for seeds 0..seeds-1, longest first; results by experiment key."""
    cases = sorted(
        ((e, s) for e in EXPERIMENTS for s in range(seeds)),
        key=lambda case: -(case[0].quick_seconds if quick else case[0].seconds),
    )
    results: dict[str, list[CaseResult]] = {e.key: [] for e in EXPERIMENTS}
    pool = executor or process_pool()
    try:
        futures = [pool.submit(run_case, e, s, quick) for e, s in cases]
        for done, future in enumerate(as_completed(futures), start=1):
            result = future.result()
            results[result.experiment].append(result)
            if progress is not None:
                progress(done, len(futures))
    finally:
        if executor is None:
            pool.shutdown()
    for runs in results.values():
        runs.sort(key=lambda r: r.seed)
    return results


def reproduce(out: Path, seeds: int = 5, quick: bool = False, progress=None) -> Path:
    """Run everything, then write ``out/report.md`` and its figures; returns the report path."""
    from core.experiments.report import write_report  # matplotlib is only needed here

    results = run_all(seeds, quick, progress=progress)
    out.mkdir(parents=True, exist_ok=True)
    return write_report(out, results, {e.key: e for e in EXPERIMENTS}, quick)
