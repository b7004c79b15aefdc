"""The lab's control panel: Simulation, Controller and View tabs plus a Status block.

Callbacks never touch the session: they queue commands on the simulation thread. Values shown
are pulled back from the session's config (``sync``), so every tab shows the same session and a
rejected value snaps back. Slider bounds come from the pydantic field constraints. Server-side
assignments also fire ``on_update`` (with ``event.client`` None); handlers ignore those.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import viser
from pydantic import BaseModel

from letitroll.app.scene_view import FOLLOW_DISTANCE
from letitroll.app.sim_thread import MAX_SPEED, Frame, SimulationThread, describe
from letitroll.core.config import SENSOR_KINDS, RuleConfig, SensorConfig, SessionConfig
from letitroll.core.controllers.registry import RULE_NAMES, controller_config, presets
from letitroll.core.fields import field_bounds as core_field_bounds
from letitroll.core.loop.session import Session

LOG_FLOOR = 1e-4  # log sliders start here when the field allows 0
CAMERA_MODES = ("follow", "overview")
SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0, "5x": 5.0, "10x": 10.0}
SPEEDS |= {"100x": 100.0, "as fast as it goes": MAX_SPEED}
SYNC_QUIET_S = 0.5  # a control a user touched this recently is not overwritten


def field_bounds(model: type[BaseModel], name: str) -> tuple[float, float]:
    """The (lower, upper) bounds of a field of ``model``, as the CLI's help states them."""
    bounds = core_field_bounds(model.model_fields[name])
    return bounds.low, bounds.high


def describe_field(model: type[BaseModel], name: str) -> str:
    return model.model_fields[name].description or ""


def from_user(event: viser.GuiEvent) -> bool:
    """True for a change a person made in a browser (not an assignment from the server)."""
    return event.client is not None


def refusing(
    what: str, act: Callable[[viser.GuiEvent], object], note: Callable[[str], None]
) -> Callable[[viser.GuiEvent], None]:
    """An on_update/on_click handler running ``act(event)`` for a person's change; a value it
    cannot take (it raises) is refused with one ``note`` and never reaches the session."""

    def handler(event: viser.GuiEvent) -> None:
        if not from_user(event):
            return
        try:
            act(event)
        except Exception as error:  # any bad input: refuse it, never the lab
            note(f"{what}: refused ({describe(error)})")

    return handler


@dataclass
class Binding:
    """A control that shows ``read(config)``; ``shown`` is the config value it last showed."""

    handle: Any
    read: Callable[[SessionConfig], Any]
    shown: Any = None


# Fields shown on a log slider with an exact number box, by their label.
LOG_FIELDS = {"eps_c": "eps_C", "eps_a": "eps_A", "regularization": "Regularization"}


ALL_SPHERES = "all spheres"


def target_labels(robots: int) -> tuple[str, ...]:
    """The choices of the Controller tab's 'Applies to': all spheres, or one of them."""
    return (ALL_SPHERES, *(f"sphere {r}" for r in range(robots))) if robots > 1 else (ALL_SPHERES,)


def speed_of(event: viser.GuiEvent) -> float:
    """The target speed a Speed choice names; a label that is no choice is a ValueError."""
    label = event.target.value
    if label not in SPEEDS:
        raise ValueError(f"unknown speed {label!r}")
    return SPEEDS[label]


def speed_label(speed: float) -> str:
    """The Speed choice for a target speed (the nearest, for a speed set another way)."""
    return min(SPEEDS, key=lambda label: abs(math.log(SPEEDS[label]) - math.log(speed))
               if math.isfinite(SPEEDS[label]) and math.isfinite(speed)
               else (0.0 if SPEEDS[label] == speed else math.inf))  # fmt: skip


def within(value: object, low: float, high: float) -> float:
    """A slider's number if it is one inside [low, high]; anything else is a ValueError."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ValueError(f"{value!r} is not a number from {low:g} to {high:g}")
    return float(value)


def whole_number(value: object) -> int:
    """An integer from a number box or slider; NaN, infinities and fractions are ValueErrors."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{value!r} is not a number")
    if not math.isfinite(value) or value != int(value):
        raise ValueError(f"{value!r} is not a whole number")
    return int(value)


def rule_choices() -> dict[str, tuple[str, str]]:
    """Dropdown labels for every rule and its named parameter sets: label -> (rule, preset)."""
    choices: dict[str, tuple[str, str]] = {}
    for rule in RULE_NAMES:
        named = presets(rule)
        default = named["default"]()
        choices[rule] = (rule, "default")
        for preset, make in named.items():
            if preset != "default" and make() != default:
                choices[f"{rule} ({preset.replace('_', ' ')})"] = (rule, preset)
    return choices


def shown_choice(controller: RuleConfig, choices: dict[str, tuple[str, str]]) -> str:
    """The label of the preset ``controller`` equals, else of its rule."""
    rule = controller.rule
    for label, (name, preset) in choices.items():
        if name == rule and controller_config(name, preset) == controller:
            return label
    return rule


class Controls:
    """Builds the panel and turns its events into queued commands."""

    def __init__(
        self,
        server: viser.ViserServer,
        sim: SimulationThread,
        scene_names: list[str],
        studio_lighting: bool = False,
    ) -> None:
        self.server, self.sim, self.gui = server, sim, server.gui
        self.bindings: list[Binding] = []
        self.inputs: dict[str, Any] = {}  # every control by a short name, for tests and tools
        self.message = ""
        self._resync = False
        config = sim.session.config
        self.status = self.gui.add_markdown("Starting...")
        self.tabs = tabs = self.gui.add_tab_group()
        with tabs.add_tab("Simulation", viser.Icon.PLAYER_PLAY):
            self._simulation_tab(config, scene_names)
        with tabs.add_tab("Controller", viser.Icon.BRAIN):
            self._controller_tab(config)
        with tabs.add_tab("View", viser.Icon.EYE):
            self.camera = self.gui.add_dropdown(
                "Camera", CAMERA_MODES, initial_value="follow",
                hint="follow: stay with the shown sphere (orbit and zoom freely); overview: "
                "the whole world",
            )  # fmt: skip
            self.follow_distance = self.gui.add_slider(
                "Follow distance", 2.0, 60.0, 0.5, FOLLOW_DISTANCE,
                hint="How far the following camera stays from the sphere, in diameters",
            )  # fmt: skip
            self.view = {"camera": "follow", "follow_distance": FOLLOW_DISTANCE}  # last good
            self.camera.on_update(self.guarded("camera", self._take_camera))
            self.follow_distance.on_update(self.guarded("follow distance", self._take_distance))
            self.record = self.gui.add_button(
                "Record", icon=viser.Icon.PLAYER_RECORD,
                hint="Record what the 3D view shows from now until stopped; then download "
                "it as an MP4 (rendered on the server)",
            )  # fmt: skip
            self.save_replay = self.gui.add_button(
                "Save replay", icon=viser.Icon.DEVICE_FLOPPY, visible=False,
                hint="The last recording as one HTML file that plays the 3D scene back in any "
                "browser, without this server (play, pause, a time slider)",
            )  # fmt: skip
            self.show_trails = self.gui.add_checkbox("Trails", True)
            self.studio_lighting = self.gui.add_checkbox(
                "Studio lighting", studio_lighting,
                hint="Environment light and shadows: nice with a GPU, slow without one",
            )  # fmt: skip
            self.robot_shown = self.gui.add_slider(
                "Sphere shown", 0, max(config.robots - 1, 1), 1, 0,
                hint="The sphere the plots, matrices and camera follow",
                visible=config.robots > 1,
            )  # fmt: skip

    # ------------------------------------------------------------ building
    def _simulation_tab(self, config: SessionConfig, scene_names: list[str]) -> None:
        gui, sim = self.gui, self.sim
        self.play = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
        step = gui.add_button("Single step", icon=viser.Icon.PLAYER_TRACK_NEXT)
        self.play.on_click(self.guarded("play", lambda e: sim.set_playing(not sim.frame.playing)))
        step.on_click(self.guarded("single step", lambda e: sim.step_once()))
        self.inputs |= {"play": self.play, "step": step}
        self.speed = gui.add_dropdown(
            "Speed", tuple(SPEEDS), initial_value="1x", hint="Target simulated s per wall s"
        )
        self.speed.on_update(self.guarded("speed", lambda e: sim.set_speed(speed_of(e))))

        low, high = field_bounds(SessionConfig, "seed")
        seed = gui.add_number(
            "Seed", config.seed, min=int(low), max=min(int(high - 1), 2**53), step=1,
            hint=describe_field(SessionConfig, "seed") + " Used by Reset.",
        )  # fmt: skip
        self.bindings.append(Binding(seed, lambda c: c.seed))

        def check_seed(event: viser.GuiEvent) -> None:  # used by Reset; refuse a bad one now
            value = whole_number(event.target.value)
            if not low <= value < high:
                raise ValueError(f"the seed must be from {int(low)} to {int(high) - 1}")

        seed.on_update(self.guarded("seed", check_seed))
        reset = gui.add_button("Reset (this seed)", icon=viser.Icon.REFRESH)
        reseed = gui.add_button("Reset (new seed)", icon=viser.Icon.DICE)
        reset.on_click(self.guarded("reset", lambda e: sim.reset(whole_number(seed.value))))
        reseed.on_click(self.guarded("reset", lambda e: sim.reset(random.randrange(2**31))))
        self.inputs |= {"speed": self.speed, "seed": seed, "reset": reset, "reseed": reseed}

        names = list(scene_names)
        if config.scene not in names:
            names.append(config.scene)
        scene = gui.add_dropdown(
            "Scene", tuple(names), initial_value=config.scene,
            hint="Every scene in scenes/; switching builds a new world",
        )  # fmt: skip
        self.bindings.append(Binding(scene, lambda c: c.scene))
        scene.on_update(self.guarded("scene", lambda e: sim.rebuild(scene=str(e.target.value))))
        low, high = field_bounds(SessionConfig, "robots")
        spheres = gui.add_slider(
            "Spheres", int(low), int(high), 1, config.robots,
            hint="Number of spheres, each with its own controller; builds a new world",
        )  # fmt: skip
        self.bindings.append(Binding(spheres, lambda c: c.robots))
        spheres.on_update(
            self.guarded("spheres", lambda e: sim.rebuild(robots=whole_number(e.target.value)))
        )
        self.inputs |= {"scene": scene, "robots": spheres}

    def _controller_tab(self, config: SessionConfig) -> None:
        gui, sim = self.gui, self.sim
        choices = rule_choices()
        self.rule_target = gui.add_dropdown(
            "Applies to", target_labels(config.robots), initial_value=ALL_SPHERES,
            hint="The spheres the rule and parameters below are for: each sphere may run a "
            "rule of its own, to watch two rules side by side",
            visible=config.robots > 1,
        )  # fmt: skip
        rule = gui.add_dropdown(
            "Rule", tuple(choices), initial_value=shown_choice(config.controller, choices),
            hint="The learning rule and its parameter set; switching starts it knowing nothing",
        )  # fmt: skip
        self.bindings.append(
            Binding(rule, lambda c: shown_choice(self.shown_controller(c), choices))
        )

        def switch(event: viser.GuiEvent) -> None:
            if event.target.value not in choices:
                raise ValueError(f"unknown rule {event.target.value!r}")
            target, (name, preset) = self.target(), choices[event.target.value]
            self.sim.submit(lambda s: s.set_controller(name, preset, target), "rule switch")

        rule.on_update(self.guarded("rule", switch))
        self.rule_target.on_update(self.guarded("applies to", self._retarget))
        self.rule_folder = gui.add_folder("Rule parameters")
        self._rule_shown: tuple[int | None, str] = (None, "")
        self._rule_inputs: list[str] = []
        self._rule_bindings: list[Binding] = []
        self._build_rule_controls(config)
        low, high = field_bounds(SensorConfig, "noise")
        noise = gui.add_slider(
            "Noise", low, high, 0.005, config.sensors.noise,
            hint=describe_field(SensorConfig, "noise"),
        )  # fmt: skip
        self.bindings.append(Binding(noise, lambda c: c.sensors.noise))
        noise.on_update(self._setter(lambda s, v: setattr(s.config.sensors, "noise", v), "noise"))
        sensors = gui.add_dropdown(
            "Sensors", SENSOR_KINDS, initial_value=config.sensors.kind,
            hint=describe_field(SensorConfig, "kind"),
        )  # fmt: skip
        self.bindings.append(Binding(sensors, lambda c: c.sensors.kind))
        sensors.on_update(self._setter(lambda s, v: s.set_sensors(v), "sensor switch"))
        gui.add_markdown(
            "*Switching sensors changes the controller's shape and re-initialises it "
            "(know nothing).*"
        )
        know_nothing = gui.add_button("Know nothing", icon=viser.Icon.ERASER)
        know_nothing.on_click(
            self.guarded("know nothing", lambda e: sim.submit(Session.know_nothing, "know nothing"))
        )
        push = gui.add_button("Push", icon=viser.Icon.HAND_FINGER, hint="A random sideways kick")
        push.on_click(self.guarded("push", lambda e: sim.submit(lambda s: s.push(), "push")))
        self.inputs |= {"rule": rule, "rule_target": self.rule_target}
        self.inputs |= {"noise": noise, "sensors": sensors}
        self.inputs |= {"know_nothing": know_nothing, "push": push}

    def _build_rule_controls(self, config: SessionConfig) -> None:
        """The shown rule's own parameters, from its pydantic model: rates and lambda on log
        sliders, other numbers in number boxes, switches as checkboxes. Rebuilt on a switch."""
        for key in self._rule_inputs:
            self.inputs.pop(key).remove()
        for binding in self._rule_bindings:
            self.bindings.remove(binding)
        before_inputs = set(self.inputs)
        before_bindings = len(self.bindings)
        shown = self.shown_controller(config)
        model = type(shown)
        with self.rule_folder:
            for name, field in model.model_fields.items():
                value = getattr(shown, name)
                if name == "rule" or value is None:
                    continue  # the rule is the dropdown; an unset (None) bound stays unset
                if name in LOG_FIELDS:
                    self._log_control(LOG_FIELDS[name], model, name, self.shown_controller,
                                      1e-6 if name == "regularization" else LOG_FLOOR)  # fmt: skip
                else:
                    self._plain_control(model, name, field.description or name)
        self._rule_shown = (self.target(), shown.rule)
        self._rule_inputs = sorted(set(self.inputs) - before_inputs)
        self._rule_bindings = self.bindings[before_bindings:]

    def _take_camera(self, event: viser.GuiEvent) -> None:
        """A camera mode a person chose; anything else is put back and refused."""
        if event.target.value not in CAMERA_MODES:
            self.camera.value = self.view["camera"]
            raise ValueError(f"no camera mode {event.target.value!r}")
        self.view["camera"] = event.target.value

    def _take_distance(self, event: viser.GuiEvent) -> None:
        """A follow distance a person set; anything outside the slider is put back, refused."""
        try:
            self.view["follow_distance"] = within(event.target.value, 2.0, 60.0)
        except ValueError:
            self.follow_distance.value = self.view["follow_distance"]
            raise

    def target(self) -> int | None:
        """The sphere the Controller tab sets, or None for all of them (also for a value that
        names no sphere, which ``show`` then puts back)."""
        value = self.rule_target.value
        if value == ALL_SPHERES or value not in self.rule_target.options:
            return None
        return int(str(value).removeprefix("sphere "))

    def shown_controller(self, config: SessionConfig) -> RuleConfig:
        """The controller config the Controller tab shows: the shared one, or the target's."""
        target = self.target()
        if target is None or target >= config.robots:
            return config.controller
        return config.controller_of(target)

    def _writable_controller(self, session: Session, target: int | None) -> RuleConfig:
        """Where a parameter change for ``target`` goes: the shared config, or the sphere's own
        (split off from the shared one on its first change)."""
        if target is None:
            return session.config.controller
        return session.config.own_controller(target)

    def _retarget(self, event: viser.GuiEvent) -> None:
        """Another sphere chosen: the next ``sync`` shows its rule and parameters."""
        if event.target.value not in self.rule_target.options:
            raise ValueError(f"no such choice {event.target.value!r}")
        self._resync = True

    def _plain_control(self, model: type[BaseModel], name: str, hint: str) -> None:
        """A checkbox or number box for one field of the rule's config."""
        value = getattr(self.shown_controller(self.sim.session.config), name)
        if isinstance(value, bool):
            handle = self.gui.add_checkbox(name, value, hint=hint)
        else:
            low, high = field_bounds(model, name)
            whole = isinstance(value, int)
            handle = self.gui.add_number(
                name, value, min=None if math.isinf(low) else low,
                max=None if math.isinf(high) else high, step=1 if whole else 1e-4, hint=hint,
            )  # fmt: skip
        self.inputs[name] = handle
        self.bindings.append(Binding(handle, lambda c: getattr(self.shown_controller(c), name)))
        handle.on_update(self._rule_setter(name, name))

    def _log_control(
        self,
        label: str,
        model: type[BaseModel],
        name: str,
        owner: Callable[[SessionConfig], BaseModel],
        floor: float = LOG_FLOOR,
    ) -> None:
        """A log10 slider over the field's range (from ``floor`` when it allows 0) and an exact
        number box beside it; both show ``owner(config).name`` and set the targeted
        spheres' field."""
        low, high = field_bounds(model, name)
        value = getattr(owner(self.sim.session.config), name)
        lo_exp, hi_exp = math.log10(max(low, floor)), math.log10(high)

        def exponent(c: SessionConfig) -> float:
            v = getattr(owner(c), name)
            return round(min(max(math.log10(v), lo_exp), hi_exp), 2) if v > 0 else lo_exp

        marks = tuple((e, f"1e{e}" if e else "1") for e in range(int(lo_exp), int(hi_exp) + 1))
        slider = self.gui.add_slider(
            f"{label} (log₁₀)", lo_exp, hi_exp, 0.01, exponent(self.sim.session.config),
            marks=marks, hint=describe_field(model, name),
        )  # fmt: skip
        exact = self.gui.add_number(
            label, value, min=low, max=high, step=floor, hint=describe_field(model, name)
        )
        self.inputs |= {f"{name}_log10": slider, name: exact}
        self.bindings += [
            Binding(slider, exponent),
            Binding(exact, lambda c: getattr(owner(c), name)),
        ]

        slider.on_update(
            self._rule_setter(name, label, lambda e: 10.0 ** within(e, lo_exp, hi_exp))
        )
        exact.on_update(self._rule_setter(name, label))

    def _rule_setter(self, name: str, what: str, convert: Callable[[Any], Any] = lambda v: v):
        """An on_update handler queuing ``name = convert(value)`` on the controller config of
        the spheres the tab targets when the person changed it."""

        def act(event: viser.GuiEvent) -> None:
            value, target = convert(event.target.value), self.target()
            self.sim.submit(
                lambda s: setattr(self._writable_controller(s, target), name, value), what
            )

        return self.guarded(what, act)

    def _setter(self, apply: Callable[[Session, Any], None], what: str):
        """An on_update handler queuing ``apply(session, value)`` for a person's change."""

        def act(event: viser.GuiEvent) -> None:
            value = event.target.value
            self.sim.submit(lambda session: apply(session, value), what)

        return self.guarded(what, act)

    def guarded(
        self, what: str, act: Callable[[viser.GuiEvent], object]
    ) -> Callable[[viser.GuiEvent], None]:
        """``refusing`` with this panel's message, after which every control snaps back to
        the session's value. Values that reach the session are checked there, by the
        config's own validation."""
        return refusing(what, act, self.note)

    # -------------------------------------------------------------- updates
    def note(self, message: str) -> None:
        """Show a message (a rejected value, a failed command) to every client."""
        self.message = message
        self._resync = True  # a rejected value must snap back to what the session has
        for client in self.server.get_clients().values():
            client.add_notification("letitroll", message, auto_close_seconds=8.0, color="red")

    def sync(self) -> None:
        """Show config values that changed in the session (reset, new seed, the other control
        of a pair) and, after a rejection, every value; a control a user is typing into or
        has just touched is left alone. (Clients' own changes reach other clients via viser.)"""
        if self.sim.pending:
            return
        config, now = self.sim.session.config, time.time()
        if (self.target(), self.shown_controller(config).rule) != self._rule_shown:
            self._build_rule_controls(config)  # another rule: its own parameters
        resync, self._resync = self._resync, False
        for binding in self.bindings:
            value = binding.read(config)
            if value == binding.shown and not resync:
                continue
            if now - binding.handle.update_timestamp < SYNC_QUIET_S:
                self._resync = resync  # try again next time
                continue
            binding.shown = value
            if binding.handle.value != value:
                binding.handle.value = value

    def show(self, frame: Frame, emergence: list[float | None]) -> None:
        """Status text, play/pause label and the 'sphere shown' slider for ``frame``."""
        self.play.label = "Pause" if frame.playing else "Play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if frame.playing else viser.Icon.PLAYER_PLAY
        robots = frame.layout.robot_count
        self.robot_shown.visible = robots > 1
        self.rule_target.visible = robots > 1
        labels = target_labels(robots)
        if tuple(self.rule_target.options) != labels:
            self.rule_target.options = labels
        if self.rule_target.value not in labels:  # a value that names no sphere: put back
            self.rule_target.value = ALL_SPHERES
        if self.robot_shown.max != max(robots - 1, 1):
            self.robot_shown.max = max(robots - 1, 1)
        robot = self.shown_robot(robots)
        quiet = time.time() - SYNC_QUIET_S
        if self.robot_shown.value != robot and self.robot_shown.update_timestamp < quiet:
            self.robot_shown.value = robot  # a value that is no sphere: put back
        speed = speed_label(frame.speed)
        if self.speed.value != speed and self.speed.update_timestamp < quiet:
            self.speed.value = speed
        emerged = emergence[robot] if robot < len(emergence) else None
        self.status.content = status_text(frame, robot, emerged, self.message)

    def shown_robot(self, robots: int) -> int:
        """The sphere the View tab shows; a value that is no sphere counts as sphere 0."""
        value = self.robot_shown.value
        if not isinstance(value, int | float) or not math.isfinite(value):
            return 0
        return min(max(int(value), 0), robots - 1)


def status_text(frame: Frame, robot: int, emerged: float | None, message: str) -> str:
    """The Status block: time, speed, |xi|, E, emergence, errors."""
    s = frame.status
    target = "max" if frame.speed == MAX_SPEED else f"{frame.speed:g}x"
    state = "running" if frame.playing else "paused"
    eig = abs(s.eigenvalues[robot]).max()
    lines = [
        f"**t = {s.time:.1f} s** ({state}) · speed target {target}, "
        f"achieved {frame.achieved:.2f}x real time",
        f"sphere {robot} ({s.rules[robot]}): rolling {s.speed[robot]:.2f} diameters/s"
        f" · |ξ| {s.xi_norm[robot]:.3f} · E {s.error[robot]:.3g} · max |λ| {eig:.2f}",
    ]
    when = "not yet" if emerged is None else f"at t = {emerged:.1f} s"
    lines.append(f"rolling emerged {when} · re-initialisations {s.reinitialisations[robot]}")
    if len(s.rules) > 1:
        lines.append("rules: " + " · ".join(f"sphere {r} {rule}" for r, rule in enumerate(s.rules)))
    if frame.error:
        lines.append(f"**Stopped:** {frame.error} (a Reset starts it again)")
    if message and not (frame.error and frame.error in message):
        lines.append(f"*{message}*")
    return "  \n".join(lines)
