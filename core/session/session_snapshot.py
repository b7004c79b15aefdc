"""A session saved to a Snapshot and made again from one, to the bit: physics state, learning
arrays, generators, servos and the recent rows."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from typing import TYPE_CHECKING, TypeVar

import mujoco
import numpy as np

from .. import snapshot as snapshot_format
from ..controllers.arrays import ControllerArrays
from ..loop import servo
from ..loop.recorder import Trajectory
from ..snapshot import Snapshot
from ..world.scene import SceneError

if TYPE_CHECKING:  # a session module imports this one when it saves or loads
    from ..config import SessionConfig
    from .session_parts import SessionParts as Session

# Checked here, where a session meets its document, so that a run that saves no snapshot
# does not import the format (its pydantic models) to start.
if servo.SERVO_STATE != snapshot_format.SERVO_STATE:
    raise ImportError(
        f"loop.h keeps {servo.SERVO_STATE} values per servo, the snapshot format "
        f"{snapshot_format.SERVO_STATE}: change both together (and FORMAT_VERSION)"
    )

S = TypeVar("S", bound="Session")  # the class a snapshot is made again as


def snapshot_of(session: Session, viewer: snapshot_format.ViewerBuffers | None = None) -> Snapshot:
    """Everything needed to resume this session exactly, as a checked Snapshot (with a
    viewer's plot buffers when one gives them)."""
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(session.model, kind))
    mujoco.mj_getState(session.model, session.data, state, kind)
    trajectory = session.recorder.trajectory()
    recent = (
        trajectory.t >= session.time - snapshot_format.RECENT_SECONDS
        if len(trajectory.t)
        else slice(0, 0)
    )
    learning = {f.name: getattr(session.arrays, f.name).tolist() for f in fields(ControllerArrays)}
    return snapshot_format.Snapshot(
        format_version=snapshot_format.FORMAT_VERSION,
        app_version=snapshot_format.app_version(),
        created=snapshot_format.now(),
        scene=snapshot_format.scene_copy(session.config.scene),
        config=session.config.model_copy(deep=True),
        physics_state=state.tolist(),
        step_count=session.step_count,
        controllers=snapshot_format.ControllerSnapshot(
            **learning, noise_state=session.noise_state.tolist()
        ),
        noise_generator=snapshot_format.GeneratorState.of(session.noise_rng),
        controller_generators=[
            snapshot_format.GeneratorState.of(g) for g in session.controller_rngs
        ],
        emergence_time_s=session.emergence.pinned[0],  # an older snapshot's time, kept
        emergence_state=session.emergence.state(),
        servo_state=session.servo_state.tolist(),
        recording=snapshot_format.RecordingSnapshot(
            **{f.name: getattr(trajectory, f.name)[recent].tolist() for f in fields(Trajectory)}
        ),
        viewer=viewer,
    )


def session_from(snapshot: Snapshot, make: Callable[[SessionConfig], S]) -> S:
    """A new session in exactly the state ``snapshot`` holds (its scene comes along)."""
    config = snapshot.config.model_copy(deep=True)
    try:
        config.scene = snapshot_format.materialise_scene(snapshot.scene)
        session = make(config)
    except (SceneError, OSError) as error:
        raise snapshot_format.SnapshotError(f"snapshot's scene does not load: {error}") from None
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    size = mujoco.mj_stateSize(session.model, kind)
    if len(snapshot.physics_state) != size:
        raise snapshot_format.SnapshotError(
            f"physics_state has {len(snapshot.physics_state)} values, the scene needs {size}"
        )
    mujoco.mj_setState(session.model, session.data, np.array(snapshot.physics_state), kind)
    for field in fields(ControllerArrays):
        getattr(session.arrays, field.name)[...] = getattr(snapshot.controllers, field.name)
    session.noise_state[...] = snapshot.controllers.noise_state
    session.noise_rng = snapshot.noise_generator.generator()
    session.controller_rngs = [g.generator() for g in snapshot.controller_generators]
    for controller, generator in zip(session.controllers, session.controller_rngs, strict=True):
        controller.rng = generator
    session.step_count = snapshot.step_count
    if snapshot.servo_state is not None:  # older snapshots: the servos start afresh
        session.servo_state[...] = snapshot.servo_state
    if snapshot.emergence_state is not None:
        try:
            session.emergence.restore(snapshot.emergence_state)
        except ValueError as error:
            raise snapshot_format.SnapshotError(str(error)) from None
    session.emergence.pinned[0] = snapshot.emergence_time_s
    rows = snapshot.recording
    if rows.t:
        saved = {
            f.name: np.asarray(getattr(rows, f.name), dtype=np.float64) for f in fields(Trajectory)
        }
        count, R = len(rows.t), session.config.robots
        for name, shape in (("body_rate", (count, R, 3)), ("mass_height", (count, R, 3)),
                            ("shell_contacts", (count, R))):  # fmt: skip
            if saved[name].size == 0:  # an older snapshot: not recorded then
                saved[name] = np.full(shape, np.nan)
        session.recorder.add(Trajectory(**saved))
    return session
