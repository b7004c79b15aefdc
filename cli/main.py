"""The ``letitroll`` command's table of subcommands, its parser and its one-line errors.

A user's mistake (unknown scene, out-of-range value, a port in use) prints one line on stderr
and exits non-zero; no traceback reaches the user. Each command's module (``cli/<name>.py``)
is imported only when that command runs, or when a parser of every command is asked for
(``build_parser()``): a start costs what its command uses, and ``letitroll --help`` loads
neither numpy nor mujoco.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from types import ModuleType

from .parsing import OneLineParser, UserError


@dataclass(frozen=True)
class Command:
    """A subcommand: its summary line and description; its module ``cli/<name>.py`` holds
    ``command_<name>`` (what runs it) and ``add_<name>`` (what adds its options)."""

    summary: str
    description: str


def command_module(name: str) -> ModuleType:
    """The module of command ``name``, imported on first use."""
    return importlib.import_module(f"{__package__}.{name}")


def handler_of(name: str) -> Callable[[argparse.Namespace], int]:
    """What runs command ``name``."""
    return getattr(command_module(name), f"command_{name}")


# Each command: the line the top-level help lists it with, and the description of its help.
COMMANDS: dict[str, Command] = {
    "run": Command(
        "run headless, write trajectory.csv and summary.json",
        "Simulate one session headless, as fast as it goes, and write DIR/trajectory.csv\n"
        "(20 rows per simulated second) and DIR/summary.json (emergence time, speed, the\n"
        "metrics of the world and the full config). --save-snapshot and --from save and\n"
        "continue a session to the bit.",
    ),
    "bench": Command(
        "measure the closed loop's speed against bare physics",
        "Print one JSON line: steps per second of bare physics and of the closed loop, their\n"
        "ratio, batches of runs on all cores and the emergence times of short runs.\n"
        "--lab measures what serving the browser lab costs instead; --soak MINUTES runs the\n"
        "lab under many viewers for that long.",
    ),
    "reproduce": Command(
        "run the paper's experiments and write report.md",
        "Run the paper's experiments over several seeds on all cores and write DIR/report.md:\n"
        "for each claim our numbers, a verdict and figures like the paper's.",
    ),
    "sweep": Command(
        "map where and how soon rolling emerges over a grid",
        "Run every combination of sensors, eps_C and noise for each seed; append a row per\n"
        "finished run to DIR/runs.csv (a second start resumes) and draw phase_diagram.png.\n"
        "Runs go to MuJoCo's batch on this machine's cores or, with --cluster, to a Dask cluster.",
    ),
    "serve": Command(
        "start the lab in the browser",
        "Serve the lab: a 3D view of the running session, its controls and plots. Every open\n"
        "tab shows the same session; Ctrl-C stops it.",
    ),
}


def build_parser(with_options: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command, with the options of those named in ``with_options`` (all
    of them by default; each one's module is imported for its options)."""
    chosen = set(COMMANDS if with_options is None else with_options)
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
        if name in chosen:
            getattr(command_module(name), f"add_{name}")(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command ``argv`` names (the process's arguments by default); its exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    named = [argv[0]] if argv and argv[0] in COMMANDS else []
    args = build_parser(named).parse_args(argv)
    from ..core.errors import NativeLoopError

    try:  # the compiled loop first: a missing or mismatched build is one line, no traceback
        from ..core.loop import native  # noqa: F401
    except NativeLoopError as error:
        sys.exit(f"letitroll: {error}")
    from ..core.world.scene import SceneError

    try:
        return handler_of(args.command)(args)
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
