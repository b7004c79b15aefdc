"""``letitroll bench``: speed as ratios measured in one run, plus the emergence check.

Absolute times drift on shared machines, so every speed is reported next to bare
``mujoco.mj_step`` of the same compiled model from the same state, measured alternately.
"""

from __future__ import annotations

import copy
import math
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..core import metrics
from ..core.config import SensorKind, SessionConfig
from ..core.controllers.registry import DEFAULT_RULE, RULE_NAMES, controller_config
from ..core.loop import closed_loop
from ..core.session.batch import SessionBatch
from ..core.session.session import Session
from . import lpz_measured
from .end_to_end import measure_end_to_end, measure_start_up
from .summary import summarise

WARMUP_SECONDS = 20.0  # let rolling emerge first, so both loops step a rolling sphere
REPEATS = 3
EMERGENCE_SECONDS = 120.0
EMERGENCE_LIMIT = 60.0


def peer_config(
    sensors: SensorKind = "axis", scene: str = "plane", rule: str = DEFAULT_RULE
) -> SessionConfig:
    """The authors' simulator's settings: physics step 0.01 s, controller every step."""
    config = SessionConfig(scene=scene, physics_dt=0.01, control_every=1)
    config.sensors.kind = sensors
    config.controller = controller_config(rule)
    return config


def measure_rules(seconds: float, paper_rule: dict[str, float]) -> dict[str, float]:
    """Every other rule's closed loop on the plane with axis sensors, beside the paper rule's
    (``paper_rule`` is its ``measure_loop``): simulated s per wall s, its ratio to the paper
    rule's, and the ratio over physics replaying the rule's own motor targets, which leaves
    out that each rule rolls the sphere differently (and so makes physics dearer or cheaper)."""
    result: dict[str, float] = {}
    for rule in RULE_NAMES:
        if rule == DEFAULT_RULE:
            continue
        measured = measure_loop(peer_config("axis", rule=rule), seconds)
        speed = measured["sim_seconds_per_wall_second"]
        result[f"{rule}_axis_sim_seconds_per_wall_second"] = speed
        result[f"{rule}_axis_over_{DEFAULT_RULE}_ratio"] = (
            speed / paper_rule["sim_seconds_per_wall_second"]
        )
        result[f"{rule}_axis_closed_loop_over_replayed_physics_ratio"] = measured[
            "closed_loop_over_replayed_physics_ratio"
        ]
        result[f"{rule}_axis_sensing_and_learning_us_per_control_step"] = measured[
            "sensing_and_learning_us_per_control_step"
        ]
    return result


def measure_loop(config: SessionConfig, seconds: float) -> dict[str, float]:
    """Closed loop against physics alone, same model and start state, best of REPEATS each.

    Two references: bare ``mj_step`` with the servo forces held still, and physics replaying
    the closed loop's own motor targets through the servos (moving masses make every physics
    step dearer); the gap to the latter is what sensing and learning cost.
    """
    session = Session(config)
    session.run(WARMUP_SECONDS)
    model, data = session.model, session.data
    steps = round(seconds / config.control_dt)
    physics_steps = steps * config.control_every
    saved = SavedRun(session)
    targets = recorded_targets(session, steps)  # one pass recording the loop's motor targets
    closed, replay, bare = [], [], []
    for _ in range(REPEATS):
        saved.restore(session)
        began = time.perf_counter()
        session.advance(steps)
        closed.append(time.perf_counter() - began)
        saved.restore(session)
        began = time.perf_counter()
        session.replay_targets(targets)
        replay.append(time.perf_counter() - began)
        saved.restore(session)
        began = time.perf_counter()
        mujoco.mj_step(model, data, physics_steps)
        bare.append(time.perf_counter() - began)
    closed_s, replay_s, bare_s = min(closed), min(replay), min(bare)
    return {
        "bare_steps_per_second": physics_steps / bare_s,
        "closed_loop_steps_per_second": physics_steps / closed_s,
        "closed_loop_over_bare_ratio": bare_s / closed_s,
        "closed_loop_over_replayed_physics_ratio": replay_s / closed_s,
        "sim_seconds_per_wall_second": seconds / closed_s,
        "bare_sim_seconds_per_wall_second": seconds / bare_s,
        "sensing_and_learning_us_per_control_step": (closed_s - replay_s) / steps * 1e6,
    }


BATCH_SIZES = (2, 16, 64)  # 16: the target
BATCH_WARMUP_SECONDS = 30.0  # rolling has emerged in most runs by then


class SavedRun:
    """A session's physics, controller and servo state, to run the same stretch again."""

    KIND = mujoco.mjtState.mjSTATE_INTEGRATION

    def __init__(self, session: Session) -> None:
        model, data = session.model, session.data
        self.physics = np.empty(mujoco.mj_stateSize(model, self.KIND))
        mujoco.mj_getState(model, data, self.physics, self.KIND)
        self.arrays = copy.deepcopy(session.arrays)
        self.servos = session.servo_state.copy()

    def restore(self, session: Session) -> None:
        mujoco.mj_setState(session.model, session.data, self.physics, self.KIND)
        session.arrays = copy.deepcopy(self.arrays)
        session.servo_state[...] = self.servos


def recorded_targets(session: Session, steps: int) -> np.ndarray:
    """The motor targets (metres) of the session's next ``steps`` control steps, recorded
    at the control rate, for physics to replay."""
    record_hz = session.config.record_hz
    session.config.record_hz = 1.0 / session.config.control_dt
    session.recorder.clear()
    session.advance(steps)
    session.config.record_hz = record_hz
    travel = session.config.robot.travel * session.config.robot.motor_sign
    return np.ascontiguousarray(session.recorder.trajectory().motors * travel)


INPUTS = closed_loop.INPUTS


def recorded_inputs(batch: SessionBatch, steps: int) -> np.ndarray:
    """Every run's controls and applied forces at each physics step of its next ``steps``
    control steps (K, physics steps, inputs): what physics alone needs to move the same way."""
    first = batch.sessions[0]
    size = mujoco.mj_stateSize(first.model, INPUTS)
    physics_steps = steps * first.config.control_every
    logs = np.zeros((len(batch), physics_steps, size))
    for session, log in zip(batch.sessions, logs, strict=True):
        session.input_log = log
    batch.advance(steps)
    for session in batch.sessions:
        session.input_log = None
    return logs


def measure_batches(seconds: float, sizes: tuple[int, ...] = BATCH_SIZES) -> dict[str, Any]:
    """Aggregate simulated seconds per wall second of K closed-loop runs at once on all cores
    (peer settings, from rolling states) on MuJoCo's batch, against MuJoCo's batch stepping
    the same K models bare (``mjb_rollout``, plain ``mj_step``) with the controls and forces
    the closed loop gave each physics step, on the same threads: what the servos, sensing
    and learning cost over the physics of the same motion. The replay moves the spheres
    exactly as the loop did, which the result says."""
    from mujoco.batch import Batch

    result: dict[str, Any] = {}
    best_ratio, best_speed = 0.0, 0.0
    for size in sizes:
        configs = [peer_config("axis").model_copy(update={"seed": seed}) for seed in range(size)]
        steps = round(seconds / configs[0].control_dt)
        physics_steps = steps * configs[0].control_every
        with SessionBatch(configs) as batch:
            batch.run(BATCH_WARMUP_SECONDS)
            saved = [SavedRun(session) for session in batch.sessions]
            inputs = recorded_inputs(batch, steps)
            after = np.stack([s.data.qpos.copy() for s in batch.sessions])
            bare = Batch(batch.sessions[0].model, size, nthread=batch.threads)
            starts = np.stack([run.physics for run in saved])
            closed, replay = math.inf, math.inf
            for _ in range(REPEATS):  # alternately, best of each: drift hits both alike
                for run, session in zip(saved, batch.sessions, strict=True):
                    run.restore(session)
                began = time.perf_counter()
                batch.advance(steps)
                closed = min(closed, time.perf_counter() - began)
                bare.state[:] = starts
                began = time.perf_counter()
                bare.rollout(physics_steps, control=inputs, control_spec=int(INPUTS), record=())
                replay = min(replay, time.perf_counter() - began)
            same = np.array_equal(bare.bind("qpos"), after)
        speed = size * seconds / closed
        result[f"batched_K{size}_sim_seconds_per_wall_second"] = round(speed, 1)
        result[f"batched_K{size}_over_bare_batch_ratio"] = round(replay / closed, 3)
        result[f"batched_K{size}_bare_batch_moves_the_same"] = bool(same)
        if speed > best_speed:
            best_speed, best_ratio = speed, replay / closed
            result["bare_batch_sim_seconds_per_wall_second"] = round(size * seconds / replay, 1)
    result["batched_sim_seconds_per_wall_second"] = round(best_speed, 1)
    result["batched_over_bare_batch_ratio"] = round(best_ratio, 3)
    return result


def emergence_check(seeds: int) -> dict[str, Any]:
    """Default settings on the plane with axis sensors: when does rolling emerge per seed,
    by the report's definition (core.metrics: against the frozen twin of each seed, 2 s
    windows every 0.5 s), and, for the comparison with LpzRobots' sphere from the same
    know-nothing start, by the earlier definition (5 s windows at half the run's steady
    speed) that its stored numbers were judged by (lpz_measured, measured there on its
    date). Their stored 5 s window speeds cannot be re-judged by the new definition: it
    needs 0.5 s readings and their frozen twin, neither stored. Every key names its
    definition; no number is compared across the two."""
    times, earlier, steady, feedback, thresholds = [], [], [], [], []
    for seed in range(seeds):
        summaries = []
        for frozen in (False, True):
            config = SessionConfig(seed=seed)
            config.controller = config.controller.model_copy(update={"frozen": frozen})
            session = Session(config)
            trajectory = session.run(EMERGENCE_SECONDS)
            summaries.append(summarise(session, trajectory, EMERGENCE_SECONDS))
            if not frozen:
                diameter = 2 * session.config.robot.radius
                xy = trajectory.position[:, 0, :2]
                earlier.append(metrics.emergence_time(trajectory.t, xy, diameter))
        learner, twin = summaries
        speeds = np.array(learner["window_speeds_dps"])
        judged = metrics.judge_emergence(
            metrics.window_times(learner["window_first_row_s"] or 0.0, len(speeds)),
            speeds,
            learner.get("feedback_time_s"),
            float(learner["seconds"]),
            [np.array(twin["window_speeds_dps"])],
        )
        times.append(judged.rolling_s)
        feedback.append(judged.feedback_s)
        thresholds.append(judged.threshold)
        steady.append(learner["steady_speed"])
    within = sum(t is not None and t < EMERGENCE_LIMIT for t in times)
    theirs = [t for t in lpz_measured.emergence_times().values() if t is not None]

    def rounded(data: list[float | None]) -> list[float | None]:
        return [None if t is None else round(t, 2) for t in data]

    def median(data: list[float | None]) -> float | None:
        found = [t for t in data if t is not None]
        return round(float(np.median(found)), 2) if found else None

    return {
        "emergence_definition": "against the frozen twin of each seed (core.metrics: 2 s "
        "windows read every 0.5 s above the twin's 99th percentile, at least 0.3 d/s, "
        "sustained 10 s)",
        "emergence_times_s": rounded(times),
        "emergence_median_s": median(times),
        "emergence_twin_thresholds_dps": rounded(thresholds),
        "feedback_times_s": rounded(feedback),
        "emerged_within_60s": f"{within}/{seeds}",
        "steady_speeds_dps": rounded(steady),
        # ours by the earlier definition, the one LpzRobots' stored numbers use
        "emergence_earlier_definition": "5 s windows, the first two at half the run's steady "
        "speed (core.metrics.emergence_time); LpzRobots' stored numbers use this one",
        "emergence_earlier_definition_times_s": rounded(earlier),
        "emergence_earlier_definition_median_s": median(earlier),
        # LpzRobots' constants as measured there (not timed now: those keys need --peer)
        "emergence_lpz_measured_median_s": round(float(np.median(theirs)), 2),
        "emergence_lpz_measured_range_s": [min(theirs), max(theirs)],
        "emergence_lpz_measured_definition": "earlier (5 s windows); not re-judged by the new "
        "one: their stored speeds have 5 s resolution and no frozen twin",
    }


FILM_WORLDS: tuple[tuple[str, SensorKind, str], ...] = (
    ("plane", "axis", DEFAULT_RULE),
    ("corridor", "ir", "invertmotornstep"),  # the corridor's experiment: round along the walls
)


def measure_video(seconds: float = 10.0) -> dict[str, Any]:
    """What filming costs (``run --video`` at its defaults), in the plane and in the corridor
    (its walls are the most to draw): the film's wall time over the simulated time it shows
    (below 1: faster than real time), stepping, rendering and encoding together, and the CPU
    time of this process and ffmpeg over the simulated time (what a core has to give)."""
    import resource
    import tempfile

    from ..core.video import VideoError, VideoSettings
    from .headless_run import film

    settings = VideoSettings()
    result: dict[str, Any] = {}
    for scene, sensors, rule in FILM_WORLDS:
        session = Session(peer_config(sensors, scene, rule))
        session.run(WARMUP_SECONDS)
        dt = session.config.control_dt
        k = settings.steps_per_frame(dt)
        frames = max(1, round(seconds / (k * dt)))
        shown = frames * k * dt
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            with tempfile.TemporaryDirectory() as folder:
                began, cpu = time.perf_counter(), time.process_time()
                with film(session, (Path(folder) / "bench.mp4", settings)) as filming:
                    assert filming is not None
                    filming.advance(frames * k)
                elapsed, cpu = time.perf_counter() - began, time.process_time() - cpu
        except VideoError as error:
            return {"video": f"unavailable: {error}"}
        after = resource.getrusage(resource.RUSAGE_CHILDREN)  # ffmpeg, once it has exited
        encoder = after.ru_utime + after.ru_stime - children.ru_utime - children.ru_stime
        result["video_settings"] = (
            f"{settings.width}x{settings.height}, {1.0 / (k * dt):.4g} frames/s"
        )
        result[f"film_wall_over_simulated_ratio_{scene}"] = round(elapsed / shown, 3)
        result[f"film_cpu_over_simulated_ratio_{scene}"] = round((cpu + encoder) / shown, 3)
    return result


def run_benchmarks(
    seconds: float = 300.0,
    emergence_seeds: int = 5,
    batch_seconds: float = 50.0,  # one BATCH_CHUNK_STEPS stride, as sweeps and reproduce step
    end_to_end_minutes: int = 60,
    peer: Path | None = None,
) -> dict[str, Any]:
    """Everything ``letitroll bench`` prints, as one flat dictionary; ``peer`` is LpzRobots'
    build folder, to time the end-to-end work in the authors' simulator too."""
    result: dict[str, Any] = {"settings": "physics_dt 0.01 s, controller every step"}
    result |= measure_start_up()
    if end_to_end_minutes > 0:
        result |= measure_end_to_end(end_to_end_minutes, peer)
    paper_rule = measure_loop(peer_config("axis"), seconds)
    for key, value in paper_rule.items():
        result[f"axis_{key}"] = round(value, 3)
    for key, value in measure_rules(seconds, paper_rule).items():
        result[key] = round(value, 3)
    for key, value in measure_loop(peer_config("ir"), seconds).items():
        result[f"ir_{key}"] = round(value, 3)
    # IR rays against the basin's heightfield: the dearest sensing of the paper's worlds.
    for key, value in measure_loop(peer_config("ir", "basin"), seconds).items():
        result[f"basin_ir_{key}"] = round(value, 3)
    # The headline keys, for the axis sensors at the peer's settings.
    for key in ("closed_loop_over_bare_ratio", "sim_seconds_per_wall_second"):
        result[key] = result[f"axis_{key}"]
    if batch_seconds > 0:
        result |= measure_batches(batch_seconds)
    if emergence_seeds > 0:
        result |= emergence_check(emergence_seeds)
    result |= measure_video()
    return result
