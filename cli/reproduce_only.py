"""``letitroll reproduce --only CLAIM``: one claim's experiment, each seed beside its frozen
twin, as the lab's Experiments tab runs it (experiments/live_claim.py); writes its folder."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from .options import Option, UserError, add_options, validated

# reproduce's measure_peer(build, out, claim): the claim's LpzRobots entries measured anew
MeasurePeer = Callable[[Path, Path, str], None]
# the flags of the claim's settings; --seeds and --rule are reproduce's own
ONLY_FLAGS = ("--seconds", "--robot", "--eps-c", "--eps-a", "--noise", "--sensors")


def _options() -> list[Option]:
    from ..experiments.live_claim import LiveSettings

    return [Option(flag, LiveSettings, (flag[2:].replace("-", "_"),)) for flag in ONLY_FLAGS]


def add_only_arguments(parser: argparse.ArgumentParser) -> None:
    """--only CLAIM and the settings of that claim's experiment (ranges from their fields)."""
    from ..experiments.live_claim import CLAIMS

    parser.add_argument(
        "--only",
        metavar="CLAIM",
        choices=tuple(CLAIMS),
        help="Run one claim's experiment only, each seed beside its frozen twin, as the lab's "
        f"Experiments tab does, and write its folder to --out. Choices: {', '.join(CLAIMS)}.",
    )
    group = parser.add_argument_group("settings of --only (the claim's headline when not given)")
    add_options(group, _options(), "homeokinetic")  # type: ignore[arg-type]


def only_settings(args: argparse.Namespace):
    """The LiveSettings the flags give; a bad value is one line naming its flag."""
    from ..experiments.live_claim import LiveSettings

    options = _options()
    given = validated(LiveSettings, options, args).model_dump()
    try:
        return LiveSettings.model_validate(given | {"seeds": args.seeds, "rule": args.rule})
    except ValueError as error:
        raise UserError(str(error).splitlines()[-1]) from None


def command_only(args: argparse.Namespace, measure_peer: MeasurePeer) -> int:
    """Run the claim's experiment, say each seed's line as it ends, write the folder; with
    --peer BUILD first measure the LpzRobots entries the claim shows, which it then shows."""
    from ..experiments import lpz_measured
    from ..experiments.live_claim import CLAIMS, LiveRun
    from ..experiments.live_claim_files import write_folder

    settings = only_settings(args)
    claim = CLAIMS[args.only]
    if args.peer:
        measure_peer(Path(args.peer), Path(args.out), args.only)
        band = lpz_measured.band(args.only)
        if band is not None:  # the figure's band says where its numbers come from
            band = (f"{band[0]}, {lpz_measured.provenance()}", *band[1:])
            print(f"LpzRobots' band: {band[0]}: {band[1]:g} to {band[2]:g}")
        claim = claim.model_copy(update={"lpz": band})
        if args.only_peer:
            return 0
    try:
        run = LiveRun(claim, settings).start()
    except ValueError as error:
        raise UserError(str(error)) from None
    said = 0
    while run.running:
        time.sleep(0.2)
        for line in run.lines[said:]:
            print(f"letitroll reproduce: {line}", file=sys.stderr, flush=True)
        said = len(run.lines)
    run.join()
    for line in run.lines[said:]:
        print(f"letitroll reproduce: {line}", file=sys.stderr, flush=True)
    folder = write_folder(run, Path(args.out))
    print(run.verdict.line() if run.verdict else "no seed finished: no verdict")
    print(f"wrote {folder}")
    return 0
