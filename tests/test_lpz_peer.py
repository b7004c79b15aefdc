"""``reproduce --peer``: LpzRobots' numbers measured anew from a build's pose logs, against a
fake build whose start_opt writes pose logs in the driver's format (CI has no LpzRobots)."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from letitroll.experiments import lpz_measured, lpz_peer
from letitroll.experiments.family import family_section

# The fake driver: the sphere goes straight at SPEED x seed d/s on the plane, and round the
# corridor's centre line (radius 10) at the same speed; the log is the driver's format.
FAKE_START_OPT = """#!{python}
import math, sys
args = sys.argv[1:]
value = lambda name: args[args.index(name) + 1]
seed, minutes, log = int(value("-r")), float(value("-simtime")), value("-poslog")
speed = {speed} * seed
with open(log, "w") as out:
    out.write("# sphere_corridor log: t x y z (s, sphere diameters)\\n")
    for k in range(round(minutes * 600)):
        t = 0.1 * k
        if "-plane" in args:
            x, y = speed * t, 0.0
        else:
            x, y = 10 * math.cos(speed * t / 10), 10 * math.sin(speed * t / 10)
        out.write("%.2f %.6f %.6f %.6f\\n" % (t, x, y, 0.5))
"""
SPEED = 0.5
COMMIT = "0123456789abcdef0123456789abcdef01234567"


@pytest.fixture
def fake_build(tmp_path: Path) -> Path:
    build = tmp_path / "build"
    folder = lpz_peer.driver_folder(build)
    folder.mkdir(parents=True)
    (build / "install" / "lib").mkdir(parents=True)
    start = folder / "start_opt"
    start.write_text(FAKE_START_OPT.format(python=sys.executable, speed=SPEED))
    start.chmod(0o755)
    shutil.copy(lpz_peer.COMMITTED_DRIVER, folder / "main.cpp")
    (build / ".lpzrobots-commit").write_text(COMMIT + "\n")
    return build


@pytest.fixture
def stored_afterwards():
    yield
    lpz_measured.use(lpz_measured.STORED)


def entries(*names: str) -> tuple[lpz_measured.PeerEntry, ...]:
    return tuple(lpz_measured.ENTRIES[name] for name in names)


def test_the_peer_path_reads_the_fake_builds_pose_logs(fake_build, tmp_path, stored_afterwards):
    chosen = entries(
        "emergence", "family/plane/axis/dep", "family/corridor/ir/dep", "frozen/cinit-0.01"
    )
    fresh = lpz_peer.measure(fake_build, tmp_path / "logs", chosen)
    assert fresh.provenance == f"measured now with --peer {fake_build} at commit {COMMIT[:8]}"
    values: dict[str, Any] = dict(fresh.values)
    speeds = values["emergence"]
    assert sorted(speeds) == list(range(1, 11))
    for seed, windows in speeds.items():  # 2 min logged to 119.9 s: 23 whole 5 s windows
        assert len(windows) == 23
        np.testing.assert_allclose(windows, SPEED * seed, atol=1e-4)
    assert fresh.values["family/plane/axis/dep"] == {"mean_speed": round(SPEED * 3, 2)}
    corridor = values["family/corridor/ir/dep"]  # the median seed: 3
    turns = SPEED * 3 * (20 * 60 - 0.1) / (2 * math.pi * 10)
    assert corridor["longest_lap_run"] == pytest.approx(turns, abs=0.01)
    assert corridor["moving_share"] == 1.0
    assert fresh.values["frozen/cinit-0.01"] == {"speed_after_30s": SPEED * 1.5}  # seeds 1, 2

    lpz_measured.use(fresh)  # the report now prints these, and says where they come from
    times = lpz_measured.emergence_times()
    assert set(times) == set(range(1, 11))
    text = "\n".join(family_section({}, tmp_path, quick=True))
    assert fresh.provenance in text
    row = next(
        line for line in text.splitlines() if "plane (axis) | *LpzRobots' measurement*, dep" in line
    )
    assert f"{SPEED * 3:.2f}" in [cell.strip() for cell in row.split("|")]


def test_every_lpzrobots_number_the_report_prints_comes_from_the_table(tmp_path, stored_afterwards):
    """Each family entry set to a number of its own: the report's rows print those numbers,
    and none of the stored ones is left in them."""
    marked = {}
    for i, entry in enumerate(lpz_measured.TABLE):
        if entry.analysis == "medians":
            marked[entry.name] = {key: 100.0 + i + k / 10 for k, key in enumerate(entry.keys)}
    lpz_measured.use(lpz_measured.PeerNumbers(marked, "measured for the test"))
    text = "\n".join(family_section({}, tmp_path, quick=True))
    rows = [line for line in text.splitlines() if "LpzRobots' measurement" in line]
    cells = {cell.strip() for row in rows for cell in row.split("|")}
    for name, numbers in marked.items():
        for value in numbers.values() if name.startswith("family/") else ():
            if isinstance(value, float):
                assert f"{value:.2f}" in cells
    stored = {
        f"{v:.2f}"
        for name, numbers in lpz_measured.STORED.values.items()
        if name.startswith("family/")
        for v in numbers.values()
    }
    assert not stored & cells
    assert "measured for the test" in text


def test_each_entry_states_its_command_with_the_committed_drivers_options():
    driver = lpz_peer.COMMITTED_DRIVER.read_text()
    for entry in lpz_measured.TABLE:
        assert entry.command().startswith(f"LpzRobots {lpz_measured.LPZ_COMMIT} sphere_corridor")
        for option in entry.options:
            if option.startswith("-"):
                assert f'"{option}"' in driver, f"{entry.name}: {option} is not the driver's"


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "disable"}
    command = [sys.executable, "-m", "letitroll.cli", "reproduce", *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


def test_reproduce_only_peer_compares_fresh_with_stored(fake_build, tmp_path):
    done = run_cli("--peer", str(fake_build), "--only-peer", "--out", "out", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    comparison = (tmp_path / "out" / "lpzrobots" / "comparison.md").read_text()
    assert f"at commit {COMMIT[:8]}" in comparison
    for entry in lpz_measured.TABLE:
        assert entry.command() in comparison
    assert (tmp_path / "out/lpzrobots/emergence/seed-10.log").is_file()  # the data stays
    assert not (tmp_path / "out" / "report.md").exists()  # only the peer's part ran


def test_peer_on_a_folder_that_is_not_a_build_is_one_line(tmp_path):
    done = run_cli("--peer", str(tmp_path), "--only-peer", "--out", "out", cwd=tmp_path)
    assert done.returncode != 0
    assert len(done.stderr.strip().splitlines()) == 1
    assert "not an LpzRobots build" in done.stderr and "Traceback" not in done.stderr
    alone = run_cli("--only-peer", cwd=tmp_path)
    assert alone.returncode != 0 and len(alone.stderr.strip().splitlines()) == 1


def test_the_studies_lpzrobots_references_come_from_the_table(stored_afterwards):
    """Every LpzRobots setting of the parameter studies reads its reference from the table's
    entries (one per sensor kind), the active ones: fresh numbers replace the stored."""
    from letitroll.experiments.studies import STUDIES

    referenced = [(s, v) for s in STUDIES for v in s.variants if v.lpz_entry]
    assert len(referenced) == 8 and not any(v.reference for _, v in referenced)
    marked: dict[str, Any] = {
        e.name: {k: (500.0 + i,) * len(e.seeds) for k in e.keys}
        for i, e in enumerate(lpz_measured.TABLE)
        if e.analysis == "seeds"
    }
    lpz_measured.use(lpz_measured.PeerNumbers(marked, "measured for the test"))
    for study, variant in referenced:
        ref = lpz_measured.by_sensors(variant.lpz_entry, study.metric)
        assert set(ref) == {"ir", "axis"}
        for sensors, value in ref.items():
            assert marked[f"{variant.lpz_entry}/{sensors}"][study.metric][0] == value


def test_only_a_claim_with_peer_measures_that_claims_entries(fake_build, tmp_path):
    """--only CLAIM --peer BUILD measures the entries the claim shows, and no others; the
    family's InvertMotorNStep cell and the Fig. 5 study's set B share their runs."""
    claim = "corridor_ir"
    done = run_cli("--only", claim, "--peer", str(fake_build), "--only-peer", "--out", "out",
                   cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    folder = tmp_path / "out" / "lpzrobots"
    (entry,) = lpz_measured.claim_entries(claim)
    assert {p.name for p in folder.iterdir() if p.is_dir()} == {entry.name.replace("/", "-")}
    assert len(list(folder.glob("*/seed-*.log"))) == len(entry.seeds)
    comparison = (folder / "comparison.md").read_text()
    assert entry.command() in comparison and lpz_measured.EMERGENCE_COMMAND not in comparison
    kept = json.loads((folder / lpz_measured.STORED_FILE.name).read_text())["entries"]
    assert list(kept) == [entry.name] and kept[entry.name]["command"] == entry.command()
    # the fake sphere goes round the centre line at SPEED x seed: the median of seeds 1-20
    turns = [SPEED * s * (20 * 60 - 0.1) / (2 * math.pi * 10) for s in entry.seeds]
    laps = kept[entry.name]["numbers"]["longest_lap_run"]
    assert laps == pytest.approx(float(np.median(turns)), abs=0.01)


def test_entries_with_one_command_share_each_seeds_run(fake_build, tmp_path):
    family, study = entries("family/corridor/ir/invertmotornstep", "fig5_study/set_b/ir")
    assert family.run_key(1) == study.run_key(1)
    fresh = lpz_peer.measure(fake_build, tmp_path / "logs", (family, study))
    assert len(list((tmp_path / "logs").glob("*/seed-*.log"))) == len(family.seeds)
    laps = fresh.values[study.name]["longest_lap_run"]
    assert np.median(laps) == pytest.approx(fresh.values[family.name]["longest_lap_run"], abs=0.01)


def test_the_stored_form_of_a_measurement_is_the_stored_files(fake_build, tmp_path):
    fresh = lpz_peer.measure(
        fake_build, tmp_path / "logs", entries("emergence", "frozen/cinit-0.1")
    )
    path = tmp_path / "lpz_stored.json"
    days = {time.strftime("%Y-%m-%d", time.gmtime())}
    lpz_peer.write_stored_form(fresh, path)
    days.add(time.strftime("%Y-%m-%d", time.gmtime()))  # (the write may cross midnight)
    again = lpz_measured.load_stored(path)
    assert again.values == fresh.values
    assert len(set((again.dates or {}).values())) == 1
    assert set((again.dates or {}).values()) <= days
