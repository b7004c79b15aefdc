"""The local process pool that reproduce and sweep run their runs on."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor


def process_pool() -> Executor:
    """One worker per core, spawned (not forked): no copied threads or numba state."""
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=os.cpu_count() or 1, mp_context=context)
