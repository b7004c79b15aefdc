"""``letitroll reproduce``: the paper's experiments over seeds, to report.md."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.controllers.registry import controller_config
from .options import UserError
from .session_flags import add_rule_arguments


def command_reproduce(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import reproduce

    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: must be at least 1")

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: {done}/{total} runs done", file=sys.stderr, flush=True)

    try:
        controller = controller_config(args.rule, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    report = reproduce(
        Path(args.out), seeds=args.seeds, quick=args.quick, progress=progress,
        controller=controller,
    )  # fmt: skip
    print(f"wrote {report}")
    return 0


def add_reproduce(parser: argparse.ArgumentParser) -> None:
    """The options of ``reproduce``."""
    parser.add_argument("--out", default="runs/reproduce", metavar="DIR", help="Output folder.")
    add_rule_arguments(parser)
    parser.add_argument("--seeds", type=int, default=5, help="Seeds per experiment, at least 1.")
    parser.add_argument("--quick", action="store_true", help="Short runs: a smoke test.")
