"""The paper's experiments, each declared once: its world, settings, claim, figures and judge.

Adding an experiment is one more ``Experiment(...)`` in ``EXPERIMENTS``; running it
(reproduce.py) and reporting it (report.py) read everything from here.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from core.config import SensorKind, SessionConfig, merged_settings
from core.controllers.registry import controller_config
from core.experiments.figures import (
    draw_basin,
    draw_corridor,
    draw_feedback,
    draw_hills,
    draw_trajectories,
)
from core.experiments.judges import (
    judge_basin_circling,
    judge_fewer_laps_than,
    judge_laps_in_a_row,
    judge_straight_and_curvy,
    judge_straighter_than,
    judge_wells_escaped,
)
from core.experiments.results import CaseResult, Outcome, Results, Verdict

Judge = Callable[[list[CaseResult], Results], Verdict]  # (its runs, every run) -> verdict
Draw = Callable[[Path, Outcome], None]  # draws one figure file


class Experiment(BaseModel):
    """One experiment of the paper: world, sensors, duration, settings, claim, judge, figures."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    key: str
    figure: str
    title: str
    scene: str
    sensors: SensorKind
    seconds: float = Field(gt=0)
    quick_seconds: float = Field(gt=0)
    claim: str
    settings: dict[str, Any] = Field(
        default_factory=dict, description="SessionConfig values on top of the defaults."
    )
    tried: str = Field(
        default="", description="What else was tried for this claim, and what it gave."
    )
    judge: Judge = Field(description="Module-level (or partial of one): workers unpickle it.")
    figures: tuple[tuple[str, Draw], ...] = Field(
        default=(),
        description="(file name, draw function) of each figure shown beside the verdict.",
    )

    def duration(self, quick: bool) -> float:
        """Simulated seconds per seed: short runs for a quick smoke test."""
        return self.quick_seconds if quick else self.seconds

    def config(self, seed: int, controller: BaseModel | None = None) -> SessionConfig:
        """The session config of this experiment for ``seed``; a ``controller`` given replaces
        the experiment's own controller settings (the whole study with another rule)."""
        base = SessionConfig.model_validate({"scene": self.scene, "seed": seed}).model_dump()
        base["sensors"]["kind"] = self.sensors
        settings = dict(self.settings)
        if controller is not None:
            settings["controller"] = controller.model_dump()
            base["controller"] = controller.model_dump()
        return SessionConfig.model_validate(merged_settings(base, settings))


# The authors' controller InvertMotorNStep with its stock parameters (set B) and with those of
# their 2006 sphere simulation (set A), as whole controller settings.
SET_A: dict[str, Any] = controller_config("invertmotornstep", "set_a").model_dump()
SET_B: dict[str, Any] = controller_config("invertmotornstep", "set_b").model_dump()
# Fig. 5 as it stands is a claim about the authors' sphere, which ran InvertMotorNStep: the
# corridor runs it with set B (the parameter study in the report shows the other settings).
CORRIDOR_SETTINGS: dict[str, Any] = {"controller": SET_B}
FREE_SPACE_SETTINGS: dict[str, Any] = {}  # the defaults

EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment(
        key="free_axis",
        figure="Fig. 2",
        title="Free space, axis sensors",
        scene="plane",
        sensors="axis",
        seconds=200 * 60.0,
        quick_seconds=90.0,
        claim="Rolling emerges from 'do nothing, know nothing'; the trajectories show passages "
        "of straight rolling as well as curvy behaviour.",
        tried="With the physics moved to the authors' sphere (shell 1.0, solid inertia, one "
        "friction 0.64, soft contacts, yaw damping): update clip 0.002 raced at 5 d/s with hops of "
        "0.3; 0.005 and 0.01 settle at 1.5 to 2.3 d/s; servo force limits 100 / 50 / 30 still let "
        "single seeds race for 10 s at 6 d/s in the first minutes, 20 does not; drag 0.05 / 0.15 "
        "slows everything and costs the corridor. The old calibration (rolling friction 0.015, "
        "drag 0.1, shell 0.3) needed eps_A 0.5 to keep rolling; the defaults now do.",
        settings=FREE_SPACE_SETTINGS,
        judge=judge_straight_and_curvy,
        figures=(
            ("fig2_free_axis.png", draw_trajectories),
            ("feedback_free_axis.png", draw_feedback),
        ),
    ),
    Experiment(
        key="basin_axis",
        figure="Fig. 3",
        title="Basin, axis sensors",
        scene="basin",
        sensors="axis",
        seconds=4 * 60.0,
        quick_seconds=90.0,
        claim="After noise-driven random movement the sphere starts rolling, first crossing "
        "the bottom of the basin, later repeatedly circling at a roughly constant height.",
        tried="Before the physics moved to the authors' sphere: eps_C 0.1 / 0.03 with eps_A 0.1 / "
        "0.03, regularization 1e-3 / 3e-3, controller at 100 / 50 / 25 Hz; circling share 0.18 "
        "(defaults), 0.50 (eps_C 0.03). Now, with eps_C 0.03, the sphere crosses the bottom in "
        "every seed but circles less (see the measurement).",
        settings={"controller": {"eps_c": 0.03}},
        judge=judge_basin_circling,
        figures=(("fig3_basin.png", draw_basin),),
    ),
    Experiment(
        key="free_ir",
        figure="Fig. 4",
        title="Free space, IR sensors",
        scene="plane",
        sensors="ir",
        seconds=60 * 60.0,
        quick_seconds=90.0,
        claim="Rolling emerges with IR sensors too; the sphere rolls straighter than with "
        "axis sensors.",
        tried="The IR sphere dithered in free space because the plane was 200 x 200: a finite "
        "MuJoCo plane stops rays beyond its size, so past x or y = 100 every ray read 0; the floor "
        "is infinite now. Coloured low noise (0.012, correlation 0.95) gave 0.75, a servo gain of "
        "200 over 100 gave 0.82 over 0.66 (4 seeds, 20 min). The Fig. 4 study below compares "
        "both controllers.",
        settings=FREE_SPACE_SETTINGS,
        judge=partial(judge_straighter_than, other="free_axis"),
        figures=(("fig4_free_ir.png", draw_trajectories),),
    ),
    Experiment(
        key="corridor_axis",
        figure="Fig. 5 (top)",
        title="Circular corridor, axis sensors",
        scene="corridor",
        sensors="axis",
        seconds=20 * 60.0,
        quick_seconds=90.0,
        claim="With axis sensors the sphere is much less successful at going round.",
        tried="The paper's rule (homeokinetic) goes round less: longest runs 3.8 (axis) against "
        "2.1 (IR) over 10 seeds, and its IR sphere keeps crossing the corridor. The study "
        "below runs both rules and five InvertMotorNStep settings, as LpzRobots did.",
        settings=CORRIDOR_SETTINGS,
        judge=partial(judge_fewer_laps_than, other="corridor_ir"),
        figures=(("fig5_corridor.png", partial(draw_corridor, other="corridor_ir")),),
    ),
    Experiment(
        key="corridor_ir",
        figure="Fig. 5 (bottom)",
        title="Circular corridor, IR sensors",
        scene="corridor",
        sensors="ir",
        seconds=20 * 60.0,
        quick_seconds=90.0,
        claim="With IR sensors the sphere follows the corridor, passing several rounds in a "
        "row smoothly.",
        tried="See the Fig. 5 parameter study below: with InvertMotorNStep set B, epsA 0.005 or "
        "steps 2 the IR sphere goes round 6 to 7 laps in a row against 2 for axis sensors; set A "
        "and adapted epsC 0.01 flip it, as they do in LpzRobots.",
        settings=CORRIDOR_SETTINGS,
        judge=judge_laps_in_a_row,
    ),
    Experiment(
        key="hills_axis",
        figure="Abstract",
        title="Hilly landscape, axis sensors",
        scene="hills",
        sensors="axis",
        seconds=10 * 60.0,
        quick_seconds=90.0,
        claim="In a hilly landscape the sphere is capable of maneuvering out of the wells.",
        tried="Wells 0.7 deep from saddle to bottom (slopes up to 12 degrees) held the sphere "
        "for minutes; at 0.4 deep (7 degrees, what the masses can climb) it travels between wells.",
        judge=judge_wells_escaped,
        figures=(("hills.png", draw_hills),),
    ),
)
