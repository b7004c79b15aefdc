"""``letitroll reproduce --only CLAIM``: one claim's experiment, each seed beside its frozen
twin, as the lab's Experiments tab runs it (experiments/live_claim.py); writes its folder."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .options import Option, UserError, add_options, validated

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


def command_only(args: argparse.Namespace) -> int:
    """Run the claim's experiment, say each seed's line as it ends, write the folder."""
    from ..experiments.live_claim import CLAIMS, LiveRun
    from ..experiments.live_claim_files import write_folder

    settings = only_settings(args)
    try:
        run = LiveRun(CLAIMS[args.only], settings).start()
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
