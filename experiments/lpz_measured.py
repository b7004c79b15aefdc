"""LpzRobots' own measurements that the report and the bench set beside ours: constants,
each with the date it was measured, the LpzRobots commit and how (the command line and the
analysis). They are LpzRobots' numbers, not ours; ``letitroll reproduce --peer`` is where
they would be measured anew.

Measured on 2026-12-16 with LpzRobots HEAD 7e1ef15e (github.com/georgmartius/lpzrobots),
built headless; the sphere of ``ode_robots/simulations/sphere_corridor`` with its ``-robot
era`` settings (shell 1.0, travel 0.25, IR range 2, exponent 1.5), 0.01 s steps. Each number
states its command: ``start_opt`` is the driver tools/lpzrobots/sphere_corridor/main.cpp,
built by ``tools/lpzrobots/build CLONE`` (which prints BUILD), run as
``cd BUILD/src/ode_robots/simulations/sphere_corridor && LD_LIBRARY_PATH=BUILD/install/lib
./start_opt -nographics -threads 1 -set "{realtimefactor=0}" -simtime MIN ...`` with the
options given, the pose log (``-poslog FILE``, every 0.1 s) as the data. They were measured
with this driver's predecessor, whose options these are; its coloured sensor noise is
``-noisekind colour`` here. Checked 2026-12-17: the committed driver gives seed 1's emergence
window speeds below to the fourth decimal, and DEP on the plane 3.90 to 3.92 d/s per seed.
"""

from __future__ import annotations

import numpy as np

from ..core import metrics

LPZ_COMMIT = "7e1ef15e"
LPZ_DATE = "2026-12-16"

# Emergence from the know-nothing start, plane, axis sensors, InvertMotorNStep at the 2006
# simulation's settings (steps 2, epsC 0.01, epsA 0.005, rootE 3, noise 0.03) with
# C = cInit I: `start_opt -simtime 2 -plane -ctrl era -robot era -sensors axis -cinit 0.01
# -noise 0.03 -noisekind colour -poslog FILE -r SEED`, seeds 1-10, 2 min each. Their speed
# in 5 s windows (horizontal path per window / 5 s, centres sampled
# every 0.1 s), per seed, in diameters per second: the first 24 windows (0-120 s).
EMERGENCE_COMMAND = (
    f"LpzRobots {LPZ_COMMIT} sphere_corridor `start_opt -simtime 2 -plane -ctrl era -robot era "
    "-sensors axis -cinit 0.01 -noise 0.03 -noisekind colour -poslog FILE -r SEED`, seeds 1-10"
)
EMERGENCE_WINDOW_SPEEDS: dict[int, tuple[float, ...]] = {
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


def emergence_times() -> dict[int, float | None]:
    """LpzRobots' emergence time per seed by our definition (core.metrics), from their
    window speeds: the same 5 s windows, steady speed, half of it for 10 s."""
    speeds = EMERGENCE_WINDOW_SPEEDS
    return {seed: metrics.emergence_from_speeds(np.array(s)) for seed, s in speeds.items()}


def steady_speeds() -> dict[int, float | None]:
    """LpzRobots' steady speed per seed (diameters/s) by our definition."""
    return {s: metrics.steady_speed(np.array(v)) for s, v in EMERGENCE_WINDOW_SPEEDS.items()}


# The rule family in LpzRobots' sphere, 5 seeds each (seeds 1-5), plane 10 min, corridor
# 20 min (wall faces at radius 9 and 11), each rule at its stock settings with LpzRobots'
# stock noise (level 0.1): `start_opt -simtime 10|20 -ctrl sox|dep -robot era -sensors axis|ir
# -noise 0.1 -noisekind colour [-plane] -poslog FILE -r SEED` (-ctrl sox and dep make Sox and
# DEP with their getDefaultConf()). Medians over the seeds; InvertMotorNStep set B (`-ctrl
# default`, same options, 20 min) from the Fig. 5 study's 20 seeds (studies.py).
# Keys: (scene, sensors, rule) -> {summary key: value}.
FAMILY_COMMAND = (
    f"LpzRobots {LPZ_COMMIT} sphere_corridor `start_opt -ctrl RULE -robot era -sensors KIND "
    "-noise 0.1 -noisekind colour [-plane] -simtime MIN -poslog FILE -r SEED`, seeds 1-5, "
    "plane 10 min, corridor 20 min (RULE sox, dep; default for InvertMotorNStep)"
)
FAMILY: dict[tuple[str, str, str], dict[str, float]] = {
    ("plane", "axis", "sox"): {"mean_speed": 1.22},
    ("plane", "ir", "sox"): {"mean_speed": 1.66},
    ("plane", "axis", "dep"): {"mean_speed": 3.91},
    ("plane", "ir", "dep"): {"mean_speed": 1.21},
    ("corridor", "axis", "sox"): {"longest_lap_run": 7.5, "moving_share": 0.97},
    ("corridor", "ir", "sox"): {"longest_lap_run": 2.2, "moving_share": 0.77},
    ("corridor", "axis", "dep"): {"longest_lap_run": 48.6, "moving_share": 1.0},
    ("corridor", "ir", "dep"): {"longest_lap_run": 8.6, "moving_share": 0.96},
    ("corridor", "axis", "invertmotornstep"): {"longest_lap_run": 5.8},
    ("corridor", "ir", "invertmotornstep"): {"longest_lap_run": 10.6},
}
