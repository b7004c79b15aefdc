"""LpzRobots' own measurements that the report and the bench set beside ours, as one table:
each entry names the committed driver's options, the seeds and minutes, the analysis that
turns its pose logs into numbers, and the numbers that analysis gave on the date stored.

They are LpzRobots' numbers, not ours. ``letitroll reproduce`` uses the stored ones and says
the command that made them; ``letitroll reproduce --peer BUILD`` runs every entry's command
anew (experiments/lpz_peer.py) and the report uses what it measured, saying so.

Stored on 2026-12-16 with LpzRobots HEAD 7e1ef15e (github.com/georgmartius/lpzrobots), built
headless by ``tools/lpzrobots/build CLONE`` (which prints BUILD). ``start_opt`` is the driver
tools/lpzrobots/sphere_corridor/main.cpp, run as ``cd BUILD/src/ode_robots/simulations/
sphere_corridor && LD_LIBRARY_PATH=BUILD/install/lib ./start_opt -nographics -threads 1 -set
"{realtimefactor=0}" -simtime MIN OPTIONS -poslog FILE -r SEED``; the pose log (every 0.1 s,
``t x y z`` in sphere diameters) is the data. They were stored with this driver's
predecessor, whose options these are (its coloured sensor noise is ``-noisekind colour``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..core import metrics

LPZ_COMMIT = "7e1ef15e"
LPZ_DATE = "2026-12-16"
DRIVER = "sphere_corridor"  # the folder under BUILD/src/ode_robots/simulations
COMMON_OPTIONS = ("-nographics", "-threads", "1", "-set", "{realtimefactor=0}")
CORRIDOR_CENTRE = (0.0, 0.0)  # the driver's corridor: wall faces at radius 9 and 11
WINDOW_S = 5.0  # the emergence entry's speed windows

# What an entry's numbers are: per seed, its speed in WINDOW_S windows (every whole window of
# the log, diameters/s: horizontal path / WINDOW_S); or the median over its seeds of summary
# keys: mean_speed (path / duration), longest_lap_run (turns round the corridor's centre,
# core.metrics), moving_share (1 s intervals above core.metrics.EMERGENCE_SPEED),
# speed_after_30s (mean speed from 30 s on), straightness (net/path over 30 s stretches,
# averaged); or the mean over its seeds of such keys.
Analysis = Literal["window_speeds", "medians", "means"]
WindowSpeeds = Mapping[int, tuple[float, ...]]
Medians = Mapping[str, float]


@dataclass(frozen=True)
class PeerEntry:
    """One LpzRobots measurement: how the driver runs it, how it is read, what it gave."""

    name: str
    options: tuple[str, ...]  # the driver's options besides COMMON_OPTIONS, -simtime, -poslog, -r
    minutes: int
    seeds: tuple[int, ...]
    analysis: Analysis
    stored: WindowSpeeds | Medians  # the numbers measured on ``date``
    note: str = ""
    date: str = LPZ_DATE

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


# The emergence entry's stored window speeds, per seed (the first 23 whole 5 s windows).
STORED_WINDOW_SPEEDS: dict[int, tuple[float, ...]] = {
    1: (
        0.6495,
        2.3371,
        3.6068,
        3.9737,
        4.7697,
        5.9942,
        6.7173,
        6.7285,
        6.3304,
        5.8034,
        5.6873,
        4.4784,
        3.9192,
        3.2831,
        2.6385,
        2.7016,
        2.1239,
        1.6038,
        1.8247,
        1.6536,
        1.8619,
        2.4646,
        3.0324,
    ),
    2: (
        0.6862,
        2.4027,
        3.6036,
        3.9497,
        4.6053,
        5.8818,
        6.295,
        6.6756,
        6.5902,
        6.2496,
        5.5733,
        3.6118,
        2.9585,
        3.1006,
        3.0577,
        2.5815,
        0.8827,
        0.8219,
        1.6362,
        2.3049,
        1.9433,
        1.5168,
        1.5526,
    ),
    3: (
        1.1234,
        3.1833,
        3.8792,
        4.3829,
        5.4927,
        6.3946,
        6.2807,
        6.3113,
        6.2242,
        5.8037,
        5.7516,
        5.2127,
        4.0518,
        3.0598,
        2.8262,
        2.3985,
        2.4585,
        1.8435,
        1.7769,
        1.9074,
        1.6278,
        1.4513,
        1.5312,
    ),
    4: (
        1.1367,
        3.6541,
        4.8734,
        5.3626,
        6.0208,
        6.2271,
        6.5162,
        5.9984,
        6.0686,
        6.0825,
        5.8205,
        6.6363,
        5.2719,
        3.9357,
        2.7401,
        2.0509,
        2.2949,
        2.0458,
        2.1088,
        1.7936,
        1.094,
        1.1701,
        1.7728,
    ),
    5: (
        1.0595,
        3.4215,
        4.9148,
        5.5107,
        6.003,
        6.1934,
        6.4186,
        6.2035,
        6.0026,
        5.6185,
        6.1104,
        5.3609,
        5.2643,
        3.3431,
        2.6657,
        1.5016,
        1.811,
        2.5491,
        1.886,
        1.6178,
        1.6973,
        1.9357,
        1.9493,
    ),
    6: (
        1.1722,
        3.2003,
        3.907,
        4.4634,
        5.5493,
        6.5095,
        6.4971,
        6.6844,
        5.7336,
        4.6511,
        1.8541,
        2.5909,
        2.0126,
        1.2453,
        1.022,
        1.8701,
        3.0034,
        3.8184,
        4.57,
        5.8045,
        6.2366,
        5.3577,
        4.596,
    ),
    7: (
        0.7101,
        2.317,
        3.5401,
        3.9595,
        4.7322,
        6.0173,
        6.7926,
        6.5886,
        6.7316,
        6.5684,
        5.2133,
        3.8635,
        2.2719,
        2.5878,
        2.4108,
        1.9001,
        1.5179,
        1.594,
        1.6175,
        1.0494,
        0.8296,
        1.1736,
        1.0146,
    ),
    8: (
        1.1764,
        2.9625,
        3.7427,
        4.2267,
        5.1325,
        6.1669,
        6.7827,
        6.246,
        6.5261,
        6.2619,
        5.7774,
        5.1034,
        2.6737,
        2.5541,
        1.7128,
        1.0752,
        0.6418,
        1.02,
        1.965,
        1.6588,
        2.1049,
        2.4549,
        2.5122,
    ),
    9: (
        1.0778,
        2.9185,
        3.6901,
        4.0794,
        4.9146,
        6.0759,
        6.8527,
        6.986,
        6.523,
        6.096,
        6.1017,
        5.1743,
        3.1172,
        2.4665,
        1.6341,
        0.6302,
        1.4574,
        3.6177,
        4.838,
        5.9185,
        5.4225,
        5.4749,
        5.0834,
    ),
    10: (
        0.6779,
        2.3887,
        3.5929,
        3.9981,
        4.7984,
        6.0493,
        6.6075,
        6.451,
        6.2745,
        6.4453,
        5.8877,
        4.9658,
        3.3235,
        1.9038,
        0.7609,
        2.0509,
        2.8106,
        2.2876,
        1.4204,
        1.4556,
        1.8913,
        1.7171,
        1.1484,
    ),
}


def driver_options(text: str) -> tuple[str, ...]:
    """Options as written on the command line, one word each."""
    return tuple(text.split())


def family_entry(scene: str, sensors: str, rule: str, stored: Medians) -> PeerEntry:
    """A cell of the family table: the rule at its stock settings with LpzRobots' stock noise
    (level 0.1, coloured), 5 seeds, 10 min on the plane or 20 min in the corridor; -ctrl sox
    and dep make Sox and DEP with their getDefaultConf(), -ctrl default InvertMotorNStep at
    its stock set B (20 seeds, those of the Fig. 5 study)."""
    ctrl = "default" if rule == "invertmotornstep" else rule
    where = ("-plane",) if scene == "plane" else ()
    options = ("-ctrl", ctrl, "-robot", "era", "-sensors", sensors, "-noise", "0.1")
    seeds = tuple(range(1, 21 if rule == "invertmotornstep" else 6))
    return PeerEntry(
        name=f"family/{scene}/{sensors}/{rule}",
        options=(*options, "-noisekind", "colour", *where),
        minutes=10 if scene == "plane" else 20,
        seeds=seeds,
        analysis="medians",
        stored=stored,
    )


def frozen_entry(c_init: str) -> PeerEntry:
    """LpzRobots' sphere rolls with learning frozen (issue 27): InvertMotorNStep at its stock
    set from C = c_init I with epsC = epsA = 0 (-frozen), LpzRobots' stock noise, plane, axis
    sensors, 2 seeds x 1 min; its speed from 30 s on (README.md, docs/science.md: 1.1 d/s)."""
    options = f"-plane -ctrl default -robot era -sensors axis -cinit {c_init} -noise 0.1"
    return PeerEntry(
        name=f"frozen/cinit-{c_init}",
        options=driver_options(f"{options} -noisekind colour -frozen"),
        minutes=1,
        seeds=(1, 2),
        analysis="medians",
        stored={"speed_after_30s": 1.12},
        date="2026-12-17",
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


def study_entry(study: str, setting: str, sensors: str, stored: Medians) -> PeerEntry:
    """A study's LpzRobots reference: the mean over its seeds, 20 min, LpzRobots' stock noise;
    Fig. 5 in the corridor over 20 seeds, Fig. 4 on the plane over 10. Stored with the
    predecessor driver; these commands are its settings written with -ctrl and -param."""
    where = ("-plane",) if study == "fig4" else ()
    options = (*STUDY_SETTINGS[setting], "-robot", "era", "-sensors", sensors, "-noise", "0.1")
    return PeerEntry(
        name=f"{study}_study/{setting}/{sensors}",
        options=(*options, "-noisekind", "colour", *where),
        minutes=20,
        seeds=tuple(range(1, 11 if study == "fig4" else 21)),
        analysis="means",
        stored=stored,
    )


STUDY_ENTRIES: tuple[PeerEntry, ...] = (
    *(
        study_entry("fig5", setting, sensors, {"longest_lap_run": value})
        for setting, values in {
            "set_a": (4.7, 5.9),
            "set_b": (10.6, 5.8),
            "set_b_eps_a_0.005": (11.2, 2.1),
            "set_b_eps_c_0.01_adapted": (3.1, 8.3),
            "set_b_root_e_3": (5.1, 9.9),
            "set_b_steps_2": (9.0, 9.3),
        }.items()
        for sensors, value in zip(("ir", "axis"), values, strict=True)
    ),
    *(
        study_entry("fig4", setting, sensors, {"straightness": value})
        for setting, values in {"set_a": (0.91, 0.94), "set_b": (0.82, 0.90)}.items()
        for sensors, value in zip(("ir", "axis"), values, strict=True)
    ),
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
        stored=STORED_WINDOW_SPEEDS,
        note="InvertMotorNStep at the 2006 simulation's set (steps 2, epsC 0.01, epsA 0.005, "
        "rootE 3) from C = 0.01 I, plane, axis sensors, noise 0.03",
    ),
    family_entry("plane", "axis", "sox", {"mean_speed": 1.22}),
    family_entry("plane", "ir", "sox", {"mean_speed": 1.66}),
    family_entry("plane", "axis", "dep", {"mean_speed": 3.91}),
    family_entry("plane", "ir", "dep", {"mean_speed": 1.21}),
    family_entry("corridor", "axis", "sox", {"longest_lap_run": 7.5, "moving_share": 0.97}),
    family_entry("corridor", "ir", "sox", {"longest_lap_run": 2.2, "moving_share": 0.77}),
    family_entry("corridor", "axis", "dep", {"longest_lap_run": 48.6, "moving_share": 1.0}),
    family_entry("corridor", "ir", "dep", {"longest_lap_run": 8.6, "moving_share": 0.96}),
    family_entry("corridor", "axis", "invertmotornstep", {"longest_lap_run": 5.8}),
    family_entry("corridor", "ir", "invertmotornstep", {"longest_lap_run": 10.6}),
    *(frozen_entry(c_init) for c_init in ("0.01", "0.1", "1.0")),
    *STUDY_ENTRIES,
)
ENTRIES: dict[str, PeerEntry] = {entry.name: entry for entry in TABLE}
EMERGENCE_COMMAND = ENTRIES["emergence"].command()
FAMILY_COMMAND = (
    f"LpzRobots {LPZ_COMMIT} {DRIVER} `start_opt -ctrl RULE -robot era -sensors KIND "
    "-noise 0.1 -noisekind colour [-plane] -simtime MIN -poslog FILE -r SEED`, seeds 1-5, "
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


SUMMARIES: dict[str, Callable[[np.ndarray], float]] = {
    "mean_speed": lambda log: (
        metrics.path_length(log[:, 0], log[:, 1:3]) / (log[-1, 0] - log[0, 0])
    ),
    "longest_lap_run": lambda log: metrics.longest_lap_run(log[:, 1:3], CORRIDOR_CENTRE),
    "moving_share": lambda log: metrics.moving_share(log[:, 0], log[:, 1:3]),
    "speed_after_30s": lambda log: SUMMARIES["mean_speed"](log[log[:, 0] >= 30.0 - 1e-9]),
    "straightness": lambda log: float(np.mean(metrics.straightness(log[:, 0], log[:, 1:3]))),
}


def analyse(entry: PeerEntry, logs: Mapping[int, np.ndarray]) -> WindowSpeeds | Medians:
    """An entry's numbers from its seeds' pose logs, in the form and rounding of ``stored``."""
    if entry.analysis == "window_speeds":
        return {seed: window_speeds(logs[seed]) for seed in entry.seeds}
    keys = [str(key) for key in entry.stored]
    middle = np.median if entry.analysis == "medians" else np.mean
    summaries: dict[str, float] = {
        key: round(float(middle([SUMMARIES[key](logs[seed]) for seed in entry.seeds])), 2)
        for key in keys
    }
    return summaries


# ------------------------------------------------------------- the numbers the report reads
@dataclass(frozen=True)
class PeerNumbers:
    """Every entry's numbers and where they come from, as the report states it."""

    values: Mapping[str, WindowSpeeds | Medians]
    provenance: str  # "measured 2026-12-16" or "measured now with --peer BUILD at commit X"


STORED = PeerNumbers({e.name: e.stored for e in TABLE}, f"measured {LPZ_DATE}")
_active = [STORED]  # what the report reads; ``use`` swaps in a fresh measurement


def use(numbers: PeerNumbers) -> None:
    """Make the report read ``numbers`` (``reproduce --peer``) instead of the stored ones."""
    _active[0] = numbers


def active() -> PeerNumbers:
    return _active[0]


def provenance() -> str:
    """How the numbers the report prints were made: stored on a date, or measured now."""
    return active().provenance


def emergence_window_speeds() -> WindowSpeeds:
    speeds = active().values["emergence"]
    return {int(seed): tuple(v) for seed, v in speeds.items() if isinstance(v, tuple)}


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
            cells[(scene, sensors, rule)] = {
                str(k): float(v) for k, v in numbers.items() if isinstance(v, float | int)
            }
    return cells


def by_sensors(prefix: str) -> dict[str, float]:
    """A study's reference by sensor kind: the one number of each entry '<prefix>/<sensors>'."""
    found = {}
    for name, numbers in active().values.items():
        head, _, sensors = name.rpartition("/")
        if head == prefix:
            found[sensors] = next(float(v) for v in numbers.values() if isinstance(v, float | int))
    return found
