"""The open-loop response of letitroll's sphere and LpzRobots', side by side.

Both spheres are driven by the same script on the plane, LpzRobots' SineController with phase
shift 1: motor value y_i = A sin(2 pi k / N + i pi / 2) at control step k (0.01 s), for A and
N over a grid. Ours through ``Session.replay_targets`` (with the yaw damping the closed loop
applies), theirs through ``sphere_corridor -ctrl sine`` (tools/lpzrobots/sphere_corridor).
Printed per point: the mean speed in diameters/s, the masses' swing (half the range of each
slider's place, in travels), and the slip (1 - |v| / (|w| r) while rolling).

    .venv/bin/python tools/lpzrobots/open_loop.py [--peer BUILD] [--seconds S] [--set k=v ...]
        [--world k=v ...]

BUILD is the folder tools/lpzrobots/build printed; ``--set`` changes a robot field of ours
(e.g. ``--set contact_timeconst=0.02``), ``--world`` a session field (``--world cone=elliptic``)
to test one difference at a time; ``--dt`` runs both simulators at another physics step.
Ours as LpzRobots' (all ten points within 20 %, docs/lpzrobots.md): ``--set
contact_stiffness=2000 --set contact_damping=45 --world cone=elliptic --world
physics_substeps=4``.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session

AMPLITUDES = (0.5, 1.0)
PERIODS = (25, 50, 100, 200, 400)
SECONDS = 40.0
SKIP = 10.0  # the first seconds are the spin-up; speeds are read after it
LOG_DT = 0.1
CONTROL_DT = 0.01  # LpzRobots' step; the periods N count steps of it
YAW_GAIN, YAW_THRESHOLD = 0.04, 0.2  # as the closed loop (RobotConfig defaults)


def sine_targets(amplitude: float, period: float, steps: int) -> np.ndarray:
    """Motor values (steps, 3) of SineController: A sin(2 pi k / N + i pi / 2)."""
    k = np.arange(steps)[:, None]
    i = np.arange(3)[None, :]
    return amplitude * np.sin(2 * np.pi * k / period + i * np.pi / 2)


def summary(state: np.ndarray, travel: float, radius: float) -> dict[str, float]:
    """Speed (d/s), swing (travels) and slip from rows t x y z vx vy vz wx wy wz p1 p2 p3."""
    keep = state[state[:, 0] >= SKIP - 1e-9]
    xy = keep[:, 1:3]
    path = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    speed = path / (keep[-1, 0] - keep[0, 0]) / (2 * radius)
    swing = float(np.mean((keep[:, 10:13].max(axis=0) - keep[:, 10:13].min(axis=0)) / 2)) / travel
    v = np.linalg.norm(keep[:, 4:6], axis=1)
    w = np.linalg.norm(keep[:, 7:9], axis=1)  # spin about horizontal axes carries the sphere
    rolling = w * radius > 0.05
    slip = float(np.mean(1 - v[rolling] / (w[rolling] * radius))) if rolling.any() else 0.0
    return {"speed": speed, "swing": swing, "slip": slip}


def ours(
    amplitude: float,
    period: float,
    seconds: float,
    changes: dict[str, float],
    world: dict[str, float | str] | None = None,
    dt: float = CONTROL_DT,
) -> np.ndarray:
    """Our sphere's state log under the sine drive, the columns of sphere_corridor's; at a
    physics step ``dt`` other than 0.01 s the drive keeps its period in seconds."""
    config = SessionConfig(scene="plane", physics_dt=dt, control_every=1, **(world or {}))
    config.robot = config.robot.model_copy(update=changes)
    session = Session(config)
    robot = config.robot
    steps = round(seconds / dt)
    targets = sine_targets(amplitude, period * CONTROL_DT / dt, steps)
    targets *= robot.travel * robot.motor_sign
    data = session.data
    body = int(session.world.body_ids[0])
    qvel = int(session.world.qvel_adr[0])
    qpos = int(session.world.qpos_adr[0])
    sliders = session.world.slider_qpos[0]
    every = round(LOG_DT / dt)
    rows = []
    for step in range(steps + 1):
        if step % every == 0:
            w_body = data.qvel[qvel + 3 : qvel + 6]
            w_world = data.xmat[body].reshape(3, 3) @ w_body if step else np.zeros(3)
            rows.append(
                [step * dt, *data.qpos[qpos : qpos + 3], *data.qvel[qvel : qvel + 3],
                 *w_world, *(data.qpos[sliders] * robot.motor_sign)]
            )  # fmt: skip
        if step == steps:
            break
        w_z = float(data.xmat[body].reshape(3, 3)[2] @ data.qvel[qvel + 3 : qvel + 6])
        damped = abs(w_z) > robot.yaw_damping_threshold
        data.xfrc_applied[body, 5] = -robot.yaw_damping * w_z if damped else 0.0
        session.replay_targets(targets[step : step + 1, None, :])
    return np.array(rows)


def theirs(
    build: Path, amplitude: float, period: float, seconds: float, dt: float = CONTROL_DT
) -> np.ndarray:
    """LpzRobots' sphere (-robot era: shell 1, masses 1 at +-0.25) under the same drive; at a
    step ``dt`` other than 0.01 s the controller still runs every step, its period scaled."""
    folder = build / "src/ode_robots/simulations/sphere_corridor"
    env = dict(os.environ, LD_LIBRARY_PATH=str(build / "install/lib"))
    # -set reads values as floats: 0.01 is set only when asked, so the default run is as before
    step = "" if dt == CONTROL_DT else f" simstepsize={dt:g}"
    settings = f"{{realtimefactor=0{step}}}"
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "state.log"
        command = [
            "./start_opt", "-nographics", "-simtime", str(math.ceil(seconds / 60)), "-r", "1",
            "-threads", "1", "-set", settings, "-plane",
            "-robot", "era", "-ctrl", "sine", "-period", f"{period * CONTROL_DT / dt:g}",
            "-amplitude", str(amplitude),
            "-statelog", str(log), "-logdt", str(LOG_DT),
        ]  # fmt: skip
        subprocess.run(command, cwd=folder, env=env, check=True, capture_output=True)
        rows = np.loadtxt(log, comments="#")
        return rows[rows[:, 0] <= seconds + 1e-9]  # -simtime counts whole minutes


def number_or_word(text: str) -> float | str:
    """A --world value: a number where it reads as one (impratio=100), else the word."""
    try:
        return float(text)
    except ValueError:
        return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--peer", type=Path, help="LpzRobots build folder")
    parser.add_argument("--seconds", type=float, default=SECONDS)
    parser.add_argument(
        "--dt", type=float, default=CONTROL_DT, help="physics step of both (s); drive in seconds"
    )
    parser.add_argument("--set", action="append", default=[], help="robot field=value of ours")
    parser.add_argument("--world", action="append", default=[], help="session field=value")
    args = parser.parse_args()
    changes = {k: float(v) for k, v in (item.split("=", 1) for item in args.set)}
    world = {k: number_or_word(v) for k, v in (item.split("=", 1) for item in args.world)}
    config = SessionConfig().robot.model_copy(update=changes)
    print(
        f"# open loop, plane, {args.seconds:g} s, step {args.dt:g} s, read after {SKIP:g} s;"
        f" ours {changes} {world}"
    )
    print("A     N    ours d/s  swing  slip   | theirs d/s swing  slip   | ours/theirs")
    for amplitude in AMPLITUDES:
        for period in PERIODS:
            state = ours(amplitude, period, args.seconds, changes, world, args.dt)
            a = summary(state, config.travel, 0.5)
            line = f"{amplitude:<5g} {period:<4d} {a['speed']:8.2f}  {a['swing']:5.2f}"
            line += f"  {a['slip']:5.2f}"
            if args.peer:
                b = summary(theirs(args.peer, amplitude, period, args.seconds, args.dt), 0.25, 0.5)
                line += f"  | {b['speed']:8.2f}  {b['swing']:5.2f}  {b['slip']:5.2f}"
                line += f"  | {a['speed'] / b['speed']:5.2f}"
            print(line, flush=True)


if __name__ == "__main__":
    sys.exit(main())
