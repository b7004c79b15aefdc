"""Crashes mid-write lose nothing: real processes killed with SIGKILL at moments spread over
their run leave every output whole or absent; a folder that cannot be written gives one
message and the lab goes on; Ctrl-C leaves what ran and a snapshot to go on from."""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.core.files import PART_SUFFIX, append_line, cut_torn_line
from letitroll.core.snapshot import read_snapshot
from letitroll.experiments.sweep import COLUMNS, Grid, read_rows, run_sweep

Wait = Callable[..., None]
RUN_SECONDS = 3000  # a second or two of wall time here: long enough to be killed in every phase
ROWS = RUN_SECONDS * 20


def spawn(*args: str, cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "letitroll.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, worker processes included
    )


def kill_after(process: subprocess.Popen[str], delay: float) -> None:
    """SIGKILL the process and its workers after ``delay`` seconds."""
    time.sleep(delay)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.communicate(timeout=30)


def assert_whole_or_absent(out: Path, snapshot: Path) -> set[str]:
    """Every result file in ``out`` and the snapshot are whole; returns the names of those
    that exist ("end.json.gz" for the snapshot)."""
    present = (
        {p.name for p in out.iterdir() if not p.name.endswith(PART_SUFFIX)}
        if out.is_dir()
        else set()
    )
    if snapshot.exists():
        present.add("end.json.gz")
    if "trajectory.csv" in present:
        rows = list(csv.reader((out / "trajectory.csv").open()))
        assert rows[0][:4] == ["t", "x", "y", "z"]
        assert len(rows) == ROWS + 1, f"trajectory.csv has {len(rows) - 1} rows"
        assert float(rows[-1][0]) == pytest.approx(RUN_SECONDS)
    if "summary.json" in present:
        summary = json.loads((out / "summary.json").read_text())
        assert summary["seconds"] == RUN_SECONDS and "trajectory.csv" in present
    if "end.json.gz" in present:
        assert read_snapshot(snapshot).step_count == ROWS * 5
        assert "summary.json" in present
    return present


def trajectory_part(process: subprocess.Popen[str], out: Path) -> Path:
    """The file a running ``letitroll run`` streams ``out/trajectory.csv`` into (its part
    file, named after the writing process, as core.files.part_path names it)."""
    return out / f"trajectory.csv.{process.pid}{PART_SUFFIX}"


def has_rows(path: Path) -> bool:
    """Whether ``path`` holds a header and at least one whole row below it."""
    try:
        return path.read_bytes().count(b"\n") >= 2
    except FileNotFoundError:
        return False


def wait_until(done: Callable[[], bool], limit: float = 300.0) -> None:
    """Poll ``done`` until it holds; fail after ``limit`` seconds (a generous bound, not a
    guess at how fast this machine is)."""
    deadline = time.monotonic() + limit
    while not done():
        assert time.monotonic() < deadline, "waited too long"
        time.sleep(0.01)


def test_a_run_killed_at_any_moment_leaves_whole_files_or_none(tmp_path: Path) -> None:
    """Kills by events, whatever this machine's speed: at once (nothing written yet), once
    the trajectory is being written, at moments spread over the run, and not at all."""
    rng = random.Random(11)
    seen: list[set[str]] = []

    def attempt(index: int, kill: Callable[[subprocess.Popen[str], Path], None]) -> None:
        out, snapshot = tmp_path / f"run{index}", tmp_path / f"end{index}.json.gz"
        process = spawn(
            "run", "--seconds", str(RUN_SECONDS), "--out", str(out),
            "--save-snapshot", str(snapshot), cwd=tmp_path,
        )  # fmt: skip
        kill(process, out)
        seen.append(assert_whole_or_absent(out, snapshot))

    def at_once(process: subprocess.Popen[str], out: Path) -> None:
        kill_after(process, 0.0)

    def while_writing(process: subprocess.Popen[str], out: Path) -> None:
        part = trajectory_part(process, out)
        wait_until(lambda: part.exists() or process.poll() is not None)
        assert process.poll() is None, "the run ended before it was seen writing"
        kill_after(process, rng.uniform(0.0, 0.2))

    def never(process: subprocess.Popen[str], out: Path) -> None:
        process.communicate(timeout=300)

    attempt(0, at_once)
    attempt(1, while_writing)
    for index, delay in enumerate([0.4, 1.0, 1.6, 2.2], start=2):
        attempt(index, lambda process, out, delay=delay: kill_after(process, delay))
    attempt(6, never)
    assert seen[0] == set(), "a run killed at once leaves nothing"
    assert seen[-1] == {"trajectory.csv", "summary.json", "end.json.gz"}, "an unkilled run"


def test_sweep_rows_are_whole_and_a_killed_sweep_finishes_each_run_once(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = ("sweep", "--eps-c", "0.03,0.1", "--seeds", "3", "--seconds", "40", "--out", str(out))
    for delay in (2.5, 4.0):
        kill_after(spawn(*args, cwd=tmp_path), delay)
        if (out / "runs.csv").exists():
            assert (out / "runs.csv").read_bytes().endswith(b"\n")
    finished = subprocess.run(
        [sys.executable, "-m", "letitroll.cli", *args], cwd=tmp_path,
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert finished.returncode == 0, finished.stderr
    keys = [row["key"] for row in read_rows(out / "runs.csv")]
    assert len(keys) == 6 and len(set(keys)) == 6


def test_a_torn_last_row_is_cut_and_its_run_done_again(tmp_path: Path) -> None:
    grid = Grid(sensors=["axis"], eps_c=[0.1], noise=[0.05], seeds=2, seconds=5)
    assert run_sweep(grid, tmp_path) == 2
    table = tmp_path / "runs.csv"
    whole = table.read_text()
    table.write_text(whole[: len(whole) - 25])  # the last row torn by a crash
    assert run_sweep(grid, tmp_path) == 1
    rows = read_rows(table)
    assert len(rows) == 2 and all(row["status"] == "ok" for row in rows)
    assert list(rows[0]) == list(COLUMNS)


def test_append_line_writes_whole_lines_and_cut_torn_line_repairs(tmp_path: Path) -> None:
    path = tmp_path / "table.csv"
    append_line(path, "a,b\n")
    with pytest.raises(ValueError):
        append_line(path, "no newline")
    path.write_bytes(path.read_bytes() + b"1,")
    assert cut_torn_line(path) and path.read_text() == "a,b\n"
    assert not cut_torn_line(path)


def test_ctrl_c_leaves_what_ran_and_a_snapshot_to_go_on_from(tmp_path: Path) -> None:
    process = spawn("run", "--seconds", "100000", "--out", "long", cwd=tmp_path)
    part = trajectory_part(process, tmp_path / "long")
    wait_until(lambda: has_rows(part) or process.poll() is not None)  # its first rows written
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    summary = json.loads((tmp_path / "long" / "summary.json").read_text())
    assert summary["interrupted"] is True and 0 < summary["seconds"] < 100000
    rows = list(csv.reader((tmp_path / "long" / "trajectory.csv").open()))
    assert len(rows) - 1 == round(summary["seconds"] * 20)
    snapshot = read_snapshot(tmp_path / "long" / "interrupted.json.gz")
    assert snapshot.step_count * 0.01 == pytest.approx(summary["seconds"])
    resumed = subprocess.run(
        [sys.executable, "-m", "letitroll.cli", "run", "--from", "long/interrupted.json.gz",
         "--seconds", "5", "--out", "more"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    first = next(csv.reader((tmp_path / "more" / "trajectory.csv").open().readlines()[1:]))
    assert float(first[0]) == pytest.approx(summary["seconds"] + 0.05)


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    return start_lab(SessionConfig(seed=2))


def test_a_folder_that_cannot_be_written_gives_one_message_and_the_lab_goes_on(
    lab: Lab, tmp_path: Path, wait_for: Wait, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    lab.snapshots.folder = blocker / "snapshots"  # cannot be made: its parent is a file
    lab.controls.message = ""
    lab.sim.save_snapshot(lab.snapshots._store)  # what "Save to folder" does
    wait_for(lambda: "save failed" in lab.controls.message, what="one message")
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="the session goes on")

    def full_disk(path: Path, data: str | bytes) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr("letitroll.core.snapshot.write_atomically", full_disk)
    lab.snapshots.folder = tmp_path / "full"
    lab.controls.message = ""
    lab.sim.save_snapshot(lab.snapshots._store)
    wait_for(lambda: "No space left" in lab.controls.message, what="the full-disk message")
    assert not list((tmp_path / "full").glob("*.json*"))
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="the session goes on")


@pytest.mark.slow  # its processes start in helpers, or it films: not derived
def test_a_reproduction_killed_late_leaves_no_torn_report_or_figure(tmp_path: Path) -> None:
    """Killed while it draws and writes (a quick reproduction takes about 10 s): whatever
    report.md or figure exists is whole."""
    out = tmp_path / "repro"
    process = spawn("reproduce", "--quick", "--seeds", "1", "--out", str(out), cwd=tmp_path)
    kill_after(process, 6.5)
    report = out / "report.md"
    if report.exists():
        assert report.read_text().rstrip().endswith("|")  # the metrics table closes it
    for figure in out.glob("*.png"):
        data = figure.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data.endswith(b"IEND\xaeB`\x82"), figure


def peak_rss_mb(tmp_path: Path, seconds: int) -> float:
    """Peak memory of a whole `letitroll run --seconds S` in a process of its own."""
    script = (
        "import resource, sys; from letitroll.cli import main; code = main(sys.argv[1:]); "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr); "
        "sys.exit(code)"
    )
    result = subprocess.run(
        [sys.executable, "-c", script, "run", "--seconds", str(seconds), "--out", f"r{seconds}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    rows = list(csv.reader((tmp_path / f"r{seconds}" / "trajectory.csv").open()))
    assert len(rows) - 1 == seconds * 20  # the output is complete
    return int(result.stderr.strip().splitlines()[-1]) / 1024.0


@pytest.mark.slow  # its processes start in helpers, or it films: not derived
def test_a_long_run_streams_its_rows_instead_of_holding_them(tmp_path: Path) -> None:
    """Five more simulated hours cost the summary's track (about 2.3 MB an hour) and its
    metrics, not the rows: holding every row cost about 50 MB an hour before."""
    short, long = peak_rss_mb(tmp_path, 1800), peak_rss_mb(tmp_path, 19800)
    assert long - short < 80.0, f"peak {short:.0f} MB for 0.5 h, {long:.0f} MB for 5.5 h"
