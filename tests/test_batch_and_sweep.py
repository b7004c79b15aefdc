"""Batched runs equal lone runs; sweeps write their rows, resume, and run on Dask too."""

from __future__ import annotations

import csv
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.session.batch import SessionBatch
from letitroll.core.session.session import Session
from letitroll.experiments.sweep import COLUMNS, Grid, run_one, run_sweep


@pytest.mark.parametrize("threads", [1, 2])
def test_batched_runs_are_bit_identical_to_the_same_runs_one_by_one(threads):
    """Each run of MuJoCo's batch executes the lone session's C loop: to the bit, whatever
    the thread count, with a value one run changes given to it alone, and runs of unequal
    length."""
    configs = [SessionConfig(seed=seed) for seed in range(5)]
    configs[3].sensors.kind = "ir"
    configs[4].robot.friction = 0.9  # one run's own friction: an expanded model field
    seconds = [10.0, 10.0, 7.0, 10.0, 10.0]
    with SessionBatch(configs, threads=threads) as batch:
        assert batch.expanded_fields == ["geom_friction"]
        batched = batch.run(seconds)
    for config, duration, trajectory in zip(configs, seconds, batched, strict=True):
        alone = Session(config).run(duration)
        assert np.array_equal(trajectory.position, alone.position)
        assert np.array_equal(trajectory.motors, alone.motors)
        assert np.array_equal(trajectory.response, alone.response)


def test_runs_of_other_worlds_get_batches_of_their_own():
    configs = [SessionConfig(seed=1), SessionConfig(scene="corridor", seed=1)]
    with SessionBatch(configs, threads=2) as batch:
        batched = batch.run(3.0)
    for config, trajectory in zip(configs, batched, strict=True):
        assert np.array_equal(trajectory.position, Session(config).run(3.0).position)


GRID = Grid(sensors=["axis", "ir"], eps_c=[0.03, 0.1], noise=[0.0, 0.05], seeds=2, seconds=15)


def read(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_a_sweep_writes_one_row_per_run_and_the_phase_diagram(tmp_path):
    ran = run_sweep(GRID, tmp_path)
    assert ran == 16
    rows = read(tmp_path / "runs.csv")
    assert len(rows) == 16 and list(rows[0]) == list(COLUMNS)
    assert {r["key"] for r in rows} == {spec.key for spec in GRID.runs()}
    assert all(r["status"] == "ok" for r in rows)
    figure = tmp_path / "phase_diagram.png"
    assert figure.read_bytes()[:4] == b"\x89PNG" and figure.stat().st_size > 20_000
    # The grid's axes reach the runs: each cell's config is what its row says.
    for row in rows:
        spec = next(s for s in GRID.runs() if s.key == row["key"])
        config = spec.config()
        assert config.sensors.noise == float(row["noise"]) == spec.noise
        assert config.controller.eps_c == float(row["eps_c"])
        assert float(row["path_length"]) >= 0.0


def test_starting_the_same_sweep_again_redoes_nothing(tmp_path):
    assert run_sweep(GRID, tmp_path) == 16
    before = (tmp_path / "runs.csv").read_text()
    assert run_sweep(GRID, tmp_path) == 0
    assert (tmp_path / "runs.csv").read_text() == before
    bigger = GRID.model_copy(update={"seeds": 3})
    assert run_sweep(bigger, tmp_path) == 8  # only the new seed's runs


def test_a_crashing_run_is_recorded_and_the_sweep_goes_on(plane_scene: Path, tmp_path: Path):
    grid = Grid(
        scene=str(plane_scene), sensors=["axis"], eps_c=[0.1], noise=[0.05], seeds=2, seconds=5
    )
    spec = grid.runs()[0]
    plane_scene.write_text("<mujoco><nonsense")  # breaks after the grid was made
    row = run_one(spec)
    assert row["status"] == "crashed" and "not valid MJCF" in row["error"]
    assert run_sweep(grid, tmp_path / "out") == 2
    assert all(r["status"] == "crashed" for r in read(tmp_path / "out" / "runs.csv"))


def test_the_dask_path_gives_the_same_rows_as_the_local_path(tmp_path):
    distributed = pytest.importorskip("distributed")
    import dask  # distributed's own dependency

    grid = Grid(sensors=["axis"], eps_c=[0.1], noise=[0.05], seeds=3, seconds=10)
    run_sweep(grid, tmp_path / "local")
    with (
        dask.config.set({"temporary-directory": str(tmp_path / "dask")}),  # not /tmp/dask-...
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as c,
        distributed.Client(c) as client,
    ):
        run_sweep(grid, tmp_path / "dask", client.get_executor())
    local = sorted(read(tmp_path / "local" / "runs.csv"), key=lambda r: r["key"])
    remote = sorted(read(tmp_path / "dask" / "runs.csv"), key=lambda r: r["key"])
    assert local == remote


def test_sweep_command_line_and_its_bad_arguments(
    letitroll: Callable[..., subprocess.CompletedProcess[str]], tmp_path: Path
) -> None:
    def sweep(*args: str) -> subprocess.CompletedProcess[str]:
        return letitroll("sweep", *args, "--out", str(tmp_path / "s"))

    ok = sweep("--sensors", "axis", "--eps-c", "0.1", "--noise", "0.05", "--seeds", "1",
               "--seconds", "5")  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert "1 runs done now" in ok.stdout
    for bad in (("--eps-c", "fast"), ("--eps-c", "5"), ("--sensors", "sonar"), ("--seeds", "0")):
        result = sweep(*bad)
        assert result.returncode != 0 and "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_a_sweeps_eps_c_is_bounded_by_each_rules_own_field():
    """InvertMotorNStep and Sox take eps_C up to 5; the paper's rule up to 1."""
    from letitroll.experiments.sweep import RunSpec

    common = {"scene": "plane", "sensors": "axis", "noise": 0.05, "seed": 0, "seconds": 1.0}
    for rule in ("invertmotornstep", "sox"):
        assert RunSpec(controller=rule, eps_c=3.0, **common).config().controller.eps_c == 3.0
    with pytest.raises(ValueError, match="less than or equal to 1"):
        RunSpec(controller="homeokinetic", eps_c=3.0, **common)
