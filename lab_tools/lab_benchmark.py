"""``letitroll bench --lab``: what serving the lab costs, as ratios measured in one run.

At "as fast as it goes", simulated seconds per wall second with the lab running and one headless
chromium connected, over the same session stepped headless in the same process (measured in
turns, so drift on a shared machine hits both). At 1x, the CPU the server process uses (all its
threads) and the browser's processes use, in cores. And the lab's own rate while the
Experiments tab runs an experiment, over its rate without one (the tab's promise: at least half).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from ..app.server import Lab
from ..app.sim_thread import MAX_SPEED, MAX_WALL_PER_ADVANCE
from ..core.config import SessionConfig
from ..core.session.session import Session
from .ports import free_port
from .screenshot import lab_page
from .traffic import measure_tab_traffic

TURNS = 3
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def tree_cpu_seconds(root: int) -> float:
    """User + system CPU seconds of every live descendant of process ``root`` (from /proc)."""
    parents, cpu = {}, {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(entry.name)] = int(fields[1])
        cpu[int(entry.name)] = (int(fields[11]) + int(fields[12])) / CLOCK_TICKS
    total = 0.0
    for pid in cpu:
        ancestor = parents.get(pid)
        while ancestor and ancestor != root:
            ancestor = parents.get(ancestor)
        if ancestor == root:
            total += cpu[pid]
    return total


def headless_rate(config: SessionConfig, wall: float) -> float:
    """Simulated s per wall s of a session advanced in the sim thread's own chunk size."""
    session = Session(config.model_copy(deep=True))
    began = time.perf_counter()
    session.advance(1000)  # warm up (caches) and time a step
    steps = max(1, int(MAX_WALL_PER_ADVANCE / ((time.perf_counter() - began) / 1000)))
    began, start = time.perf_counter(), session.time
    while time.perf_counter() - began < wall:
        session.advance(steps)
        session.recorder.take()  # the lab keeps no unbounded recording either
    return (session.time - start) / (time.perf_counter() - began)


def lab_rate(lab: Lab, wall: float) -> float:
    """Simulated s per wall s of the lab running at full speed for ``wall`` s."""
    lab.sim.set_speed(MAX_SPEED)
    lab.sim.set_playing(True)
    time.sleep(0.5)  # let the speed change land and the pace settle
    began, start = time.perf_counter(), lab.session.time
    time.sleep(wall)
    rate = (lab.session.time - start) / (time.perf_counter() - began)
    lab.sim.set_playing(False)
    time.sleep(0.3)
    return rate


def lab_rates(lab: Lab, wall: float) -> tuple[float, float]:
    """(simulated s, published frames) per wall s of the lab at full speed for ``wall`` s."""
    frames = lab.published_frames
    began = time.perf_counter()
    rate = lab_rate(lab, wall)
    return rate, (lab.published_frames - frames) / (time.perf_counter() - began)


def experiment_cost(lab: Lab, wall: float) -> dict[str, Any]:
    """The lab's own rate while the Experiments tab runs an experiment, over its rate
    without one, in turns: the simulation at full speed (simulated s per wall s) and the
    frames the publisher sends the viewers (per wall s)."""
    from ..experiments.live_claim import CLAIMS, LiveRun, LiveSettings

    slot = lab.controls.experiments.slot
    sim_ratios, frame_ratios = [], []
    for _ in range(TURNS):
        alone, alone_frames = lab_rates(lab, wall)
        run = slot.start(LiveRun(CLAIMS["free_ir"], LiveSettings(seeds=1, seconds=3600.0)))
        while run.fraction <= 0 and run.running:  # the batch is built and stepping
            time.sleep(0.05)
        beside, beside_frames = lab_rates(lab, wall)
        run.stop()
        run.join()
        sim_ratios.append(beside / alone)
        frame_ratios.append(beside_frames / alone_frames)
    return {
        "experiment_settings": "free_ir, its learner, twin and free_axis's beside it (4 runs "
        "on one batch thread), while the lab runs at full speed",
        "lab_rate_during_experiment_ratio": round(sorted(sim_ratios)[len(sim_ratios) // 2], 3),
        "lab_frames_during_experiment_ratio": round(
            sorted(frame_ratios)[len(frame_ratios) // 2], 3
        ),
        "lab_rate_during_experiment_turns": [round(r, 3) for r in sim_ratios],
    }


def run_lab_benchmark(wall: float = 4.0, twin: bool = True) -> dict[str, Any]:
    """The JSON line of ``letitroll bench --lab`` (the lab as it opens: with its frozen twin,
    which the headless session it is compared with does not run)."""
    config = SessionConfig()
    lab = Lab(config.model_copy(deep=True), port=free_port(), studio_lighting=False, twin=twin)
    lab.start()
    result: dict[str, Any] = {
        "lab_settings": "plane, 1 sphere, axis sensors; chromium headless 1200x800, plain light",
        "lab_frozen_twin": twin,
    }
    try:
        with lab_page(lab, 1200, 800, timeout_s=30.0):
            time.sleep(2.0)
            headless, served = [], []
            for _ in range(TURNS):
                lab.sim.set_playing(False)
                time.sleep(0.3)
                headless.append(headless_rate(config, wall))
                served.append(lab_rate(lab, wall))
            experiment = experiment_cost(lab, wall)
            # 1x: CPU of this process (all its threads) and of the browser, in cores.
            lab.sim.reset()
            lab.sim.set_speed(1.0)
            lab.sim.set_playing(True)
            time.sleep(1.0)
            began, cpu0 = time.perf_counter(), time.process_time()
            browser0, sim0 = tree_cpu_seconds(os.getpid()), lab.session.time
            time.sleep(2 * wall)
            elapsed = time.perf_counter() - began
            server_cores = (time.process_time() - cpu0) / elapsed
            browser_cores = (tree_cpu_seconds(os.getpid()) - browser0) / elapsed
            achieved = (lab.session.time - sim0) / elapsed
        traffic = measure_tab_traffic(lab)
    finally:
        lab.stop()
    best_headless, best_served = max(headless), max(served)
    paired = sorted(s / h for s, h in zip(served, headless, strict=True))
    result |= {
        "headless_sim_seconds_per_wall_second": round(best_headless, 1),
        "lab_sim_seconds_per_wall_second": round(best_served, 1),
        "lab_over_headless_ratio": round(best_served / best_headless, 3),
        "lab_cost_share_of_headless_speed": round(1 - best_served / best_headless, 3),
        "lab_over_headless_ratio_median_of_turns": round(paired[len(paired) // 2], 3),
        "lab_server_cpu_cores_at_1x": round(server_cores, 3),
        "lab_browser_cpu_cores_at_1x": round(browser_cores, 3),
        "lab_achieved_real_time_factor_at_1x": round(achieved, 3),
        **traffic,
        **experiment,
        "lab_turns_headless": [round(v, 1) for v in headless],
        "lab_turns_served": [round(v, 1) for v in served],
    }
    return result
