"""One claim of the paper run in the background of the lab: its seeds, each beside its frozen
twin, on MuJoCo's batch, judged by the report's own judgement (eras.judgement).

Nothing here knows viser: the Experiments tab (app/experiments_tab.py) and ``letitroll
reproduce --only`` both drive a ``LiveRun``. A run goes seed by seed (each seed's learner and
twin, of every experiment the claim compares, share one batch), so a seed's measures are out
as soon as it ends; ``stop`` ends it between chunks of steps; a seed that fails is one line and
the others go on. The lab's own simulation keeps its pace because the batch runs in C with
the GIL released, on one thread (``letitroll bench --lab`` measures the ratio).
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from ..core.config import ROBOT_PRESET_NAMES, SensorConfig, SensorKind
from ..core.controllers.homeokinetic import HomeokineticConfig
from ..core.controllers.registry import DEFAULT_RULE, RULE_NAMES, controller_config
from ..core.fields import field_bounds
from ..core.metrics import EMERGENCE_SPEED
from ..core.metrics_shape import CURVY, STRAIGHT
from ..core.session.batch import SessionBatch
from ..core.session.session import CHUNK_STEPS
from . import lpz_measured
from .claims import balancing_section, modes_section
from .eras import (
    case_key,
    judge_against_twins,
    judgement,
    label_of,
    learning_cell,
    twin_key,
    twin_of,
)
from .paper import EXPERIMENTS, Experiment
from .reproduce import case_result
from .results import CaseResult, Results, values
from .statistics import Comparison, compare

CONDITION = "live"  # the controller part of the results keys: the user's own settings
ERA_DEFAULT = "lpzrobots"
PAPER = {e.key: e for e in EXPERIMENTS}


class LiveClaim(BaseModel):
    """A claim the tab offers: the experiments it runs, the measure it plots per seed, the
    judge's thresholds on that measure, and LpzRobots' stored value or band where there is one."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    key: str
    label: str
    sentence: str = Field(description="The paper's claim, as paper.py states it.")
    experiments: tuple[str, ...] = Field(description="paper.py keys; the first is judged.")
    metric: str = Field(description="The summary value plotted per seed.")
    metric_label: str
    thresholds: tuple[tuple[str, float], ...] = ()
    lpz: tuple[str, float, float] | None = Field(
        default=None, description="(what, low, high): LpzRobots' stored value or band."
    )
    learning: bool = Field(
        default=False, description="Judged as 'rolling comes from learning' (learner vs twin)."
    )
    section: Literal["balancing", "modes"] | None = Field(
        default=None, description="Judged by this section of claims.py (its verdict line)."
    )
    also: tuple[str, ...] = Field(
        default=(), description="paper.py keys run beside, not plotted (what a section reads)."
    )

    @property
    def experiment(self) -> Experiment:
        return PAPER[self.experiments[0]]


def _lpz_steady() -> tuple[str, float, float]:
    speeds = [v for v in lpz_measured.steady_speeds().values() if v]
    return "LpzRobots' steady speed, 10 seeds (lpz_measured)", min(speeds), max(speeds)


class Measure(NamedTuple):
    """What a claim plots per seed: the summary key, its words, the judge's thresholds on it."""

    metric: str
    label: str
    thresholds: tuple[tuple[str, float], ...] = ()


STRAIGHTNESS = Measure(
    "straightness", "straightness (net/path)", (("straight", STRAIGHT), ("curvy", CURVY))
)
LAPS_IN_A_ROW = Measure("longest_lap_run", "laps in a row")


def _claim(
    key: str,
    measure: Measure,
    others: tuple[str, ...] = (),
    lpz: tuple[str, float, float] | None = None,
) -> LiveClaim:
    """The claim of paper.py's experiment ``key`` (judged against ``others``), in its words."""
    experiment = PAPER[key]
    return LiveClaim(
        key=key,
        label=f"{experiment.figure}: {experiment.title}",
        sentence=experiment.claim,
        experiments=(key, *others),
        metric=measure.metric,
        metric_label=measure.label,
        thresholds=measure.thresholds,
        lpz=lpz,
    )


LIVE_CLAIMS: tuple[LiveClaim, ...] = (
    LiveClaim(
        key="learning",
        label="Emergence: rolling comes from learning",
        sentence="Rolling emerges from 'do nothing, know nothing': the learner rolls, the same "
        "sphere with learning frozen does not (the report's first row).",
        experiments=("free_axis",),
        metric="mean_speed",
        metric_label="mean speed (d/s)",
        thresholds=(("a twin rolling", EMERGENCE_SPEED),),
        lpz=lpz_measured.band("learning"),
        learning=True,
    ),
    _claim("free_axis", STRAIGHTNESS),
    _claim("basin_axis", Measure("circling_share", "share of time circling", (("circling", 0.3),))),
    _claim("free_ir", STRAIGHTNESS, ("free_axis",)),
    _claim(
        "corridor_ir",
        LAPS_IN_A_ROW._replace(thresholds=(("twice round", 2.0),)),
        ("corridor_axis",),
        lpz_measured.band("corridor_ir"),
    ),
    _claim("corridor_axis", LAPS_IN_A_ROW, ("corridor_ir",), lpz_measured.band("corridor_axis")),
    _claim("hills_axis", Measure("wells_escaped", "wells escaped", (("a well left", 1.0),))),
    LiveClaim(
        key="balancing",
        label="Fig. 6: balancing at the curved wall",
        sentence="The IR sphere balances carefully at the wall so that the rotation about one "
        "axis is preserved; much better with IR than with axis sensors.",
        experiments=("corridor_ir", "corridor_axis"),
        also=("free_axis",),  # the section reads the conditions that ran free space
        metric="balancing_share",
        metric_label="share of the run balancing at the wall",
        section="balancing",
    ),
    LiveClaim(
        key="modes",
        label="Free space: two rolling modes and the jumps",
        sentence="The sphere rolls about one body axis with that axis's mass steering, and "
        "alternatively with all three masses shifting on an equal footing; occasionally it "
        "jumps.",
        experiments=("free_axis", "free_ir"),
        metric="three_axis_share",
        metric_label="share of rolling on an equal footing",
        thresholds=(("5 % of the rolling", 0.05),),
        section="modes",
    ),
)
CLAIMS = {claim.key: claim for claim in LIVE_CLAIMS}


def claim_named(key: str) -> LiveClaim:
    """The claim ``key``; an unknown one is a ValueError naming the choices."""
    if key not in CLAIMS:
        raise ValueError(f"no claim {key!r}; choose one of {', '.join(CLAIMS)}")
    return CLAIMS[key]


_EPS_C = field_bounds(HomeokineticConfig.model_fields["eps_c"])
_EPS_A = field_bounds(HomeokineticConfig.model_fields["eps_a"])
_NOISE = field_bounds(SensorConfig.model_fields["noise"])


class LiveSettings(BaseModel):
    """What a user sets for one claim's experiment; every default is the claim's headline."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    seeds: int = Field(default=5, ge=1, le=50, description="Seeds, each beside its frozen twin.")
    seconds: float = Field(
        default=90.0, ge=5.0, le=3600.0, description="Simulated seconds per seed."
    )
    robot: str = Field(
        default=ERA_DEFAULT, description=f"The era's sphere: {', '.join(ROBOT_PRESET_NAMES)}."
    )
    rule: str = Field(default=DEFAULT_RULE, description=f"The rule: {', '.join(RULE_NAMES)}.")
    eps_c: float | None = Field(
        default=None,
        ge=_EPS_C.low,
        le=_EPS_C.high,
        description="Learning rate of the controller (none: the rule's own).",
    )
    eps_a: float | None = Field(
        default=None,
        ge=_EPS_A.low,
        le=_EPS_A.high,
        description="Learning rate of the model (none: the rule's own).",
    )
    noise: float | None = Field(
        default=None,
        ge=_NOISE.low,
        le=_NOISE.high,
        description="Std of the sensor noise (none: the default, "
        f"{SensorConfig.model_fields['noise'].default}).",
    )
    sensors: SensorKind | None = Field(
        default=None,
        description="Sensors of a claim about one experiment (none: the experiment's own).",
    )

    @field_validator("robot", "rule")
    @classmethod
    def _known_name(cls, value: str, info: ValidationInfo) -> str:
        choices = ROBOT_PRESET_NAMES if info.field_name == "robot" else RULE_NAMES
        if value not in choices:
            raise ValueError(f"{info.field_name} {value!r}: choose one of {', '.join(choices)}")
        return value

    def controller(self) -> dict[str, Any] | None:
        """The controller settings these imply, or None for the experiment's own."""
        rates = {k: v for k, v in (("eps_c", self.eps_c), ("eps_a", self.eps_a)) if v is not None}
        if self.rule == DEFAULT_RULE and not rates:
            return None
        rule = controller_config(self.rule)
        missing = [name for name in rates if not hasattr(rule, name)]
        if missing:
            raise ValueError(f"the rule {self.rule} has no {', '.join(missing)}")
        return type(rule).model_validate(rule.model_dump() | rates).model_dump()


def live_experiment(claim: LiveClaim, key: str, settings: LiveSettings) -> Experiment:
    """Experiment ``key`` of ``claim`` under the user's settings, keyed as the report keys a
    condition's runs (so eras.judgement reads them as the first table does)."""
    experiment = PAPER[key]
    own = dict(experiment.settings) | {"robot_preset": settings.robot}
    controller = settings.controller()
    if controller is not None:
        own["controller"] = controller
    if settings.noise is not None:
        own["sensors"] = {"noise": settings.noise}
    sensors = experiment.sensors
    if settings.sensors is not None and len(claim.experiments) == 1:
        sensors = settings.sensors
    return experiment.model_copy(
        update={
            "key": case_key(settings.robot, CONDITION, key),
            "settings": own,
            "sensors": sensors,
            "seconds": settings.seconds,
            "quick_seconds": settings.seconds,
            "figures": (),
        }
    )


def planned(claim: LiveClaim, settings: LiveSettings) -> list[Experiment]:
    """Every run of one seed: each experiment of the claim, then each one's frozen twin,
    then what the claim's section reads beside them."""
    runs = [live_experiment(claim, key, settings) for key in claim.experiments]
    return (
        runs
        + [twin_of(e) for e in runs]
        + [live_experiment(claim, k, settings) for k in claim.also]
    )


@dataclass(frozen=True)
class Verdict:
    """The judge's answer over the finished seeds, with the measure's comparison."""

    verdict: str
    text: str
    numbers: str
    compared: Comparison  # learner over twin, or (a claim of two) first over second
    compared_what: str

    def line(self) -> str:
        return f"{self.verdict}: {self.text}; {self.compared_what}: {self.compared.words()}"


def judged(claim: LiveClaim, settings: LiveSettings, results: Results) -> Verdict:
    """The report's own judgement of these runs: eras.judgement (or, for emergence,
    eras.learning_cell), with the twins applied as reproduce applies them."""
    judge_against_twins(results)
    key = case_key(settings.robot, CONDITION, claim.experiments[0])
    learner = values(results.get(key, []), claim.metric)
    if claim.learning:
        verdict, text = learning_cell(results, settings.robot, CONDITION)
        numbers = text
    elif claim.section is not None:
        verdict, text, numbers = section_verdict(claim, settings, results)
    else:
        verdict, text, numbers = judgement(results, claim.experiment, settings.robot, CONDITION)
    if len(claim.experiments) > 1:
        other = case_key(settings.robot, CONDITION, claim.experiments[1])
        against = values(results.get(other, []), claim.metric)
        what = f"{claim.metric_label}, {claim.experiments[0]} against {claim.experiments[1]}"
    else:
        against = values(results.get(twin_key(key), []), claim.metric)
        what = f"{claim.metric_label}, learner against its frozen twin"
    return Verdict(verdict, text, numbers, compare(learner, against), what)


SECTION_CONDITION = "homeokinetic"  # a first-table condition: claims.py's sections read those
SECTIONS = {"balancing": balancing_section, "modes": modes_section}


def section_verdict(
    claim: LiveClaim, settings: LiveSettings, results: Results
) -> tuple[str, str, str]:
    """(verdict, text, the section's rows) of a claim that claims.py judges inside its
    section: the runs put under one of the first table's conditions (the section reads
    those), the verdict read from the section's own verdict line."""
    era = settings.robot
    live, table = case_key(era, CONDITION, ""), case_key(era, SECTION_CONDITION, "")
    under = {key.replace(live, table, 1): runs for key, runs in results.items()}
    lines = SECTIONS[claim.section](under)  # type: ignore[index]
    label = label_of((era, SECTION_CONDITION))
    rows = [line for line in lines if line.startswith(f"| {label} |")]
    said = next((line for line in lines if line.startswith("- Verdict")), "")
    held = said.split("holds under ", 1)[-1].rstrip(".").split("; ")
    holding = [entry for entry in held if entry.startswith(label)]
    verdict = "reproduced" if holding else "not reproduced"
    where = [entry.removeprefix(label).strip(" ()") for entry in holding]
    text = "holds" + (f" ({', '.join(w for w in where if w)})" if any(where) else "")
    text = text if holding else "fails"
    numbers = " / ".join(" ".join(row.split()) for row in rows)
    return verdict, text, f"the section's rows: {numbers}"


@dataclass
class SeedPoint:
    """One finished (or failed) seed: learner and twin measure per experiment of the claim."""

    seed: int
    measures: dict[str, tuple[float, float]] = field(default_factory=dict)
    error: str | None = None
    wall_s: float = 0.0


State = Literal["running", "done", "stopped", "loaded"]
SeedRunner = Callable[["LiveRun", int], list[CaseResult]]
BATCH_THREADS = 1  # one core for the experiment: the lab's simulation keeps the other
WORKER_NICENESS = int(os.environ.get("LETITROLL_EXPERIMENT_NICE", "19"))


def run_seed(run: LiveRun, seed: int) -> list[CaseResult]:
    """Every run of one seed on one batch, in chunks so that Stop and progress reach it."""
    experiments = planned(run.claim, run.settings)
    seconds = run.settings.seconds
    with SessionBatch([e.config(seed) for e in experiments], BATCH_THREADS) as batch:
        dt = batch.sessions[0].config.control_dt
        total = round(seconds / dt)
        first = [s.recorder.row_count() for s in batch.sessions]
        done = 0
        while done < total:
            if run.stopping:
                return []
            chunk = min(CHUNK_STEPS, total - done)
            batch.advance(chunk)
            done += chunk
            run.seed_progress(done / total)
        return [
            case_result(experiment, seed, session, session.recorder.rows_since(count), seconds)
            for experiment, session, count in zip(experiments, batch.sessions, first, strict=True)
        ]


class LiveRun:
    """One claim's experiment in a background thread; every field is read by the tab."""

    def __init__(
        self,
        claim: LiveClaim,
        settings: LiveSettings,
        seed_runner: SeedRunner = run_seed,
        on_change: Callable[[], None] | None = None,
    ) -> None:
        settings.controller()  # a rate the rule has not is refused here, before any thread
        self.claim, self.settings = claim, settings
        self.seed_runner, self.on_change = seed_runner, on_change
        self.state: State = "running"
        self.points: list[SeedPoint] = []
        self.results: Results = {}
        self.lines: list[str] = []  # one per finished or failed seed, in order
        self.verdict: Verdict | None = None
        self.version = 0  # goes up at every change the tab should show
        self.stopping = False
        self._seed_fraction = 0.0
        self._began = time.monotonic()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._work, name="letitroll-experiment")
        self._thread.daemon = True

    def start(self) -> LiveRun:
        self._thread.start()
        return self

    def stop(self) -> None:
        """End the run at the next chunk of steps; what finished stays."""
        self.stopping = True

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    @property
    def running(self) -> bool:
        return self.state == "running"

    @property
    def fraction(self) -> float:
        """How much of the run is done, 0 to 1."""
        if self.state != "running":
            return (
                1.0 if self.state in ("done", "loaded") else self._done_seeds / self.settings.seeds
            )
        return (self._done_seeds + self._seed_fraction) / self.settings.seeds

    @property
    def _done_seeds(self) -> int:
        return len(self.points)

    def time_left(self) -> float | None:
        """Wall seconds to the end at the pace so far (None before any progress)."""
        fraction = self.fraction
        if self.state != "running" or fraction <= 0:
            return None
        elapsed = time.monotonic() - self._began
        return elapsed * (1 - fraction) / fraction

    def seed_progress(self, fraction: float) -> None:
        self._seed_fraction = fraction
        self._changed()

    def _changed(self) -> None:
        with self._lock:
            self.version += 1
        if self.on_change is not None:
            self.on_change()

    def _work(self) -> None:
        if WORKER_NICENESS:  # this thread (and the batch threads it makes) yield to the lab's
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), WORKER_NICENESS)
        for seed in range(self.settings.seeds):
            if self.stopping:
                break
            self._seed_fraction = 0.0
            began = time.monotonic()
            try:
                runs = self.seed_runner(self, seed)
            except Exception as error:  # one seed's failure is its line; the rest go on
                message = str(error).splitlines()[0] if str(error) else type(error).__name__
                self.points.append(SeedPoint(seed, error=message))
                self.lines.append(f"seed {seed} failed: {message}")
                self._changed()
                continue
            if self.stopping and not runs:
                break
            for result in runs:
                self.results.setdefault(result.experiment, []).append(result)
            point = SeedPoint(seed, measures(self.claim, self.settings, runs))
            point.wall_s = time.monotonic() - began
            self.points.append(point)
            self.lines.append(seed_line(self.claim, point))
            self._changed()
        self._finish()

    def _finish(self) -> None:
        finished = any(p.error is None for p in self.points)
        if finished:
            try:
                self.verdict = judged(self.claim, self.settings, self.results)
            except Exception as error:  # the judge's failure is said, the runs stay
                self.lines.append(f"the judge failed: {error}")
        self.state = "stopped" if self.stopping else "done"
        self._changed()


def measures(
    claim: LiveClaim, settings: LiveSettings, runs: list[CaseResult]
) -> dict[str, tuple[float, float]]:
    """(learner, twin) of the claim's measure for each of its experiments, from one seed."""
    by_key = {run.experiment: run for run in runs}
    found = {}
    for key in claim.experiments:
        learner = by_key[case_key(settings.robot, CONDITION, key)]
        twin = by_key[twin_key(case_key(settings.robot, CONDITION, key))]
        found[key] = (_value(learner, claim.metric), _value(twin, claim.metric))
    return found


def _value(run: CaseResult, metric: str) -> float:
    value = run.summary.get(metric)
    return math.nan if value is None else float(value)


def seed_line(claim: LiveClaim, point: SeedPoint) -> str:
    """'seed 3: free_axis 0.97 (twin 0.12); ...' for the log."""
    parts = [
        f"{key} {learner:.3g} (twin {twin:.3g})" for key, (learner, twin) in point.measures.items()
    ]
    return f"seed {point.seed}: {claim.metric_label} " + "; ".join(parts)


def series(points: list[SeedPoint], claim: LiveClaim) -> tuple[np.ndarray, list[np.ndarray]]:
    """(seeds, [learner, twin] per experiment) of the finished seeds, for the chart."""
    done = [p for p in points if p.error is None]
    seeds = np.array([p.seed for p in done], dtype=float)
    columns = []
    for key in claim.experiments:
        for role in (0, 1):
            columns.append(np.array([p.measures[key][role] for p in done], dtype=float))
    return seeds, columns


def command(claim: LiveClaim, settings: LiveSettings, out: str = "") -> str:
    """The command line that runs the same experiment: ``letitroll reproduce --only``."""
    parts = ["letitroll reproduce", f"--only {claim.key}", f"--seeds {settings.seeds}"]
    parts.append(f"--seconds {settings.seconds:g}")
    if settings.robot != ERA_DEFAULT:
        parts.append(f"--robot {settings.robot}")
    if settings.rule != DEFAULT_RULE:
        parts.append(f"--rule {settings.rule}")
    for name in ("eps_c", "eps_a", "noise"):
        value = getattr(settings, name)
        if value is not None:
            parts.append(f"--{name.replace('_', '-')} {value:g}")
    if settings.sensors is not None:
        parts.append(f"--sensors {settings.sensors}")
    parts.append(f"--out {out or 'runs/' + claim.key}")
    return " ".join(parts)


class ExperimentSlot:
    """The server's one experiment: a second Run while one runs is refused."""

    def __init__(self) -> None:
        self.run: LiveRun | None = None
        self._lock = threading.Lock()

    def start(self, run: LiveRun) -> LiveRun:
        with self._lock:
            if self.run is not None and self.run.running:
                raise ValueError("an experiment is running already; Stop it first")
            self.run = run.start()
            return run
