"""The Status block's text: what the lab is doing now, said from the latest Frame only."""

from __future__ import annotations

import math

from ..core.scene_settings import recommended_items
from .sim_thread import MAX_SPEED, Frame, differences


def starting_text(what: str) -> str:
    """The Status block before the simulation has run its first step."""
    return f"**Starting** · {what}…"


def world_text(frame: Frame) -> str:
    """One line naming the world and what runs in it."""
    c = frame.config
    twin = ", and its frozen twin" if frame.layout.twins else ""
    return f"scene {c.scene}, {c.robots} robot(s){twin}, {c.sensors.kind} sensors"


def twin_line(frame: Frame, robot: int) -> str | None:
    """The frozen twin of the shown sphere beside it: its speed, and that it learns nothing;
    None without a twin."""
    if not frame.layout.twins:
        return None
    s, learners = frame.status, frame.layout.robot_count
    twin = learners + min(robot, frame.layout.twins - 1)
    if twin >= len(s.speed):
        return None
    name = "robot" if learners == 1 else f"robot {robot}"
    return (
        f"frozen twin (grey, learning off, same seed and start): rolling "
        f"{s.speed[twin]:.2f} diameters/s against the {name}'s {s.speed[robot]:.2f}"
    )


def scene_line(frame: Frame) -> str | None:
    """What differs from the settings the session's scene starts with (its experiment's
    settings over the defaults), or that it runs them; nothing for a scene without any."""
    info, scene = frame.scene_info, frame.config.scene
    if not info.recommended:
        return None
    changed = differences(frame.config, info)
    if not changed:  # why these settings: the notice of the switch and the sidecar say it
        settings = ", ".join(f"{path[-1]} {value}" for path, value in recommended_items(info))
        return f"scene {scene} runs its experiment's settings ({settings})"
    return f"scene {scene}: changed from its experiment's settings, now {', '.join(changed)}"


def time_text(t: float, frame: Frame) -> str:
    """The session's time: to 0.1 s while it runs, to one control step when paused, so
    that Single step shows its step."""
    if frame.playing:
        return f"{t:.1f}"
    places = max(1, math.ceil(-math.log10(frame.config.control_dt) - 1e-9))
    return f"{t:.{places}f}"


def emergence_line(emerged: float | None, said: tuple[str, ...] = (), robot: int = 0) -> str:
    """What the session says of emergence (``Status.emergence_messages``: emerged, not yet,
    too short to tell, the frozen twin rolls too); a time alone if it says nothing."""
    if robot < len(said):
        return said[robot]
    if emerged is None:
        return "rolling has not emerged yet"
    return f"rolling emerged at t = {emerged:.1f} s"


def status_text(frame: Frame, robot: int, emerged: float | None, message: str) -> str:
    """The Status block: time, speed, |xi|, E, emergence, the scene's settings, errors."""
    s = frame.status
    state = "running" if frame.playing else "paused"
    if s.step_count == 0 and frame.playing:
        lines = [starting_text(f"{world_text(frame)}: the first control step is on its way")]
    else:
        target = "max" if frame.speed == MAX_SPEED else f"{frame.speed:g}x"
        if not frame.playing:
            achieved = "nothing runs"
        elif frame.achieved is None:
            achieved = "achieved: measuring"
        else:
            achieved = f"achieved {frame.achieved:.2f}x real time"
        eig = abs(s.eigenvalues[robot]).max()
        lines = [
            f"**t = {time_text(s.time, frame)} s** ({state}) · speed target {target}, {achieved}",
            f"robot {robot} ({s.rules[robot]}): rolling {s.speed[robot]:.2f} diameters/s"
            f" · |ξ| {s.xi_norm[robot]:.3f} · E {s.error[robot]:.3g} · max |λ| {eig:.2f}",
            f"{emergence_line(emerged, s.emergence_messages, robot)}"
            f" · re-initialisations {s.reinitialisations[robot]}",
        ]
        twin = twin_line(frame, robot)
        if twin:
            lines.append(twin)
    rules = s.rules[: frame.layout.robot_count]  # the twin's are the learner's, frozen
    if len(rules) > 1:
        lines.append("rules: " + " · ".join(f"robot {r} {rule}" for r, rule in enumerate(rules)))
    scene = scene_line(frame)
    if scene:
        lines.append(scene)
    if frame.error:
        lines.append(f"**Stopped:** {frame.error} (a Reset starts it again)")
    if message and not (frame.error and frame.error in message):
        lines.append(f"*{message}*")
    return "  \n".join(lines)
