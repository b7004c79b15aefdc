"""Hostile input through the GUI: every control driven through viser's real websocket protocol
with NaN, infinities, huge and negative numbers, wrong types, unknown options, rapid repeats
and two tabs at once. Each bad value is refused with a message, the control shows the
session's value again, and the session runs on with its state unchanged."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import numpy as np
import pytest
import viser
from websockets.sync.client import ClientConnection, connect

from letitroll.app.number_box import shown_number
from letitroll.app.server import PLOT_EVERY, Lab
from letitroll.core.config import SessionConfig
from tests.lab_page import commands_applied

Wait = Callable[..., None]
BAD_NUMBERS: list[Any] = [math.nan, math.inf, -math.inf, 1e308, -1e308, -50, "abc", [1, 2], None]
BAD_CHOICES: list[Any] = ["no such option", 12, math.nan, None, {"a": 1}]


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    return start_lab(SessionConfig(seed=8, robots=2))


class Tab:
    """A browser-like websocket client that sends GUI updates and reads what comes back."""

    def __init__(self, lab: Lab) -> None:
        self.connection: ClientConnection = connect(
            f"ws://127.0.0.1:{lab.port}",
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
        )
        self.received = 0
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        before = len(lab.server.get_clients())
        camera = {  # viser counts a client as connected from its first camera message
            "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
            "position": [10.0, 10.0, 10.0], "fov": 1.0, "near": 0.01, "far": 1000.0,
            "image_height": 900, "image_width": 1400, "look_at": [0.0, 0.0, 0.0],
            "up_direction": [0.0, 0.0, 1.0],
        }  # fmt: skip
        self.connection.send(msgspec.msgpack.encode(camera))
        deadline = time.monotonic() + 10.0
        while len(lab.server.get_clients()) <= before and time.monotonic() < deadline:
            time.sleep(0.02)

    def _read(self) -> None:
        try:
            for _ in self.connection:
                self.received += 1
        except Exception:  # closed
            return

    def send(self, handle: Any, value: Any, prop: str = "value") -> None:
        message = {"type": "GuiUpdateMessage", "uuid": handle._impl.uuid, "updates": {prop: value}}
        self.connection.send(msgspec.msgpack.encode(message))

    def close(self) -> None:
        self.connection.close()


@pytest.fixture
def tabs(lab: Lab) -> Iterator[tuple[Tab, Tab]]:
    pair = (Tab(lab), Tab(lab))
    yield pair
    for tab in pair:
        tab.close()


def read_up_to_here(lab: Lab, tab: Tab, mark: str, wait_for: Wait) -> None:
    """Wait until the server has read all ``tab`` sent so far: viser reads a tab's messages
    in order, and the input guard refuses this last one (a property named ``mark``) at once,
    on reading it. Only for when no other notice can overwrite the guard's meanwhile."""
    tab.send(lab.controls.inputs["noise"], 0, prop=mark)
    wait_for(lambda: repr(mark) in lab.controls.message, what=f"the server to read {mark}")


def landed(lab: Lab, tab: Tab, value: int, wait_for: Wait) -> None:
    """Wait until the server has read all ``tab`` sent so far, through a last value for a
    control that nothing acts on until its Run (the Experiments tab's seeds): viser sets a
    control's value on reading its message, in the order a tab sent them."""
    seeds = lab.controls.experiments.seeds
    tab.send(seeds, value)
    wait_for(lambda: seeds.value == value, what=f"the server to read seeds = {value}")


def state(lab: Lab) -> dict[str, Any]:
    """What must not change: the config and the learning state (minus time's own progress)."""
    session = lab.session
    return {
        "config": session.config.model_dump(),
        "world": lab.sim.layout.world_version,
        "rules": [c.rule for c in session.config.robot_controllers()],
    }


def test_every_control_refuses_bad_values_and_the_session_runs_on(
    lab: Lab, tabs: tuple[Tab, Tab], wait_for: Wait
) -> None:
    tab, _ = tabs
    wait_for(lambda: lab.session.time > 1.0, what="the lab runs")
    before = state(lab)
    controls = lab.controls
    numbers = ["seed", "robots", "noise", "eps_c", "eps_a", "regularization", "eps_c_log10"]
    numbers += ["eps_a_log10", "regularization_log10", "update_clip", "init_scale"]
    choices = ["speed", "scene", "rule", "rule_target", "sensors"]
    boxes = {id(box.handle): box for box in controls.parts.boxes}  # read after a pause
    refused = 0
    for name in numbers:
        box = boxes.get(id(controls.inputs[name]))
        for bad in BAD_NUMBERS:
            controls.message = ""
            tab.send(controls.inputs[name], bad)
            wait_for(lambda: controls.message != "", timeout=5.0, what=f"{name} = {bad!r} refused")
            if box is not None:  # one message per value: nothing left to read in the box
                wait_for(lambda b=box: b.typed is None, timeout=5.0, what=f"{name} read")
            refused += 1
    for name in choices:
        for bad in BAD_CHOICES:
            controls.message = ""
            tab.send(controls.inputs[name], bad)
            wait_for(lambda: controls.message != "", timeout=5.0, what=f"{name} = {bad!r} refused")
            refused += 1
    for name in ("camera", "follow_distance", "robot_shown"):
        handle = getattr(controls, name)
        tab.send(handle, [1, 2])
        tab.send(handle, "x", prop="no_such_property")
        tab.send(handle, 5, prop="update_cb")  # the handle's own state: never from a client
    assert refused == len(numbers) * len(BAD_NUMBERS) + len(choices) * len(BAD_CHOICES)
    read_up_to_here(lab, tab, "end_of_the_bad_values", wait_for)
    for name in ("camera", "follow_distance", "robot_shown"):  # their callbacks survived
        assert isinstance(getattr(controls, name)._impl.update_cb, list)
    commands_applied(lab, wait_for)  # whatever the refusals queued has run
    assert state(lab) == before
    config = lab.session.config
    wait_for(lambda: controls.inputs["noise"].value == config.sensors.noise, what="noise back")
    eps_c, seed = shown_number(config.controller.eps_c), shown_number(config.seed)
    wait_for(lambda: controls.inputs["eps_c"].value == eps_c, what="eps_c back")
    wait_for(lambda: controls.inputs["seed"].value == seed, what="seed back")
    wait_for(lambda: controls.inputs["scene"].value == config.scene, what="scene back")
    wait_for(lambda: controls.inputs["speed"].value == "1x", what="speed back")
    wait_for(lambda: controls.inputs["rule_target"].value == "all robots", what="target back")
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="the session runs on")
    assert np.isfinite(lab.session.arrays.C).all()
    assert lab.sim.error is None


def test_rapid_repeats_and_two_tabs_at_once_end_in_one_consistent_value(
    lab: Lab, tabs: tuple[Tab, Tab], wait_for: Wait
) -> None:
    first, second = tabs
    noise = lab.controls.inputs["noise"]
    push = lab.controls.inputs["push"]
    senders = [
        threading.Thread(target=lambda t=tab, v=value: [t.send(noise, v) for _ in range(100)])
        for tab, value in ((first, 0.02), (second, 0.07))
    ]
    for sender in senders:
        sender.start()
    for _ in range(50):
        first.send(push, True)  # fifty pushes in a burst
    for sender in senders:
        sender.join()
    landed(lab, first, 3, wait_for)
    landed(lab, second, 4, wait_for)
    commands_applied(lab, wait_for)
    wait_for(lambda: lab.session.config.sensors.noise in (0.02, 0.07), what="one of the two")
    wait_for(lambda: noise.value == lab.session.config.sensors.noise,
             what="the control shows the session's value")  # fmt: skip
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="the session runs on")
    assert first.received > 0 and second.received > 0
    assert lab.sim.error is None


def edge_texts(box: Any) -> tuple[list[str], list[str]]:
    """What a number box must take (its field's ends, or just inside an open end) and must
    refuse (just outside each end), as typed; from the box's pydantic field bounds."""
    bounds, whole = box.bounds, box.whole
    inside, outside = [], []
    ends = ((bounds.low, bounds.low_inclusive, 1), (bounds.high, bounds.high_inclusive, -1))
    for end, inclusive, step in ends:
        if not math.isfinite(end):
            continue
        if whole:
            first = int(end) if inclusive else int(end) + step  # exact beyond 2**53
            inside.append(str(first))
            outside.append(str(first - step))
        else:
            nudge = max(abs(end), 1.0) * 1e-9
            inside.append(repr(end if inclusive else end + step * nudge))
            outside.append(repr(end - step * nudge if inclusive else end))
    return inside, outside


def test_every_number_box_takes_exactly_its_field_s_range(
    lab: Lab, tabs: tuple[Tab, Tab], wait_for: Wait
) -> None:
    """Each number box of the lab, the seed and every rule's own, typed at both ends of its
    pydantic field's range and just beyond them: the ends reach the session (the seed: Reset
    then uses it), the rest is refused with one message quoting what was typed, and the box
    shows the session's value again. (The Seed box once refused 0 and 16: it read the Robots
    slider's bounds.)"""
    from letitroll.core.controllers.registry import RULE_NAMES, controller_config

    tab, _ = tabs
    controls = lab.controls
    notes: list[str] = []
    note = controls.note
    controls.note = lambda message, kind="error": (notes.append(message), note(message, kind))

    def session_value(box: Any) -> Any:
        config = lab.sim.frame.config
        return config.seed if box.field == "seed" else getattr(config.controller, box.field)

    checked = 0
    try:
        for rule in RULE_NAMES:
            lab.sim.submit(lambda s, r=rule: s.set_controller(r), "rule switch")
            wait_for(lambda r=rule: controls.controller.shown[1] == r, 30, f"{rule}'s boxes")
            boxes = list(controls.parts.boxes)
            assert "seed" in [box.field for box in boxes] and len(boxes) > 1
            cases = {}
            for box in boxes:
                inside, outside = edge_texts(box)
                cases[box.field] = [(t, True) for t in inside] + [(t, False) for t in outside]
            for k in range(max(len(texts) for texts in cases.values())):
                # from the rule's defaults each time: bounds between fields (InvertMotorNStep's
                # steps < buffersize) are the session's to check, not the box's
                lab.sim.submit(lambda s, r=rule: s.set_controller(r), "defaults")
                wait_for(lambda r=rule: lab.sim.frame.config.controller == controller_config(r),
                         30, f"{rule}'s defaults")  # fmt: skip
                notes.clear()
                sent = [(box, *cases[box.field][k]) for box in boxes if k < len(cases[box.field])]
                for box, text, _ in sent:  # every box at once: each is read on its own
                    tab.send(box.handle, text)
                for box, text, good in sent:
                    what = f"{box.handle.label} = {text}"
                    refused = f"{box.handle.label}: refused ({text} "
                    if good:
                        wait_for(lambda b=box, t=text: session_value(b) == b.parse(t)
                                 or (b.field == "seed" and b.typed is None and b.value == t),
                                 20, f"{what} taken")  # fmt: skip
                    else:
                        wait_for(lambda r=refused: any(n.startswith(r) for n in notes), 20,
                                 f"{what} refused")  # fmt: skip
                        wait_for(lambda b=box: b.value == shown_number(session_value(b)), 20,
                                 f"{what}: the box shows the session's value again")  # fmt: skip
                    assert good != any(n.startswith(refused) for n in notes), what
                    checked += 1
        seed = next(box for box in controls.parts.boxes if box.field == "seed")
        tab.send(seed.handle, str(2**63 - 1))
        wait_for(lambda: seed.typed is None, 20, "the highest seed read")
        tab.send(controls.inputs["reset"], True)
        wait_for(lambda: lab.sim.frame.config.seed == 2**63 - 1, 30, "Reset with the highest seed")
    finally:
        controls.note = note
    assert checked > 40
    assert lab.sim.error is None


def test_a_typed_seed_stays_for_reset_when_another_value_is_refused(
    lab: Lab, wait_for: Wait
) -> None:
    """A seed typed and taken stays in its box, for Reset, when another box's value is refused
    after it. (A refusal re-showed every control's session value, the taken seed with them:
    found when this module's tests were first run one by one.)"""
    tab = Tab(lab)
    try:
        boxes = {box.field: box for box in lab.controls.parts.boxes}
        seed, rate = boxes["seed"], boxes["eps_c"]
        tab.send(seed.handle, "0")
        wait_for(lambda: seed.typed is None and seed.value == "0", 20, "the seed taken")
        lab.controls.message = ""
        tab.send(rate.handle, "-1")  # below eps_C's range
        wait_for(lambda: "refused" in lab.controls.message, 20, "eps_C = -1 refused")
        synced = lab.published_frames + 3 * PLOT_EVERY  # the controls sync every PLOT_EVERY
        wait_for(lambda: lab.published_frames > synced, 20, "three syncs of the controls since")
        assert seed.value == "0"
        tab.send(lab.controls.inputs["reset"], True)
        wait_for(lambda: lab.sim.frame.config.seed == 0, 30, "Reset with the typed seed")
    finally:
        tab.close()


def test_a_value_typed_as_the_session_s_changes_is_read_however_late_viser_s_pool_runs(
    lab: Lab, wait_for: Wait, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A box's value changes in the session (the rule's defaults again) and a person types
    into it at once, while viser's thread pool starts every callback 0.7 s late, as a loaded
    machine may: what was typed is read and refused, not overwritten by the session's value
    first. (With the box's callback on the pool, the 2 was lost: no refusal came.)"""
    from letitroll.core.controllers.registry import controller_config

    pool = getattr(lab.server.gui, "_thread_executor", None)  # viser's; private, so checked
    if pool is None or not callable(getattr(pool, "submit", None)):
        pytest.skip("viser's GUI thread pool has another shape: nothing to hold back")
    tab = Tab(lab)
    notes: list[str] = []
    note = lab.controls.note
    monkeypatch.setattr(
        lab.controls,
        "note",
        lambda message, kind="error": (notes.append(message), note(message, kind)),
    )
    try:
        lab.sim.submit(lambda s: s.set_controller("invertmotornstep"), "rule switch")
        wait_for(lambda: lab.controls.controller.shown[1] == "invertmotornstep", 30, "its boxes")
        box = next(b for b in lab.controls.parts.boxes if b.field == "buffersize")
        tab.send(box.handle, "1000")
        wait_for(lambda: lab.sim.frame.config.controller.buffersize == 1000, 20, "1000 taken")
        wait_for(lambda: box.value == "1000" and box.typed is None, 20, "the box showing 1000")
        submit = pool.submit

        def late(function: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
            def later() -> Any:
                time.sleep(0.7)  # longer than the lab's SYNC_QUIET_S
                return function(*args, **kwargs)

            return submit(later)

        monkeypatch.setattr(pool, "submit", late)
        defaults = controller_config("invertmotornstep")
        lab.sim.submit(lambda s: s.set_controller("invertmotornstep"), "defaults")
        wait_for(lambda: lab.sim.frame.config.controller == defaults, 30, "the defaults")
        notes.clear()
        tab.send(box.handle, "2")  # below buffersize's range
        refused = f"{box.handle.label}: refused (2 "
        wait_for(lambda: any(n.startswith(refused) for n in notes), 20, "buffersize = 2 refused")
    finally:
        tab.close()
