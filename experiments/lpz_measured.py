"""LpzRobots' own measurements that the report and the bench set beside ours, as one table:
each entry names the committed driver's options, the seeds and minutes, and the analysis that
turns its pose logs into numbers; the numbers it gave are stored in lpz_stored.json beside
this module, each entry's with its date and command.

They are LpzRobots' numbers, not ours. ``letitroll reproduce`` uses the stored ones and says
the command that made them; ``letitroll reproduce --peer BUILD`` runs every entry's command
anew (experiments/lpz_peer.py), the report uses what it measured and says so, and
``OUT/lpzrobots/lpz_stored.json`` is that measurement in the stored file's form: the stored
file is one such output, copied here (DESIGN.md, "LpzRobots' numbers").

LpzRobots HEAD 7e1ef15e (github.com/georgmartius/lpzrobots), built headless by
``tools/lpzrobots/build CLONE`` (which prints BUILD). ``start_opt`` is the driver
tools/lpzrobots/sphere_corridor/main.cpp, run as ``cd BUILD/src/ode_robots/simulations/
sphere_corridor && LD_LIBRARY_PATH=BUILD/install/lib ./start_opt -nographics -threads 1 -set
"{realtimefactor=0}" -simtime MIN OPTIONS -poslog FILE -r SEED``; the pose log (every 0.1 s,
``t x y z`` in sphere diameters) is the data.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..core import metrics
from ..core.metrics_shape import CURVY, STRAIGHT, tortuosity

LPZ_COMMIT = "7e1ef15e"
DRIVER = "sphere_corridor"  # the folder under BUILD/src/ode_robots/simulations
COMMON_OPTIONS = ("-nographics", "-threads", "1", "-set", "{realtimefactor=0}")
CORRIDOR_CENTRE = (0.0, 0.0)  # the driver's corridor: wall faces at radius 9 and 11
WINDOW_S = 5.0  # the emergence entry's speed windows
FIGURE_SCALES = (1000.0, 2000.0, 5000.0)  # Fig. 2's scale, diameters of path (judges.py)
STORED_FILE = Path(__file__).with_name("lpz_stored.json")

# What an entry's numbers are: per seed, its speed in WINDOW_S windows (every whole window of
# the log, diameters/s: horizontal path / WINDOW_S); or the median over its seeds of summary
# keys (SUMMARIES); or each seed's value of such keys, in seed order (the report reads their
# mean, and a p value between two entries).
Analysis = Literal["window_speeds", "medians", "seeds"]
WindowSpeeds = Mapping[int, tuple[float, ...]]
Numbers = Mapping[Any, Any]  # WindowSpeeds, {key: median} or {key: (value per seed)}


@dataclass(frozen=True)
class PeerEntry:
    """One LpzRobots measurement: how the driver runs it and how its logs are read."""

    name: str
    options: tuple[str, ...]  # the driver's options besides COMMON_OPTIONS, -simtime, -poslog, -r
    minutes: int
    seeds: tuple[int, ...]
    analysis: Analysis
    keys: tuple[str, ...] = ()  # the SUMMARIES it gives (none for window_speeds)
    note: str = ""

    def command(self) -> str:
        """The command line, FILE and SEED standing for each seed's log and seed."""
        first, last = self.seeds[0], self.seeds[-1]
        return (
            f"LpzRobots {LPZ_COMMIT} {DRIVER} `start_opt -simtime {self.minutes} "
            f"{' '.join(self.options)} -poslog FILE -r SEED`, seeds {first}-{last}"
        )

    def arguments(self, seed: int, log: str) -> list[str]:
        """The driver's arguments for one seed, its pose log written to ``log``."""
        simtime = ["-simtime", str(self.minutes)]
        return [*COMMON_OPTIONS, *simtime, *self.options, "-poslog", log, "-r", str(seed)]

    def run_key(self, seed: int) -> tuple[object, ...]:
        """What makes one seed's run: two entries with the same key share one run."""
        return (self.options, self.minutes, seed)


def driver_options(text: str) -> tuple[str, ...]:
    """Options as written on the command line, one word each."""
    return tuple(text.split())


STOCK_NOISE = "-robot era -noise 0.1 -noisekind colour"  # LpzRobots' sphericalrobot noise


def family_entry(scene: str, sensors: str, rule: str, keys: tuple[str, ...]) -> PeerEntry:
    """A cell of the family table: the rule at its stock settings with LpzRobots' stock noise
    (level 0.1, coloured), 5 seeds, 10 min on the plane or 20 min in the corridor; -ctrl sox
    and dep make Sox and DEP with their getDefaultConf(), -ctrl default InvertMotorNStep at
    its stock set B (20 seeds: the Fig. 5 study's set B runs, the same command)."""
    ctrl = "default" if rule == "invertmotornstep" else rule
    where = " -plane" if scene == "plane" else ""
    seeds = tuple(range(1, 21 if rule == "invertmotornstep" else 6))
    return PeerEntry(
        name=f"family/{scene}/{sensors}/{rule}",
        options=driver_options(f"-ctrl {ctrl} {STOCK_NOISE} -sensors {sensors}{where}"),
        minutes=10 if scene == "plane" else 20,
        seeds=seeds,
        analysis="medians",
        keys=keys,
    )


def frozen_entry(c_init: str) -> PeerEntry:
    """LpzRobots' sphere rolls with learning frozen (issue 27): InvertMotorNStep at its stock
    set from C = c_init I with epsC = epsA = 0 (-frozen), LpzRobots' stock noise, plane, axis
    sensors, 2 seeds x 1 min; its speed from 30 s on (README.md, docs/science.md: 1.1 d/s)."""
    return PeerEntry(
        name=f"frozen/cinit-{c_init}",
        options=driver_options(
            f"-plane -ctrl default {STOCK_NOISE} -sensors axis -cinit {c_init} -frozen"
        ),
        minutes=1,
        seeds=(1, 2),
        analysis="medians",
        keys=("speed_after_30s",),
    )


# The parameter studies' InvertMotorNStep settings (experiments/studies.py): -ctrl and -param.
STUDY_SETTINGS: dict[str, tuple[str, ...]] = {
    "set_a": driver_options("-ctrl era"),
    "set_b": driver_options("-ctrl default"),
    "set_b_eps_a_0.005": driver_options("-ctrl default -param epsA=0.005"),
    "set_b_eps_c_0.01_adapted": driver_options(
        "-ctrl default -param epsC=0.01 -param adaptrate=0.001"
    ),
    "set_b_root_e_3": driver_options("-ctrl default -param rootE=3"),
    "set_b_steps_2": driver_options("-ctrl default -param steps=2"),
}
STUDY_KEYS = {
    "fig5": ("longest_lap_run",),
    "fig4": ("straightness", "mean_speed", "moving_share"),
    "fig2": (
        "straight_share_30s",
        "curvy_share_30s",
        "straight_share_figure",
        "curvy_share_figure",
    ),
}


def study_entry(study: str, setting: str, sensors: str) -> PeerEntry:
    """A study's LpzRobots reference, each seed's value, LpzRobots' stock noise: Fig. 5 in the
    corridor over 20 seeds x 20 min, Fig. 4 on the plane over 10 x 20 min, Fig. 2 (paper.py's
    free-space prose) on the plane over 5 x 200 min, as its experiment runs."""
    where = "" if study == "fig5" else " -plane"
    minutes, seeds = {"fig5": (20, 20), "fig4": (20, 10), "fig2": (200, 5)}[study]
    options = f"{' '.join(STUDY_SETTINGS[setting])} {STOCK_NOISE} -sensors {sensors}{where}"
    return PeerEntry(
        name=f"{study}_study/{setting}/{sensors}",
        options=driver_options(options),
        minutes=minutes,
        seeds=tuple(range(1, seeds + 1)),
        analysis="seeds",
        keys=STUDY_KEYS[study],
    )


STUDY_ENTRIES: tuple[PeerEntry, ...] = (
    *(study_entry("fig5", s, sensors) for s in STUDY_SETTINGS for sensors in ("ir", "axis")),
    *(study_entry("fig4", s, sensors) for s in ("set_a", "set_b") for sensors in ("ir", "axis")),
    *(study_entry("fig2", s, "axis") for s in ("set_a", "set_b")),
)


# THE TABLE: every LpzRobots number the report, the bench, README.md, DESIGN.md and docs/ cite.
TABLE: tuple[PeerEntry, ...] = (
    PeerEntry(
        name="emergence",
        options=driver_options(
            "-plane -ctrl era -robot era -sensors axis -cinit 0.01 -noise 0.03 -noisekind colour"
        ),
        minutes=2,
        seeds=tuple(range(1, 11)),
        analysis="window_speeds",
        note="InvertMotorNStep at the 2006 simulation's set (steps 2, epsC 0.01, epsA 0.005, "
        "rootE 3) from C = 0.01 I, plane, axis sensors, noise 0.03",
    ),
    family_entry("plane", "axis", "sox", ("mean_speed",)),
    family_entry("plane", "ir", "sox", ("mean_speed",)),
    family_entry("plane", "axis", "dep", ("mean_speed",)),
    family_entry("plane", "ir", "dep", ("mean_speed",)),
    family_entry("corridor", "axis", "sox", ("longest_lap_run", "moving_share")),
    family_entry("corridor", "ir", "sox", ("longest_lap_run", "moving_share")),
    family_entry("corridor", "axis", "dep", ("longest_lap_run", "moving_share", "mean_speed")),
    family_entry("corridor", "ir", "dep", ("longest_lap_run", "moving_share")),
    family_entry("corridor", "axis", "invertmotornstep", ("longest_lap_run",)),
    family_entry("corridor", "ir", "invertmotornstep", ("longest_lap_run",)),
    *(frozen_entry(c_init) for c_init in ("0.01", "0.1", "1.0")),
    *STUDY_ENTRIES,
)
ENTRIES: dict[str, PeerEntry] = {entry.name: entry for entry in TABLE}
EMERGENCE_COMMAND = ENTRIES["emergence"].command()
FAMILY_COMMAND = (
    f"LpzRobots {LPZ_COMMIT} {DRIVER} `start_opt -ctrl RULE {STOCK_NOISE} -sensors KIND "
    "[-plane] -simtime MIN -poslog FILE -r SEED`, seeds 1-5, "
    "plane 10 min, corridor 20 min (RULE sox, dep; default for InvertMotorNStep, seeds 1-20); "
    "each cell is an entry of experiments/lpz_measured.py's TABLE"
)


# ------------------------------------------------------------------------------ the analyses
def window_speeds(log: np.ndarray) -> tuple[float, ...]:
    """Speed in each whole WINDOW_S window of a pose log (rows t x y z), diameters/s."""
    t, xy = log[:, 0], log[:, 1:3]
    speeds = []
    for start in np.arange(0.0, t[-1] - WINDOW_S + 1e-9, WINDOW_S):
        inside = (t >= start - 1e-9) & (t <= start + WINDOW_S + 1e-9)
        speeds.append(round(metrics.path_length(t[inside], xy[inside]) / WINDOW_S, 4))
    return tuple(speeds)


def _share(ratios: np.ndarray, above: float | None = None, below: float | None = None) -> float:
    """The share of ``ratios`` above ``above`` or below ``below`` (nan when there is none)."""
    if not len(ratios):
        return float("nan")
    return float(np.mean(ratios > above)) if above is not None else float(np.mean(ratios < below))


def _figure_ratios(log: np.ndarray) -> np.ndarray:
    """Net/path over windows of FIGURE_SCALES diameters of path, pooled (Fig. 2's judge)."""
    return np.concatenate([tortuosity(log[:, 1:3], scale) for scale in FIGURE_SCALES])


def _stretches(log: np.ndarray) -> np.ndarray:
    return metrics.straightness(log[:, 0], log[:, 1:3])


# Each summary of one seed's pose log: mean_speed (path / duration), longest_lap_run (turns
# round the corridor's centre, core.metrics), moving_share (1 s intervals above
# core.metrics.EMERGENCE_SPEED), speed_after_30s (mean speed from 30 s on), straightness
# (net/path over 30 s stretches, averaged), the shares of 30 s stretches straight (net/path
# above STRAIGHT) and curvy (below CURVY), and the same shares at Fig. 2's scale.
SUMMARIES: dict[str, Callable[[np.ndarray], float]] = {
    "mean_speed": lambda log: (
        metrics.path_length(log[:, 0], log[:, 1:3]) / (log[-1, 0] - log[0, 0])
    ),
    "longest_lap_run": lambda log: metrics.longest_lap_run(log[:, 1:3], CORRIDOR_CENTRE),
    "moving_share": lambda log: metrics.moving_share(log[:, 0], log[:, 1:3]),
    "speed_after_30s": lambda log: SUMMARIES["mean_speed"](log[log[:, 0] >= 30.0 - 1e-9]),
    "straightness": lambda log: float(np.mean(_stretches(log))),
    "straight_share_30s": lambda log: _share(_stretches(log), above=STRAIGHT),
    "curvy_share_30s": lambda log: _share(_stretches(log), below=CURVY),
    "straight_share_figure": lambda log: _share(_figure_ratios(log), above=STRAIGHT),
    "curvy_share_figure": lambda log: _share(_figure_ratios(log), below=CURVY),
}


def analyse(entry: PeerEntry, logs: Mapping[int, np.ndarray]) -> Numbers:
    """An entry's numbers from its seeds' pose logs: medians to 2 decimals, each seed's value
    to 4, window speeds to 4."""
    if entry.analysis == "window_speeds":
        return {seed: window_speeds(logs[seed]) for seed in entry.seeds}
    if entry.analysis == "seeds":
        return {
            key: tuple(round(float(SUMMARIES[key](logs[seed])), 4) for seed in entry.seeds)
            for key in entry.keys
        }
    return {
        key: round(float(np.median([SUMMARIES[key](logs[seed]) for seed in entry.seeds])), 2)
        for key in entry.keys
    }


# ------------------------------------------------------------- the numbers the report reads
@dataclass(frozen=True)
class PeerNumbers:
    """Every entry's numbers and where they come from, as the report states it."""

    values: Mapping[str, Numbers]
    provenance: str  # "measured 2026-12-18" or "measured now with --peer BUILD at commit X"
    dates: Mapping[str, str] | None = None  # each entry's date, when stored


def to_json(numbers: PeerNumbers, date: str) -> dict[str, Any]:
    """The stored file's form: every entry's numbers with its date and command."""
    entries = {}
    for entry in TABLE:
        if entry.name not in numbers.values:
            continue
        values = numbers.values[entry.name]
        entries[entry.name] = {
            "date": (numbers.dates or {}).get(entry.name, date),
            "command": entry.command(),
            "numbers": {str(k): list(v) if isinstance(v, tuple) else v for k, v in values.items()},
        }
    return {"lpzrobots": LPZ_COMMIT, "driver": "tools/lpzrobots/sphere_corridor/main.cpp",
            "entries": entries}  # fmt: skip


def from_json(data: Mapping[str, Any]) -> PeerNumbers:
    """The stored file read back: window speeds keyed by seed, per-seed values as tuples."""
    values: dict[str, Numbers] = {}
    dates: dict[str, str] = {}
    for name, stored in data["entries"].items():
        numbers = stored["numbers"]
        if ENTRIES[name].analysis == "window_speeds":
            values[name] = {int(seed): tuple(v) for seed, v in numbers.items()}
        else:
            values[name] = {k: tuple(v) if isinstance(v, list) else v for k, v in numbers.items()}
        dates[name] = stored["date"]
    span = sorted(set(dates.values())) or ["never"]
    when = span[0] if len(span) == 1 else f"{span[0]} to {span[-1]}"
    return PeerNumbers(values, f"measured {when}", dates)


def load_stored(path: Path = STORED_FILE) -> PeerNumbers:
    return from_json(json.loads(path.read_text()))


STORED = load_stored()
_active = [STORED]  # what the report reads; ``use`` swaps in a fresh measurement


def use(numbers: PeerNumbers) -> None:
    """Make the report read ``numbers`` (``reproduce --peer``) instead of the stored ones;
    entries it lacks stay stored."""
    merged = {**STORED.values, **numbers.values}
    _active[0] = PeerNumbers(merged, numbers.provenance, numbers.dates)


def active() -> PeerNumbers:
    return _active[0]


def provenance() -> str:
    """How the numbers the report prints were made: stored on a date, or measured now."""
    return active().provenance


def number(name: str, key: str) -> float:
    """One number of an entry: its median, or the mean of its seeds' values."""
    value = active().values[name][key]
    return float(np.mean(value)) if isinstance(value, tuple) else float(value)


def seed_values(name: str, key: str) -> np.ndarray:
    """Each seed's value of ``key`` (an entry analysed per seed)."""
    return np.asarray(active().values[name][key], dtype=float)


TOKEN = re.compile(r"\{lpz:([^:}]+):([^:}]+)(?::([^}]*))?\}")


def fill(text: str) -> str:
    """``text`` with every ``{lpz:ENTRY:KEY[:FORMAT]}`` replaced by that number (FORMAT .2f
    unless given), so prose cites the active numbers, stored or measured now."""
    return TOKEN.sub(lambda m: format(number(m[1], m[2]), m[3] or ".2f"), text)


def emergence_window_speeds() -> WindowSpeeds:
    speeds = active().values["emergence"]
    return {int(seed): tuple(v) for seed, v in speeds.items()}


def emergence_times() -> dict[int, float | None]:
    """LpzRobots' emergence time per seed by the earlier definition (core.metrics), from their
    window speeds: the same 5 s windows, steady speed, half of it for 10 s."""
    speeds = emergence_window_speeds()
    return {seed: metrics.emergence_from_speeds(np.array(s)) for seed, s in speeds.items()}


def steady_speeds() -> dict[int, float | None]:
    """LpzRobots' steady speed per seed (diameters/s) by our definition."""
    return {s: metrics.steady_speed(np.array(v)) for s, v in emergence_window_speeds().items()}


def family() -> dict[tuple[str, str, str], dict[str, float]]:
    """The family table's cells: (scene, sensors, rule) -> {summary key: median}."""
    cells = {}
    for name, numbers in active().values.items():
        if name.startswith("family/"):
            scene, sensors, rule = name.split("/")[1:]
            cells[(scene, sensors, rule)] = {str(k): float(v) for k, v in numbers.items()}
    return cells


def by_sensors(prefix: str, key: str) -> dict[str, float]:
    """A study's reference by sensor kind: ``key``'s mean over the seeds of each entry
    '<prefix>/<sensors>'."""
    found = {}
    for name in active().values:
        head, _, sensors = name.rpartition("/")
        if head == prefix:
            found[sensors] = number(name, key)
    return found


PLANE_SPEED_ENTRIES = tuple(
    f"fig4_study/{s}/{k}" for s in ("set_a", "set_b") for k in ("ir", "axis")
)


def plane_speeds() -> tuple[float, float]:
    """The lowest and highest mean speed of LpzRobots' sphere on its plane with
    InvertMotorNStep sets A and B, IR and axis sensors (the Fig. 4 study's entries), d/s."""
    speeds = [round(number(name, "mean_speed"), 2) for name in PLANE_SPEED_ENTRIES]
    return min(speeds), max(speeds)


def plane_moving_shares() -> tuple[float, float]:
    """The same entries' lowest and highest share of 1 s intervals spent moving."""
    shares = [round(number(name, "moving_share"), 2) for name in PLANE_SPEED_ENTRIES]
    return min(shares), max(shares)


# The lab's claims (live_claim.py) that show an LpzRobots band: what it is, and its entries and
# key; `reproduce --only CLAIM --peer BUILD` measures these entries.
CLAIM_BANDS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "learning": (
        "LpzRobots' mean speed, InvertMotorNStep sets A, B",
        PLANE_SPEED_ENTRIES,
        "mean_speed",
    ),
    "corridor_ir": (
        "LpzRobots, InvertMotorNStep set B, IR",
        ("family/corridor/ir/invertmotornstep",),
        "longest_lap_run",
    ),
    "corridor_axis": (
        "LpzRobots, InvertMotorNStep set B, axis",
        ("family/corridor/axis/invertmotornstep",),
        "longest_lap_run",
    ),
}


def band(claim: str) -> tuple[str, float, float] | None:
    """(what, low, high) of a lab claim's LpzRobots band from the active numbers, or None."""
    if claim not in CLAIM_BANDS:
        return None
    what, names, key = CLAIM_BANDS[claim]
    found = [round(number(name, key), 2) for name in names]
    return what, min(found), max(found)


def claim_entries(claim: str) -> tuple[PeerEntry, ...]:
    """The entries a lab claim shows (none for a claim without an LpzRobots band)."""
    return tuple(ENTRIES[name] for name in CLAIM_BANDS.get(claim, ("", (), ""))[1])
