"""The spherical robot as MjSpec elements: a shell with a free joint and three sliding masses.

Each mass sits on a body-fixed slide joint through the centre (body x, y, z) and is driven by a
force actuator; the loop computes its force each physics step from LpzRobots' slider servo, a
PID (``core.loop.servo``). The masses collide with nothing. The robot is added to any scene
spec in code, under a name prefix, so one terrain file can host several spheres.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..config import RobotConfig

AXES = ("x", "y", "z")
MASS_GEOM_GROUP = 3  # rays see groups 0-2 only, so the masses never block an IR sensor
MASS_VISUAL_RADIUS = 0.06
SHELL_PRIORITY = 2  # above any terrain geom: the shell's contact parameters decide
# Stops beyond the servo travel (RobotConfig.slider_stop), where LpzRobots puts them (1.3
# travel): its PID overshoots a fast-moving target, and a mass swinging past +-travel is part
# of how their sphere rolls. The 2005 servo has no force limit: its actuator gets this one.
UNLIMITED_FORCE = 1e6
SHELL_RGBA = (0.55, 0.75, 0.95, 0.35)
MASS_RGBA = ((0.9, 0.25, 0.2, 1.0), (0.2, 0.75, 0.3, 1.0), (0.25, 0.4, 0.95, 1.0))

# Unit quaternions (w, x, y, z) turning a site's +z onto +-x, +-y, +-z of the sphere body.
_HALF = float(np.sqrt(0.5))
# The spring contact (RobotConfig.contact_stiffness): a constant, low impedance makes MuJoCo's
# soft constraint a spring-damper (only SPRING_IMPEDANCE of the other forces is cancelled
# rigidly), and its negative solref is in reference acceleration: N/m times SPRING_SCALE,
# fitted so that 2000 N/m sinks the resting 4 kg sphere 21 mm, as LpzRobots' ODE contact.
SPRING_IMPEDANCE = 0.05
SPRING_SCALE = 595.0 / 2000.0


def contact_solref(config: RobotConfig) -> list[float]:
    """The shell's solref: time constant and damping ratio, or (-stiffness, -damping)."""
    if config.contact_stiffness > 0:
        return [-config.contact_stiffness * SPRING_SCALE, -config.contact_damping * SPRING_SCALE]
    return [config.contact_timeconst, config.contact_dampratio]


def contact_solimp(config: RobotConfig) -> list[float]:
    """The shell's solimp: the impedance ramp, or the spring's constant low impedance."""
    if config.contact_stiffness > 0:
        return [SPRING_IMPEDANCE, SPRING_IMPEDANCE, config.contact_width, 0.5, 2.0]
    return [config.contact_dmin, config.contact_dmax, config.contact_width, 0.5, 2.0]


IR_DIRECTIONS: tuple[
    tuple[str, tuple[float, float, float], tuple[float, float, float, float]], ...
] = (
    ("x+", (1.0, 0.0, 0.0), (_HALF, 0.0, _HALF, 0.0)),
    ("x-", (-1.0, 0.0, 0.0), (_HALF, 0.0, -_HALF, 0.0)),
    ("y+", (0.0, 1.0, 0.0), (_HALF, -_HALF, 0.0, 0.0)),
    ("y-", (0.0, -1.0, 0.0), (_HALF, _HALF, 0.0, 0.0)),
    ("z+", (0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)),
    ("z-", (0.0, 0.0, -1.0), (0.0, 1.0, 0.0, 0.0)),
)


@dataclass(frozen=True)
class RobotNames:
    """The MJCF names of one robot's elements, to look up their ids after compiling."""

    prefix: str

    @property
    def body(self) -> str:
        return f"{self.prefix}sphere"

    @property
    def free_joint(self) -> str:
        return f"{self.prefix}free"

    @property
    def shell_geom(self) -> str:
        return f"{self.prefix}shell"

    def slider_joint(self, axis: str) -> str:
        return f"{self.prefix}slider_{axis}"

    def mass_body(self, axis: str) -> str:
        return f"{self.prefix}mass_{axis}"

    def servo(self, axis: str) -> str:
        return f"{self.prefix}servo_{axis}"

    def ir_site(self, direction: str) -> str:
        return f"{self.prefix}ir_{direction}"


def shell_inertia(mass: float, radius: float, factor: float) -> float:
    """Moment of inertia of the shell about any diameter: factor m r^2 (2/5 solid, 2/3 thin)."""
    return factor * mass * radius**2


def add_robot(
    spec: mujoco.MjSpec, config: RobotConfig, prefix: str, position: tuple[float, float, float]
) -> RobotNames:
    """Add one sphere robot to ``spec`` at ``position`` with element names starting ``prefix``."""
    names = RobotNames(prefix)
    sphere = spec.worldbody.add_body(name=names.body, pos=list(position))
    free = sphere.add_freejoint(name=names.free_joint)
    free.damping = np.array([config.air_drag, 0.0, 0.0])
    inertia = shell_inertia(config.shell_mass, config.radius, config.shell_inertia_factor)
    sphere.explicitinertial = True
    sphere.mass = config.shell_mass
    sphere.inertia = np.array([inertia, inertia, inertia])
    # Set the inertial frame too: left unset (NaN), MuJoCo 4.0 puts it at the body's ``pos``,
    # i.e. the shell's centre of mass at the start position, far off the centre.
    sphere.ipos = np.array([0.0, 0.0, 0.0])
    sphere.iquat = np.array([1.0, 0.0, 0.0, 0.0])
    shell = sphere.add_geom(
        name=names.shell_geom,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[config.radius, 0, 0],
        condim=config.contact_condim,
        friction=[config.friction, config.torsional_friction, config.rolling_friction],
        rgba=list(SHELL_RGBA),
        mass=0.0,
        solref=contact_solref(config),
        solimp=contact_solimp(config),
    )
    # MuJoCo mixes two geoms' contact parameters (the larger friction wins), so without a
    # priority a floor's friction of 1 or a wall's 0.2 would override the shell's. With it the
    # shell's friction and softness hold on every contact, as LpzRobots' one coefficient does.
    shell.priority = SHELL_PRIORITY
    for axis_index, axis in enumerate(AXES):
        direction = [0.0, 0.0, 0.0]
        direction[axis_index] = 1.0
        mass_body = sphere.add_body(name=names.mass_body(axis))
        mass_body.add_joint(
            name=names.slider_joint(axis),
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=direction,
            range=[-config.slider_stop * config.travel, config.slider_stop * config.travel],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
        mass_body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[MASS_VISUAL_RADIUS, 0, 0],
            mass=config.slider_mass,
            contype=0,
            conaffinity=0,
            group=MASS_GEOM_GROUP,
            rgba=list(MASS_RGBA[axis_index]),
        )
        limit = config.servo_force_limit if config.servo_kind == "pid2007" else UNLIMITED_FORCE
        spec.add_actuator(  # a plain force actuator: ctrl is the servo's force (N)
            name=names.servo(axis),
            target=names.slider_joint(axis),
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=[-limit, limit],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-limit, limit],
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
    for direction_name, direction, quat in IR_DIRECTIONS:
        sphere.add_site(  # marks where each IR ray leaves the shell; the rays are cast in code
            name=names.ir_site(direction_name),
            pos=[config.radius * component for component in direction],
            quat=list(quat),
            size=[0.02, 0, 0],
            group=MASS_GEOM_GROUP,
        )
    return names
