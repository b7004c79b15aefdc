"""``letitroll reproduce``: the paper's experiments over several seeds, in parallel.

What each experiment is lives in paper.py; here every case (experiment, seed) runs as a plain
headless session, all of them on MuJoCo's batch (``run_many``) unless an executor is given,
and the report is written from what the runs return.
"""

from __future__ import annotations

import resource
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from ..core import metrics, metrics_shape
from ..core.controllers.registry import DEFAULT_RULE, controller_config
from ..core.loop.recorder import Trajectory
from ..core.session.batch import run_many
from ..core.session.session import Session
from . import sensitivity
from .eras import SEEDS as ERA_SEEDS
from .eras import era_experiments, is_twin, judge_against_twins, with_twins
from .family import SEEDS as FAMILY_SEEDS
from .family import family_experiments
from .paper import EXPERIMENTS, EXTRA_EXPERIMENTS, Experiment
from .report import write_report
from .results import CaseResult, Results
from .studies import STUDIES
from .summary import summarise

# every claim in both eras, three controllers, each beside its frozen twin
ERA_EXPERIMENTS = with_twins(era_experiments())
QUICK_STUDY_SEEDS = 2  # a quick smoke run: the studies' statistics then mean nothing
FIGURE_RATE = 5.0  # trajectory rows per simulated second kept for the figures
Progress = Callable[[int, int], None]  # (runs done, runs in all)


def run_case(
    experiment: Experiment, seed: int, quick: bool, controller: BaseModel | None = None
) -> CaseResult:
    """Run one experiment for one seed headless (in a worker of an executor)."""
    seconds = experiment.duration(quick)
    session = Session(experiment.config(seed, controller))
    return case_result(experiment, seed, session, session.run(seconds), seconds)


def case_result(
    experiment: Experiment, seed: int, session: Session, trajectory: Trajectory, seconds: float
) -> CaseResult:
    """What the report keeps of one finished run: its summary and thinned figure rows."""
    summary = summarise(session, trajectory, seconds) | motion_details(session, trajectory)
    step = max(1, round(session.config.record_hz / FIGURE_RATE))
    rows = slice(None, None, step)
    eigen = np.abs(np.linalg.eigvals(trajectory.response[rows, 0])).max(axis=1)
    return CaseResult(
        experiment.key, seed, summary, trajectory.t[rows], trajectory.position[rows, 0], eigen
    )


def motion_details(session: Session, trajectory: Trajectory) -> dict[str, Any]:
    """What the report's new claims read beyond summary.json, from the whole run: rolling
    modes (from the body's rotation), jumps, straightness against scale and turning
    everywhere, balancing and smoothness at the corridor's wall, the basin's centrifugal
    ratio (core.metrics, core.metrics_shape)."""
    t, xy, z = trajectory.t, trajectory.position[:, 0, :2], trajectory.position[:, 0, 2]
    rates = trajectory.body_rate[:, 0]
    robot = session.config.robot
    diameter = 2 * robot.radius
    details: dict[str, Any] = metrics_shape.mode_shares(t, xy, rates)
    details |= metrics_shape.jumps(
        t, z, trajectory.mass_height[:, 0], trajectory.shell_contacts[:, 0], robot.travel, diameter
    )
    details |= metrics_shape.path_shape(t, xy / diameter)
    info = session.world.info
    if info.layout == "corridor" and info.corridor_radius and info.corridor_width:
        touching = metrics.touching_a_wall(
            xy, info.centre, info.corridor_radius, info.corridor_width, robot.radius
        )
        durations = metrics_shape.wall_balancing(t, xy, rates, touching)
        details["balancing_s"] = durations.tolist()
        details["balancing_share"] = float(durations.sum() / max(t[-1] - t[0], 1e-9))
        turns = metrics_shape.turns_travelled(xy, info.centre)
        details["contacts_per_lap"] = metrics_shape.contacts_per_lap(touching, turns)
    if info.layout == "basin":
        details["centrifugal_ratio"] = metrics.centrifugal_ratio(t, xy, z, info.centre)
    return details


def run_all(
    seeds: int,
    quick: bool,
    executor: Executor | None = None,
    progress: Progress | None = None,
    experiments: tuple[Experiment, ...] = EXPERIMENTS,
    controller: BaseModel | None = None,
) -> Results:
    """Every experiment for seeds 0..seeds-1, longest first; results by experiment key."""
    cases = [(e, s) for e in experiments for s in range(seeds)]
    cases.sort(key=lambda case: -case[0].duration(quick))
    results: Results = {e.key: [] for e in experiments}
    if executor is None:
        configs = [e.config(s, twin_controller(e, controller)) for e, s in cases]
        durations = [e.duration(quick) for e, _ in cases]
        finished: Iterable[CaseResult] = (
            case_result(*cases[k], session, trajectory, durations[k])
            for k, session, trajectory in run_many(configs, durations)
        )
    else:
        futures = [
            executor.submit(run_case, e, s, quick, twin_controller(e, controller)) for e, s in cases
        ]
        finished = (future.result() for future in as_completed(futures))
    for done, result in enumerate(finished, start=1):
        results[result.experiment].append(result)
        if progress is not None:
            progress(done, len(cases))
    for runs in results.values():
        runs.sort(key=lambda r: r.seed)
    judge_against_twins(results)
    return results


def twin_controller(experiment: Experiment, controller: BaseModel | None) -> BaseModel | None:
    """The controller that replaces an experiment's own: frozen for a frozen twin."""
    if controller is None or not is_twin(experiment):
        return controller
    return controller.model_copy(update={"frozen": True})


def reproduce(
    out: Path,
    seeds: int = 5,
    quick: bool = False,
    progress: Progress | None = None,
    controller: BaseModel | None = None,
) -> Path:
    """Run everything, then write ``out/report.md`` and its figures; returns the report path.
    A ``controller`` other than the default rule's defaults runs every experiment with it."""
    if controller is not None and controller == controller_config(DEFAULT_RULE):
        controller = None  # the defaults: each experiment keeps its own settings
    results = run_all(
        seeds, quick, progress=progress, controller=controller, experiments=with_twins(EXPERIMENTS)
    )
    sensitivity_cost = ""
    if controller is None:  # the studies compare controllers, so they run with their own
        cases = with_twins([case for study in STUDIES for case in study.experiments()])
        study_seeds = QUICK_STUDY_SEEDS if quick else max(study.seeds for study in STUDIES)
        results |= run_all(study_seeds, quick, progress=progress, experiments=cases)
        extras = with_twins(EXTRA_EXPERIMENTS)
        results |= run_all(seeds, quick, progress=progress, experiments=extras)
        era_seeds = QUICK_STUDY_SEEDS if quick else ERA_SEEDS
        results |= run_all(era_seeds, quick, progress=progress, experiments=ERA_EXPERIMENTS)
        family_seeds = QUICK_STUDY_SEEDS if quick else FAMILY_SEEDS
        family = with_twins(family_experiments())
        results |= run_all(family_seeds, quick, progress=progress, experiments=family)
        size = sensitivity.QUICK if quick else sensitivity.DEFAULT
        began = resource.getrusage(resource.RUSAGE_SELF)
        cases = sensitivity.experiments(size)
        results |= run_all(size.seeds, quick, progress=progress, experiments=cases)
        ended = resource.getrusage(resource.RUSAGE_SELF)
        cpu = ended.ru_utime + ended.ru_stime - began.ru_utime - began.ru_stime
        hours = sensitivity.simulated_seconds(size) / 3600
        sensitivity_cost = f"{hours:.3g} simulated hours in {cpu / 60:.1f} CPU minutes (measured)"
    out.mkdir(parents=True, exist_ok=True)
    studies = STUDIES if controller is None else ()
    return write_report(
        out, results, EXPERIMENTS, quick, controller, studies, family=controller is None,
        sensitivity_cost=sensitivity_cost if controller is None else "",
    )  # fmt: skip
