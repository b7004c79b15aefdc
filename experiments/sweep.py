"""``letitroll sweep``: a grid of runs over eps_C, noise, sensors and seeds, mapping where
and how soon rolling emerges.

Locally the runs go to MuJoCo's batch (``run_many``: many runs of one model on its thread
pool, a value the grid varies given per run); with a Dask cluster each run is a task of its
executor. Each finished run is appended to ``runs.csv`` at once, so a sweep started again on
the same folder redoes nothing finished.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import statistics
import threading
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, as_completed
from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..core.config import SensorKind, SessionConfig
from ..core.controllers.registry import DEFAULT_RULE, RULES, controller_config
from ..core.files import append_line, cut_torn_line, save_figure, write_atomically

if TYPE_CHECKING:  # the loop is imported when a sweep runs, not when the CLI reads a grid
    from ..core.loop.recorder import Trajectory
    from ..core.session.session import Session

PARAMETERS = ("scene", "controller", "preset", "sensors", "eps_c", "noise", "seed", "seconds")
METRICS = (
    "emergence_time_s",
    "mean_speed",
    "path_length",
    "net_displacement",
    "rolling_share",
    "reinitialisations",
    "circling_share",
    "mean_radius",
    "mean_height",
    "laps",
    "longest_lap_run",
    "wall_contacts_per_minute",
    "wells_escaped",
)
COLUMNS: tuple[str, ...] = ("key", *PARAMETERS, "status", *METRICS, "error")


class RunSpec(BaseModel):
    """One run of a sweep: a cell of the grid and a seed."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    scene: str
    controller: str = DEFAULT_RULE
    preset: str = "default"
    sensors: SensorKind
    eps_c: float | None = Field(
        default=None, description="None for a rule without eps_c (DEP); bounded by the rule's own."
    )
    noise: float = Field(ge=0, le=1)
    seed: int = Field(ge=0)
    seconds: float = Field(gt=0)

    @model_validator(mode="after")
    def _known_rule_and_preset(self) -> RunSpec:
        self.controller_settings()  # ValueError naming the known rules, presets or the bound
        return self

    def controller_settings(self) -> Any:
        """The rule's config with this run's eps_c, validated by the rule's own field (its
        bounds differ between rules: InvertMotorNStep and Sox take up to 5)."""
        controller = controller_config(self.controller, self.preset)
        if self.eps_c is None:
            return controller
        return type(controller).model_validate(controller.model_dump() | {"eps_c": self.eps_c})

    @property
    def key(self) -> str:
        """A stable name of this run, to find it again in runs.csv."""
        rule = "" if self.controller == DEFAULT_RULE else f"{self.controller}|"
        preset = "" if self.preset == "default" else f"preset={self.preset}|"
        eps_c = "" if self.eps_c is None else f"|eps_c={self.eps_c:g}"
        return (
            f"{self.scene}|{rule}{preset}{self.sensors}{eps_c}|noise={self.noise:g}"
            f"|seed={self.seed}|seconds={self.seconds:g}"
        )

    def config(self) -> SessionConfig:
        config = SessionConfig(scene=self.scene, seed=self.seed)
        config.controller = self.controller_settings()
        config.sensors.kind = self.sensors
        config.sensors.noise = self.noise
        return config


class Grid(BaseModel):
    """The grid of a sweep; every combination runs once per seed."""

    model_config = ConfigDict(extra="forbid")

    scene: str = "plane"
    sensors: list[SensorKind] = Field(
        default=["axis"], min_length=1, description="Sensor kinds to try."
    )
    eps_c: list[float] = Field(
        default=[0.01, 0.03, 0.1],
        min_length=1,
        description="Controller learning rates eps_C to try.",
    )
    noise: list[float] = Field(
        default=[0.05], min_length=1, description="Sensor noise levels to try."
    )
    seeds: int = Field(
        default=5, ge=1, le=100_000, description="Runs per cell, seeds 0 to seeds - 1."
    )
    seconds: float = Field(
        default=120.0, gt=0, le=1_000_000, description="Simulated seconds of each run."
    )
    controller: list[str] = Field(
        default=[DEFAULT_RULE], min_length=1, description="Learning rules to try."
    )
    preset: str = Field(default="default", description="The rules' named parameter set.")

    def runs(self) -> list[RunSpec]:
        return [
            RunSpec(
                scene=self.scene,
                controller=c,
                preset=self.preset,
                sensors=s,
                eps_c=e,
                noise=n,
                seed=seed,
                seconds=self.seconds,
            )
            for c in self.controller
            for s, e, n, seed in itertools.product(
                self.sensors, eps_values(c, self.eps_c), self.noise, range(self.seeds)
            )
        ]


def eps_values(rule: str, grid: list[float]) -> list[float | None]:
    """The grid's eps_c values, or [None] for a rule that has no eps_c (DEP)."""
    return list(grid) if "eps_c" in RULES[rule].config.model_fields else [None]


def crashed_row(spec: RunSpec, error: Exception) -> dict[str, Any]:
    """The runs.csv row of a run that raised: a sweep records it and goes on."""
    last = traceback.extract_tb(error.__traceback__)[-1]
    message = f"{type(error).__name__}: {error} ({last.name})"
    return {"key": spec.key, **spec.model_dump(), "status": "crashed", "error": message}


def finished_row(spec: RunSpec, session: Session, trajectory: Trajectory) -> dict[str, Any]:
    """The runs.csv row of a finished run: its parameters, metrics and status."""
    from .summary import summarise

    summary = summarise(session, trajectory, spec.seconds)
    row: dict[str, Any] = {"key": spec.key, **spec.model_dump()}
    row |= {name: summary.get(name) for name in METRICS}
    diverged = summary["reinitialisations"] > 0
    row["status"] = "diverged" if diverged else "ok"
    if diverged:
        row["error"] = f"controller re-initialised {summary['reinitialisations']} times"
    return row


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one spec headless and return its runs.csv row; a crash becomes a row too."""
    from ..core.session.session import Session

    try:
        session = Session(spec.config())
        trajectory = session.run(spec.seconds)
        return finished_row(spec, session, trajectory)
    except Exception as error:
        return crashed_row(spec, error)


def run_batched(specs: Sequence[RunSpec]) -> Iterator[dict[str, Any]]:
    """The rows of ``specs`` run on MuJoCo's batch, as each batch finishes. A run whose
    config does not build is a crashed row; a batch that raises runs again one by one, so
    that only the run at fault becomes a crashed row."""
    from ..core.session.batch import WAVE, run_many

    configs, runnable = [], []
    for spec in specs:
        try:
            configs.append(spec.config())
            runnable.append(spec)
        except Exception as error:
            yield crashed_row(spec, error)
    for first in range(0, len(runnable), WAVE):
        wave = runnable[first : first + WAVE]
        try:
            done = list(run_many(configs[first : first + WAVE], [s.seconds for s in wave]))
        except Exception:
            yield from (run_one(spec) for spec in wave)
            continue
        for k, session, trajectory in done:
            yield finished_row(wave[k], session, trajectory)


def csv_line(row: dict[str, Any]) -> str:
    """One runs.csv row (or the header, given column -> column) as a line of text."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writerow(row)
    return buffer.getvalue()


def finished_keys(path: Path) -> set[str]:
    """Keys of the runs already in runs.csv (crashed and diverged ones count as finished)."""
    if not path.is_file():
        return set()
    with path.open(newline="") as handle:
        return {row["key"] for row in csv.DictReader(handle) if row.get("status")}


def read_header(path: Path) -> list[str]:
    with path.open(newline="") as handle:
        return next(csv.reader(handle), [])


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def run_sweep(
    grid: Grid,
    out: Path,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Run every run of ``grid`` not yet in ``out/runs.csv``, appending rows as they finish;
    then draw the phase diagram. Returns how many runs this call did."""
    out.mkdir(parents=True, exist_ok=True)
    table = out / "runs.csv"
    cut_torn_line(table)  # a row a crash tore is not a finished run: it runs again
    if table.is_file() and read_header(table) != list(COLUMNS):
        raise ValueError(f"{table} has other columns (an older letitroll?): use a new folder")
    done = finished_keys(table)
    todo = [spec for spec in grid.runs() if spec.key not in done]
    # matplotlib's import (about 0.4 s) goes on beside the runs, which leave Python's lock.
    threading.Thread(target=import_module, args=("matplotlib.figure",), daemon=True).start()
    if not table.is_file():
        write_atomically(table, csv_line(dict(zip(COLUMNS, COLUMNS, strict=True))))
    if executor is None:
        rows: Iterable[dict[str, Any]] = run_batched(todo)
    else:
        rows = (
            future.result()
            for future in as_completed(executor.submit(run_one, spec) for spec in todo)
        )
    for count, row in enumerate(rows, start=1):
        append_line(table, csv_line(row))  # one whole row per write
        if progress is not None:
            progress(count, len(todo))
    draw_phase_diagram(read_rows(table), out / "phase_diagram.png")
    return len(todo)


def cell_statistics(rows: Sequence[dict[str, str]]) -> dict[tuple[str, str, float], dict]:
    """Per (rule and sensors, eps_c as written, noise): share of runs that rolled and median
    emergence time; a rule without eps_c has the one column "-"."""
    cells: dict[tuple[str, str, float], list[float]] = {}
    for row in rows:
        if row["status"] == "crashed":
            continue
        kind = f"{row.get('controller') or DEFAULT_RULE} {row['sensors']}"
        key = (kind, f"{float(row['eps_c']):g}" if row["eps_c"] else "-", float(row["noise"]))
        emergence = row["emergence_time_s"]
        cells.setdefault(key, []).append(float(emergence) if emergence else math.nan)
    per_cell = {}
    for key, times in cells.items():
        rolled = [t for t in times if not math.isnan(t)]
        median = statistics.median(rolled) if rolled else math.nan  # of two: their mean
        per_cell[key] = {"share_rolled": len(rolled) / len(times), "median_emergence": median}
    return per_cell


def label_colour(rgba: Sequence[float]) -> str:
    """Black on a pale cell, white on a dark one: by the cell colour's relative luminance."""
    red, green, blue = (
        c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgba[:3]
    )
    return "k" if 0.2126 * red + 0.7152 * green + 0.0722 * blue > 0.18 else "w"


def draw_phase_diagram(rows: Sequence[dict[str, str]], path: Path) -> Any:
    """For each sensor kind: share of seeds that rolled, and median emergence time, per cell;
    returns the figure (None without rows). Each colour bar spans its measure's own range
    (a share 0 to 1; a time 0 to the longest run), whatever the cells hold.

    Drawn on a bare ``Figure``: pyplot's import alone costs a sweep about 0.4 s."""
    import numpy as np
    from matplotlib.figure import Figure

    statistics = cell_statistics(rows)
    kinds = sorted({key[0] for key in statistics})
    if not kinds:
        return None
    longest = max((float(row["seconds"]) for row in rows if row.get("seconds")), default=1.0)
    # Fixed margins: the constrained layout engine alone took a sweep about 0.14 s.
    height = 3.8 * len(kinds)
    figure = Figure(figsize=(10, height))
    axes = figure.subplots(len(kinds), 2, squeeze=False)
    figure.subplots_adjust(
        left=0.08, right=0.97, bottom=0.55 / height, top=1 - 0.35 / height, wspace=0.3,
        hspace=1.0 / height * len(kinds),
    )  # fmt: skip
    for row_axes, kind in zip(axes, kinds, strict=True):
        eps = sorted(
            {key[1] for key in statistics if key[0] == kind},
            key=lambda e: -math.inf if e == "-" else float(e),
        )
        noise = sorted({key[2] for key in statistics if key[0] == kind})
        for axis, name, label, cmap, top in (
            (row_axes[0], "share_rolled", "share of seeds that rolled", "viridis", 1.0),
            (row_axes[1], "median_emergence", "median emergence time (s)", "magma_r", longest),
        ):
            grid = np.full((len(noise), len(eps)), np.nan)
            for (k, e, n), cell in statistics.items():
                if k == kind:
                    grid[noise.index(n), eps.index(e)] = cell[name]
            image = axis.imshow(grid, origin="lower", cmap=cmap, aspect="auto", vmin=0.0, vmax=top)
            for (i, j), value in np.ndenumerate(grid):
                text = "-" if np.isnan(value) else f"{value:.3g}"
                colour = "k" if np.isnan(value) else label_colour(image.to_rgba(value))
                axis.text(j, i, text, ha="center", va="center", color=colour, fontsize=8)
            axis.set_xticks(range(len(eps)), eps)
            axis.set_yticks(range(len(noise)), [f"{n:g}" for n in noise])
            axis.set_xlabel("eps_C")
            axis.set_ylabel("noise")
            axis.set_title(f"{kind}: {label}", fontsize=10)
            figure.colorbar(image, ax=axis)
    save_figure(figure, path, dpi=90)
    return figure


def connect_cluster(address: str):
    """A dask.distributed Client for the cluster at ``address`` (needs the `cluster` extra;
    its workers need letitroll installed). Its ``get_executor()`` is an Executor."""
    from distributed import Client

    return Client(address, timeout="10s")
