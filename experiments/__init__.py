"""Experiments on top of sessions: headless runs, the paper's claims, sweeps and benchmarks."""
