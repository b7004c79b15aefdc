"""The Experiments tab's runner (experiments/live_claim.py): its verdict is the report's judge's
on the same runs, Stop ends it cleanly, a failed seed is one line and the others go on, and a
kept folder reads back as it was."""

from __future__ import annotations

import json
import math
import time

import pytest

from letitroll.experiments import live_claim, live_claim_files
from letitroll.experiments.eras import case_key, era_experiments, judgement, with_twins
from letitroll.experiments.live_claim import CLAIMS, LiveRun, LiveSettings, run_seed
from letitroll.experiments.paper import EXPERIMENTS
from letitroll.experiments.reproduce import run_all

TINY = LiveSettings(seeds=2, seconds=8.0)
WAIT_S = 600.0  # generous: the machine is shared


def finished(run: LiveRun) -> LiveRun:
    run.join(WAIT_S)
    assert not run.running, "the run did not end"
    return run


def test_verdict_is_the_reports_judge_on_the_same_runs():
    """The report's own path (reproduce.run_all over the first table's condition that runs
    these settings) gives the same runs and so the same judgement, numbers included."""
    claim = CLAIMS["corridor_axis"]  # a claim that compares two experiments
    run = finished(LiveRun(claim, TINY).start())
    assert run.state == "done" and run.verdict is not None
    assert [p.seed for p in run.points] == [0, 1] and all(p.error is None for p in run.points)
    wanted = {case_key("lpzrobots", "homeokinetic", key) for key in claim.experiments}
    cases = [
        case.model_copy(update={"quick_seconds": TINY.seconds})
        for case in era_experiments(EXPERIMENTS)
        if case.key in wanted
    ]
    report = run_all(TINY.seeds, True, experiments=with_twins(cases))
    verdict, text, numbers = judgement(report, claim.experiment, "lpzrobots", "homeokinetic")
    assert (run.verdict.verdict, run.verdict.numbers) == (verdict, numbers)
    assert run.verdict.text == text
    # the chart's points are the summaries' own values
    for point in run.points:
        learner = run.results[case_key("lpzrobots", "live", "corridor_axis")][point.seed]
        assert point.measures["corridor_axis"][0] == learner.summary["longest_lap_run"]


def test_learning_claim_uses_the_first_rows_judge():
    run = finished(LiveRun(CLAIMS["learning"], TINY).start())
    assert run.verdict is not None
    assert run.verdict.verdict in ("reproduced", "not reproduced")
    assert "frozen twin" in run.verdict.numbers
    assert run.verdict.compared.n_a == run.verdict.compared.n_b == 2


def test_stop_ends_the_run_between_chunks():
    long = LiveSettings(seeds=3, seconds=600.0)
    run = LiveRun(CLAIMS["free_axis"], long).start()
    deadline = time.monotonic() + WAIT_S
    while run.fraction <= 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    run.stop()
    finished(run)
    assert run.state == "stopped"
    assert run.points == [] and run.verdict is None  # the first seed was cut: nothing judged


def test_a_failed_seed_is_one_line_and_the_others_go_on():
    def failing_on_one(run: LiveRun, seed: int):
        if seed == 1:
            raise RuntimeError("MuJoCo failed in run 0: a made-up divergence\nsecond line")
        return run_seed(run, seed)

    settings = LiveSettings(seeds=3, seconds=8.0)
    run = finished(LiveRun(CLAIMS["learning"], settings, seed_runner=failing_on_one).start())
    assert run.state == "done"
    assert [p.error is None for p in run.points] == [True, False, True]
    assert run.lines[1] == "seed 1 failed: MuJoCo failed in run 0: a made-up divergence"
    assert run.verdict is not None  # judged over the two seeds that finished
    assert run.verdict.compared.n_a == 2


def test_rates_a_rule_lacks_are_refused_before_any_thread():
    with pytest.raises(ValueError, match="dep has no eps_c"):
        LiveRun(CLAIMS["free_axis"], LiveSettings(rule="dep", eps_c=0.1))
    with pytest.raises(ValueError):
        LiveSettings(robot="nosuch")


def test_settings_reach_the_runs():
    settings = LiveSettings(robot="paper2006", rule="invertmotornstep", eps_c=0.2, noise=0.01)
    learner, _, twin, _ = live_claim.planned(CLAIMS["free_ir"], settings)
    config = learner.config(3)
    assert config.robot_preset == "paper2006" and config.seed == 3
    assert config.controller.rule == "invertmotornstep" and config.controller.eps_c == 0.2
    assert config.sensors.noise == 0.01 and config.sensors.kind == "ir"
    assert twin.config(3).controller.frozen and not config.controller.frozen


def test_the_command_runs_the_same_settings():
    from letitroll.cli.main import build_parser
    from letitroll.cli.reproduce_only import only_settings

    settings = LiveSettings(seeds=3, seconds=20, robot="paper2006", eps_a=0.05, sensors="ir")
    line = live_claim.command(CLAIMS["basin_axis"], settings)
    args = build_parser().parse_args(line.split()[1:])
    assert args.only == "basin_axis" and only_settings(args) == settings


def test_a_kept_folder_reads_back(tmp_path):
    run = finished(LiveRun(CLAIMS["hills_axis"], LiveSettings(seeds=2, seconds=6.0)).start())
    folder = live_claim_files.write_folder(run, tmp_path / "kept")
    names = {p.name for p in folder.iterdir()}
    assert names == {"seeds.csv", "summary.json", "settings.json", "figure.png", "section.md"}
    assert (folder / "figure.png").read_bytes()[:4] == b"\x89PNG"
    section = (folder / "section.md").read_text()
    assert section.startswith("### Abstract: Hilly landscape") and "- Verdict: **" in section
    rows = (folder / "seeds.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2  # header, then learner and twin of each seed
    again = live_claim_files.loaded_run(live_claim_files.folder_zip(run, "kept"))
    assert again.state == "loaded" and again.settings == run.settings
    assert [p.measures for p in again.points] == [p.measures for p in run.points]
    assert again.verdict is not None and run.verdict is not None
    assert again.verdict.line() == run.verdict.line()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["command"].startswith("letitroll reproduce --only hills_axis")
    with pytest.raises(live_claim_files.KeptError):
        live_claim_files.loaded_run(b"not a zip")
    assert math.isfinite(run.points[0].measures["hills_axis"][0])


def test_reproduce_only_writes_the_folder_the_tab_downloads(letitroll, tmp_path):
    """The command the tab prints runs the same experiment and writes the same folder."""
    settings = LiveSettings(seeds=2, seconds=6.0, eps_c=0.05)
    line = live_claim.command(CLAIMS["learning"], settings, out=str(tmp_path / "out"))
    result = letitroll(*line.split()[1:], timeout=900)
    assert result.returncode == 0, result.stderr
    assert "seed 0: mean speed" in result.stderr and "seed 1: mean speed" in result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert LiveSettings.model_validate(summary["settings"]) == settings
    tab = finished(LiveRun(CLAIMS["learning"], settings).start())
    assert tab.verdict is not None
    assert summary["verdict"]["verdict"] == tab.verdict.verdict
    assert summary["verdict"]["numbers"] == tab.verdict.numbers
    assert result.stdout.splitlines()[0] == tab.verdict.line()


def test_reproduce_only_refuses_a_bad_value_in_one_line(letitroll):
    result = letitroll("reproduce", "--only", "learning", "--seconds", "1")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "--seconds" in result.stderr
    result = letitroll("reproduce", "--only", "learning", "--rule", "dep", "--eps-c", "0.1")
    assert result.returncode == 2 and "dep has no eps_c" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("key", ["modes", "balancing"])
def test_a_section_claim_is_the_sections_own_verdict(key):
    """Claims judged inside a section of the report (claims.py) read that section over the
    report's own runs of the same settings: the same rows, and its verdict line."""
    from letitroll.experiments.claims import balancing_section, modes_section
    from letitroll.experiments.eras import label_of

    claim = CLAIMS[key]
    run = finished(LiveRun(claim, TINY).start())
    assert run.verdict is not None
    wanted = {case_key("lpzrobots", "homeokinetic", k) for k in (*claim.experiments, *claim.also)}
    cases = [
        case.model_copy(update={"quick_seconds": TINY.seconds})
        for case in era_experiments(EXPERIMENTS)
        if case.key in wanted
    ]
    report = run_all(TINY.seeds, True, experiments=with_twins(cases))
    lines = {"modes": modes_section, "balancing": balancing_section}[key](report)
    label = label_of(("lpzrobots", "homeokinetic"))
    rows = [" ".join(line.split()) for line in lines if line.startswith(f"| {label} |")]
    assert rows and all(row in run.verdict.numbers for row in rows)
    said = next(line for line in lines if line.startswith("- Verdict"))
    assert (label in said.split("holds under ", 1)[1]) == (run.verdict.verdict == "reproduced")
