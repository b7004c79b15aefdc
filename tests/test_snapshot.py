"""Snapshots: exact resume, round trips, and every kind of bad input rejected cleanly."""

from __future__ import annotations

import csv
import gzip
import json
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.controllers.registry import controller_config
from letitroll.core.session.session import Session
from letitroll.core.snapshot import (
    DEFAULT_MAX_BYTES,
    SnapshotError,
    parse_snapshot,
    read_snapshot,
    snapshot_bytes,
    write_snapshot,
)

Cli = Callable[..., subprocess.CompletedProcess[str]]


def rows(path: Path) -> list[list[str]]:
    return list(csv.reader(path.open()))[1:]


RULE_FLAGS = {
    "homeokinetic": [],
    "invertmotornstep": ["--controller", "invertmotornstep", "--preset", "set_a"],
    "sox": ["--controller", "sox", "--sensors", "ir"],
    "dep": ["--controller", "dep"],
}


@pytest.mark.parametrize("rule", list(RULE_FLAGS))
def test_resuming_in_a_new_process_continues_to_the_bit(
    letitroll: Cli, tmp_path: Path, rule: str
) -> None:
    """T1 + T2 straight equals T1, save, load in another process, T2 (relative paths: tmp_path)."""
    flags = RULE_FLAGS[rule]
    straight = letitroll("run", "--seconds", "45", "--seed", "5", "--out", "whole", *flags)
    assert straight.returncode == 0, straight.stderr
    first = letitroll(
        "run", "--seconds", "20", "--seed", "5", "--out", "a", "--save-snapshot", "s.json.gz",
        *flags,
    )  # fmt: skip
    assert first.returncode == 0, first.stderr
    second = letitroll("run", "--from", "s.json.gz", "--seconds", "25", "--out", "b")
    assert second.returncode == 0, second.stderr
    whole = rows(tmp_path / "whole" / "trajectory.csv")
    assert whole == rows(tmp_path / "a" / "trajectory.csv") + rows(
        tmp_path / "b" / "trajectory.csv"
    )
    assert len(whole) == 45 * 20


@pytest.mark.parametrize(
    ("kind", "rule"),
    [
        ("axis", "homeokinetic"),
        ("ir", "homeokinetic"),
        ("ir", "invertmotornstep"),
        ("axis", "sox"),
        ("ir", "dep"),
        ("axis", "mixed"),
    ],
)
def test_round_trip_keeps_every_field(tmp_path, kind, rule):
    config = SessionConfig(seed=2, robots=2)
    if rule == "mixed":  # each sphere its own rule
        config.own_controllers = {1: controller_config("sox")}
    else:
        config.controller = controller_config(rule)
    config.sensors.kind = kind
    config.sensors.noise_correlation = 0.5
    session = Session(config)
    session.run(15.0)
    snapshot = session.snapshot()
    path = tmp_path / "s.json"
    write_snapshot(snapshot, path)
    loaded = read_snapshot(path)
    assert loaded == snapshot
    resumed = Session.from_snapshot(loaded)
    again = resumed.snapshot()
    assert again.model_dump(exclude={"created"}) == snapshot.model_dump(exclude={"created"})
    session.advance(300)
    resumed.advance(300)
    assert np.array_equal(session.data.qpos, resumed.data.qpos)
    assert np.array_equal(session.arrays.C, resumed.arrays.C)
    assert np.array_equal(session.arrays.rule_state, resumed.arrays.rule_state)
    assert np.array_equal(resumed.recorder.trajectory().t[-1], session.recorder.trajectory().t[-1])


def test_a_snapshot_without_a_rule_is_the_papers_rule(tmp_path):
    """Snapshots written before there were several rules name none: they load as homeokinetic."""
    session = Session(SessionConfig(seed=1))
    session.run(2.0)
    document = json.loads(session.snapshot().model_dump_json())
    del document["config"]["controller"]["rule"]
    del document["controllers"]["rule_state"]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(document))
    resumed = Session.from_snapshot(read_snapshot(path))
    assert resumed.config.controller.rule == "homeokinetic"
    assert resumed.config.controller == session.config.controller


def test_snapshot_of_another_scene_loads_its_scene_even_when_the_file_is_gone(
    wall_scene: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = tmp_path / "cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))  # where the carried scene is written
    session = Session(SessionConfig(scene=str(wall_scene)))
    session.run(5.0)
    data = snapshot_bytes(session.snapshot(), gzipped=True)
    wall_scene.unlink()
    resumed = Session.from_snapshot(parse_snapshot(data))
    assert resumed.model.ngeom == session.model.ngeom
    copies = list((cache / "letitroll" / "scenes").glob("*/wall.xml"))
    assert [str(c) for c in copies] == [resumed.config.scene]
    resumed.advance(100)
    session.advance(100)
    assert np.array_equal(resumed.data.qpos, session.data.qpos)


def test_a_basin_snapshot_resumes_in_the_basin():
    session = Session(SessionConfig(scene="basin", seed=1))
    session.run(3.0)
    resumed = Session.from_snapshot(parse_snapshot(snapshot_bytes(session.snapshot())))
    assert resumed.config.scene == "basin"
    assert resumed.world.info.layout == "basin"


@pytest.fixture(scope="module")
def good() -> dict:
    session = Session(SessionConfig(seed=1))
    session.run(2.0)
    return json.loads(snapshot_bytes(session.snapshot()))


def spoil(document: dict, path: tuple, value) -> bytes:
    spoilt = json.loads(json.dumps(document))
    target = spoilt
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return json.dumps(spoilt).encode()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda g: spoil(g, ("format_version",), 99), "unknown format version 99"),
        (lambda g: spoil(g, ("config", "sensors", "kind"), "ir"), "controllers.C has shape"),
        (lambda g: spoil(g, ("controllers", "C", 0, 0, 0), float("nan")), "finite"),
        (lambda g: spoil(g, ("controllers", "C", 0, 0, 0), float("inf")), "finite"),
        (lambda g: spoil(g, ("physics_state",), [0.0, 1.0]), "physics_state has 2 values"),
        (lambda g: spoil(g, ("scene", "text"), "<mujoco/>"), "does not match its sha256"),
        (lambda g: spoil(g, ("controllers", "H"), [[0.0, 0.0]]), "controllers.H has shape"),
        (lambda g: spoil(g, ("config", "controller", "eps_c"), 7), "less than or equal to 1"),
        (lambda g: json.dumps(g).encode()[:5000], "not a usable snapshot"),
        (lambda g: b"PK\x03\x04 certainly not json", "neither JSON nor gzip"),
        (lambda g: b"\x1f\x8b\x08\x00broken gzip", "not valid gzip"),
        (lambda g: gzip.compress(b" " * (DEFAULT_MAX_BYTES + 10)), "unpacks to over"),
        (lambda g: b" " * (DEFAULT_MAX_BYTES + 1), "over the limit"),
        (lambda g: b"[1, 2, 3]", "not a usable snapshot"),
    ],
)
def test_bad_snapshots_are_rejected_with_one_clear_message(good, make, message):
    with pytest.raises(SnapshotError) as raised:
        data = make(good)
        Session.from_snapshot(parse_snapshot(data))
    text = str(raised.value)
    assert message in text, text
    assert "\n" not in text


def test_cli_rejects_a_bad_snapshot_in_one_line(letitroll: Cli, tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text('{"format_version": 3}')
    result = letitroll("run", "--from", "bad.json", "--seconds", "1")
    assert result.returncode != 0
    assert "unknown format version 3" in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    missing = letitroll("run", "--from", "nowhere.json", "--seconds", "1")
    assert missing.returncode != 0 and "cannot read snapshot" in missing.stderr


@pytest.mark.parametrize(
    "name",
    ["../outside.json", "/etc/passwd", "sub/inner.json", ".hidden.json", "notes.txt", "", "..",
     "a\\b.json"],
)  # fmt: skip
def test_server_side_names_cannot_escape_their_folder(tmp_path, name):
    from letitroll.core.snapshot import path_in_folder

    with pytest.raises(SnapshotError):
        path_in_folder(tmp_path, name)


def test_server_side_listing_and_plain_names(tmp_path):
    from letitroll.core.snapshot import list_snapshots, path_in_folder

    session = Session(SessionConfig(seed=1))
    session.run(1.0)
    write_snapshot(session.snapshot(), tmp_path / "one.json.gz")
    (tmp_path / "other.txt").write_text("not a snapshot")
    assert list_snapshots(tmp_path) == ["one.json.gz"]
    assert path_in_folder(tmp_path, "one.json.gz") == (tmp_path / "one.json.gz").resolve()
    assert list_snapshots(tmp_path / "missing") == []


def test_a_snapshot_from_before_the_c_loop_loads_and_continues():
    """Saved by the loop before it was C (the numba loop of commit e63ef71: two spheres, IR,
    one running InvertMotorNStep set A, 20 s in). It loads, continues, and goes where that
    loop went."""
    data = Path(__file__).parent / "data"
    session = Session.from_snapshot(read_snapshot(data / "snapshot_before_the_c_loop.json.gz"))
    assert session.time == pytest.approx(20.0)
    assert [c.rule for c in session.config.robot_controllers()] == [
        "homeokinetic", "invertmotornstep"
    ]  # fmt: skip
    trajectory = session.run(2.0)
    expected = json.loads((data / "snapshot_before_the_c_loop_continuation.json").read_text())
    assert np.isfinite(trajectory.position).all()
    np.testing.assert_allclose(trajectory.position[-1], expected["positions"], atol=0.05)


def test_a_file_named_gz_that_is_not_gzip_says_so(good) -> None:
    """A name ending in .gz over bytes that are no gzip: the message says that, not 'Invalid
    JSON' (the same bytes under a .json name are taken as JSON)."""
    data = json.dumps(good).encode()
    with pytest.raises(SnapshotError, match=r"named \.gz but not gzip"):
        parse_snapshot(b"certainly no gzip", name="session.json.gz")
    assert parse_snapshot(data, name="session.json").step_count == good["step_count"]
