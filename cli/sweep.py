"""``letitroll sweep``: every combination of a grid, appended to runs.csv, and its phase diagram."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pydantic import ValidationError

from ..core.config import SessionConfig
from ..core.controllers.registry import DEFAULT_RULE
from ..core.errors import first_error_line
from ..experiments.sweep import Grid
from .options import Option, UserError, add_options, comma_list, flag_names
from .session_flags import add_rule_arguments, session_option

SWEEP_OPTIONS = (
    session_option("--scene", "scene"),
    Option("--sensors", Grid, ("sensors",), ("sensors", "kind"), SessionConfig),
    Option("--eps-c", Grid, ("eps_c",), ("controller", "eps_c"), SessionConfig),
    Option("--noise", Grid, ("noise",), ("sensors", "noise"), SessionConfig),
    Option("--seeds", Grid, ("seeds",)),
    Option("--seconds", Grid, ("seconds",)),
)


def command_sweep(args: argparse.Namespace) -> int:
    from ..core.world.scene import resolve_scene
    from ..experiments.sweep import connect_cluster, run_sweep

    try:
        grid = Grid(
            scene=args.scene,
            sensors=comma_list(args.sensors, str, "--sensors"),
            eps_c=comma_list(args.eps_c, float, "--eps-c"),
            noise=comma_list(args.noise, float, "--noise"),
            controller=comma_list(args.rule, str, "--rule"),
            preset=args.preset,
            seeds=args.seeds,
            seconds=args.seconds,
        )
        for spec in grid.runs()[:: max(1, len(grid.runs()) // 50)]:
            spec.config()  # out-of-range values fail here, before any run starts
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(SWEEP_OPTIONS))) from None
    resolve_scene(grid.scene)

    def progress(done: int, total: int) -> None:
        print(f"letitroll sweep: {done}/{total} runs done", file=sys.stderr, flush=True)

    out = Path(args.out)
    if args.cluster:
        try:
            client = connect_cluster(args.cluster)
        except ImportError:
            raise UserError("--cluster needs dask: pip install 'letitroll[cluster]'") from None
        except OSError as error:
            raise UserError(f"--cluster {args.cluster}: cannot connect ({error})") from None
        with client:
            ran = run_sweep(grid, out, client.get_executor(), progress)
    else:
        try:
            ran = run_sweep(grid, out, progress=progress)
        except ValueError as error:  # a runs.csv of another layout
            raise UserError(str(error)) from None
    total = len(grid.runs())
    print(f"{ran} runs done now, {total - ran} were done before; wrote {out}/runs.csv")
    return 0


def add_sweep(parser: argparse.ArgumentParser) -> None:
    """The options of ``sweep``."""
    add_options(parser, SWEEP_OPTIONS, DEFAULT_RULE)
    add_rule_arguments(parser, many=True)
    parser.add_argument(
        "--out", default="runs/sweep", metavar="DIR", help="Folder of runs.csv (resumes)."
    )
    parser.add_argument(
        "--cluster", metavar="ADDRESS", help="A Dask scheduler, e.g. tcp://host:8786."
    )
