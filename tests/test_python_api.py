"""The Python API reaches the lab and the batch: ``letitroll.serve(session)`` opens the lab
where a script's session stands, ``letitroll.run_many`` and ``SessionBatch`` run many sessions
on MuJoCo's batch (README's examples run in tests/test_readme.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import letitroll
from letitroll import SessionConfig

SECONDS = 40.0  # simulated before serving: the lab, paced at real time, would need 40 s more


@pytest.mark.slow
def test_serve_opens_the_lab_where_the_session_stands(free_port, wait_for, tmp_path: Path):
    session = letitroll.Session(SessionConfig(seed=4))
    session.run(seconds=SECONDS)
    steps, C = session.step_count, session.arrays.C.copy()
    lab = letitroll.serve(session, port=free_port(), snapshots=tmp_path)
    try:
        # The lab's thread loads the session's snapshot before its first step, so its time
        # is past SECONDS long before a fresh lab at real time could get there.
        wait_for(lambda: lab.sim.frame.status.time >= SECONDS, timeout=30.0, what="resumed")
        assert lab.sim.is_alive() and lab.url.startswith("http://")
    finally:
        lab.stop()
    assert session.step_count == steps and np.array_equal(session.arrays.C, C), "left as it was"


def test_run_many_is_each_session_run_alone() -> None:
    configs = [SessionConfig(seed=seed) for seed in (1, 2)]
    batched = {k: rows for k, _, rows in letitroll.run_many(configs, seconds=[1.0, 0.5])}
    for k, seconds in ((0, 1.0), (1, 0.5)):
        alone = letitroll.Session(configs[k]).run(seconds=seconds)
        assert np.array_equal(batched[k].position, alone.position), k
    with letitroll.SessionBatch(configs) as batch:
        assert len(batch.run(0.2)) == 2
