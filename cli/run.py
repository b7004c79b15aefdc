"""``letitroll run``: one session headless, as fast as it goes, to trajectory and summary."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field, ValidationError

from ..core.errors import VideoError, first_error_line
from ..core.files import check_writable
from .options import Option, UserError, validated
from .session_flags import SESSION_OPTIONS, add_session_options, scene_session

# 25 frames a second land on whole control steps (one every 4 at 10 ms; 30 gave 33.3) and
# cost a quarter less to render than 33.3: see core.experiments.video.
DEFAULT_FPS = 25.0


class RunPlan(BaseModel):
    """How long to run and how to film it (not part of a session's config)."""

    seconds: float = Field(
        default=300.0, gt=0, le=10_000_000, description="Simulated seconds to run."
    )
    video_fps: float = Field(
        default=DEFAULT_FPS,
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


RUN_OPTIONS = (
    *SESSION_OPTIONS,
    Option("--seconds", RunPlan, ("seconds",)),
    Option("--video-fps", RunPlan, ("video_fps",)),
    Option("--video-size", RunPlan, ("video_size",)),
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
        left = "" if finished else f", about {time_left((total - done) / speed)} left"
        print(
            f"letitroll: {done:.0f}/{total:.0f} simulated s ({speed_text(speed)} real time{left})",
            end=end,
            file=sys.stderr,
            flush=True,
        )


def time_left(seconds: float) -> str:
    """Seconds as "40 s", "3 min" or "2.5 h"."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def video_request(args: argparse.Namespace, plan: RunPlan) -> tuple[Path, Any] | None:
    """The --video file and its settings, checked before the run starts, or None."""
    if not args.video:
        return None
    from ..core.video import VideoSettings

    path = Path(args.video)
    if path.suffix.lower() != ".mp4":
        raise UserError(f"--video {path}: the file must end in .mp4")
    writable_place("--video", path)
    width, height = (int(part) for part in plan.video_size.split("x"))
    try:
        settings = VideoSettings(fps=plan.video_fps, width=width, height=height)
    except ValidationError as error:
        raise UserError(f"--video-size {plan.video_size}: {first_error_line(error)}") from None
    return path, settings


def writable_place(flag: str, path: Path) -> None:
    """Make ``path``'s folder (as --out makes its own) and check a file can be written there,
    before the run rather than after it; a UserError naming the flag and the file if not."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        check_writable(path)
    except OSError as error:
        raise UserError(f"{flag} {path}: cannot write there ({error.strerror or error})") from None


def command_run(args: argparse.Namespace) -> int:
    from ..core.session.session import Session
    from ..core.snapshot import SnapshotError, read_snapshot, write_snapshot
    from ..experiments.headless_run import run_experiment

    plan = validated(RunPlan, RUN_OPTIONS, args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    save = Path(args.save_snapshot) if args.save_snapshot else None
    if save is not None:
        writable_place("--save-snapshot", save)
    try:
        if args.from_snapshot:
            session = Session.from_snapshot(read_snapshot(Path(args.from_snapshot)))
            said = f"continuing {args.from_snapshot}: the settings it was saved with"
        else:
            chosen = scene_session(args)
            session, said = Session(chosen.config), chosen.scene_line
    except SnapshotError as error:
        raise UserError(f"--from {args.from_snapshot}: {error}") from None
    video = video_request(args, plan)
    print(f"letitroll run: {said}", flush=True)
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
    saved = f" and {save}" if save is not None else ""
    print(
        f"{plan.seconds:g} s simulated (to t = {session.time:g} s); {summary['emergence']}; "
        f"mean speed {summary['mean_speed']:.2f} diameters/s; wrote {out}/{saved}"
    )
    return 0


def add_run(parser: argparse.ArgumentParser) -> None:
    """The options of ``run``."""
    add_session_options(parser, RUN_OPTIONS)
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
