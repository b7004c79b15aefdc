"""The configuration of a run, one pydantic model per concern: the robot, its sensors and the
session that holds them and the controllers' configs.

The same models feed the command line, the GUI sliders (their bounds come from the field
constraints, read by ``core/fields.py``) and the snapshot file, so every value of a session
has exactly one home. Here live the robot's, the sensors' and the session's; each learning
rule's own parameters live beside its maths (``core/controllers/<rule>.py``, joined here in
``RuleConfig``). Values that are not part of a session have their homes where they are
used: a scene's geometry and recommendations (``SceneInfo``, core/world/scene.py), a sweep's
grid (``Grid``, experiments/sweep.py), a film's size and rate (``VideoSettings``,
core/video.py) and how long ``run`` runs (``RunPlan``, cli/run.py).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, get_args

from pydantic import (
    AliasChoices,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)

from .controllers.registry import ALL_RULES, DEFAULT_RULE, RULES
from .controllers.rule import Rule

# The sensor kinds, the one list (loop.h's LTR_SENSORS_* follow it, checked at import).
SensorKind = Literal["axis", "ir", "axis+ir"]
ServoKind = Literal["pid2007", "pid2005"]
IrOrder = Literal["ours", "lpzrobots"]
AxisReading = Literal["z_projection", "z_axis"]
RobotPreset = Literal["lpzrobots", "paper2006", "lpzrobots-ode"]
SENSOR_KINDS: tuple[str, ...] = get_args(SensorKind)
SENSOR_COUNTS: dict[str, int] = dict(zip(SENSOR_KINDS, (3, 6, 9), strict=True))
N_MOTORS = 3  # one servo per internal mass
MAX_SENSORS = 9  # the compiled loop's stack buffers (loop.h's LTR_MAX_SENSORS, checked at import)
MAX_ROBOTS = 16  # robots one world may hold


class _Model(BaseModel):
    """Common settings: unknown keys are errors, assignments are validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class RobotConfig(_Model):
    """The sphere and its three internal sliding masses (lengths in sphere diameters)."""

    @model_validator(mode="before")
    @classmethod
    def _drop_retired_fields(cls, data: Any) -> Any:
        """Snapshots from before the PID servo name its damping ratio; the PID has none."""
        if isinstance(data, dict) and "servo_damping_ratio" in data:
            data = {key: value for key, value in data.items() if key != "servo_damping_ratio"}
        return data

    radius: float = Field(
        default=0.5, gt=0.05, le=5.0, description="Shell radius; diameter 1 as in the paper."
    )
    shell_mass: float = Field(
        default=1.0,
        gt=0.0,
        le=10.0,
        description="Shell mass, as LpzRobots' Sphererobot3Masses (1.0).",
    )
    shell_inertia_factor: float = Field(
        default=0.4,
        gt=0.0,
        le=1.0,
        description="Shell inertia as a share of m r^2: 2/5 solid (LpzRobots), 2/3 thin shell.",
    )
    slider_mass: float = Field(
        default=1.0, gt=0.0, le=10.0, description="Each internal mass, as in LpzRobots."
    )
    travel: float = Field(
        default=0.25,
        gt=0.0,
        lt=0.5,
        description="Slider travel from the centre at motor value +-1 (ref. 0.2 to 0.3).",
    )
    motor_sign: Literal[1, -1] = Field(
        default=-1,
        description="-1: motor value +1 puts the mass at -travel on its body axis, as in "
        "LpzRobots in every era (its slider joint measures the shell against the mass); 1: "
        "at +travel (this project before 2026-12-16; snapshots from then resume so).",
    )
    servo_kp: float = Field(
        default=100.0,
        gt=0.0,
        le=5000.0,
        description="Servo's proportional gain per unit mass (N/m per kg; LpzRobots: 100).",
    )
    servo_kd: float = Field(
        default=0.1,
        ge=0.0,
        le=1.0,
        description="Derivative time (s) on the error, target moves included (LpzRobots: 0.1).",
    )
    servo_ki: float = Field(
        default=0.5,
        ge=0.0,
        le=10.0,
        description="Integral gain (1/s): cancels the sag under gravity (LpzRobots: 0.5).",
    )
    servo_force_limit: float = Field(
        default=100.0,
        gt=0.0,
        le=1000.0,
        description="Force limit of each servo (LpzRobots: KP, 100 N); pid2007 only.",
    )
    servo_kind: ServoKind = Field(
        default="pid2007",
        description="pid2007: LpzRobots' servo since 2007 (D on the error, bounded I, force "
        "limit); pid2005: the paper's era (I a low-pass of KI e, D on the velocity, no limit).",
    )
    servo_lowpass: float = Field(
        default=0.05,
        gt=0.0,
        le=1.0,
        description="pid2005: share of the way the I term moves to KI e per step (2005: 0.05).",
    )
    slider_stop: float = Field(
        default=1.3,
        ge=1.0,
        le=1.9,
        description="Slider stops in travels from the centre (LpzRobots: 1.3; 2005-06: 1.1).",
    )
    friction: float = Field(
        default=0.64,
        ge=0.0,
        le=5.0,
        description="Sliding friction of the shell on floor and walls alike (LpzRobots: 0.64).",
    )
    rolling_friction: float = Field(
        default=0.0,
        ge=0.0,
        le=0.5,
        description="Rolling resistance (length); only with contact_condim 6. LpzRobots: none.",
    )
    air_drag: float = Field(
        default=0.0,
        ge=0.0,
        le=10.0,
        description="Free-joint damping, drag on speed and spin; LpzRobots has none.",
    )
    torsional_friction: float = Field(
        default=0.0,
        ge=0.0,
        le=0.5,
        description="Spinning resistance about the contact normal; only with contact_condim 6.",
    )
    contact_condim: Literal[3, 6] = Field(
        default=3, description="3: sliding friction only (as ODE in LpzRobots); 6: also rolling."
    )
    contact_timeconst: float = Field(
        default=0.1, gt=0.0, le=1.0, description="Contact softness: solref time constant (s)."
    )
    contact_dampratio: float = Field(
        default=1.0, gt=0.0, le=10.0, description="Contact damping ratio (solref)."
    )
    contact_dmin: float = Field(
        default=0.5, gt=0.0, lt=1.0, description="Contact impedance at no penetration (solimp)."
    )
    contact_dmax: float = Field(
        default=0.9, gt=0.0, lt=1.0, description="Contact impedance at full width (solimp)."
    )
    contact_width: float = Field(
        default=0.03,
        gt=0.0,
        le=1.0,
        description="Penetration over which the impedance ramps (solimp): the shell sinks ~2 cm.",
    )
    contact_stiffness: float = Field(
        default=0.0,
        ge=0.0,
        le=100000.0,
        description="0: MuJoCo's impedance contact (solref, solimp above). Above 0: a linear "
        "spring of this many N/m under the shell, as ODE's ERP/CFM contact (LpzRobots: 2000); "
        "use with cone elliptic: at impratio 1 its friction yields 0.025 m/s per N, as ODE's "
        "force-dependent slip (0.02), at 100 it is rigid.",
    )
    contact_damping: float = Field(
        default=0.0,
        ge=0.0,
        le=10000.0,
        description="Damper beside contact_stiffness, N s/m; only with it. LpzRobots: 25, "
        "which ODE's implicit 0.01 s step makes 45 (25 + 0.01 s x 2000 N/m).",
    )
    yaw_damping: float = Field(
        default=0.04,
        ge=0.0,
        le=10.0,
        description="Torque -k w_z against spin about the vertical (LpzRobots: 0.04).",
    )
    yaw_damping_threshold: float = Field(
        default=0.2,
        ge=0.0,
        le=100.0,
        description="Yaw damping acts only while |w_z| exceeds this (rad/s; LpzRobots: 0.2).",
    )

    @model_validator(mode="after")
    def _frictions_that_act(self) -> RobotConfig:
        """MuJoCo applies torsional and rolling friction only on condim 6 contacts: a value
        that could not act is refused rather than kept as a field without effect."""
        for name in ("rolling_friction", "torsional_friction"):
            if getattr(self, name) > 0 and self.contact_condim != 6:
                raise ValueError(
                    f"{name} {getattr(self, name):g} acts only with contact_condim 6 "
                    f"(MuJoCo ignores it on condim {self.contact_condim} contacts); set both"
                )
        if self.contact_damping > 0 and self.contact_stiffness == 0:
            raise ValueError(
                f"contact_damping {self.contact_damping:g} acts only with contact_stiffness > 0 "
                "(the impedance contact takes its damping from contact_dampratio)"
            )
        return self


class SensorConfig(_Model):
    """What the controller sees: axis projections, IR rangefinders or both, plus noise."""

    kind: SensorKind = Field(
        default="axis", description="axis: 3 values; ir: 6 rays; axis+ir: 9 values."
    )
    axis_reading: AxisReading = Field(
        default="z_projection",
        description="Axis values: z_projection, the world z of the shell's three axes (row 2 "
        "of R; LpzRobots' ZProjection, today's); z_axis, its z axis in world coordinates "
        "(column 2; Sphererobot3Masses' axisZsensor at db9f607f, 2006).",
    )
    noise: float = Field(
        default=0.04,
        ge=0.0,
        le=1.0,
        description="Std of the noise added to every sensor value (LpzRobots' stock 0.1: 0.04).",
    )
    noise_correlation: float = Field(
        default=0.95,
        ge=0.0,
        lt=1.0,
        description="0 is white noise; towards 1 low-pass coloured (AR(1)), same std. "
        "LpzRobots' coloured noise: 0.95.",
    )
    ir_range: float = Field(
        default=2.0, gt=0.0, le=20.0, description="IR range in diameters, as in the paper."
    )
    ir_inset: float = Field(
        default=0.02,
        ge=0.0,
        le=0.5,
        description="Rays start this far inside the shell (LpzRobots: 0.02).",
    )
    ir_exponent: float = Field(
        default=1.5, gt=0.0, le=5.0, description="IR value s**exponent, s = 1 - dist/range."
    )
    ir_order: IrOrder = Field(
        default="ours",
        description="Order of the six IR values: ours x+ x- y+ y- z+ z-; lpzrobots y+ y- x- "
        "x+ z- z+ (which InvertMotorNStep's start C = I wires to the motors).",
    )


# The robot of each era of LpzRobots' sphere: values laid under whatever a config sets itself.
# "lpzrobots" is the sphere since 2007-08 (the field defaults); "paper2006" the sphere the
# paper's figures were made with: Sphererobot3Masses and SliderServo as of db9f607f
# (2006-07-14), the servo unchanged since e1da70b9 (2005-11-14). DESIGN.md names the commit
# and file of every value. Not modelled: ODE's contact slip 0.005 and the stops' CFM/ERP.
ROBOT_PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "lpzrobots": {},
    "paper2006": {
        "robot": {
            "shell_mass": 1.0,  # conf.spheremass = 1 in the 2006 simulation
            "slider_mass": 1.0,
            "travel": 0.25,
            "servo_kind": "pid2005",
            "servo_kp": 200.0,  # PID(mass * 200, 2.0, 0.3)
            "servo_ki": 2.0,
            "servo_kd": 0.3,
            "servo_lowpass": 0.05,  # alpha 0.95
            "slider_stop": 1.1,
            "friction": 2.0,  # mu 2.0 in the robot's own contact callback
            "contact_timeconst": 0.02,  # hard contacts (ERP 1): as hard as MuJoCo holds at 0.01 s
            "yaw_damping": 0.0,  # came in 2007-08
        },
        "sensors": {
            "axis_reading": "z_axis",  # A.column(2) in getSensors, 6d7509f2 to 8da1fa5b
            "ir_inset": 0.0,
            "ir_order": "lpzrobots",
            "ir_range": 2.0,
            "ir_exponent": 1.5,
        },
    },
    # "lpzrobots-ode" is today's sphere with ODE's contact and step modelled as LpzRobots runs
    # them (docs/lpzrobots.md, "Open loop"): the substance spring 2000 N/m, its damper 25 N s/m
    # plus the 20 N s/m that ODE's implicit 0.01 s step adds, friction that yields as ODE's
    # force-dependent slip (elliptic cone at impratio 1: 0.025 m/s per N, theirs 0.02), and four
    # MuJoCo steps per 0.01 s step. Under the open-loop sine drive it rolls within 20 % of
    # LpzRobots' sphere at every point of the grid, where the default is at half of it under
    # fast, strong drives; a step costs about 2.4 times the default's. "session" values are laid
    # under the config's own top-level values.
    "lpzrobots-ode": {
        "robot": {"contact_stiffness": 2000.0, "contact_damping": 45.0},
        "session": {"cone": "elliptic", "impratio": 1.0, "physics_substeps": 4},
    },
}
ROBOT_PRESET_NAMES: tuple[str, ...] = tuple(ROBOT_PRESETS)
PRESET_SESSION_KEYS = frozenset(k for p in ROBOT_PRESETS.values() for k in p.get("session", {}))


def _with_robot_preset(data: Any) -> Any:
    """A config's data with its robot preset's values laid under the robot and sensor
    values it sets itself (a config without a preset is LpzRobots' sphere of today)."""
    if not isinstance(data, dict) or data.get("robot_preset", "lpzrobots") not in ROBOT_PRESETS:
        return data
    preset = ROBOT_PRESETS[data.get("robot_preset", "lpzrobots")]
    if not preset:
        return data
    data = preset.get("session", {}) | dict(data)
    for part, values in preset.items():
        if part == "session":
            continue
        own = data.get(part, {})
        if isinstance(own, dict):  # a RobotConfig or SensorConfig given whole stays as it is
            data[part] = values | own  # (so does a field assigned on a built config)
    return data


def _rule_of(value: Any) -> str:
    """The rule a controller config names; a config without one (older snapshots) is the
    paper's rule."""
    if isinstance(value, dict):
        return value.get("rule", DEFAULT_RULE)
    return getattr(value, "rule", DEFAULT_RULE)


def rule_config_union(rules: tuple[Rule, ...]) -> Any:
    """The tagged union of the rules' configs, for pydantic: each config is chosen by its
    ``rule`` field (``_rule_of``)."""
    tagged = tuple(Annotated[rule.config, Tag(rule.name)] for rule in rules)
    return Annotated[Union[tagged], Discriminator(_rule_of)]  # noqa: UP007 (built at run time)


if TYPE_CHECKING:  # for type checkers, which cannot read a union built at run time
    from .controllers.rule import RuleSettings as RuleConfig
else:
    # Any rule's config: the rule and its parameters, the paper's rule by default. Each rule's
    # config lives in its module under core/controllers and names itself in its ``rule``
    # field; the union is derived from the registry's list.
    RuleConfig = rule_config_union(ALL_RULES)


class SessionConfig(_Model):
    """A whole run: the world, the robots in it, timing and the seed."""

    scene: str = Field(
        default="plane",
        min_length=1,
        description="A scene name in scenes/ or a path to an MJCF file.",
    )
    robots: int = Field(
        default=1,
        ge=1,
        le=MAX_ROBOTS,
        description="Number of robots, each with its own controller.",
    )
    seed: int = Field(
        default=0, ge=0, lt=2**63, description="Drives every random number of the run."
    )
    physics_dt: float = Field(
        default=0.01, ge=0.001, le=0.02, description="Physics step (LpzRobots: 0.01 s)."
    )
    physics_substeps: int = Field(
        default=1,
        ge=1,
        le=16,
        description="MuJoCo steps per physics step, servo forces held (1: as before; 4 cuts "
        "the step error of fast masses in a spinning shell, which ODE's LpzRobots lacks).",
    )
    control_every: int = Field(
        default=1, ge=1, le=20, description="Physics steps per control step (1: 100 Hz)."
    )
    impratio: float = Field(
        default=1.0,
        ge=1.0,
        le=1000.0,
        description="Friction hardness (MuJoCo impratio); 1 with the pyramid cone.",
    )
    cone: Literal["pyramidal", "elliptic"] = Field(
        default="pyramidal", description="Friction cone (ODE in LpzRobots: a pyramid)."
    )
    record_hz: float = Field(
        default=20.0, gt=0.0, le=1000.0, description="Trajectory rows per simulated second."
    )
    robot_preset: RobotPreset = Field(
        default="lpzrobots",
        description="The sphere of an era of LpzRobots: lpzrobots (since 2007-08, the "
        "defaults), paper2006 (the paper's: 2005 servo, stops 1.1, friction 2, no yaw "
        "damping, IR from the shell in LpzRobots' order) or lpzrobots-ode (today's with "
        "ODE's contact spring, its slip and 4 substeps: LpzRobots' open-loop speeds within "
        "20 %, 2.4x the cost); values set explicitly win.",
    )
    robot: RobotConfig = Field(default_factory=RobotConfig)
    sensors: SensorConfig = Field(default_factory=SensorConfig)
    controller: RuleConfig = Field(default_factory=RULES[DEFAULT_RULE].config)
    own_controllers: dict[Annotated[int, Field(ge=0, lt=MAX_ROBOTS)], RuleConfig] = Field(
        default_factory=dict,
        # Snapshots written before 2026-12-16 call it sphere_controllers.
        validation_alias=AliasChoices("own_controllers", "sphere_controllers"),
        description="Robots that run a controller of their own, by index from 0 (indices "
        "beyond the robots in the world are ignored); the others run `controller`.",
    )

    @model_validator(mode="before")
    @classmethod
    def _apply_robot_preset(cls, data: Any) -> Any:
        return _with_robot_preset(data)

    @field_validator("scene", mode="before")
    @classmethod
    def _scene_path_as_text(cls, scene: Any) -> Any:
        """A scene file given as any os.PathLike (a pathlib.Path) is its path as text."""
        return os.fspath(scene) if isinstance(scene, os.PathLike) else scene

    @model_validator(mode="after")
    def _invertible_sensitivity(self) -> SessionConfig:
        if self.n_sensors > MAX_SENSORS:
            raise ValueError(
                f"sensors {self.sensors.kind} give {self.n_sensors} values; the compiled loop "
                f"takes at most {MAX_SENSORS}"
            )
        problem = sensitivity_problem(self)
        if problem:
            raise ValueError(problem)
        return self

    def controller_of(self, robot: int) -> RuleConfig:
        """The controller config (rule and parameters) robot ``robot`` runs."""
        return self.own_controllers.get(robot, self.controller)

    def own_controller(self, robot: int) -> RuleConfig:
        """Robot ``robot``'s own controller config, split off from the shared one on first
        use, so that a change to it changes that robot only."""
        if robot not in self.own_controllers:
            own = self.controller.model_copy()
            self.own_controllers = {**self.own_controllers, robot: own}
        return self.own_controllers[robot]

    def robot_controllers(self) -> list[RuleConfig]:
        """Every robot's controller config, in robot order."""
        return [self.controller_of(r) for r in range(self.robots)]

    @property
    def n_sensors(self) -> int:
        """Sensor values each controller sees."""
        return SENSOR_COUNTS[self.sensors.kind]

    @property
    def control_dt(self) -> float:
        """Simulated seconds between two control steps."""
        return self.physics_dt * self.control_every


def sensitivity_problem(config: SessionConfig) -> str | None:
    """Why the paper's rule cannot run as configured, or None: with more sensors than motors
    its L is singular, so Q = L L^T + lambda I needs lambda > 0."""
    for controller in [config.controller, *config.own_controllers.values()]:
        regularization = getattr(controller, "regularization", None)
        if regularization is not None and regularization <= 0 and config.n_sensors > N_MOTORS:
            return "regularization must be > 0 with more sensors than motors (ir, axis+ir)"
    return None


def merged_settings(base: dict[str, Any], settings: dict[str, Any]) -> dict[str, Any]:
    """A SessionConfig dump with ``settings`` laid over it: nested dicts merge field by field,
    and a controller naming another rule starts from that rule's defaults."""
    from .controllers.registry import controller_config

    merged = {key: dict(value) if isinstance(value, dict) else value for key, value in base.items()}
    for key, value in settings.items():
        if not isinstance(value, dict):
            merged[key] = value
            continue
        if key == "controller" and value.get("rule", merged[key]["rule"]) != merged[key]["rule"]:
            merged[key] = controller_config(value["rule"]).model_dump()
        merged[key] = merged[key] | value
    return merged
