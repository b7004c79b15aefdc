"""The lab's frozen twin: the learner's session run again with learning frozen, beside it.

The twin is a Session of its own, made from the learner's config with every rule frozen (eps
0 for C, H, A and B): same seed, same start, same noise draws, in its own copy of the world,
so it never touches the learner and is exactly the twin ``letitroll reproduce`` runs. It
follows every change of the learner's settings except learning, and viewers see both as
one world of 2R spheres: the learner's R, then the twin's R (``joined_*``). The learner's
emergence is judged against the twin's window speeds, as the report judges it.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from ..core.config import SessionConfig
from ..core.loop.emergence import EmergenceWatch
from ..core.loop.recorder import Trajectory
from ..core.session.readout import Poses, Status
from ..core.session.session import Session

TWIN_LABEL = "frozen twin"


def frozen_config(config: SessionConfig) -> SessionConfig:
    """``config`` with every robot's rule frozen: the twin's settings (copied as they are,
    not validated again: a session the lab refuses to step is the learner's to say)."""
    frozen = {"frozen": True}
    own = {robot: c.model_copy(update=frozen) for robot, c in config.own_controllers.items()}
    update = {"controller": config.controller.model_copy(update=frozen), "own_controllers": own}
    return config.model_copy(deep=True, update=update)


def follow(twin: Session, learner: Session) -> None:
    """Give ``twin`` the learner's settings now, frozen: a rate changed in the lab reaches
    it (and does nothing, frozen), a new rule or sensor kind restarts it knowing nothing as
    it does the learner, noise and seed are the learner's."""
    wanted = frozen_config(learner.config)
    if wanted == twin.config:
        return
    sensors_changed = wanted.sensors.kind != twin.config.sensors.kind
    twin.config = wanted
    if sensors_changed:
        twin.set_sensors(wanted.sensors.kind)
    else:  # now, not at its next step: a viewer reads its arrays (a new rule's size) first
        twin._sync_controllers()


def joined_rows(learner: Trajectory, twin: Trajectory) -> Trajectory:
    """The rows of both sessions as one world's: the learner's robots, then the twin's
    (the two record at the same times; the shorter sets the count if they ever differ)."""
    rows = min(len(learner.t), len(twin.t))
    joined = {"t": learner.t[:rows]}
    for f in fields(Trajectory):
        if f.name == "t":
            continue
        mine, theirs = getattr(learner, f.name), getattr(twin, f.name)
        if mine.ndim < 2 or theirs.ndim < 2:  # absent in rows made elsewhere
            joined[f.name] = np.empty(0)
            continue
        joined[f.name] = np.concatenate([mine[:rows], theirs[:rows]], axis=1)
    return Trajectory(**joined)


def joined_poses(learner: Poses, twin: Poses) -> Poses:
    """Both sessions' spheres as one list; the recorded qpos is the learner's world's, then
    the twin's (the film splits it at the learner's model's nq)."""
    qpos = None
    if learner.qpos is not None and twin.qpos is not None:
        qpos = np.concatenate([learner.qpos, twin.qpos])
    return Poses(
        centre=np.concatenate([learner.centre, twin.centre]),
        wxyz=np.concatenate([learner.wxyz, twin.wxyz]),
        masses=np.concatenate([learner.masses, twin.masses]),
        qpos=qpos,
    )


def against_twin(learner: EmergenceWatch, twin: EmergenceWatch) -> tuple[list, list[str]]:
    """Each learning sphere's emergence time and line, judged against the window speeds of
    the twin and of any sphere frozen in the learner's own world (an old snapshot's pinned
    time kept, as the watch itself keeps it)."""
    speeds = [np.array(stream.speeds) for stream in twin.streams]
    in_world = [
        s for r, s in enumerate(learner.streams) if r < len(learner.frozen) and learner.frozen[r]
    ]
    speeds += [np.array(stream.speeds) for stream in in_world]
    times, lines = [], []
    for robot, stream in enumerate(learner.streams):
        pinned = learner.pinned[robot]
        if pinned is not None:
            times.append(pinned)
            lines.append(f"rolling emerged at t = {pinned:.1f} s (as saved)")
            continue
        result = stream.result(None if learner.frozen[robot] else speeds)
        times.append(result.rolling_s)
        lines.append(result.message())
    return times, lines


def joined_status(learner: Session, twin: Session) -> Status:
    """Both sessions' status as one world's (time and steps the learner's), the learner's
    emergence said against the twin and the twin's own as the frozen sphere it is."""
    mine, theirs = learner.status(), twin.status()
    times, lines = against_twin(learner.emergence, twin.emergence)
    joined: dict[str, object] = {}
    for f in fields(Status):
        a, b = getattr(mine, f.name), getattr(theirs, f.name)
        if f.name in ("time", "step_count"):
            joined[f.name] = a
        elif isinstance(a, tuple):
            joined[f.name] = (*a, *b)
        elif a is None or b is None:
            joined[f.name] = None
        else:
            joined[f.name] = np.concatenate([a, b])
    joined["emergence_s"] = (*times, *theirs.emergence_s)
    joined["emergence_messages"] = (*lines, *theirs.emergence_messages)
    return replace(mine, **joined)
