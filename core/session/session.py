"""A Session: the compiled world, its robots' controllers and the seeded generators.

It advances by control steps through the compiled closed loop; ``session_snapshot`` saves
and restores it, ``readout`` copies what viewers draw. One seed makes a run
reproducible to the bit, however the steps are chunked (``advance(1000)`` equals ten
``advance(100)``): noise is drawn in order from one generator, controller
re-initialisations from one generator per robot.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from ..config import N_MOTORS, RuleConfig, SensorKind, SessionConfig, sensitivity_problem
from ..controllers.arrays import ControllerArrays
from ..controllers.registry import RULES, Controller, controller_config, draws_per_step, state_width
from ..loop import closed_loop, servo
from ..loop.emergence import EmergenceWatch
from ..loop.native import lib, pointer
from ..loop.recorder import Trajectory, TrajectoryRecorder
from ..world.build import World, build_world
from ..world.robot import MASS_GEOM_GROUP
from . import readout
from .readout import Poses, Status, push_velocity

if TYPE_CHECKING:  # the snapshot document is imported when a snapshot is made or read
    from ..snapshot import Snapshot, ViewerBuffers

CHUNK_STEPS = 1000  # control steps per call of the compiled loop on long stretches


@dataclass
class PreparedCall:
    """One call's worth of closed-loop work: its noise, its rows, its constants, and how much
    of it is done (a robot that diverges ends a part early; the call goes on after it)."""

    steps: int
    white: np.ndarray  # (steps, R, draws) standard normal draws, in the generator's order
    block: Trajectory  # room for the rows
    physics: Any  # ltrPhysics
    rules: list[tuple[Any, Any]]  # each robot's (rule config, C parameter struct)
    done: int = 0
    rows: int = 0


def ray_geomgroup() -> np.ndarray:
    """Geom groups the IR rays see: all but the group holding the internal masses."""
    groups = np.ones(6, dtype=np.uint8)
    groups[MASS_GEOM_GROUP] = 0
    return groups


def needs_restart(config: RuleConfig, applied: RuleConfig, n_sensors: int) -> bool:
    """True when a controller cannot take ``config`` in place of ``applied``: another rule, or
    a state of another shape (InvertMotorNStep's buffer size)."""
    if config.rule != applied.rule:
        return True
    size = RULES[config.rule].state_size
    return size(n_sensors, N_MOTORS, config) != size(n_sensors, N_MOTORS, applied)


class Session:
    """One run: advance it by control steps and read what the recorder and controllers hold."""

    def __init__(self, config: SessionConfig) -> None:
        self.config = config
        self.world: World = build_world(config)
        self.model = self.world.model
        self.data = mujoco.MjData(self.model)
        self.recorder = TrajectoryRecorder()
        self._geomgroup = ray_geomgroup()
        self._bodies = closed_loop.bodies_array(self.world)
        # The bench's log of each physics step's inputs (see ltrLoop.input_log), or None.
        self.input_log: np.ndarray | None = None
        self.reset()

    # ----------------------------------------------------------------- state
    @property
    def n_sensors(self) -> int:
        return self.config.n_sensors

    @property
    def robot_count(self) -> int:
        """Number of spheres in the world."""
        return self.config.robots

    @property
    def time(self) -> float:
        """Simulated seconds since the reset (control steps times the control period)."""
        return self.step_count * self.config.control_dt

    def reset(self, seed: int | None = None) -> None:
        """Back to the start: physics at the start poses, controllers knowing nothing."""
        if seed is not None:
            self.config.seed = seed
        seeds = np.random.SeedSequence(self.config.seed).spawn(1 + self.robot_count)
        self.noise_rng = np.random.Generator(np.random.PCG64(seeds[0]))
        self.controller_rngs = [np.random.Generator(np.random.PCG64(s)) for s in seeds[1:]]
        mujoco.mj_resetData(self.model, self.data)
        for r in range(self.robot_count):
            adr = self.world.qpos_adr[r]
            self.data.qpos[adr : adr + 3] = self.world.start_positions[r]
        mujoco.mj_forward(self.model, self.data)
        self.servo_state = np.zeros((self.robot_count, N_MOTORS, servo.SERVO_STATE))
        self.step_count = 0
        self.emergence = EmergenceWatch(self.robot_count, 2 * self.config.robot.radius)
        self.recorder.clear()
        self._init_controllers()

    def _init_controllers(self) -> None:
        """Fresh 'know nothing' controllers sized for the current sensors, each sphere with
        the rule it is configured to run."""
        n, configs = self.n_sensors, self.config.robot_controllers()
        width = state_width(configs, n, N_MOTORS)
        self.arrays = ControllerArrays.zeros(self.robot_count, n, N_MOTORS, width)
        self.noise_state = np.zeros((self.robot_count, n))
        self.controllers: list[Controller] = [
            RULES[config.rule].controller(self.arrays, r, config, rng)
            for r, (config, rng) in enumerate(zip(configs, self.controller_rngs, strict=True))
        ]
        for controller in self.controllers:
            controller.know_nothing()
        self._applied_controllers = [config.model_copy() for config in configs]

    def _sync_controllers(self) -> None:
        """Let the controllers take configs changed since the last step (a new rate from the
        lab); a sphere switched to another rule starts a new controller knowing nothing while
        the others learn on."""
        configs = self.config.robot_controllers()
        if configs == self._applied_controllers:
            return
        n = self.n_sensors
        width = state_width(configs, n, N_MOTORS)
        if width != self.arrays.rule_state.shape[1]:  # exactly the room the rules now need
            kept = min(width, self.arrays.rule_state.shape[1])  # every unchanged row fits
            resized = np.zeros((self.robot_count, width))
            resized[:, :kept] = self.arrays.rule_state[:, :kept]
            self.arrays.rule_state = resized
        for r, (config, applied) in enumerate(zip(configs, self._applied_controllers, strict=True)):
            if config == applied:
                continue
            if needs_restart(config, applied, n):
                self.controllers[r] = RULES[config.rule].controller(
                    self.arrays, r, config, self.controllers[r].rng
                )
                self.controllers[r].know_nothing()
            else:
                self.controllers[r].configure(config)
            self._applied_controllers[r] = config.model_copy()

    def set_controller(self, rule: str, preset: str = "default", robot: int | None = None) -> None:
        """Switch to ``rule`` with one of its named parameter sets: every sphere (``robot``
        None) or one sphere only; a switched sphere starts knowing nothing. An unknown rule or
        preset is a ValueError naming the known ones, as is a sphere not in the world."""
        config = controller_config(rule, preset)
        if robot is None:
            self.config.controller = config
            self.config.own_controllers = {}
            self._init_controllers()
            return
        if not 0 <= robot < self.robot_count:
            raise ValueError(f"no sphere {robot} (the world has {self.robot_count})")
        self.config.own_controllers = {**self.config.own_controllers, robot: config}
        self._sync_controllers()

    def set_sensors(self, kind: SensorKind) -> None:
        """Switch the sensors; the controllers change shape and start knowing nothing."""
        self.config.sensors.kind = kind  # validated by the model
        self._init_controllers()

    def know_nothing(self) -> None:
        """Re-initialise every controller ('do nothing, know nothing'); physics goes on."""
        for controller in self.controllers:
            controller.know_nothing()

    # --------------------------------------------------------------- stepping
    @property
    def record_every(self) -> int:
        """Control steps between two recorded rows."""
        return max(1, round(1.0 / (self.config.record_hz * self.config.control_dt)))

    def _loop_constants(self) -> tuple[Any, Any]:
        """The loop's physics struct and per-robot rule list, read from the configs at every
        call so that a changed value takes effect at the next one."""
        physics = closed_loop.physics_struct(self.config, self._geomgroup)
        configs = self.config.robot_controllers()
        rules = [(config, closed_loop.rule_parameters(config)) for config in configs]
        return physics, rules

    def prepare_call(self, steps: int) -> PreparedCall:
        """Everything one call of the closed loop needs for ``steps`` control steps: the
        configs taken in, the noise drawn for them, room for their rows, the loop's constants.
        A session runs it itself (``advance``) or hands it to a batch (``loop_for``)."""
        if steps < 0:
            raise ValueError("steps must be >= 0")
        problem = sensitivity_problem(self.config)
        if problem:
            raise ValueError(problem)
        self._sync_controllers()
        physics, rules = self._loop_constants()
        configs = self.config.robot_controllers()
        n = self.n_sensors
        draws = n + draws_per_step(configs, n, N_MOTORS)
        white = self.noise_rng.standard_normal((steps, self.robot_count, draws))
        block = Trajectory.empty(steps // self.record_every + 1, self.robot_count, n, N_MOTORS)
        return PreparedCall(steps, white, block, physics, rules)

    def _still_call(self) -> PreparedCall:
        """A call of no steps with the configs as they are, taking nothing in: what reading
        the sensors and replaying targets build their loop struct from."""
        physics, rules = self._loop_constants()
        n, robots = self.n_sensors, self.robot_count
        block = Trajectory.empty(1, robots, n, N_MOTORS)
        return PreparedCall(0, np.zeros((1, robots, n)), block, physics, rules)

    def _loop_for(self, call: PreparedCall) -> closed_loop.LoopStruct:
        """The ``ltrLoop`` for what is left of ``call``, pointing into this session's arrays."""
        inputs = closed_loop.LoopInputs(
            step_count=self.step_count,
            servo=self.servo_state,
            white=call.white[call.done :],
            noise_state=self.noise_state,
            arrays=self.arrays,
            rows=call.block.rows_from(call.rows),
            record_every=self.record_every,
            diverged=np.zeros(self.robot_count, dtype=np.uint8),
        )
        loop = closed_loop.build_loop(call.physics, self._bodies, call.rules, inputs)
        if self.input_log is not None:  # the part starts this far into the call's log
            first = call.done * self.config.control_every
            log = self.input_log[first:]
            size = mujoco.mj_stateSize(self.model, closed_loop.INPUTS)
            if log.ndim != 2 or log.shape[1] != size:
                raise ValueError(f"input_log needs rows of {size} values (CTRL | XFRC_APPLIED)")
            loop.loop.input_log, loop.loop.input_log_rows = pointer(log), len(log)
        return loop

    def loop_for(self, call: PreparedCall) -> closed_loop.LoopStruct:
        """The loop struct a batch runs for this session, with the steps still to do."""
        loop = self._loop_for(call)
        loop.loop.steps_requested = call.steps - call.done
        return loop

    def finish_part(self, call: PreparedCall, loop: closed_loop.LoopStruct) -> None:
        """Take what a run of ``loop`` did: count its steps and rows, re-initialise every
        robot that diverged (the loop already put its motors at rest)."""
        call.done += loop.steps_done
        call.rows += loop.rows_recorded
        self.step_count = int(loop.loop.step_count)
        for r in np.flatnonzero(loop.inputs.diverged):
            self.controllers[r].recover()

    def finish_call(self, call: PreparedCall) -> None:
        """Hand the rows of a finished call to the recorder."""
        rows = call.block.select(slice(0, call.rows))
        self.recorder.add(rows)
        configs = self.config.robot_controllers()
        self.emergence.frozen = tuple(bool(getattr(c, "frozen", False)) for c in configs)
        self.emergence.add(rows)

    @property
    def emergence_time_s(self) -> float | None:
        """When sphere 0's rolling emerged (core/loop/emergence.py), or None."""
        return self.emergence.time(0)

    @emergence_time_s.setter
    def emergence_time_s(self, value: float | None) -> None:
        self.emergence.pinned[0] = value

    def advance(self, steps: int) -> None:
        """Run ``steps`` control steps (each: sensors, learning, motors, physics)."""
        call = self.prepare_call(steps)
        model, data = closed_loop.model_pointer(self.model), closed_loop.data_pointer(self.data)
        while call.done < call.steps:
            loop = self._loop_for(call)
            lib.ltr_run(model, data, loop.loop, call.steps - call.done)
            self.finish_part(call, loop)
        self.finish_call(call)

    def replay_targets(self, targets: np.ndarray) -> None:
        """Physics alone, one control step per row of ``targets`` (T, R, 3): the servos drive
        each mass towards that row's place along its slider (metres). No sensing, learning
        or recording; what the bench compares the loop with, and how tests hold masses."""
        rows = np.ascontiguousarray(targets, dtype=np.float64)
        loop = self._loop_for(self._still_call())
        lib.ltr_replay(
            closed_loop.model_pointer(self.model), closed_loop.data_pointer(self.data),
            loop.loop, pointer(rows), len(rows), len(rows),
        )  # fmt: skip

    def run(
        self, seconds: float, progress: Callable[[float, float], None] | None = None
    ) -> Trajectory:
        """Advance by ``seconds`` of simulated time in chunks (``progress(done, total)``
        after each) and return the rows this call recorded: a second ``run(30)`` returns
        its own 30 s, not the session's whole history (``recorder.trajectory()`` has that)."""
        total = round(seconds / self.config.control_dt)
        first = self.recorder.row_count()
        done = 0
        while done < total:
            chunk = min(CHUNK_STEPS, total - done)
            self.advance(chunk)
            done += chunk
            if progress is not None:
                progress(done * self.config.control_dt, total * self.config.control_dt)
        return self.recorder.rows_since(first)

    # ---------------------------------------------------------------- reading
    def sensor_values(self) -> np.ndarray:
        """Noise-free sensor values of every robot now (R, n), as the loop reads them."""
        mujoco.mj_kinematics(self.model, self.data)  # poses of the current state
        out = np.zeros((self.robot_count, self.n_sensors))
        loop = self._loop_for(self._still_call())
        for r in range(self.robot_count):
            lib.ltr_read_sensors(
                closed_loop.model_pointer(self.model), closed_loop.data_pointer(self.data),
                loop.loop, r, pointer(out[r]),
            )  # fmt: skip
        return out

    def positions(self) -> np.ndarray:
        """Sphere centres now (R, 3)."""
        return np.stack([self.data.qpos[a : a + 3] for a in self.world.qpos_adr])

    # -------------------------------------------------------------- snapshots
    def snapshot(self, viewer: ViewerBuffers | None = None) -> Snapshot:
        """Everything needed to resume this session exactly (session_snapshot.py)."""
        from .session_snapshot import snapshot_of

        return snapshot_of(self, viewer)

    @classmethod
    def from_snapshot(cls, snapshot: Snapshot) -> Session:
        """A new session in exactly the state ``snapshot`` holds (session_snapshot.py)."""
        from .session_snapshot import session_from

        return session_from(snapshot, cls)

    # ------------------------------------------------------ viewers (read-only)
    def poses(self) -> Poses:
        """Copies of every robot's centre, orientation and mass positions (readout.py)."""
        return readout.poses_of(self)

    def status(self) -> Status:
        """Copies of time, speeds and every robot's learning state (readout.py)."""
        return readout.status_of(self)

    def push(self, rng: np.random.Generator | None = None) -> None:
        """Kick every sphere sideways in a random direction; by default the kick is drawn from
        the seed and the step count, so a run with the same pushes is reproducible."""
        if rng is None:
            rng = np.random.default_rng([self.config.seed, self.step_count, 0x9054])
        diameter = 2.0 * self.config.robot.radius
        for v in self.world.qvel_adr:
            self.data.qvel[v : v + 3] += push_velocity(rng, diameter)
