"""The command line, as a user runs it."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

Cli = Callable[..., subprocess.CompletedProcess[str]]


def test_run_with_the_authors_controller_names_it_in_the_summary(
    letitroll: Cli, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    args = ("--controller", "invertmotornstep", "--preset", "set_a", "--eps-a", "0.01")
    result = letitroll("run", "--seconds", "5", "--out", str(out), *args)
    assert result.returncode == 0, result.stderr
    controller = json.loads((out / "summary.json").read_text())["config"]["controller"]
    assert controller["rule"] == "invertmotornstep"
    assert controller["steps"] == 2 and controller["eps_a"] == 0.01  # set A, then the flag


def test_a_run_shorter_than_one_row_writes_a_header_and_an_empty_summary(
    letitroll: Cli, tmp_path: Path
) -> None:
    out = tmp_path / "tiny"
    result = letitroll("run", "--seconds", "0.01", "--out", str(out))
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    assert (out / "trajectory.csv").read_text().splitlines() == [
        "t,x,y,z,x0,x1,x2,y0,y1,y2,xi_norm"
    ]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["path_length"] == 0.0 and summary["emergence_time_s"] is None
    assert summary["eigenvalues_R"]["t"] == []


def test_run_writes_trajectory_and_summary(letitroll: Cli, tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = letitroll("run", "--seconds", "30", "--seed", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    header, *rows = (out / "trajectory.csv").read_text().splitlines()
    assert header.split(",")[:4] == ["t", "x", "y", "z"]
    assert header.split(",")[-1] == "xi_norm"
    assert len(rows) >= 300
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "emergence_time_s",
        "mean_speed",
        "path_length",
        "net_displacement",
        "seconds",
        "seed",
    ):
        assert key in summary
    assert summary["seed"] == 2 and summary["seconds"] == 30
    assert summary["config"]["sensors"]["kind"] == "axis"
    assert summary["path_length"] > 0


@pytest.mark.parametrize(
    "args",
    [
        ("run", "--scene", "no-such-scene"),
        ("run", "--sensors", "sonar"),
        ("run", "--seconds", "-5"),
        ("run", "--eps-c", "3"),
        ("run", "--noise", "-1"),
        ("run", "--seed", "many"),
        ("run", "--scene", "/no/such/file.xml"),
        ("run", "--sensors", "ir", "--regularization", "0"),
        ("run", "--controller", "hebbian"),
        ("run", "--controller", "invertmotornstep", "--preset", "set_z"),
        ("run", "--controller", "invertmotornstep", "--regularization", "0.01"),
        ("run", "--controller", "invertmotornstep", "--eps-c", "7"),
        ("run", "--controller", "sox", "--regularization", "0.01"),
        ("run", "--controller", "sox", "--eps-c", "nan"),
        ("run", "--controller", "dep", "--eps-c", "0.1"),
        ("run", "--controller", "dep", "--preset", "sphere"),
        ("run", "--scene", "/etc/passwd"),  # MuJoCo warned on stdout before the line
        ("run", "--scene", "corridor", "--regularization", "0.01"),  # not the corridor's rule
    ],
)
def test_bad_arguments_give_one_line_and_a_non_zero_exit(
    letitroll: Cli, tmp_path: Path, args: tuple[str, ...]
) -> None:
    result = letitroll(*args, "--out", "unused")
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert result.stdout == "", "nothing but the one line"
    assert not (tmp_path / "unused").exists(), "a rejected run writes nothing"


def test_an_output_folder_that_cannot_be_made_gives_one_line(letitroll: Cli) -> None:
    result = letitroll("run", "--seconds", "1", "--out", "/proc/letitroll-cannot-be-here")
    assert result.returncode != 0
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_broken_scene_file_gives_one_clear_line(
    letitroll: Cli, broken_scene: Path, tmp_path: Path
) -> None:
    result = letitroll("run", "--scene", str(broken_scene), "--out", str(tmp_path / "o"))
    assert result.returncode != 0
    assert "not valid MJCF" in result.stderr and "Traceback" not in result.stderr


def test_bench_prints_one_json_line_with_ratios(letitroll: Cli) -> None:
    result = letitroll(
        "bench", "--seconds", "5", "--emergence-seeds", "1", "--end-to-end-minutes", "1"
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1
    report = json.loads(lines[0])
    # A ratio, not a speed target: on a shared machine one 5 s turn can land anywhere.
    assert math.isfinite(report["closed_loop_over_bare_ratio"])
    assert report["closed_loop_over_bare_ratio"] > 0
    assert report["sim_seconds_per_wall_second"] > 0
    assert report["axis_bare_steps_per_second"] > 0
    assert "ir_closed_loop_over_bare_ratio" in report
    # Whole `letitroll run` processes, timed from outside: a minute simulated in some time.
    assert report["end_to_end_plane_axis_1min_wall_s"] > 0
    assert report["end_to_end_plane_axis_1min_sim_seconds_per_wall_second"] > 0
    assert report["end_to_end_plane_axis_4_runs_1min_x4_sim_seconds_per_wall_second"] > 0
    assert report["batched_over_bare_batch_ratio"] > 0
    assert not any("lpzrobots" in key for key in report)  # no --peer given
    # emergence by the report's definition, beside LpzRobots' measured constants
    assert len(report["emergence_times_s"]) == 1 and len(report["steady_speeds_dps"]) == 1
    from letitroll.experiments import lpz_measured  # the stored numbers, by the earlier rule

    theirs = sorted(t for t in lpz_measured.emergence_times().values() if t is not None)
    middle = (theirs[(len(theirs) - 1) // 2] + theirs[len(theirs) // 2]) / 2
    assert report["emergence_lpz_measured_median_s"] == round(middle, 2)


def test_bench_refuses_a_peer_folder_that_is_no_lpzrobots_build(letitroll: Cli, tmp_path) -> None:
    result = letitroll("bench", "--peer", str(tmp_path))
    assert result.returncode == 2 and "not an LpzRobots build folder" in result.stderr
    assert "Traceback" not in result.stderr


def flat(text: str) -> str:
    """Help text with argparse's line wrapping undone."""
    return " ".join(text.split())


def test_top_level_help_lists_every_command_in_one_line_without_markup(letitroll: Cli) -> None:
    from letitroll.cli.main import COMMANDS

    result = letitroll("--help")
    assert result.returncode == 0, result.stderr
    assert "``" not in result.stdout
    lines = [line.strip() for line in result.stdout.splitlines()]
    for name, command in COMMANDS.items():
        assert f"{name} {command.summary}" in [" ".join(line.split()) for line in lines], name
    assert set(COMMANDS) == {"run", "bench", "reproduce", "sweep", "serve"}


@pytest.mark.parametrize("command", ["run", "bench", "reproduce", "sweep", "serve"])
def test_every_command_help_is_plain_text(letitroll: Cli, command: str) -> None:
    result = letitroll(command, "--help")
    assert result.returncode == 0, result.stderr
    assert "``" not in result.stdout and ":class:" not in result.stdout


def test_run_help_shows_the_field_description_default_and_range(letitroll: Cli) -> None:
    from letitroll.core.controllers.homeokinetic import HomeokineticConfig as ControllerConfig

    field = ControllerConfig.model_fields["eps_c"]
    result = letitroll("run", "--help")
    assert result.returncode == 0, result.stderr
    text = flat(result.stdout)
    entry = text[text.index(f"--eps-c EPS_C {field.description}") :].split("--eps-a")[0]
    rule_default = f"Default: the rule's ({field.default} for homeokinetic). "
    ranges = "0 <= value <= 1 (homeokinetic); 0 <= value <= 5 (invertmotornstep, sox)"
    assert entry.endswith(f" Range: {ranges}. {rule_default}")  # each rule's own bounds


def test_help_follows_a_changed_field_description(monkeypatch, capsys):
    from letitroll.cli import main
    from letitroll.core.config import SensorConfig
    from letitroll.core.controllers.homeokinetic import HomeokineticConfig as ControllerConfig

    field = ControllerConfig.model_fields["eps_c"]
    monkeypatch.setattr(field, "description", "Now 100% new.")
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = flat(capsys.readouterr().out)
    assert "--eps-c EPS_C Now 100% new. Range: 0 <= value <= 1 (homeokinetic); " in text
    sensors = SensorConfig.model_fields["kind"].description
    assert f"--sensors SENSORS {sensors} Choices: axis, ir, axis+ir. Default: axis." in text


def test_every_model_flag_is_an_argument_and_names_its_errors():
    from letitroll.cli.main import build_parser
    from letitroll.cli.options import UserError, flag_names
    from letitroll.cli.run import RUN_OPTIONS
    from letitroll.cli.session_flags import session_config

    parser = build_parser()
    args = parser.parse_args(["run", "--eps-c", "3", "--robots", "2"])
    assert args.robots == 2
    with pytest.raises(UserError, match=r"^--eps-c: .*less than or equal to 1 \(got 3.0\)$"):
        session_config(args)
    inmns = parser.parse_args(["run", "--eps-c", "3", "--controller", "invertmotornstep"])
    assert session_config(inmns).controller.eps_c == 3  # its own bound, 5, not the first rule's
    assert flag_names(RUN_OPTIONS)[("controller", "eps_c")] == "--eps-c"


def test_rule_is_the_flag_and_controller_its_older_name():
    from letitroll.cli.main import build_parser
    from letitroll.cli.session_flags import session_config

    parser = build_parser()
    by_rule = session_config(parser.parse_args(["run", "--rule", "sox", "--eps-c", "2"]))
    by_old_name = session_config(parser.parse_args(["run", "--controller", "sox", "--eps-c", "2"]))
    assert by_rule.controller.rule == by_old_name.controller.rule == "sox"
    assert by_rule == by_old_name
    swept = parser.parse_args(["sweep", "--rule", "sox,dep"])
    assert swept.rule == "sox,dep"


def run_config(*argv: str):
    """The config and the scene line ``letitroll run ARGV`` would run with."""
    from letitroll.cli.main import build_parser
    from letitroll.cli.session_flags import scene_session

    return scene_session(build_parser().parse_args(["run", *argv]))


def test_a_scene_runs_its_own_settings_and_flags_given_win_over_them() -> None:
    """`run --scene corridor` ran axis sensors with the paper's rule and `--scene basin` eps_C
    0.03 while the lab ran the scenes' own IR with InvertMotorNStep and 0.1."""
    corridor = run_config("--scene", "corridor")
    assert (corridor.config.sensors.kind, corridor.config.controller.rule) == (
        "ir", "invertmotornstep"
    )  # fmt: skip
    assert "sensors.kind = ir, controller.rule = invertmotornstep" in corridor.scene_line
    basin = run_config("--scene", "basin")
    assert basin.config.controller.eps_c == 0.1 and "controller.eps_c = 0.1" in basin.scene_line
    flagged = run_config("--scene", "basin", "--eps-c", "0.05", "--sensors", "ir")
    assert (flagged.config.controller.eps_c, flagged.config.sensors.kind) == (0.05, "ir")
    assert flagged.config.controller.rule == "homeokinetic"  # the scene's, not overridden
    assert flagged.scene_line.endswith("given instead: --sensors ir, --eps-c 0.05")
    assert "controller.eps_c = 0.1" not in flagged.scene_line
    other_rule = run_config("--scene", "basin", "--rule", "sox")  # the scene's rates are not sox's
    assert other_rule.config.controller == run_config("--rule", "sox").config.controller
    assert other_rule.config.sensors.kind == "axis" and "--rule sox" in other_rule.scene_line
    same_rule = run_config("--scene", "basin", "--rule", "homeokinetic")
    assert same_rule.config.controller.eps_c == 0.1  # the scene's rate for its own rule
    preset = run_config("--scene", "corridor", "--preset", "set_a")  # the corridor's rule's set
    assert preset.config.controller.rule == "invertmotornstep"
    assert preset.config.controller.steps == 2
    hills = run_config("--scene", "hills", "--eps-a", "0.05").config.controller
    assert (hills.eps_c, hills.eps_a) == (0.1, 0.05)


@pytest.mark.parametrize("scene", ["plane", "basin", "corridor", "hills"])
def test_the_lab_runs_a_scene_as_the_command_line_does(
    scene: str, wait_for: Callable[..., None]
) -> None:
    """The lab switched to a scene and `letitroll run --scene` run one config."""
    from letitroll.app.sim_thread import SimulationThread
    from letitroll.core.config import SessionConfig

    messages: list[str] = []
    start = "hills" if scene == "plane" else "plane"
    sim = SimulationThread(SessionConfig(scene=start), lambda text, kind: messages.append(text))
    sim.start()
    try:
        sim.rebuild(scene=scene)
        wait_for(lambda: sim.frame.config.scene == scene, timeout=60, what=scene)
        cli = run_config("--scene", scene)
        assert sim.frame.config == cli.config
        wait_for(lambda: messages, what="the lab's message")
        assert messages[-1] == cli.scene_line  # and each says the same of what it ran
    finally:
        sim.stop()
        sim.join(timeout=10)


def test_run_says_which_scene_settings_it_ran(letitroll: Cli, tmp_path: Path) -> None:
    result = letitroll("run", "--scene", "basin", "--seconds", "1", "--out", str(tmp_path / "b"))
    assert result.returncode == 0, result.stderr
    first, last = result.stdout.strip().splitlines()
    assert first.startswith("letitroll run: scene basin: its experiment's settings ")
    assert "controller.eps_c = 0.1" in first and last.startswith("1 s simulated")
    config = json.loads((tmp_path / "b" / "summary.json").read_text())["config"]
    assert config["controller"]["eps_c"] == 0.1


def test_a_snapshot_place_that_cannot_be_written_is_refused_before_the_run(
    letitroll: Cli, tmp_path: Path
) -> None:
    """It failed only after the whole run, naming its temporary file."""
    out = tmp_path / "o"
    result = letitroll("run", "--seconds", "600", "--out", str(out), "--save-snapshot",
                       "/proc/x.json", timeout=60)  # fmt: skip
    assert result.returncode == 2 and not out.exists(), "refused before it ran"
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("letitroll run: --save-snapshot /proc/x.json: cannot write there (")
    assert ".part" not in line, "the user's file is named, not the temporary one"


def test_a_film_s_folder_is_made_as_the_output_folder_is(tmp_path: Path) -> None:
    """`--video runs/corr.mp4` was refused when runs/ did not exist; --out makes its own."""
    from letitroll.cli.main import build_parser
    from letitroll.cli.options import UserError, validated
    from letitroll.cli.run import RUN_OPTIONS, RunPlan, video_request

    film = tmp_path / "runs" / "deeper" / "corr.mp4"
    args = build_parser().parse_args(["run", "--video", str(film)])
    request = video_request(args, validated(RunPlan, RUN_OPTIONS, args))
    assert request is not None and request[0] == film and film.parent.is_dir()
    assert not list(film.parent.iterdir()), "the trial write leaves nothing behind"
    refused = build_parser().parse_args(["run", "--video", "/proc/none/corr.mp4"])
    with pytest.raises(UserError, match=r"^--video /proc/none/corr.mp4: cannot write there"):
        video_request(refused, validated(RunPlan, RUN_OPTIONS, refused))


def test_the_command_is_where_the_readme_says(tmp_path: Path) -> None:
    """After `make serve`, `letitroll --help` was `command not found`: the README names the
    venv's bin, which is where the install put it."""
    import sys

    from tests.conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    assert "`.venv/bin/letitroll --help`" in readme
    command = Path(sys.executable).with_name("letitroll")  # the venv the tests run in
    done = subprocess.run([str(command), "--help"], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0 and "run headless" in done.stdout, done.stderr


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_run_passes_its_arguments_to_letitroll_run() -> None:
    from tests.conftest import ROOT

    done = subprocess.run(
        ["make", "-n", "run", "ARGS=--scene basin --seconds 5"], cwd=ROOT, capture_output=True,
        text=True, check=True,
    )  # fmt: skip
    line = next(line for line in done.stdout.splitlines() if "letitroll run" in line)
    assert line.split() == [".venv/bin/letitroll", "run", "--scene", "basin", "--seconds", "5"]
    assert "`make run ARGS=" in (ROOT / "README.md").read_text()


def test_emergence_messages_of_a_short_fast_run_and_a_resumed_one(
    letitroll: Cli, tmp_path: Path
) -> None:
    """Issue 29: a 20 s run rolling fast said 'rolling emerged never'. It says what is known,
    and what it measured against; `run --from` says the same emergence as the saved run."""
    snapshot = tmp_path / "s.json.gz"
    out = tmp_path / "fast"
    result = letitroll(
        "run", "--seconds", "20", "--seed", "2", "--out", str(out), "--save-snapshot",
        str(snapshot),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mean_speed"] > 1.0 and "never" not in result.stdout
    assert summary["emergence"] in result.stdout
    assert summary["emergence"].startswith("rolling emerged at t = ")
    assert "no frozen twin ran" in summary["emergence"]
    again = tmp_path / "again"
    result = letitroll("run", "--from", str(snapshot), "--seconds", "0.5", "--out", str(again))
    assert result.returncode == 0, result.stderr
    resumed = json.loads((again / "summary.json").read_text())
    for key in ("emergence_time_s", "feedback_time_s", "emergence_threshold_dps"):
        assert resumed[key] == summary[key], key
