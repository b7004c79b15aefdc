"""The Controller tab: the rule and the spheres it applies to, the rule's own parameters
(rebuilt when the shown rule changes), noise, sensors, Know nothing and Push."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import viser
from pydantic import BaseModel

from ..core.config import SENSOR_KINDS, RuleConfig, SensorConfig, SessionConfig
from ..core.controllers.registry import controller_config, log_fields, presets, rates
from ..core.fields import field_range
from ..core.session.session import Session
from .controls_common import Binding, Kind, PanelParts
from .gui_values import (
    ALL_ROBOTS,
    describe_field,
    rule_choices,
    shown_choice,
    target_labels,
    within,
)
from .number_box import NumberBox, add_number_box, shown_number

LOG_FLOOR = 1e-4  # log sliders start here when the field allows 0
# Fields shown on a log slider with an exact number box, by their label.
LOG_FIELDS = log_fields()
RATES = rates()  # what a switch of rule keeps, where the new rule has it


def carried_rates(before: RuleConfig, rule: str) -> dict[str, float]:
    """The learning rates of ``before`` that someone set (they differ from every named
    parameter set of its rule) and ``rule`` also has, each put inside ``rule``'s bounds."""
    new_model = type(controller_config(rule))
    named = [make() for make in presets(before.rule).values()]
    kept = {}
    for name in RATES:
        if name not in type(before).model_fields or name not in new_model.model_fields:
            continue
        value = getattr(before, name)
        if all(getattr(preset, name) == value for preset in named):
            continue  # the old rule's own value: the new rule's own applies
        low, high = field_range(new_model, name)
        kept[name] = min(max(value, low), high)
    return kept


def switch_rule(session: Session, rule: str, preset: str, target: int | None) -> str | None:
    """Switch ``target`` (None: every sphere) to ``rule``'s ``preset``; with the rule's own
    defaults, the rates someone set are kept. Returns a line saying which, or None."""
    config = session.config
    before = config.controller if target is None else config.controller_of(target)
    kept = carried_rates(before, rule) if preset == "default" else {}
    session.set_controller(rule, preset, target)
    if not kept:
        return None
    writable = config.controller if target is None else config.own_controller(target)
    for name, value in kept.items():
        setattr(writable, name, value)
    values = ", ".join(f"{LOG_FIELDS[name]} = {value:g}" for name, value in kept.items())
    return f"rule {rule}: kept your {values}"


class ControllerTab:
    """Builds the tab; the rule's own parameters follow the shown rule (``follow``)."""

    def __init__(self, parts: PanelParts, note: Callable[[str, Kind], None]) -> None:
        self.parts = parts
        gui, sim, guarded, config = parts.gui, parts.sim, parts.guarded, parts.config
        self.choices = choices = rule_choices()
        self.rule_target = gui.add_dropdown(
            "Applies to", target_labels(config.robots), initial_value=ALL_ROBOTS,
            hint="The robots the rule and parameters below are for: each robot may run a "
            "rule of its own, to watch two rules side by side",
            visible=config.robots > 1,
        )  # fmt: skip
        rule = gui.add_dropdown(
            "Rule", tuple(choices), initial_value=shown_choice(config.controller, choices),
            hint="The learning rule and its parameter set; switching starts it knowing nothing "
            "and keeps the rates you set where the rule's defaults would replace them",
        )  # fmt: skip
        parts.bindings.append(
            Binding(rule, lambda c: shown_choice(self.shown_controller(c), choices))
        )

        def switch(event: viser.GuiEvent) -> None:
            if event.target.value not in choices:
                raise ValueError(f"unknown rule {event.target.value!r}")
            target, (name, preset) = self.target(), choices[event.target.value]

            def command(session: Session) -> None:
                said = switch_rule(session, name, preset, target)
                if said:
                    note(said, "info")

            sim.submit(command, "rule switch")

        rule.on_update(guarded("rule", switch))
        self.rule_target.on_update(guarded("applies to", self._retarget))
        self.rule_folder = gui.add_folder("Rule parameters")
        self.shown: tuple[int | None, str] = (None, "")
        self._rule_inputs: list[str] = []
        self._rule_bindings: list[Binding] = []
        self._rule_boxes: list[NumberBox] = []
        self.retargeted = False
        self.build_rule_controls(config)
        low, high = field_range(SensorConfig, "noise")
        noise = gui.add_slider(
            "Noise", low, high, 0.005, config.sensors.noise,
            hint=describe_field(SensorConfig, "noise"),
        )  # fmt: skip
        parts.bindings.append(Binding(noise, lambda c: c.sensors.noise))
        noise.on_update(self._setter(lambda s, v: setattr(s.config.sensors, "noise", v), "noise"))
        sensors = gui.add_dropdown(
            "Sensors", SENSOR_KINDS, initial_value=config.sensors.kind,
            hint=describe_field(SensorConfig, "kind"),
        )  # fmt: skip
        parts.bindings.append(Binding(sensors, lambda c: c.sensors.kind))
        sensors.on_update(self._setter(lambda s, v: s.set_sensors(v), "sensor switch"))
        gui.add_markdown(
            "*Switching sensors changes the controller's shape and re-initialises it "
            "(know nothing).*"
        )
        know_nothing = gui.add_button("Know nothing", icon=viser.Icon.ERASER)
        forget = Session.know_nothing  # the frozen twin starts again too, as the null control
        know_nothing.on_click(
            guarded("know nothing", lambda e: sim.submit(forget, "know nothing", forget))
        )
        self.push = gui.add_button(
            "Push", icon=viser.Icon.HAND_FINGER, hint="A random sideways kick to every robot"
        )

        def push(session: Session) -> None:
            session.push()
            note(f"pushed at t = {session.time:.1f} s: a sideways kick to every robot", "info")

        self.push.on_click(  # the twin gets the same kick (drawn from the seed and the time)
            guarded("push", lambda e: sim.submit(push, "push", Session.push))
        )
        parts.inputs |= {"rule": rule, "rule_target": self.rule_target}
        parts.inputs |= {"noise": noise, "sensors": sensors}
        parts.inputs |= {"know_nothing": know_nothing, "push": self.push}

    def follow(self, config: SessionConfig) -> None:
        """Rebuild the rule's parameter controls if the shown rule is another now."""
        if (self.target(), self.shown_controller(config).rule) != self.shown:
            self.build_rule_controls(config)

    def build_rule_controls(self, config: SessionConfig) -> None:
        """The shown rule's own parameters, from its pydantic model: rates and lambda on log
        sliders, other numbers in number boxes, switches as checkboxes. Rebuilt on a switch."""
        inputs, bindings = self.parts.inputs, self.parts.bindings
        for key in self._rule_inputs:
            inputs.pop(key).remove()
        for binding in self._rule_bindings:
            bindings.remove(binding)
        boxes = self.parts.boxes
        boxes[:] = [box for box in boxes if box not in self._rule_boxes]
        before_inputs = set(inputs)
        before_bindings, before_boxes = len(bindings), len(boxes)
        shown = self.shown_controller(config)
        model = type(shown)
        with self.rule_folder:
            for name, field in model.model_fields.items():
                value = getattr(shown, name)
                if name == "rule" or value is None:
                    continue  # the rule is the dropdown; an unset (None) bound stays unset
                if name in LOG_FIELDS:
                    self._log_control(LOG_FIELDS[name], model, name, shown,
                                      1e-6 if name == "regularization" else LOG_FLOOR)  # fmt: skip
                else:
                    self._plain_control(model, name, value, field.description or name)
        self.shown = (self.target(), shown.rule)
        self._rule_inputs = sorted(set(inputs) - before_inputs)
        self._rule_bindings = bindings[before_bindings:]
        self._rule_boxes = boxes[before_boxes:]

    def target(self) -> int | None:
        """The sphere the Controller tab sets, or None for all of them (also for a value that
        names no sphere, which ``show_robots`` then puts back)."""
        value = self.rule_target.value
        if value == ALL_ROBOTS or value not in self.rule_target.options:
            return None
        return int(str(value).removeprefix("robot "))

    def shown_controller(self, config: SessionConfig) -> RuleConfig:
        """The controller config the Controller tab shows: the shared one, or the target's."""
        target = self.target()
        if target is None or target >= config.robots:
            return config.controller
        return config.controller_of(target)

    def show_robots(self, robots: int) -> None:
        """Fit 'Applies to' to ``robots`` spheres; a value that names no sphere is put back."""
        self.rule_target.visible = robots > 1
        labels = target_labels(robots)
        if tuple(self.rule_target.options) != labels:
            self.rule_target.options = labels
        if self.rule_target.value not in labels:
            self.rule_target.value = ALL_ROBOTS

    def _retarget(self, event: viser.GuiEvent) -> None:
        """Another sphere chosen: the next ``sync`` shows its rule and parameters."""
        if event.target.value not in self.rule_target.options:
            raise ValueError(f"no such choice {event.target.value!r}")
        self.retargeted = True

    def _plain_control(self, model: type[BaseModel], name: str, value: Any, hint: str) -> None:
        """A checkbox or number box for one field of the rule's config."""
        gui = self.parts.gui
        if isinstance(value, bool):
            handle = gui.add_checkbox(name, value, hint=hint)
            self.parts.bindings.append(
                Binding(handle, lambda c: getattr(self.shown_controller(c), name))
            )
            handle.on_update(self._rule_setter(name, name))
        else:
            box = add_number_box(gui, name, model, name, value, self._rule_taker(name), hint)
            self.parts.boxes.append(box)
            handle = box.handle
            self.parts.bindings.append(
                Binding(handle, lambda c: shown_number(getattr(self.shown_controller(c), name)))
            )
        self.parts.inputs[name] = handle

    def _log_control(
        self, label: str, model: type[BaseModel], name: str, shown: RuleConfig, floor: float
    ) -> None:
        """A log10 slider over the field's range (from ``floor`` when it allows 0) and an exact
        number box beside it; both show the shown controller's field and set the targeted
        spheres' field."""
        low, high = field_range(model, name)
        value = getattr(shown, name)
        lo_exp, hi_exp = math.log10(max(low, floor)), math.log10(high)

        def exponent_of(v: float) -> float:
            return round(min(max(math.log10(v), lo_exp), hi_exp), 2) if v > 0 else lo_exp

        def exponent(c: SessionConfig) -> float:
            return exponent_of(getattr(self.shown_controller(c), name))

        marks = tuple((e, f"1e{e}" if e else "1") for e in range(int(lo_exp), int(hi_exp) + 1))
        gui = self.parts.gui
        slider = gui.add_slider(
            f"{label} (log₁₀)", lo_exp, hi_exp, 0.01, exponent_of(value),
            marks=marks, hint=describe_field(model, name),
        )  # fmt: skip
        exact = add_number_box(gui, label, model, name, value, self._rule_taker(name))
        self.parts.boxes.append(exact)
        self.parts.inputs |= {f"{name}_log10": slider, name: exact.handle}
        self.parts.bindings.extend(
            [
                Binding(slider, exponent),
                Binding(
                    exact.handle,
                    lambda c: shown_number(getattr(self.shown_controller(c), name)),
                ),
            ]
        )
        slider.on_update(
            self._rule_setter(name, label, lambda e: 10.0 ** within(e, lo_exp, hi_exp))
        )

    def _rule_setter(self, name: str, what: str, convert: Callable[[Any], Any] = lambda v: v):
        """An on_update handler queuing ``name = convert(value)`` on the controller config of
        the spheres the tab targets when the person changed it."""

        def act(event: viser.GuiEvent) -> None:
            value, target = convert(event.target.value), self.target()

            def apply(session: Session) -> None:
                config = session.config
                writable = config.controller if target is None else config.own_controller(target)
                setattr(writable, name, value)

            self.parts.sim.submit(apply, what)

        return self.parts.guarded(what, act)

    def _rule_taker(self, name: str) -> Callable[[float | int], None]:
        """What a number box does with a checked value: queue ``name = value`` on the
        controller config of the spheres the tab targets."""

        def take(value: float | int) -> None:
            target = self.target()

            def apply(session: Session) -> None:
                config = session.config
                writable = config.controller if target is None else config.own_controller(target)
                setattr(writable, name, value)

            self.parts.sim.submit(apply, name)

        return take

    def _setter(self, apply: Callable[[Session, Any], None], what: str):
        """An on_update handler queuing ``apply(session, value)`` for a person's change."""

        def act(event: viser.GuiEvent) -> None:
            value = event.target.value
            self.parts.sim.submit(lambda session: apply(session, value), what)

        return self.parts.guarded(what, act)
