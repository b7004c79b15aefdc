"""The ``letitroll`` command line: run, bench, reproduce, sweep and serve.

A user's mistake (unknown scene, out-of-range value, a port in use) prints one line on stderr
and exits non-zero; no traceback reaches the user.
"""

from __future__ import annotations

import os

# mujoco would load GLFW at import for an on-screen renderer we never use (videos make their
# own EGL or OSMesa context): skipping it saves about 0.08 s of every start. A value the user
# set wins.
os.environ.setdefault("MUJOCO_GL", "disable")

import argparse  # the imports below bring in mujoco, which reads MUJOCO_GL
import contextlib
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NoReturn, TypeVar, get_args, get_origin

from pydantic import BaseModel, Field, ValidationError
from pydantic.fields import FieldInfo

from core.loop.errors import NativeLoopError

try:  # the compiled loop first: a missing or mismatched build is one line, not a traceback
    import core.loop.native  # noqa: F401
except NativeLoopError as error:
    sys.exit(f"letitroll: {error}")

from core.config import SessionConfig
from core.controllers.registry import DEFAULT_RULE, RULE_NAMES, controller_config, presets
from core.errors import first_error_line
from core.experiments.sweep import Grid
from core.world.scene import SceneError

M = TypeVar("M", bound=BaseModel)


class UserError(Exception):
    """A mistake in what the user asked for; its message is shown as one line."""


class RunPlan(BaseModel):
    """How long to run (not part of a session's config)."""

    seconds: float = Field(
        default=300.0, gt=0, le=10_000_000, description="Simulated seconds to run."
    )
    video_fps: float = Field(
        default=30.0,
        gt=0,
        le=100,
        description="Frames per second of --video (at most one "
        "frame per control step: 100 at the default 10 ms).",
    )
    video_size: str = Field(
        default="640x480",
        pattern=r"^\d{2,4}x\d{2,4}$",
        description="WIDTHxHEIGHT of --video in pixels, both even.",
    )


@dataclass(frozen=True)
class Option:
    """A flag whose help, default and range come from one pydantic field."""

    flag: str
    model: type[BaseModel]
    path: tuple[str, ...]
    each: tuple[str, ...] | None = None  # a comma list: its items feed this SessionConfig field

    @property
    def dest(self) -> str:
        """The attribute argparse stores the value in."""
        return self.flag.removeprefix("--").replace("-", "_")

    @property
    def field(self) -> FieldInfo:
        """The pydantic field behind the flag."""
        return model_field(self.model, self.path)


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written; every option's help ends with its default, when it has one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = (action.help or "").strip()
        hidden = action.default is None or isinstance(action.default, bool)
        if hidden or action.default is argparse.SUPPRESS or not action.option_strings:
            return text
        return f"{text} Default: %(default)s."


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line instead of usage plus error."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def session_option(flag: str, *path: str) -> Option:
    """A flag of a SessionConfig field."""
    return Option(flag, SessionConfig, path)


# The one table of flags and the fields they set: it builds the arguments and names errors.
SESSION_OPTIONS = (
    session_option("--scene", "scene"),
    session_option("--sensors", "sensors", "kind"),
    session_option("--seed", "seed"),
    session_option("--robots", "robots"),
    session_option("--eps-c", "controller", "eps_c"),
    session_option("--eps-a", "controller", "eps_a"),
    session_option("--noise", "sensors", "noise"),
    session_option("--regularization", "controller", "regularization"),
    session_option("--physics-dt", "physics_dt"),
    session_option("--control-every", "control_every"),
)
RUN_OPTIONS = (
    *SESSION_OPTIONS,
    Option("--seconds", RunPlan, ("seconds",)),
    Option("--video-fps", RunPlan, ("video_fps",)),
    Option("--video-size", RunPlan, ("video_size",)),
)
SWEEP_OPTIONS = (
    session_option("--scene", "scene"),
    Option("--sensors", Grid, ("sensors",), each=("sensors", "kind")),
    Option("--eps-c", Grid, ("eps_c",), each=("controller", "eps_c")),
    Option("--noise", Grid, ("noise",), each=("sensors", "noise")),
    Option("--seeds", Grid, ("seeds",)),
    Option("--seconds", Grid, ("seconds",)),
)
BOUNDS = (("gt", "<"), ("ge", "<="), ("lt", "<"), ("le", "<="))


def member_models(annotation: object) -> list[type[BaseModel]]:
    """The pydantic models an annotation allows: itself, or the members of a (tagged) union."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [model for arg in get_args(annotation) for model in member_models(arg)]


def model_field(model: type[BaseModel], path: tuple[str, ...]) -> FieldInfo:
    """The field at ``path``, walking into sub-models; in a union of models (the controller
    rules) the first that has the field, which is the default rule's."""
    field = model.model_fields[path[0]]
    for name in path[1:]:
        members = [m for m in member_models(field.annotation) if name in m.model_fields]
        if not members:
            raise TypeError(f"{'.'.join(path)}: no model of {field.annotation} has {name}")
        field = members[0].model_fields[name]
    return field


def number(value: float) -> str:
    """A bound as written in the config: 1.0 as 1, 0.02 as 0.02."""
    return str(int(value)) if isinstance(value, float) and value.is_integer() else str(value)


def value_range(field: FieldInfo) -> str:
    """A field's allowed values: "0 <= value <= 1", "value > 0", the Literal choices, or ""."""
    if get_origin(field.annotation) is Literal:
        return "Choices: " + ", ".join(get_args(field.annotation)) + "."
    bound = {k: getattr(m, k) for m in field.metadata for k, _ in BOUNDS if hasattr(m, k)}
    ops = dict(BOUNDS)
    low = next((f"{number(bound[k])} {ops[k]} " for k in ("gt", "ge") if k in bound), "")
    high = next((f" {ops[k]} {number(bound[k])}" for k in ("lt", "le") if k in bound), "")
    return f"Range: {low}value{high}." if low or high else ""


def field_type(field: FieldInfo) -> type:
    """The argparse type of a plain field (int, float or str)."""
    kinds = (field.annotation, *get_args(field.annotation))
    return next((kind for kind in (int, float) if kind in kinds), str)


def escape(text: str) -> str:
    """Help text safe from argparse's %-formatting."""
    return text.replace("%", "%%")


def add_options(parser: argparse.ArgumentParser, options: Sequence[Option]) -> None:
    """One argument per option, its help, default and range taken from its field."""
    for option in options:
        field = option.field
        default = field.get_default(call_default_factory=True)
        if option.each:  # a comma list, its items checked by the SessionConfig field they feed
            bounds = value_range(model_field(SessionConfig, option.each))
            text = f"{field.description} Comma-separated. {bounds}"
            parser.add_argument(option.flag, default=",".join(map(str, default)), help=escape(text))
            continue
        text = f"{field.description} {value_range(field)}"
        if option.path[0] == "controller":  # each rule has its own defaults: set only if given
            text += f" Default: the rule's ({default} for {DEFAULT_RULE})."
            default = None
        parser.add_argument(option.flag, type=field_type(field), default=default, help=escape(text))


def flag_names(options: Sequence[Option]) -> dict[tuple[str, ...], str]:
    """Field path to flag, to name the flag in a validation error."""
    return {option.path: option.flag for option in options}


def validated(model: type[M], options: Sequence[Option], args: argparse.Namespace) -> M:
    """The model built from the options of ``model``; a bad value is a UserError naming its flag."""
    data: dict = {}
    for option in options:
        if option.model is model:
            *parents, leaf = option.path
            node = data
            for name in parents:
                node = node.setdefault(name, {})
            node[leaf] = getattr(args, option.dest)
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(options))) from None


def controller_settings(args: argparse.Namespace, options: Sequence[Option]) -> dict[str, Any]:
    """The chosen rule's parameters: its preset, then the controller flags that were given
    (a flag the rule does not have is a UserError)."""
    try:
        base = controller_config(args.controller, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    settings = base.model_dump()
    for option in options:
        value = getattr(args, option.dest, None)
        if option.path[0] != "controller" or value is None:
            continue
        if option.path[1] not in settings:
            raise UserError(f"{option.flag}: the {args.controller} rule has no such parameter")
        settings[option.path[1]] = value
    return settings


def session_config(args: argparse.Namespace) -> SessionConfig:
    """Build and validate the session config from the parsed flags."""
    general = [option for option in SESSION_OPTIONS if option.path[0] != "controller"]
    config = validated(SessionConfig, general, args)
    data = config.model_dump() | {"controller": controller_settings(args, SESSION_OPTIONS)}
    try:
        return SessionConfig.model_validate(data)
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(SESSION_OPTIONS))) from None


def add_rule_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """--controller (the learning rule; a comma list when ``many``) and --preset."""
    rules = ", ".join(RULE_NAMES)
    parser.add_argument(
        "--controller",
        default=DEFAULT_RULE,
        choices=None if many else RULE_NAMES,
        help=f"The learning rule{'s, comma-separated' if many else ''}: homeokinetic is the "
        f"paper's, invertmotornstep the authors' LpzRobots controller, sox its successor "
        f"(The Playful Machine), dep differential extrinsic plasticity. Choices: {rules}.",
    )
    named = "; ".join(f"{rule}: {', '.join(presets(rule))}" for rule in RULE_NAMES)
    parser.add_argument(
        "--preset", default="default", help=f"A named parameter set of the rule ({named})."
    )


def speed_text(speed: float) -> str:
    """A real-time factor as people read it: 1234x, 12x, 0.3x."""
    return f"{speed:.0f}x" if speed >= 10 else f"{speed:.2g}x"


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
            f"letitroll: {done:.0f}/{total:.0f} simulated s ({speed_text(speed)} real time)",
            end=end,
            file=sys.stderr,
            flush=True,
        )


def video_request(args: argparse.Namespace, plan: RunPlan) -> tuple[Path, Any] | None:
    """The --video file and its settings, checked before the run starts, or None."""
    if not args.video:
        return None
    from core.experiments.video import VideoSettings

    path = Path(args.video)
    if path.suffix.lower() != ".mp4":
        raise UserError(f"--video {path}: the file must end in .mp4")
    if not path.parent.is_dir():
        raise UserError(f"--video {path}: folder {path.parent} does not exist")
    width, height = (int(part) for part in plan.video_size.split("x"))
    try:
        settings = VideoSettings(fps=plan.video_fps, width=width, height=height)
    except ValidationError as error:
        raise UserError(f"--video-size {plan.video_size}: {first_error_line(error)}") from None
    return path, settings


def command_run(args: argparse.Namespace) -> int:
    from core.experiments.headless_run import run_experiment
    from core.experiments.video import VideoError
    from core.loop.session import Session
    from core.snapshot import SnapshotError, read_snapshot, write_snapshot

    plan = validated(RunPlan, RUN_OPTIONS, args)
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
    video = video_request(args, plan)
    try:
        summary = run_experiment(session, plan.seconds, out, Progress(), video)
    except VideoError as error:
        raise UserError(str(error)) from None
    except KeyboardInterrupt:  # the files hold what ran; leave a snapshot to go on from
        resume = save if save is not None else out / "interrupted.json.gz"
        write_snapshot(session.snapshot(), resume)
        print(
            f"letitroll run: interrupted at t = {session.time:g} s; wrote {out}/ with what "
            f"ran and {resume}; go on with: letitroll run --from {resume} --seconds S",
            file=sys.stderr,
        )
        return 130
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
    if args.soak is not None:
        if not args.soak > 0 or args.clients < 1:
            raise UserError("--soak MINUTES must be > 0 and --clients at least 1")
        from app.soak import run_soak  # the app is a layer over core

        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is the JSON line
            result = run_soak(args.soak, args.clients)
        print(json.dumps(result))
        return 0
    if args.lab:
        from app.lab_benchmark import run_lab_benchmark  # the app is a layer over core

        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is the JSON line
            result = run_lab_benchmark()
        print(json.dumps(result))
        return 0
    from core.experiments.benchmark import run_benchmarks

    if args.end_to_end_minutes < 0:
        raise UserError(f"--end-to-end-minutes {args.end_to_end_minutes}: must be 0 or more")
    peer = None if args.peer is None else Path(args.peer)
    if peer is not None and not (peer / "install" / "lib").is_dir():
        raise UserError(f"--peer {peer}: not an LpzRobots build folder (no install/lib)")
    result = run_benchmarks(
        seconds=args.seconds,
        emergence_seeds=args.emergence_seeds,
        batch_seconds=args.batch_seconds,
        end_to_end_minutes=args.end_to_end_minutes,
        peer=peer,
    )
    print(json.dumps(result))
    return 0


def command_reproduce(args: argparse.Namespace) -> int:
    from core.experiments.reproduce import reproduce

    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: must be at least 1")

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: {done}/{total} runs done", file=sys.stderr, flush=True)

    try:
        controller = controller_config(args.controller, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    report = reproduce(
        Path(args.out), seeds=args.seeds, quick=args.quick, progress=progress,
        controller=controller,
    )  # fmt: skip
    print(f"wrote {report}")
    return 0


def comma_list(text: str, kind: type, flag: str) -> list:
    """'0.1,0.3' to [0.1, 0.3], with one clear line when an item does not parse."""
    try:
        return [kind(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise UserError(f"{flag} {text!r}: give comma-separated {kind.__name__} values") from None


def command_sweep(args: argparse.Namespace) -> int:
    from core.experiments.sweep import connect_cluster, run_sweep

    try:
        grid = Grid(
            scene=args.scene,
            sensors=comma_list(args.sensors, str, "--sensors"),
            eps_c=comma_list(args.eps_c, float, "--eps-c"),
            noise=comma_list(args.noise, float, "--noise"),
            controller=comma_list(args.controller, str, "--controller"),
            preset=args.preset,
            seeds=args.seeds,
            seconds=args.seconds,
        )
        for spec in grid.runs()[:: max(1, len(grid.runs()) // 50)]:
            spec.config()  # out-of-range values fail here, before any run starts
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(SWEEP_OPTIONS))) from None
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
        try:
            ran = run_sweep(grid, out, progress=progress)
        except ValueError as error:  # a runs.csv of another layout
            raise UserError(str(error)) from None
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


def add_run(parser: argparse.ArgumentParser) -> None:
    """The options of ``run``."""
    add_options(parser, RUN_OPTIONS)
    add_rule_arguments(parser)
    parser.add_argument("--out", default="runs/latest", metavar="DIR", help="Output folder.")
    parser.add_argument(
        "--from", dest="from_snapshot", metavar="FILE", help="Continue a saved session."
    )
    parser.add_argument(
        "--save-snapshot", metavar="FILE", help="Save the session at the end (.gz compresses)."
    )
    parser.add_argument(
        "--video",
        metavar="FILE.mp4",
        help="Film the run (H.264 MP4, the camera following the first sphere); needs an "
        "OpenGL renderer without a screen (Debian: libegl1, libgl1-mesa-dri).",
    )


def add_bench(parser: argparse.ArgumentParser) -> None:
    """The options of ``bench``."""
    parser.add_argument(
        "--seconds", type=float, default=300.0, help="Simulated seconds per measurement."
    )
    parser.add_argument(
        "--emergence-seeds", type=int, default=5, help="Seeds of the 120 s emergence check."
    )
    parser.add_argument(
        "--batch-seconds",
        type=float,
        default=50.0,
        help="Simulated seconds per batched run (50: one stride of a batch, as sweeps take).",
    )
    parser.add_argument(
        "--end-to-end-minutes",
        type=int,
        default=60,
        metavar="MINUTES",
        help="Time whole `letitroll run` processes: the plane for MINUTES, the corridor with "
        "IR for a third of it, four plane runs on all cores (0: skip).",
    )
    parser.add_argument(
        "--peer",
        metavar="DIR",
        help="The build folder of LpzRobots, built headless (its install/ and src/): time "
        "the same work in the authors' simulator too and print our ratio over theirs.",
    )
    parser.add_argument(
        "--lab", action="store_true", help="Measure serving the lab to a headless chromium."
    )
    parser.add_argument(
        "--soak",
        type=float,
        metavar="MINUTES",
        help="Run the lab at full speed (four IR spheres in the basin) for MINUTES with "
        "--clients websocket viewers plus one that never reads, all on 127.0.0.1; print "
        "memory, the slowest viewer's updates per second and the errors.",
    )
    parser.add_argument(
        "--clients", type=int, default=8, help="Reading viewers of --soak (default 8)."
    )


def add_reproduce(parser: argparse.ArgumentParser) -> None:
    """The options of ``reproduce``."""
    parser.add_argument("--out", default="runs/reproduce", metavar="DIR", help="Output folder.")
    add_rule_arguments(parser)
    parser.add_argument("--seeds", type=int, default=5, help="Seeds per experiment, at least 1.")
    parser.add_argument("--quick", action="store_true", help="Short runs: a smoke test.")


def add_sweep(parser: argparse.ArgumentParser) -> None:
    """The options of ``sweep``."""
    add_options(parser, SWEEP_OPTIONS)
    add_rule_arguments(parser, many=True)
    parser.add_argument(
        "--out", default="runs/sweep", metavar="DIR", help="Folder of runs.csv (resumes)."
    )
    parser.add_argument(
        "--cluster", metavar="ADDRESS", help="A Dask scheduler, e.g. tcp://host:8786."
    )


def add_serve(parser: argparse.ArgumentParser) -> None:
    """The options of ``serve``."""
    add_options(parser, SESSION_OPTIONS)
    add_rule_arguments(parser)
    parser.add_argument(
        "--host", default="127.0.0.1", help="Address to bind; 0.0.0.0 shares it on the network."
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="Port, 1 to 65535; moves up when taken."
    )
    parser.add_argument("--snapshot", metavar="FILE", help="Start from a saved session.")
    parser.add_argument(
        "--snapshots", default="snapshots", metavar="DIR", help="Server-side snapshot folder."
    )
    parser.add_argument(
        "--max-snapshot-mb",
        type=float,
        default=8.0,
        help="Largest snapshot file accepted, in MB (at most 1024).",
    )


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
        "Runs go to a local process pool or, with --cluster, to a Dask cluster.",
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
