"""The Experiments tab: pick a claim of the paper, set its settings, Run: its seeds run in the
background, each beside its frozen twin, and the answer forms live (a point per seed as it
ends, the judge's thresholds, LpzRobots' stored value, then the report's verdict).

The run lives on the server (experiments/live_claim.py's LiveRun in one ExperimentSlot), and a
small thread copies what changed into the tab's handles, which viser shares: a page reload or
a second viewer sees the same progress. A seed opens in the 3D view as the live session
rebuilt from that seed's settings (loaded through the simulation thread, like a snapshot).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import viser
from viser import uplot

from ..core.config import ROBOT_PRESET_NAMES, SENSOR_KINDS
from ..core.controllers.registry import RULE_NAMES, controller_config
from ..core.session.session import Session
from ..experiments.live_claim import (
    CLAIMS,
    LIVE_CLAIMS,
    ExperimentSlot,
    LiveClaim,
    LiveRun,
    LiveSettings,
    SeedRunner,
    command,
    planned,
    run_seed,
    series,
)
from ..experiments.live_claim_files import KeptError, folder_zip, loaded_run
from .controls_common import PanelParts, refusing
from .plots import colour

REFRESH_S = 0.25  # how often the tab copies the run's state into its handles
OWN = "the experiment's own"
NONE_YET: str = "(none yet)"
HUES = (0.6, 0.02)  # the first experiment blue, the second red
HIDDEN_X = -1.0  # the chart's one starting point sits left of its range (viser 1.1 needs one)


def _bounds(name: str) -> tuple[float, float]:
    info = LiveSettings.model_fields[name]
    low = next(m.ge for m in info.metadata if hasattr(m, "ge"))
    high = next(m.le for m in info.metadata if hasattr(m, "le"))
    return float(low), float(high)


def points_series(label: str, hue: float, hollow: bool) -> uplot.Series:
    """A series drawn as points only (its line dashed to nothing), filled or hollow."""
    stroke = colour(hue)
    points = uplot.Series(label=label, stroke=stroke, width=1.0, scale="y")
    points["dash"] = (0.0, 10_000.0)
    points["points"] = {"show": True, "size": 10.0, "width": 2.0, "stroke": stroke,
                        "fill": "#fff" if hollow else stroke}  # fmt: skip
    return points


def level_series(label: str, stroke: str, dash: tuple[float, float]) -> uplot.Series:
    line = uplot.Series(label=label, stroke=stroke, width=1.5, scale="y")
    line["dash"], line["points"] = dash, {"show": False}
    return line


def chart_series(claim: LiveClaim) -> tuple[uplot.Series, ...]:
    """x (seed), learner and twin of each experiment, each threshold, LpzRobots' band."""
    made = [uplot.Series(label="seed")]
    for k, key in enumerate(claim.experiments):
        made.append(points_series(f"{key} learner", HUES[k], hollow=False))
        made.append(points_series(f"{key} frozen twin", HUES[k], hollow=True))
    made += [level_series(f"judge: {name}", "#555", (6.0, 4.0)) for name, _ in claim.thresholds]
    if claim.lpz is not None:
        what, low, high = claim.lpz
        if low == high:
            made.append(level_series(what, "rgb(230,140,0)", (2.0, 3.0)))
        else:
            made.append(level_series(f"{what}: low", "rgb(230,140,0)", (2.0, 3.0)))
            made.append(level_series("LpzRobots: high", "rgb(230,140,0)", (2.0, 3.0)))
    return tuple(made)


def chart_data(run: LiveRun | None, claim: LiveClaim) -> tuple[np.ndarray, ...]:
    """The chart's columns: the finished seeds' measures, the levels at each of them."""
    seeds, columns = series(run.points if run is not None else [], claim)
    if not len(seeds):  # one hidden point: viser 1.1 draws no chart made without one
        seeds = np.array([HIDDEN_X])
        columns = [np.zeros(1) for _ in claim.experiments for _ in (0, 1)]
    levels = [value for _, value in claim.thresholds]
    if claim.lpz is not None:
        low, high = claim.lpz[1:]
        levels += [low] if low == high else [low, high]
    columns += [np.full(len(seeds), level) for level in levels]
    return (seeds, *columns)


def y_range(data: tuple[np.ndarray, ...]) -> tuple[float, float]:
    """The y range the chart shows, set here: a NaN (a measure a seed has not) would spoil
    uPlot's own; every point, threshold and LpzRobots' band stays inside."""
    values = np.concatenate([np.asarray(column, dtype=float) for column in data[1:]])
    finite = values[np.isfinite(values)]
    if not len(finite):
        return 0.0, 1.0
    low, high = float(finite.min()), float(finite.max())
    pad = 0.08 * (high - low) if high > low else max(abs(high) * 0.1, 0.5)
    return min(low - pad, 0.0) if low >= 0 else low - pad, high + pad


def progress_words(run: LiveRun) -> str:
    """'running: seed 2 of 5, 40 %, about 35 s left' and the like."""
    done = sum(1 for _ in run.points)
    if run.state == "running":
        left = run.time_left()
        when = "" if left is None else f", about {left:.0f} s left"
        return (
            f"**running** {run.claim.label}: {done} of {run.settings.seeds} seeds done, "
            f"{100 * run.fraction:.0f} %{when}"
        )
    if run.state == "stopped":
        return f"**stopped** after {done} of {run.settings.seeds} seeds"
    if run.state == "loaded":
        return f"**loaded** a kept experiment: {done} seeds"
    return f"**done**: {done} of {run.settings.seeds} seeds"


def verdict_words(run: LiveRun | None) -> str:
    if run is None or run.verdict is None:
        return "Verdict: not yet" if run is None or run.running else "Verdict: none (no seed ended)"
    v = run.verdict
    said = f"**Verdict: {v.verdict}** ({v.text}). {v.compared_what}: {v.compared.words()}."
    return said if v.numbers in v.text else f"{said}  \nThe report's judge measured: {v.numbers}"


class ExperimentsTab:
    """The tab's controls over the server's one experiment slot."""

    def __init__(
        self, parts: PanelParts, server: viser.ViserServer, note: Callable[..., None]
    ) -> None:
        gui, self.sim, self.server, self.note = parts.gui, parts.sim, server, note
        self.slot = ExperimentSlot()
        self.seed_runner: SeedRunner = run_seed  # what runs one seed (tests hold one back)
        self._shown = (-1, -1)  # (id of the run, its version) last copied into the handles
        gui.add_markdown(
            "Run one of the paper's experiments here: its seeds, each beside its **frozen "
            "twin** (the same sphere with learning off), run in the background while the "
            "session goes on; each seed's measure appears as it ends, then the report's verdict."
        )
        labels = tuple(claim.label for claim in LIVE_CLAIMS)
        self.claim = gui.add_dropdown("Claim", labels, initial_value=labels[0])
        self.sentence = gui.add_markdown("")
        defaults = LiveSettings()
        self.seeds = gui.add_number(
            "Seeds", defaults.seeds, min=int(_bounds("seeds")[0]), max=int(_bounds("seeds")[1]),
            step=1, hint=LiveSettings.model_fields["seeds"].description,
        )  # fmt: skip
        low, high = _bounds("seconds")
        self.seconds = gui.add_number(
            "Seconds per seed", defaults.seconds, min=low, max=high, step=1.0,
            hint=LiveSettings.model_fields["seconds"].description,
        )  # fmt: skip
        self.robot = gui.add_dropdown("Robot (era)", ROBOT_PRESET_NAMES, initial_value="lpzrobots")
        self.rule = gui.add_dropdown("Rule", RULE_NAMES, initial_value=defaults.rule)
        self.rates = {}
        for name, label in (("eps_c", "eps_C"), ("eps_a", "eps_A")):
            low, high = _bounds(name)
            value = getattr(controller_config(defaults.rule), name)
            self.rates[name] = gui.add_number(
                label, value, min=low, max=high, step=0.001,
                hint=LiveSettings.model_fields[name].description,
            )  # fmt: skip
        low, high = _bounds("noise")
        self.noise_default = 0.04
        self.noise = gui.add_number(
            "Sensor noise", self.noise_default, min=low, max=high, step=0.001,
            hint=LiveSettings.model_fields["noise"].description,
        )  # fmt: skip
        self.sensors = gui.add_dropdown("Sensors", (OWN, *SENSOR_KINDS), initial_value=OWN)
        self.run_button = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY)
        self.stop_button = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP, disabled=True)
        self.progress_bar = gui.add_progress_bar(0.0)
        self.progress = gui.add_markdown("No experiment yet.")
        first = LIVE_CLAIMS[0]
        data = chart_data(None, first)
        self.chart = gui.add_uplot(
            data, chart_series(first), title=self._title(first), scales=self._scales(5, data),
            aspect=1.6,
        )  # fmt: skip
        self.verdict = gui.add_markdown(verdict_words(None))
        self.log = gui.add_markdown("")
        none_yet: tuple[str, ...] = (NONE_YET,)  # a str, so the dropdown takes any seed's name
        self.watch = gui.add_dropdown("Seed to watch", none_yet)
        self.open_seed = gui.add_button("Open in the 3D view", icon=viser.Icon.EYE)
        self.download = gui.add_button("Download (zip)", icon=viser.Icon.DOWNLOAD, disabled=True)
        self.upload = gui.add_upload_button(
            "Load a kept experiment", icon=viser.Icon.UPLOAD, mime_type="*/*",
            hint="A zip this tab downloaded (or its summary.json)",
        )  # fmt: skip
        self.command = gui.add_markdown("")
        self._chart_claim = first.key
        self.claim.on_update(refusing("claim", lambda e: self._show_claim(), note))
        self.rule.on_update(refusing("rule", lambda e: self._rule_defaults(), note))
        self.run_button.on_click(refusing("run", lambda e: self._run(), note))
        self.stop_button.on_click(refusing("stop", lambda e: self._stop(), note))
        self.open_seed.on_click(refusing("open seed", lambda e: self._open_seed(), note))
        self.download.on_click(refusing("download", self._download, note))
        self.upload.on_upload(refusing("load", self._uploaded, note))
        parts.inputs |= {"experiment_claim": self.claim, "experiment_run": self.run_button}
        self._show_claim()
        self._refresher = threading.Thread(target=self._refresh_loop, name="letitroll-exp-tab")
        self._refresher.daemon = True
        self._refresher.start()

    # ------------------------------------------------------------ reading
    def selected_claim(self) -> LiveClaim:
        return next(c for c in LIVE_CLAIMS if c.label == self.claim.value)

    def settings(self) -> LiveSettings:
        """The settings the controls show; a rate equal to the rule's own counts as unset."""
        rule = controller_config(str(self.rule.value))
        rates = {}
        for name, handle in self.rates.items():
            own = getattr(rule, name, None)
            rates[name] = None if own is None or float(handle.value) == own else handle.value
        sensors = None if self.sensors.value == OWN else self.sensors.value
        noise = None if float(self.noise.value) == self.noise_default else self.noise.value
        return LiveSettings.model_validate(
            {"seeds": self.seeds.value, "seconds": self.seconds.value, "robot": self.robot.value,
             "rule": self.rule.value, "noise": noise, "sensors": sensors, **rates}
        )  # fmt: skip

    # ------------------------------------------------------------ actions
    def _show_claim(self) -> None:
        claim = self.selected_claim()
        self.sentence.content = f"*Paper:* {claim.sentence}"
        one = len(claim.experiments) == 1
        self.sensors.disabled = not one
        if not one:
            self.sensors.value = OWN
        run = self.slot.run
        if run is None or not run.running:
            self.command.content = (
                f"Same from the command line: `{command(claim, self.settings())}`"
            )

    def _rule_defaults(self) -> None:
        rule = controller_config(str(self.rule.value))
        for name, handle in self.rates.items():
            own = getattr(rule, name, None)
            handle.disabled = own is None
            if own is not None:
                handle.value = own

    def _run(self) -> None:
        claim = self.selected_claim()
        run = self.slot.start(LiveRun(claim, self.settings(), self.seed_runner))
        self.command.content = f"Same from the command line: `{command(claim, run.settings)}`"
        self._copy(run)

    def _stop(self) -> None:
        run = self.slot.run
        if run is None or not run.running:
            raise ValueError("no experiment is running")
        run.stop()

    def _watch_choices(self, run: LiveRun) -> tuple[str, ...]:
        done = [p.seed for p in run.points if p.error is None]
        keys = run.claim.experiments
        return tuple(
            f"seed {seed}, {key}, {role}" for seed in done for key in keys
            for role in ("learner", "frozen twin")
        ) or (NONE_YET,)  # fmt: skip

    def _open_seed(self) -> None:
        """Rebuild the live session from the chosen seed's settings, at its start."""
        run, chosen = self.slot.run, str(self.watch.value)
        if run is None or not chosen.startswith("seed "):
            raise ValueError("no finished seed to open yet")
        seed_text, key, role = (part.strip() for part in chosen.split(","))
        seed = int(seed_text.removeprefix("seed "))
        runs = planned(run.claim, run.settings)
        index = run.claim.experiments.index(key) + (
            len(run.claim.experiments) if role != "learner" else 0
        )
        snapshot = Session(runs[index].config(seed)).snapshot()
        self.sim.load_snapshot(snapshot, f"{chosen} of {run.claim.key}")

    def _download(self, event: viser.GuiEvent) -> None:
        run = self.slot.run
        if run is None or run.running or event.client is None:
            raise ValueError("no finished experiment to download")
        name = f"letitroll-{run.claim.key}-{run.settings.seeds}seeds"
        event.client.send_file_download(f"{name}.zip", folder_zip(run, name), save_immediately=True)

    def _uploaded(self, event: viser.GuiEvent) -> None:
        upload = event.target.value
        if self.slot.run is not None and self.slot.run.running:
            raise ValueError("an experiment is running; Stop it first")
        try:
            run = loaded_run(upload.content)
        except KeptError as error:
            self.note(f"{upload.name}: {error}")
            return
        self.slot.run = run
        self.claim.value = run.claim.label
        self.note(f"loaded {upload.name}: {run.claim.label}, {len(run.points)} seeds", "info")

    # ------------------------------------------------------------ showing
    def _title(self, claim: LiveClaim) -> str:
        return f"{claim.metric_label} per seed (filled: learner, hollow: frozen twin)"

    def _scales(self, seeds: int, data: tuple[np.ndarray, ...]) -> dict[str, uplot.Scale]:
        return {
            "x": uplot.Scale(time=False, auto=False, range=(-0.5, max(seeds, 1) - 0.5)),
            "y": uplot.Scale(auto=False, range=y_range(data)),
        }

    def _refresh_loop(self) -> None:
        seen_alive = False
        while True:
            alive = self.sim.is_alive()
            seen_alive = seen_alive or alive
            if seen_alive and not alive:
                return  # the lab stopped
            run = self.slot.run
            if run is not None and (id(run), run.version) != self._shown:
                try:
                    self._copy(run)
                except Exception as error:  # a drawing bug must not end the tab's updates
                    print(f"letitroll serve: the Experiments tab: {error}")
            time.sleep(REFRESH_S)

    def _copy(self, run: LiveRun) -> None:
        """Show ``run``'s state in every handle (they are shared by every viewer)."""
        self._shown = (id(run), run.version)
        claim = run.claim
        data = chart_data(run, claim)
        with self.server.atomic():
            if self._chart_claim != claim.key:
                self._chart_claim = claim.key
                self.chart.title = self._title(claim)
                self.chart.series = chart_series(claim)
            self.chart.scales = self._scales(run.settings.seeds, data)
            self.chart.data = data
        self.progress_bar.value = 100.0 * run.fraction
        self.progress_bar.animated = run.running
        self.progress.content = progress_words(run)
        self.verdict.content = verdict_words(run)
        self.log.content = "  \n".join(run.lines[-12:])
        self.run_button.disabled = run.running
        self.stop_button.disabled = not run.running
        self.download.disabled = run.running or not run.points
        choices = self._watch_choices(run)
        if tuple(self.watch.options) != choices:
            self.watch.options = choices
        if not run.running:
            self.command.content = f"Same from the command line: `{command(claim, run.settings)}`"


def add_experiments_tab(
    tabs: viser.GuiTabGroupHandle, parts: PanelParts, server: viser.ViserServer, note
) -> ExperimentsTab:
    """The Experiments tab in ``tabs`` (the one line app/gui.py adds it with)."""
    with tabs.add_tab("Experiments", viser.Icon.FLASK):
        return ExperimentsTab(parts, server, note)


__all__ = ["CLAIMS", "ExperimentsTab", "add_experiments_tab"]
