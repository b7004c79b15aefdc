"""``letitroll reproduce``: the paper's experiments over seeds, to report.md."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.controllers.registry import controller_config
from .options import UserError
from .reproduce_only import add_only_arguments, command_only
from .session_flags import add_rule_arguments


def command_reproduce(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import reproduce

    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: must be at least 1")
    if args.only_peer and not args.peer:
        raise UserError("--only-peer needs --peer BUILD (an LpzRobots build)")
    if args.only:
        return command_only(args, measure_peer)

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: {done}/{total} runs done", file=sys.stderr, flush=True)

    try:
        controller = controller_config(args.rule, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    if args.peer:
        measure_peer(Path(args.peer), Path(args.out))
        if args.only_peer:
            return 0
    report = reproduce(
        Path(args.out), seeds=args.seeds, quick=args.quick, progress=progress,
        controller=controller,
    )  # fmt: skip
    print(f"wrote {report}")
    return 0


def measure_peer(build: Path, out: Path, claim: str | None = None) -> None:
    """Every LpzRobots number anew in ``build`` (only ``claim``'s entries when given); the
    report then reads them, ``out/lpzrobots/comparison.md`` sets them beside the stored ones
    and ``out/lpzrobots/lpz_stored.json`` is them in the stored file's form."""
    from ..experiments import lpz_measured, lpz_peer

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: LpzRobots {done}/{total} runs", file=sys.stderr, flush=True)

    folder = out / "lpzrobots"
    entries = lpz_measured.TABLE if claim is None else lpz_measured.claim_entries(claim)
    if not entries:
        print(f"letitroll reproduce: {claim} cites no LpzRobots number; --peer measures none")
        return
    try:
        fresh = lpz_peer.measure(build, folder, entries, progress=progress)
    except lpz_peer.NotABuildError as error:
        raise UserError(f"--peer {error}") from None
    except RuntimeError as error:
        raise UserError(f"--peer {build}: {error}") from None
    lpz_measured.use(fresh)
    comparison = folder / "comparison.md"
    comparison.write_text("\n".join(lpz_peer.differences(fresh)))
    lpz_peer.write_stored_form(fresh, folder / lpz_measured.STORED_FILE.name)
    print(f"wrote {comparison} ({fresh.provenance})")


def add_reproduce(parser: argparse.ArgumentParser) -> None:
    """The options of ``reproduce``."""
    parser.add_argument("--out", default="runs/reproduce", metavar="DIR", help="Output folder.")
    add_rule_arguments(parser)
    parser.add_argument("--seeds", type=int, default=5, help="Seeds per experiment, at least 1.")
    parser.add_argument("--quick", action="store_true", help="Short runs: a smoke test.")
    parser.add_argument(
        "--peer",
        metavar="BUILD",
        help="An LpzRobots build (tools/lpzrobots/build prints it): measure every LpzRobots "
        "number anew with the committed driver; the report uses them and says so.",
    )
    parser.add_argument(
        "--only-peer",
        action="store_true",
        help="With --peer: measure LpzRobots' numbers and compare them with the stored ones "
        "(OUT/lpzrobots/comparison.md; OUT/lpzrobots/lpz_stored.json is them in the stored "
        "file's form), without running our experiments.",
    )
    add_only_arguments(parser)
