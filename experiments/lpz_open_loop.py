"""LpzRobots' open-loop speeds, stored with the command that measured them (issue 27).

LpzRobots' sphere (HEAD 7e1ef15e, built here) driven by its SineController (phase shift 1),
y_i = A sin(2 pi k / N + i pi / 2) at control step k of 0.01 s, on the plane from rest:
mean speed of the centre (sampled every 0.1 s) from 10 to 40 s, in diameters per second.
Measured 2026-12-17 with ``tools/lpzrobots/open_loop.py --peer BUILD``, which runs the
committed driver as below for each A and N.
"""

from __future__ import annotations

OPEN_LOOP_COMMIT = "7e1ef15e"
OPEN_LOOP_DATE = "2026-12-17"
OPEN_LOOP_COMMAND = (
    f"LpzRobots {OPEN_LOOP_COMMIT} sphere_corridor `start_opt -nographics -simtime 1 -r 1 "
    "-threads 1 -set {realtimefactor=0} -plane -robot era -ctrl sine -period N -amplitude A "
    "-statelog FILE -logdt 0.1`, read from 10 to 40 s (tools/lpzrobots/open_loop.py --peer)"
)
# (amplitude A, period N in control steps) -> speed in diameters/s
OPEN_LOOP_SPEEDS: dict[tuple[float, int], float] = {
    (0.5, 25): 2.26,
    (0.5, 50): 1.57,
    (0.5, 100): 1.13,
    (0.5, 200): 1.58,
    (0.5, 400): 0.80,
    (1.0, 25): 3.81,
    (1.0, 50): 2.11,
    (1.0, 100): 2.06,
    (1.0, 200): 1.57,
    (1.0, 400): 0.80,
}
# Their resting centre height: ODE's contact (2000 N/m, 25 N s/m) sinks the 4 kg sphere 21 mm.
RESTING_CENTRE_HEIGHT = 0.479
