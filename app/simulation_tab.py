"""The Simulation tab: play, pause, single step, speed, seed and reset, scene, spheres."""

from __future__ import annotations

import random

import viser

from ..core.config import ROBOT_PRESET_NAMES, SessionConfig
from ..core.fields import field_range
from .controls_common import Binding, PanelParts
from .gui_values import SPEEDS, describe_field, speed_of, whole_number
from .number_box import add_number_box, shown_number


class SimulationTab:
    """Builds the tab's controls; each queues its command on the simulation thread."""

    def __init__(self, parts: PanelParts, scene_names: list[str]) -> None:
        gui, sim, guarded, config = parts.gui, parts.sim, parts.guarded, parts.config
        self.play = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
        step = gui.add_button("Single step", icon=viser.Icon.PLAYER_TRACK_NEXT)
        self.play.on_click(guarded("play", lambda e: sim.set_playing(not sim.frame.playing)))
        step.on_click(guarded("single step", lambda e: sim.step_once()))
        self.speed = gui.add_dropdown(
            "Speed", tuple(SPEEDS), initial_value="1x", hint="Target simulated s per wall s"
        )
        self.speed.on_update(guarded("speed", lambda e: sim.set_speed(speed_of(e))))

        seed = add_number_box(
            gui,
            "Seed",
            SessionConfig,
            "seed",
            config.seed,
            lambda value: None,
            hint=describe_field(SessionConfig, "seed") + " Used by Reset.",
            keep_taken=True,
        )  # fmt: skip (a seed typed is checked at once, and kept in the box until Reset)
        parts.boxes.append(seed)
        # shown from the start: the first sync must not put it back over a seed typed before it
        shown = shown_number(config.seed)
        parts.bindings.append(Binding(seed.handle, lambda c: shown_number(c.seed), shown))
        reset = gui.add_button("Reset (this seed)", icon=viser.Icon.REFRESH)
        reseed = gui.add_button("Reset (new seed)", icon=viser.Icon.DICE)
        reset.on_click(guarded("reset", lambda e: sim.reset(int(seed.parse(seed.value)))))
        reseed.on_click(guarded("reset", lambda e: sim.reset(random.randrange(2**31))))

        names = list(scene_names)
        if config.scene not in names:
            names.append(config.scene)
        scene = gui.add_dropdown(
            "Scene", tuple(names), initial_value=config.scene,
            hint="Every scene in scenes/; switching builds a new world with the settings its "
            "experiment uses",
        )  # fmt: skip
        parts.bindings.append(Binding(scene, lambda c: c.scene))
        scene.on_update(guarded("scene", lambda e: sim.rebuild(scene=str(e.target.value))))
        robot = gui.add_dropdown(
            "Robot", ROBOT_PRESET_NAMES, initial_value=config.robot_preset,
            hint="The sphere of an era of LpzRobots: lpzrobots (since 2007, the default) or "
            "paper2006 (the one the paper was made with); builds a new world",
        )  # fmt: skip
        parts.bindings.append(Binding(robot, lambda c: c.robot_preset))
        robot.on_update(guarded("robot", lambda e: sim.rebuild(robot_preset=str(e.target.value))))
        low, high = field_range(SessionConfig, "robots")  # the slider's own bounds
        spheres = gui.add_slider(
            "Robots", int(low), int(high), 1, config.robots,
            hint="Number of robots, each with its own controller; builds a new world",
        )  # fmt: skip
        parts.bindings.append(Binding(spheres, lambda c: c.robots))
        spheres.on_update(
            guarded("robots", lambda e: sim.rebuild(robots=whole_number(e.target.value)))
        )
        self.twin = gui.add_checkbox(
            "Frozen twin", initial_value=sim.twin is not None,
            hint="Run the same session with learning frozen beside the learner (grey, same "
            "seed and start, a world of its own): what learning adds; builds a new world",
        )  # fmt: skip
        self.twin.on_update(guarded("frozen twin", lambda e: sim.set_twin(bool(e.target.value))))
        parts.inputs |= {"twin": self.twin}
        parts.inputs |= {"play": self.play, "step": step, "speed": self.speed, "seed": seed.handle}
        parts.inputs |= {"reset": reset, "reseed": reseed, "scene": scene, "robots": spheres}
        parts.inputs |= {"robot": robot}
