"""Session snapshots: one versioned JSON document holding everything needed to resume exactly.

A snapshot can come from anyone, so it is only ever parsed as JSON through these pydantic
models (never unpickled), with size limits (also after gunzip), finite numbers only, and
shapes checked against the config it carries. Loading builds a new Session; nothing running
is touched until the whole document has been checked.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import os
import zlib
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .config import N_MOTORS, SessionConfig
from .errors import first_error_line
from .files import write_atomically
from .world.scene import SCENES_DIR, resolve_scene

FORMAT_VERSION = 1
# Each servo's saved state: target, integral, last error, started. A fact of this document;
# core/session/session_snapshot.py checks at import that the compiled loop (loop.h's
# LTR_SERVO_STATE) agrees, so the format itself never loads the library.
SERVO_STATE = 4
DEFAULT_MAX_BYTES = 8 * 1024 * 1024  # on disk or uploaded, and again after gunzip
RECENT_SECONDS = 120.0  # trajectory kept in a snapshot so plots resume where they were

Finite = Annotated[float, Field(allow_inf_nan=False)]
Vector = list[Finite]
Matrix = list[Vector]
Stack = list[Matrix]
Stack4 = list[Stack]


class SnapshotError(ValueError):
    """A snapshot that cannot be read or used; the message says what is wrong, in one line."""


def app_version() -> str:
    try:
        return version("letitroll")
    except PackageNotFoundError:
        return "unknown"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)


class SceneCopy(_Strict):
    """The scene file the session ran in, carried along so the snapshot loads anywhere."""

    name: str = Field(min_length=1, max_length=4096)
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    text: str
    sidecar: str | None = None

    @model_validator(mode="after")
    def _hash_matches(self) -> SceneCopy:
        if hashlib.sha256(self.text.encode()).hexdigest() != self.sha256:
            raise ValueError("scene text does not match its sha256")
        return self


class GeneratorState(_Strict):
    """The state of one numpy PCG64 generator."""

    bit_generator: Literal["PCG64"]
    state: int = Field(ge=0, lt=2**128)
    inc: int = Field(ge=0, lt=2**128)
    has_uint32: int = Field(ge=0, le=1)
    uinteger: int = Field(ge=0, lt=2**32)

    @classmethod
    def of(cls, generator: np.random.Generator) -> GeneratorState:
        raw = generator.bit_generator.state
        return cls(
            bit_generator=raw["bit_generator"],
            state=raw["state"]["state"],
            inc=raw["state"]["inc"],
            has_uint32=raw["has_uint32"],
            uinteger=raw["uinteger"],
        )

    def generator(self) -> np.random.Generator:
        bit_generator = np.random.PCG64()
        bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": self.state, "inc": self.inc},
            "has_uint32": self.has_uint32,
            "uinteger": self.uinteger,
        }
        return np.random.Generator(bit_generator)


class ControllerSnapshot(_Strict):
    """Every controller's learning state (stacked over robots) and the sensor noise filter."""

    C: Stack
    H: Matrix
    A: Stack
    B: Matrix
    x_prev: Matrix
    y_prev: Matrix
    has_prev: list[Annotated[int, Field(ge=0, le=1)]]
    xi: Matrix
    error: Vector
    reinitialisations: list[Annotated[int, Field(ge=0)]]
    noise_state: Matrix
    rule_state: Matrix = Field(
        default_factory=list, description="What the rule keeps beyond C, H, A, B (may be none)."
    )


class RecordingSnapshot(_Strict):
    """The recent trajectory rows (see ``core.loop.recorder.Trajectory``)."""

    t: Vector
    position: Stack
    sensors: Stack
    motors: Stack
    xi_norm: Matrix
    error: Matrix
    response: Stack4
    # rows saved before these were recorded lack them: empty, then NaN when restored
    body_rate: Stack = Field(default_factory=list)
    mass_height: Stack = Field(default_factory=list)
    shell_contacts: Matrix = Field(default_factory=list)


class SeriesSnapshot(_Strict):
    """One thinned time series of a viewer: times (K,) and rows (K, width)."""

    t: Vector
    values: Matrix


class ViewerBuffers(_Strict):
    """What a live viewer (the lab) plots, so its plots resume where they were: plain data
    the viewer gives and takes back, checked for finiteness here and for shape by the viewer."""

    series: dict[str, SeriesSnapshot]
    path: Vector  # path length so far per robot, diameters
    last_xy: Matrix | None  # last recorded x-y of every robot
    emergence: list[Finite | None]


def _with_old_motor_sign(data: object) -> object:
    """A snapshot from before RobotConfig.motor_sign drove its masses the other way round
    (motor +1 to +travel): it resumes so, exactly where it was."""
    if not isinstance(data, dict) or not isinstance(data.get("config"), dict):
        return data
    config = data["config"]
    robot = config.get("robot")
    if isinstance(robot, dict) and "motor_sign" not in robot:
        data = {**data, "config": {**config, "robot": {**robot, "motor_sign": 1}}}
    return data


def _with_old_axis_reading(data: object) -> object:
    """A snapshot from before SensorConfig.axis_reading read row 2 of R in every preset
    (paper2006 now reads column 2, as db9f607f did): it resumes so, exactly as it was."""
    if not isinstance(data, dict) or not isinstance(data.get("config"), dict):
        return data
    config = data["config"]
    sensors = config.get("sensors")
    if isinstance(sensors, dict) and "axis_reading" not in sensors:
        sensors = {**sensors, "axis_reading": "z_projection"}
        data = {**data, "config": {**config, "sensors": sensors}}
    return data


class Snapshot(_Strict):
    """A whole session at one moment."""

    format_version: int
    app_version: str
    created: datetime
    scene: SceneCopy
    config: SessionConfig
    physics_state: Vector  # MuJoCo's mjSTATE_INTEGRATION of the whole world
    step_count: int = Field(ge=0)
    controllers: ControllerSnapshot
    noise_generator: GeneratorState
    controller_generators: list[GeneratorState]
    emergence_time_s: Finite | None = None  # snapshots before 2026-12-17: sphere 0's time
    emergence_state: list[dict[str, Any]] | None = Field(
        default=None, description="Each sphere's emergence streams (core/loop/emergence.py)."
    )
    servo_state: list[list[list[Finite]]] | None = Field(
        default=None, description="Each servo's target, integral, last error, started (R, 3, 4)."
    )
    recording: RecordingSnapshot
    viewer: ViewerBuffers | None = None
    twin: Snapshot | None = Field(
        default=None,
        description="The lab's frozen twin: this session with learning frozen, in a world "
        "of its own (app/twin.py); the lab's viewer buffers hold both.",
    )

    @model_validator(mode="before")
    @classmethod
    def _known_version(cls, data: object) -> object:
        if isinstance(data, dict) and data.get("format_version") != FORMAT_VERSION:
            raise ValueError(
                f"unknown format version {data.get('format_version')!r} "
                f"(this letitroll reads version {FORMAT_VERSION})"
            )
        return _with_old_axis_reading(_with_old_motor_sign(data))

    @model_validator(mode="after")
    def _shapes_fit_the_config(self) -> Snapshot:
        from .controllers.registry import state_width

        R, m, n = self.config.robots, N_MOTORS, self.config.n_sensors
        state_size = state_width(self.config.robot_controllers(), n, m)
        c = self.controllers
        expected = {
            "C": (R, m, n),
            "H": (R, m),
            "A": (R, n, m),
            "B": (R, n),
            "x_prev": (R, n),
            "y_prev": (R, m),
            "has_prev": (R,),
            "xi": (R, n),
            "error": (R,),
            "reinitialisations": (R,),
            "noise_state": (R, n),
            "rule_state": (R, state_size),
        }
        for name, shape in expected.items():
            check_shape(f"controllers.{name}", getattr(c, name), shape)
        if self.servo_state is not None:
            check_shape("servo_state", self.servo_state, (R, m, SERVO_STATE))
        if len(self.controller_generators) != R:
            raise ValueError(
                f"controller_generators has {len(self.controller_generators)}, need {R}"
            )
        rows = len(self.recording.t)
        rec = self.recording
        for name, shape in {
            "position": (rows, R, 3),
            "sensors": (rows, R, n),
            "motors": (rows, R, m),
            "xi_norm": (rows, R),
            "error": (rows, R),
            "response": (rows, R, m, m),
        }.items():
            check_shape(f"recording.{name}", getattr(rec, name), shape)
        for name, shape in {
            "body_rate": (rows, R, 3),
            "mass_height": (rows, R, 3),
            "shell_contacts": (rows, R),
        }.items():
            if getattr(rec, name):  # absent from older snapshots
                check_shape(f"recording.{name}", getattr(rec, name), shape)
        return self


def check_shape(name: str, values: list, shape: tuple[int, ...]) -> None:
    """Raise if a nested list is ragged or not of ``shape``."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except ValueError:
        raise ValueError(f"{name} is ragged") from None
    if array.shape != shape and not (array.size == 0 and 0 in shape):
        sensors = "" if len(shape) < 2 else " (does it match the sensors in the config?)"
        raise ValueError(f"{name} has shape {array.shape}, need {shape}{sensors}")


# ---------------------------------------------------------------- reading and writing
GZIP_MAGIC = b"\x1f\x8b"


def parse_snapshot(data: bytes, max_bytes: int = DEFAULT_MAX_BYTES, name: str = "") -> Snapshot:
    """Bytes of a snapshot file (JSON, or gzip of JSON) to a checked Snapshot; ``name``, the
    file's name, lets the message say that a ``.gz`` file is not gzip at all."""
    if len(data) > max_bytes:
        raise SnapshotError(f"snapshot is {len(data)} bytes, over the limit of {max_bytes}")
    if data[:2] != GZIP_MAGIC and name.lower().endswith(".gz"):
        raise SnapshotError("named .gz but not gzip (it lacks gzip's first two bytes)")
    if data[:2] != GZIP_MAGIC and data.lstrip()[:1] not in (b"{", b"["):
        raise SnapshotError("not a usable snapshot: neither JSON nor gzip")
    if data[:2] == GZIP_MAGIC:
        try:
            with gzip.GzipFile(fileobj=io.BytesIO(data)) as stream:
                data = stream.read(max_bytes + 1)
        except (OSError, EOFError, zlib.error) as error:
            raise SnapshotError(f"snapshot is not valid gzip: {error}") from None
        if len(data) > max_bytes:
            raise SnapshotError(f"snapshot unpacks to over {max_bytes} bytes")
    try:
        return Snapshot.model_validate_json(data)
    except ValidationError as error:
        raise SnapshotError(f"not a usable snapshot: {first_error_line(error)}") from None


def read_snapshot(path: str | os.PathLike[str], max_bytes: int = DEFAULT_MAX_BYTES) -> Snapshot:
    """Read and check a snapshot file (a str or a path; ``.gz`` or not, as its bytes say)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise SnapshotError(f"{path} is {size} bytes, over the limit of {max_bytes}")
        return parse_snapshot(path.read_bytes(), max_bytes, path.name)
    except OSError as error:
        raise SnapshotError(f"cannot read snapshot {path}: {error.strerror}") from None


def snapshot_bytes(snapshot: Snapshot, gzipped: bool = False) -> bytes:
    """The file contents of a snapshot (gzip when asked; mtime 0 so equal snapshots match)."""
    text = snapshot.model_dump_json().encode()
    return gzip.compress(text, mtime=0) if gzipped else text


def write_snapshot(snapshot: Snapshot, path: str | os.PathLike[str]) -> None:
    """Write a snapshot to ``path`` (a str or a path); gzip when the name ends in .gz.
    Written whole or not at all."""
    path = Path(path)
    write_atomically(path, snapshot_bytes(snapshot, gzipped=path.suffix == ".gz"))


# ------------------------------------------------------------------------- scenes
def scene_copy(scene: str) -> SceneCopy:
    """The scene file (and sidecar) of ``scene`` as text with its hash."""
    path = resolve_scene(scene)
    text = path.read_text()
    sidecar = path.with_suffix(".json")
    return SceneCopy(
        name=path.stem if path.parent == SCENES_DIR else str(path),
        sha256=hashlib.sha256(text.encode()).hexdigest(),
        text=text,
        sidecar=sidecar.read_text() if sidecar.is_file() else None,
    )


def cache_dir() -> Path:
    """Where scenes carried by snapshots are written when they are not on this machine."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "letitroll" / "scenes"


def materialise_scene(copy: SceneCopy) -> str:
    """A scene reference to load ``copy``: the local file if identical, else a cached copy."""
    try:
        local = resolve_scene(copy.name)
        if hashlib.sha256(local.read_bytes()).hexdigest() == copy.sha256:
            return copy.name
    except (ValueError, OSError):
        pass
    folder = cache_dir() / copy.sha256[:16]
    folder.mkdir(parents=True, exist_ok=True)
    stem = Path(copy.name).stem or "scene"
    target = folder / f"{stem}.xml"
    if copy.sidecar is not None:  # the sidecar first: a scene file found is a whole pair
        write_atomically(target.with_suffix(".json"), copy.sidecar)
    write_atomically(target, copy.text)
    return str(target)


def now() -> datetime:
    return datetime.now(UTC)


SNAPSHOT_SUFFIXES = (".json", ".json.gz")


def path_in_folder(folder: Path, name: str) -> Path:
    """``folder/name`` for a plain snapshot file name; anything that could reach outside the
    folder (separators, '..', hidden names) or is not a snapshot name raises SnapshotError."""
    if (
        not name
        or Path(name).name != name
        or name.startswith(".")
        or "\\" in name
        or not name.endswith(SNAPSHOT_SUFFIXES)
    ):
        raise SnapshotError(f"not a snapshot name in the folder: {name!r}")
    path = (folder / name).resolve()
    if path.parent != folder.resolve():
        raise SnapshotError(f"not a snapshot name in the folder: {name!r}")
    return path


def list_snapshots(folder: Path) -> list[str]:
    """Snapshot file names in ``folder``, newest first (none if it does not exist)."""
    if not folder.is_dir():
        return []
    files = [p for p in folder.iterdir() if p.is_file() and p.name.endswith(SNAPSHOT_SUFFIXES)]
    return [p.name for p in sorted(files, key=lambda p: p.stat().st_mtime, reverse=True)]


def snapshot_name(snapshot: Snapshot) -> str:
    """A file name that says what is inside: scene, sensors, simulated time, when it was made."""
    scene = Path(snapshot.scene.name).stem or "scene"
    time = snapshot.step_count * snapshot.config.control_dt
    stamp = snapshot.created.strftime("%Y%m%d-%H%M%S")
    return f"letitroll-{scene}-{snapshot.config.sensors.kind}-t{time:.0f}s-{stamp}.json.gz"
