"""Many independent runs in one process, stepped together by MuJoCo's own batch (mjbatch.h).

Runs whose models have the same structure share one ``mjBatch``: a physical value that
differs between them (a friction, a mass) becomes a per-simulation model field
(``mjb_expand``), so the batch holds one model, not one per run. ``mjb_apply`` runs the C
closed loop of every run on MuJoCo's thread pool; each run's learning state stays in its
own Session's arrays and its physics state is its row of the batch's integration states, so
a run in a batch executes exactly what the same run alone executes, bit for bit, at any
thread count. Runs whose models cannot share a batch (another scene) get a batch of their own.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from ..config import SessionConfig
from ..loop import closed_loop
from ..loop.native import ffi, lib
from ..loop.recorder import Trajectory
from .session import CHUNK_STEPS, PreparedCall, Session

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# Control steps per batch call on long stretches: each call costs every run its Python set-up
# (noise, room for rows, the loop struct), so a batch takes longer strides than a session.
BATCH_CHUNK_STEPS = 5 * CHUNK_STEPS


def usable_cores() -> int:
    """The cores this process may run on (a container's share, not the host's count)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def model_arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every array of the model by the name ``mjb_expand`` knows it by (mjOption's fields
    as 'opt.<name>', as mjOption keeps them: float64 or int32)."""
    values: dict[str, np.ndarray] = {}
    for name in dir(model):
        value = getattr(model, name, None) if not name.startswith("_") else None
        if isinstance(value, np.ndarray):
            values[name] = value
    for name in dir(model.opt):
        value = getattr(model.opt, name, None) if not name.startswith("_") else None
        if isinstance(value, int | float | np.ndarray) and not isinstance(value, bool):
            array = np.asarray(value)
            values[f"opt.{name}"] = array.astype(
                np.float64 if array.dtype.kind == "f" else np.int32
            )
    return values


def sizes(model: mujoco.MjModel) -> tuple[tuple[str, int], ...]:
    """The model's sizes (nq, nv, ngeom, ...): runs of one batch have the same."""
    return tuple(
        (name, value)
        for name in dir(model)
        if name.startswith("n") and isinstance(value := getattr(model, name, None), int)
    )


def share_a_batch(models: Sequence[mujoco.MjModel]) -> list[tuple[list[int], list[str]]]:
    """The models split into groups that can share one batch, each with the fields its
    models differ in (all of which ``mjb_expand`` can give per-simulation values): models of
    other sizes, or that differ in a field that cannot be expanded (a terrain's heights, a
    geom's type), go to groups of their own."""
    by_sizes: dict[tuple[tuple[str, int], ...], list[int]] = {}
    for k, model in enumerate(models):
        by_sizes.setdefault(sizes(model), []).append(k)
    groups: list[tuple[list[int], list[str]]] = []
    for members in by_sizes.values():
        arrays = [model_arrays(models[k]) for k in members]
        differing = [
            name
            for name, first in arrays[0].items()
            if any(not np.array_equal(first, other[name]) for other in arrays[1:])
        ]
        if not differing:  # the usual sweep over seeds: no probe of what can be expanded
            groups.append((members, []))
            continue
        from mujoco.batch import MODEL_FIELDS  # its import builds a probe batch (0.2 s)

        fixed = [name for name in differing if name not in MODEL_FIELDS]
        expandable = [name for name in differing if name in MODEL_FIELDS]
        by_fixed: dict[tuple[bytes, ...], list[int]] = {}
        for k, values in zip(members, arrays, strict=True):
            by_fixed.setdefault(tuple(values[n].tobytes() for n in fixed), []).append(k)
        groups.extend((subgroup, expandable) for subgroup in by_fixed.values())
    return groups


@dataclass
class _Group:
    """One mjBatch and the runs it steps (their indices into ``SessionBatch.sessions``)."""

    batch: Any  # cdata mjBatch *
    members: list[int]
    expanded: list[str]  # the model fields given per-simulation values
    states: np.ndarray  # (nsim, nstate) live view of the batch's integration states


class SessionBatch:
    """K sessions (any configs) stepped together; ``sessions[k]`` is run k."""

    def __init__(self, configs: Sequence[SessionConfig], threads: int | None = None) -> None:
        self.sessions = [Session(config) for config in configs]
        self.threads = max(1, min(threads or usable_cores(), len(self.sessions)))
        models = [session.model for session in self.sessions]
        self._groups = [self._make_group(m, fields) for m, fields in share_a_batch(models)]

    def _make_group(self, members: list[int], fields: list[str]) -> _Group:
        """An mjBatch over the first member's model, with ``fields`` (where the members'
        models differ) expanded to each run's own values."""
        models = [self.sessions[k].model for k in members]
        error = ffi.new("char[]", 500)
        model = closed_loop.model_pointer(models[0])
        batch = lib.ltr_make_batch(model, len(members), self.threads, error, 500)
        if batch == ffi.NULL:
            raise RuntimeError(f"MuJoCo could not make a batch: {ffi.string(error).decode()}")
        batch = ffi.gc(batch, lib.mjb_deleteBatch)
        arrays = [model_arrays(model) for model in models] if fields else []
        for name in fields:
            first = arrays[0][name]
            size, elemsize = ffi.new("int *"), ffi.new("int *")
            raw = lib.mjb_expand(batch, name.encode(), size, elemsize)
            if raw == ffi.NULL or elemsize[0] != first.dtype.itemsize:
                raise RuntimeError(f"MuJoCo cannot give {name} per-simulation values")
            per_sim = np.frombuffer(
                ffi.buffer(raw, len(models) * size[0] * elemsize[0]), dtype=first.dtype
            ).reshape(len(models), size[0])
            for row, values in zip(per_sim, arrays, strict=True):
                row[:] = values[name].ravel()
        nstate = lib.mjb_nstate(batch)
        states = np.frombuffer(
            ffi.buffer(lib.mjb_state(batch), len(members) * nstate * 8), dtype=np.float64
        ).reshape(len(members), nstate)
        return _Group(batch, members, fields, states)

    def __len__(self) -> int:
        return len(self.sessions)

    @property
    def expanded_fields(self) -> list[str]:
        """The model fields given per-simulation values, over all batches."""
        return sorted({name for group in self._groups for name in group.expanded})

    def _run_group(self, group: _Group, calls: dict[int, PreparedCall]) -> None:
        """Every member's call on the group's batch, to its end: a part ends early where a
        robot diverged, and the call then goes on from there."""
        sessions = [self.sessions[k] for k in group.members]
        for row, session in zip(group.states, sessions, strict=True):
            mujoco.mj_getState(session.model, session.data, row, STATE)
        while any(calls[k].done < calls[k].steps for k in group.members):
            loops = [s.loop_for(calls[k]) for k, s in zip(group.members, sessions, strict=True)]
            pointers = ffi.new("ltrLoop *[]", [loop.loop for loop in loops])
            failed = lib.ltr_run_batch(group.batch, pointers)
            statuses = lib.mjb_status(group.batch)
            for i, (k, session, loop) in enumerate(
                zip(group.members, sessions, loops, strict=True)
            ):
                if not statuses[i]:
                    session.finish_part(calls[k], loop)
            if failed:  # the others are whole; MuJoCo left a failed run's physics as it was
                for row, session in zip(group.states, sessions, strict=True):
                    mujoco.mj_setState(session.model, session.data, row, STATE)
                sim = next(i for i in range(len(sessions)) if statuses[i])
                message = ffi.string(lib.mjb_error(group.batch, sim)).decode()
                raise RuntimeError(f"MuJoCo failed in run {group.members[sim]}: {message}")
        for row, session in zip(group.states, sessions, strict=True):
            mujoco.mj_setState(session.model, session.data, row, STATE)

    def advance(self, steps: int | Sequence[int]) -> None:
        """Advance every run by ``steps`` control steps (or run k by ``steps[k]``), all runs
        of a batch at once."""
        counts = [steps] * len(self.sessions) if isinstance(steps, int) else list(steps)
        calls = {
            k: s.prepare_call(n) for k, (s, n) in enumerate(zip(self.sessions, counts, strict=True))
        }
        for group in self._groups:
            self._run_group(group, calls)
        for k, session in enumerate(self.sessions):
            session.finish_call(calls[k])

    def replay(self, targets: Sequence[np.ndarray]) -> None:
        """Physics alone for every run, ``targets[k]`` (T, R, 3) driving run k's servos
        (``Session.replay_targets``)."""
        for session, rows in zip(self.sessions, targets, strict=True):
            session.replay_targets(rows)

    def run(self, seconds: float | Sequence[float]) -> list[Trajectory]:
        """Advance every run by ``seconds`` (or run k by ``seconds[k]``), in chunks like
        ``Session.run``; a run that has done its part waits for the others. Returns each
        run's rows of this call (as ``Session.run`` does)."""
        durations = [seconds] * len(self) if isinstance(seconds, int | float) else seconds
        totals = [
            round(t / s.config.control_dt) for t, s in zip(durations, self.sessions, strict=True)
        ]
        first = [session.recorder.row_count() for session in self.sessions]
        done = [0] * len(self)
        while any(d < t for d, t in zip(done, totals, strict=True)):
            chunk = [min(BATCH_CHUNK_STEPS, t - d) for d, t in zip(done, totals, strict=True)]
            self.advance(chunk)
            done = [d + c for d, c in zip(done, chunk, strict=True)]
        return [
            session.recorder.rows_since(count)
            for session, count in zip(self.sessions, first, strict=True)
        ]

    def close(self) -> None:
        """Free the batches (also done when the object goes)."""
        self._groups.clear()

    def __enter__(self) -> SessionBatch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


WAVE = 16  # runs per batch in ``run_many``: all cores busy, memory of a few runs' rows


def run_many(
    configs: Sequence[SessionConfig], seconds: Sequence[float], threads: int | None = None
) -> Iterator[tuple[int, Session, Trajectory]]:
    """Run ``configs[k]`` for ``seconds[k]`` each, in batches of up to ``WAVE`` runs of
    similar length; yields (k, session, trajectory) as each batch finishes."""
    order = sorted(range(len(configs)), key=lambda k: -seconds[k])
    for first in range(0, len(order), WAVE):
        wave = order[first : first + WAVE]
        with SessionBatch([configs[k] for k in wave], threads) as batch:
            trajectories = batch.run([seconds[k] for k in wave])
            yield from zip(wave, batch.sessions, trajectories, strict=True)
