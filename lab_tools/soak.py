"""``letitroll bench --soak MINUTES``: the lab at full speed under many viewers, bounded in time.

The lab runs in this process (so its memory is what ``rss_*_mb`` reads) with four IR spheres in
the basin, as fast as it goes. A second process plays the viewers on 127.0.0.1: N browser-like
websocket clients that announce a camera and read everything, and one that completes the
handshake and then never reads. What it reports: memory at the start and the end, the update
rate (websocket messages per second) of the slowest reading client, the simulated seconds, and
the errors (dropped connections, exceptions the publisher survived, a stopped simulation, a
dead thread; details on stderr).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from pathlib import Path
from typing import Any

from ..app.server import Lab
from ..app.sim_thread import MAX_SPEED
from ..core.config import SessionConfig
from .ports import free_port
from .viewer_client import ReadingClient, stalled_client

WARMUP_S = 5.0  # compile and settle before the first memory reading


def rss_mb(pid: int | None = None) -> float:
    """Resident memory of a process (this one by default) in MB, from /proc."""
    status = Path(f"/proc/{pid or os.getpid()}/status").read_text()
    line = next(row for row in status.splitlines() if row.startswith("VmRSS:"))
    return int(line.split()[1]) / 1024.0


def viewers(port: int, clients: int, seconds: float, results: Any) -> None:
    """The second process: ``clients`` reading viewers and a stalled one for ``seconds``."""
    errors: list[str] = []
    readers: list[ReadingClient] = []
    try:
        stalled = stalled_client(port)
        readers = [ReadingClient(port) for _ in range(clients)]
        time.sleep(2.0)  # every viewer has the initial scene
        counts = [reader.messages for reader in readers]
        for reader in readers:
            reader.start_gaps()
        began = time.monotonic()
        time.sleep(seconds)
        elapsed = time.monotonic() - began
        rates = [(r.messages - c) / elapsed for r, c in zip(readers, counts, strict=True)]
        gaps = [reader.longest_gap for reader in readers]
        errors += [f"client {i}: {r.error}" for i, r in enumerate(readers) if r.error]
        stalled.close()
    except Exception as error:  # could not even connect
        errors.append(f"viewers: {type(error).__name__}: {error}")
        rates, gaps = [0.0], [0.0]
    finally:
        for reader in readers:
            reader.close()
    results.put({"rates": rates, "gaps": gaps, "errors": errors})


def run_soak(minutes: float, clients: int = 8, robots: int = 4) -> dict[str, Any]:
    """Serve the lab at full speed to ``clients`` viewers plus a stalled one for ``minutes``."""
    config = SessionConfig(scene="basin", robots=robots)
    config.sensors.kind = "ir"
    lab = Lab(config, port=free_port(), studio_lighting=False).start()
    errors: list[str] = []
    try:
        lab.sim.set_speed(MAX_SPEED)
        time.sleep(WARMUP_S)
        rss_start, simulated_start = rss_mb(), lab.session.time
        context = multiprocessing.get_context("spawn")
        results = context.Queue()
        swarm = context.Process(
            target=viewers, args=(lab.port, clients, minutes * 60.0, results), daemon=True
        )
        swarm.start()
        outcome = results.get(timeout=minutes * 60.0 + 120.0)
        swarm.join(timeout=30)
        rss_end, simulated = rss_mb(), lab.session.time - simulated_start
        errors += outcome["errors"]
        if lab.publish_errors:
            errors.append(f"the publisher survived {lab.publish_errors} exception(s), see above")
        if lab.sim.error is not None:
            errors.append(f"the simulation stopped: {lab.sim.error}")
        if not lab.sim.is_alive():
            errors.append("the simulation thread died")
    finally:
        lab.stop()
    for error in errors:
        print(f"letitroll bench --soak: {error}", file=sys.stderr)
    return {
        "soak_minutes": minutes,
        "clients": clients,
        "robots": robots,
        "rss_start_mb": round(rss_start, 1),
        "rss_end_mb": round(rss_end, 1),
        "min_updates_per_second": round(min(outcome["rates"]), 1),
        # the slowest viewer against the fastest: 1 when the publisher serves all alike,
        # however fast this machine is
        "slowest_to_fastest_viewer": round(
            min(outcome["rates"]) / max(max(outcome["rates"]), 1e-9), 2
        ),
        "longest_gap_s": round(max(outcome["gaps"]), 2),
        "simulated_seconds": round(simulated, 1),
        "errors": len(errors),
    }
