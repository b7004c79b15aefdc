"""The ``letitroll`` command's table of subcommands, its parser and its one-line errors.

A user's mistake (unknown scene, out-of-range value, a port in use) prints one line on stderr
and exits non-zero; no traceback reaches the user.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..core.errors import NativeLoopError

try:  # the compiled loop first: a missing or mismatched build is one line, not a traceback
    from ..core.loop import native  # noqa: F401
except NativeLoopError as error:
    sys.exit(f"letitroll: {error}")

from ..core.world.scene import SceneError
from .bench import add_bench, command_bench
from .options import OneLineParser, UserError
from .reproduce import add_reproduce, command_reproduce
from .run import add_run, command_run
from .serve import add_serve, command_serve
from .sweep import add_sweep, command_sweep


@dataclass(frozen=True)
class Command:
    """A subcommand: what runs it, what adds its options, its summary line and description."""

    handler: Callable[[argparse.Namespace], int]
    add_options: Callable[[argparse.ArgumentParser], None]
    summary: str
    description: str


# Each command: the line the top-level help lists it with, and the description of its help.
COMMANDS: dict[str, Command] = {
    "run": Command(
        command_run,
        add_run,
        "run headless, write trajectory.csv and summary.json",
        "Simulate one session headless, as fast as it goes, and write DIR/trajectory.csv\n"
        "(20 rows per simulated second) and DIR/summary.json (emergence time, speed, the\n"
        "metrics of the world and the full config). --save-snapshot and --from save and\n"
        "continue a session to the bit.",
    ),
    "bench": Command(
        command_bench,
        add_bench,
        "measure the closed loop's speed against bare physics",
        "Print one JSON line: steps per second of bare physics and of the closed loop, their\n"
        "ratio, batches of runs on all cores and the emergence times of short runs.\n"
        "--lab measures what serving the browser lab costs instead; --soak MINUTES runs the\n"
        "lab under many viewers for that long.",
    ),
    "reproduce": Command(
        command_reproduce,
        add_reproduce,
        "run the paper's experiments and write report.md",
        "Run the paper's experiments over several seeds on all cores and write DIR/report.md:\n"
        "for each claim our numbers, a verdict and figures like the paper's.",
    ),
    "sweep": Command(
        command_sweep,
        add_sweep,
        "map where and how soon rolling emerges over a grid",
        "Run every combination of sensors, eps_C and noise for each seed; append a row per\n"
        "finished run to DIR/runs.csv (a second start resumes) and draw phase_diagram.png.\n"
        "Runs go to MuJoCo's batch on this machine's cores or, with --cluster, to a Dask cluster.",
    ),
    "serve": Command(
        command_serve,
        add_serve,
        "start the lab in the browser",
        "Serve the lab: a 3D view of the running session, its controls and plots. Every open\n"
        "tab shows the same session; Ctrl-C stops it.",
    ),
}


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command."""
    parser = OneLineParser(
        prog="letitroll",
        description="A sphere driven by three sliding masses learns to roll by itself.",
        epilog="Run 'letitroll COMMAND --help' for the options of a command.",
    )
    commands = parser.add_subparsers(
        title="commands", dest="command", required=True,
        parser_class=OneLineParser,
    )  # fmt: skip
    for name, command in COMMANDS.items():
        sub = commands.add_parser(name, help=command.summary, description=command.description)
        sub.set_defaults(handler=command.handler)
        command.add_options(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command ``argv`` names (the process's arguments by default); its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (UserError, SceneError) as error:
        print(f"letitroll {args.command}: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # a folder or file the user named cannot be written or read
        where = f": {error.filename}" if error.filename else ""
        print(f"letitroll {args.command}: {error.strerror or error}{where}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("letitroll: interrupted", file=sys.stderr)
        return 130
