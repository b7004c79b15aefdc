"""A scene with its robots: compiled MuJoCo model plus the ids the closed loop needs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..config import SessionConfig
from .robot import AXES, RobotNames, add_robot
from .scene import SceneInfo, load_scene_info, load_scene_spec, resolve_scene

ROBOT_SPACING = 2.5  # diameters between neighbouring start positions
START_CLEARANCE = 0.002  # drop height above the ground at the start


@dataclass(frozen=True)
class World:
    """The compiled model of a scene with R robots and where each robot's pieces live."""

    model: mujoco.MjModel
    scene_path: Path
    robot_names: tuple[RobotNames, ...]
    body_ids: NDArray[np.int64]  # (R,) sphere body ids
    qpos_adr: NDArray[np.int64]  # (R,) first qpos index of each free joint (x, y, z, quat)
    qvel_adr: NDArray[np.int64]  # (R,) first qvel index of each free joint
    ctrl_adr: NDArray[np.int64]  # (R, 3) actuator index of each servo
    slider_qpos: NDArray[np.int64]  # (R, 3) qpos index of each mass's slider joint
    slider_dof: NDArray[np.int64]  # (R, 3) qvel index of each mass's slider joint
    start_positions: NDArray[np.float64]  # (R, 3) sphere centres at reset
    info: SceneInfo  # start poses and the geometry the scene's metrics need


def start_xy(info: SceneInfo, robots: int) -> NDArray[np.float64]:
    """Start positions in the x-y plane: the scene's own, then a row or a ring for the rest."""
    starts = list(info.starts[:robots])
    first = np.array(info.starts[0])
    centre = np.array(info.centre)
    for index in range(len(starts), robots):
        if info.spread == "ring":
            offset = first - centre
            radius = float(np.linalg.norm(offset)) or ROBOT_SPACING
            angle = np.arctan2(offset[1], offset[0]) + index * ROBOT_SPACING / radius
            starts.append(tuple(centre + radius * np.array([np.cos(angle), np.sin(angle)])))
        else:
            starts.append(tuple(first + np.array([index * ROBOT_SPACING, 0.0])))
    return np.array(starts, dtype=np.float64)


def ground_heights(model: mujoco.MjModel, xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Height of the terrain under each (x, y), by a ray from high above (0 where none)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    top = float(model.stat.extent) * 10.0 + 100.0
    heights = np.zeros(len(xy))
    geomid = np.zeros(1, dtype=np.int32)
    for index, (x, y) in enumerate(xy):
        distance = mujoco.mj_ray(
            model, data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), None, True, -1, geomid
        )
        heights[index] = top - distance if distance >= 0 else 0.0
    return heights


CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


def configure_physics(spec: mujoco.MjSpec, config: SessionConfig) -> None:
    """Physics options the robot relies on, whatever the scene file says."""
    # MuJoCo integrates the sliders in the shell's rotating frame, their Coriolis forces
    # explicit: substeps shrink that error while the servo keeps its physics_dt.
    spec.option.timestep = config.physics_dt / config.physics_substeps
    # Semi-implicit Euler: the servos are explicit PID forces (core/loop/servo.py) and no joint
    # has damping, so implicitfast would integrate the same motion at 6 % more per step.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    # The pyramid cone with impratio 1 is what ODE does in LpzRobots; with condim 3 and no
    # rolling friction a sphere whose masses sit centred does not creep (tests check it).
    # It is also the cheapest that holds: the elliptic cone (impratio 100) cost 7.4 us a step
    # against 5.4. The solver is left at MuJoCo's defaults (Newton, 100 iterations, tolerance
    # 1e-8): on a rolling sphere it converges in one or two iterations, and CG, PGS, fewer
    # iterations, a looser tolerance or no warm start measured no faster (within 0.1 us of
    # 5.0 us) and moved the sphere the same way.
    spec.option.cone = CONES[config.cone]
    spec.option.impratio = config.impratio
    # Constraint islands let the solver take each sphere's contacts apart: with one sphere
    # there is nothing to split, and finding the islands costs 4.3 % of a physics step
    # (instruction counts; with four spheres the islands save 3.9 %).
    if config.robots == 1:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    # A sleeping body's state is not part of the integration state a batch keeps per run, so
    # sleep would make a batched run differ from the same run alone: a scene cannot ask for it.
    spec.option.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def build_world(config: SessionConfig) -> World:
    """Load the scene, add ``config.robots`` spheres standing on its ground, compile."""
    scene_path = resolve_scene(config.scene)
    info = load_scene_info(config.scene)
    spec = load_scene_spec(config.scene)
    xy = start_xy(info, config.robots)
    z = ground_heights(spec.compile(), xy) + config.robot.radius + START_CLEARANCE
    starts = np.column_stack([xy, z])

    configure_physics(spec, config)
    robots = tuple(
        add_robot(spec, config.robot, f"robot{index}/", tuple(starts[index]))
        for index in range(config.robots)
    )
    model = spec.compile()
    body_ids = np.array([model.body(r.body).id for r in robots], dtype=np.int64)
    joints = [model.joint(r.free_joint) for r in robots]
    return World(
        model=model,
        scene_path=scene_path,
        robot_names=robots,
        body_ids=body_ids,
        qpos_adr=np.array([int(j.qposadr[0]) for j in joints], dtype=np.int64),
        qvel_adr=np.array([int(j.dofadr[0]) for j in joints], dtype=np.int64),
        ctrl_adr=np.array(
            [[model.actuator(r.servo(axis)).id for axis in AXES] for r in robots], dtype=np.int64
        ),
        slider_qpos=np.array(
            [[int(model.joint(r.slider_joint(axis)).qposadr[0]) for axis in AXES] for r in robots],
            dtype=np.int64,
        ),
        slider_dof=np.array(
            [[int(model.joint(r.slider_joint(axis)).dofadr[0]) for axis in AXES] for r in robots],
            dtype=np.int64,
        ),
        start_positions=starts,
        info=info,
    )
