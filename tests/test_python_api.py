"""The Python API as a program or a notebook uses it: ``from letitroll import ...``; it reaches
the lab and the batch: ``letitroll.serve(session)`` opens the lab where a script's session
stands, ``letitroll.run_many`` and ``SessionBatch`` run many sessions on MuJoCo's batch
(README's examples run in tests/test_readme.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import letitroll
from letitroll import SessionConfig
from letitroll.core.session.session import Session

SECONDS = 40.0  # simulated before serving: the lab, paced at real time, would need 40 s more


class OwnPath(os.PathLike):
    """A path type of a user's own, known only by ``__fspath__``."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __fspath__(self) -> str:
        return self.text


def test_snapshots_take_a_str_or_any_path_like(tmp_path: Path) -> None:
    """`write_snapshot(snapshot, "snap.json.gz")` raised AttributeError: 'str' object has no
    attribute 'suffix'."""
    from letitroll import read_snapshot, write_snapshot

    session = Session(SessionConfig(seed=1))
    session.run(0.5)
    snapshot = session.snapshot()
    as_text, own = str(tmp_path / "snap.json.gz"), OwnPath(str(tmp_path / "own.json"))
    write_snapshot(snapshot, as_text)
    write_snapshot(snapshot, own)
    assert Path(as_text).read_bytes()[:2] == b"\x1f\x8b", "gzipped, as the name says"
    assert json.loads(Path(own.text).read_text())["format_version"] >= 1
    for path in (as_text, own, Path(as_text)):
        assert read_snapshot(path).step_count == snapshot.step_count


def test_dir_lists_the_public_names_and_not_the_module_s_imports() -> None:
    """`dir(letitroll)` listed Any, TYPE_CHECKING, annotations, importlib and no Session."""
    code = "import letitroll; print(' '.join(dir(letitroll)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    names = set(done.stdout.split())
    import letitroll

    assert set(letitroll.__all__) <= names and "Session" in names
    assert not names & {"Any", "TYPE_CHECKING", "annotations", "importlib"}


def test_a_second_run_returns_the_rows_it_ran() -> None:
    """A second `session.run(30)` returned every row from t = 0.05, not the 30 s it ran."""
    session = Session(SessionConfig(seed=3))
    first = session.run(2.0)
    second = session.run(3.0)
    step = 1 / session.config.record_hz
    assert np.isclose(first.t[0], step) and np.isclose(first.t[-1], 2.0)
    assert np.isclose(second.t[0], 2.0 + step) and np.isclose(second.t[-1], 5.0)
    assert len(second.t) == round(3.0 * session.config.record_hz)
    whole = session.recorder.trajectory()  # the session's whole history is still kept
    np.testing.assert_array_equal(np.concatenate([first.position, second.position]), whole.position)


def test_a_batch_s_second_run_returns_the_rows_it_ran() -> None:
    from letitroll.core.session.batch import SessionBatch

    configs = [SessionConfig(seed=seed) for seed in (1, 2)]
    with SessionBatch(configs) as batch:
        batch.run(1.0)
        again = batch.run(1.0)
    for rows in again:
        assert np.isclose(rows.t[0], 1.05) and np.isclose(rows.t[-1], 2.0)


def test_a_scene_file_may_be_given_as_a_path(tmp_path: Path) -> None:
    from letitroll.core.world.scene import SCENES_DIR

    scene = tmp_path / "flat.xml"
    scene.write_text((SCENES_DIR / "plane.xml").read_text())
    config = SessionConfig(scene=scene)  # type: ignore[arg-type]  # a Path, as users pass it
    assert config.scene == str(scene)
    assert Session(config).run(0.1).t[-1] > 0


@pytest.mark.slow  # its processes start in helpers, or it films: not derived
def test_serve_opens_the_lab_where_the_session_stands(free_port, wait_for, tmp_path: Path):
    session = letitroll.Session(SessionConfig(seed=4))
    session.run(seconds=SECONDS)
    steps, C = session.step_count, session.arrays.C.copy()
    lab = letitroll.serve(session, port=free_port(), snapshots=tmp_path)
    try:
        # The lab's thread loads the session's snapshot before its first step, so its time
        # is past SECONDS long before a fresh lab at real time could get there.
        wait_for(lambda: lab.sim.frame.status.time >= SECONDS, timeout=120.0, what="resumed")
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
