"""The ``letitroll`` command line: run, bench, reproduce, sweep and serve.

A user's mistake (unknown scene, out-of-range value, a port in use) prints one line on stderr
and exits non-zero; no traceback reaches the user.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from pydantic import BaseModel, Field, ValidationError

from core.config import SENSOR_KINDS, SessionConfig
from core.world.scene import SceneError

# CLI flag for each config field a user can set from the command line.
FLAGS = {
    ("scene",): "--scene",
    ("seed",): "--seed",
    ("robots",): "--robots",
    ("sensors", "kind"): "--sensors",
    ("sensors", "noise"): "--noise",
    ("controller", "eps_c"): "--eps-c",
    ("controller", "eps_a"): "--eps-a",
    ("controller", "regularization"): "--regularization",
    ("physics_dt",): "--physics-dt",
    ("control_every",): "--control-every",
    ("seconds",): "--seconds",
    ("sensors",): "--sensors",
    ("eps_c",): "--eps-c",
    ("noise",): "--noise",
    ("seeds",): "--seeds",
}


class UserError(Exception):
    """A mistake in what the user asked for; its message is shown as one line."""


class RunPlan(BaseModel):
    """How long to run (not part of a session's config)."""

    seconds: float = Field(gt=0, le=10_000_000)


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line instead of usage plus error."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def describe_validation_error(error: ValidationError) -> str:
    """The first problem of a pydantic error, named by its CLI flag."""
    first = error.errors()[0]
    message = first["msg"].removeprefix("Value error, ")
    location = tuple(str(part) for part in first["loc"])
    if not location:  # a rule across several fields
        return message
    flag = FLAGS.get(location, ".".join(location))
    return f"{flag} {first.get('input')!r}: {message}"


def add_session_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags shared by the commands that build a session."""
    defaults = SessionConfig()
    parser.add_argument("--scene", default=defaults.scene, help="scene name or MJCF path")
    parser.add_argument("--sensors", default=defaults.sensors.kind, help="/".join(SENSOR_KINDS))
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--robots", type=int, default=defaults.robots)
    parser.add_argument("--eps-c", type=float, default=defaults.controller.eps_c)
    parser.add_argument("--eps-a", type=float, default=defaults.controller.eps_a)
    parser.add_argument("--noise", type=float, default=defaults.sensors.noise)
    parser.add_argument("--regularization", type=float, default=defaults.controller.regularization)
    parser.add_argument("--physics-dt", type=float, default=defaults.physics_dt)
    parser.add_argument("--control-every", type=int, default=defaults.control_every)


def session_config(args: argparse.Namespace) -> SessionConfig:
    """Build and validate the session config from the parsed flags."""
    try:
        return SessionConfig.model_validate(
            {
                "scene": args.scene,
                "seed": args.seed,
                "robots": args.robots,
                "physics_dt": args.physics_dt,
                "control_every": args.control_every,
                "sensors": {"kind": args.sensors, "noise": args.noise},
                "controller": {
                    "eps_c": args.eps_c,
                    "eps_a": args.eps_a,
                    "regularization": args.regularization,
                },
            }
        )
    except ValidationError as error:
        raise UserError(describe_validation_error(error)) from None


class Progress:
    """Progress on stderr, at most every ``interval`` wall seconds, only for long runs."""

    def __init__(self, interval: float = 2.0) -> None:
        self.interval = interval
        self.started = time.perf_counter()
        self.last = self.started
        self.shown = False

    def __call__(self, done: float, total: float) -> None:
        now = time.perf_counter()
        finished = done >= total
        if now - self.last < self.interval and not (finished and self.shown):
            return
        self.last = now
        self.shown = True
        speed = done / max(now - self.started, 1e-9)
        end = "\n" if finished or not sys.stderr.isatty() else "\r"
        print(
            f"letitroll: {done:.0f}/{total:.0f} simulated s ({speed:.0f}x real time)",
            end=end,
            file=sys.stderr,
            flush=True,
        )


def command_run(args: argparse.Namespace) -> int:
    from core.experiments.headless_run import run_experiment
    from core.loop.session import Session
    from core.snapshot import SnapshotError, read_snapshot, write_snapshot

    try:
        plan = RunPlan(seconds=args.seconds)
    except ValidationError as error:
        raise UserError(describe_validation_error(error)) from None
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    save = Path(args.save_snapshot) if args.save_snapshot else None
    if save is not None and not save.parent.is_dir():
        raise UserError(f"--save-snapshot {save}: folder {save.parent} does not exist")
    try:
        if args.from_snapshot:
            session = Session.from_snapshot(read_snapshot(Path(args.from_snapshot)))
        else:
            session = Session(session_config(args))
    except SnapshotError as error:
        raise UserError(f"--from {args.from_snapshot}: {error}") from None
    summary = run_experiment(session, plan.seconds, out, Progress())
    if save is not None:
        write_snapshot(session.snapshot(), save)
    emergence = summary["emergence_time_s"]
    emerged = "never" if emergence is None else f"at {emergence:.1f} s"
    saved = f" and {save}" if save is not None else ""
    print(
        f"{plan.seconds:g} s simulated (to t = {session.time:g} s); rolling emerged {emerged}; "
        f"mean speed {summary['mean_speed']:.2f} diameters/s; wrote {out}/{saved}"
    )
    return 0


def command_bench(args: argparse.Namespace) -> int:
    if args.lab:
        from app.lab_benchmark import run_lab_benchmark  # the app is a layer over core

        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is the JSON line
            result = run_lab_benchmark()
        print(json.dumps(result))
        return 0
    from core.experiments.benchmark import run_benchmarks

    result = run_benchmarks(
        seconds=args.seconds,
        emergence_seeds=args.emergence_seeds,
        batch_seconds=args.batch_seconds,
    )
    print(json.dumps(result))
    return 0


def command_reproduce(args: argparse.Namespace) -> int:
    try:
        from core.experiments.reproduce import reproduce
    except ImportError as error:  # matplotlib lives in the optional `report` extra
        raise UserError(f"{error.name} is missing: pip install 'letitroll[report]'") from None
    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: must be at least 1")

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: {done}/{total} runs done", file=sys.stderr, flush=True)

    report = reproduce(Path(args.out), seeds=args.seeds, quick=args.quick, progress=progress)
    print(f"wrote {report}")
    return 0


def comma_list(text: str, kind: type, flag: str) -> list:
    """'0.1,0.3' to [0.1, 0.3], with one clear line when an item does not parse."""
    try:
        return [kind(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise UserError(f"{flag} {text!r}: give comma-separated {kind.__name__} values") from None


def command_sweep(args: argparse.Namespace) -> int:
    from core.experiments.sweep import Grid, connect_cluster, run_sweep

    try:
        grid = Grid(
            scene=args.scene,
            sensors=comma_list(args.sensors, str, "--sensors"),
            eps_c=comma_list(args.eps_c, float, "--eps-c"),
            noise=comma_list(args.noise, float, "--noise"),
            seeds=args.seeds,
            seconds=args.seconds,
        )
        for spec in grid.runs()[:: max(1, len(grid.runs()) // 50)]:
            spec.config()  # out-of-range values fail here, before any run starts
    except ValidationError as error:
        raise UserError(describe_validation_error(error)) from None
    from core.world.scene import resolve_scene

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
        ran = run_sweep(grid, out, progress=progress)
    total = len(grid.runs())
    print(f"{ran} runs done now, {total - ran} were done before; wrote {out}/runs.csv")
    return 0


def command_serve(args: argparse.Namespace) -> int:
    from core.snapshot import SnapshotError, read_snapshot

    config = session_config(args)
    if not 0 < args.port < 65536:
        raise UserError(f"--port {args.port}: must be between 1 and 65535")
    if not 0 < args.max_snapshot_mb <= 1024:
        raise UserError(f"--max-snapshot-mb {args.max_snapshot_mb}: must be in (0, 1024]")
    max_bytes = int(args.max_snapshot_mb * 1024 * 1024)
    snapshot = None
    if args.snapshot:
        try:
            snapshot = read_snapshot(Path(args.snapshot), max_bytes)
        except SnapshotError as error:
            raise UserError(f"--snapshot {args.snapshot}: {error}") from None
    folder = Path(args.snapshots)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"--snapshots {folder}: exists and is not a folder")
    from app.server import serve  # the app is a layer over core; import it only to serve

    return serve(
        config, host=args.host, port=args.port, snapshot=snapshot, snapshots=folder,
        max_snapshot_bytes=max_bytes,
    )  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="letitroll", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    run = commands.add_parser("run", help="run headless and write trajectory.csv, summary.json")
    add_session_arguments(run)
    run.add_argument("--seconds", type=float, default=300.0, help="simulated seconds")
    run.add_argument("--out", default="runs/latest", help="output folder")
    run.add_argument(
        "--from", dest="from_snapshot", metavar="FILE", help="continue a saved session"
    )
    run.add_argument("--save-snapshot", metavar="FILE", help="save the session at the end")
    run.set_defaults(handler=command_run)

    bench = commands.add_parser("bench", help="speed of the closed loop over bare physics")
    bench.add_argument("--seconds", type=float, default=300.0, help="simulated s per measurement")
    bench.add_argument(
        "--emergence-seeds", type=int, default=5, help="seeds of the 120 s emergence check"
    )
    bench.add_argument(
        "--batch-seconds", type=float, default=20.0, help="simulated s per run of the batches"
    )
    bench.add_argument(
        "--lab", action="store_true", help="cost of serving the lab to a headless chromium"
    )
    bench.set_defaults(handler=command_bench)

    reproduce = commands.add_parser(
        "reproduce", help="the paper's experiments over seeds: figures and report.md"
    )
    reproduce.add_argument("--out", default="runs/reproduce", help="output folder")
    reproduce.add_argument("--seeds", type=int, default=5, help="seeds per experiment")
    reproduce.add_argument("--quick", action="store_true", help="short runs: a smoke test")
    reproduce.set_defaults(handler=command_reproduce)

    sweep = commands.add_parser("sweep", help="a grid of runs: where and how soon rolling emerges")
    sweep.add_argument("--scene", default="plane")
    sweep.add_argument("--sensors", default="axis", help="comma-separated, e.g. axis,ir")
    sweep.add_argument("--eps-c", default="0.01,0.03,0.1", help="comma-separated")
    sweep.add_argument("--noise", default="0.05", help="comma-separated")
    sweep.add_argument("--seeds", type=int, default=5)
    sweep.add_argument("--seconds", type=float, default=120.0)
    sweep.add_argument("--out", default="runs/sweep", help="folder of runs.csv (resumes)")
    sweep.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://h:8786")
    sweep.set_defaults(handler=command_sweep)

    serve = commands.add_parser("serve", help="start the lab in the browser")
    add_session_arguments(serve)
    serve.add_argument("--host", default="127.0.0.1", help="0.0.0.0 shares it on the network")
    serve.add_argument("--port", type=int, default=8080, help="moves up when taken")
    serve.add_argument("--snapshot", metavar="FILE", help="start from a saved session")
    serve.add_argument(
        "--snapshots", default="snapshots", metavar="DIR", help="server-side snapshot folder"
    )
    serve.add_argument(
        "--max-snapshot-mb", type=float, default=8.0, help="largest snapshot file accepted"
    )
    serve.set_defaults(handler=command_serve)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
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


if __name__ == "__main__":
    sys.exit(main())
