"""The paper's experiments, each declared once: its world, settings, claim, figures and judge.

Adding an experiment is one more ``headline(Case(...), ...)`` in ``EXPERIMENTS``: its name,
figure, title, world and sensors as one row, then its duration, claim, judge and figures; the
headline settings and the quick run's length come from ``headline``. Running it (reproduce.py)
and reporting it (report.py) read everything from here.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple

from pydantic import BaseModel, ConfigDict, Field

from ..core.config import SensorKind, SessionConfig, merged_settings
from ..core.controllers.registry import controller_config
from .figures import draw_basin, draw_corridor, draw_feedback, draw_hills, draw_trajectories
from .judges import (
    judge_basin_circling,
    judge_fewer_laps_than,
    judge_laps_in_a_row,
    judge_none,
    judge_straight_and_curvy,
    judge_straighter_than,
    judge_wells_escaped,
)
from .results import CaseResult, Outcome, Results, Verdict

Judge = Callable[[list[CaseResult], Results], Verdict]  # (its runs, every run) -> verdict
Draw = Callable[[Path, Outcome], None]  # draws one figure file


class Case(NamedTuple):
    """What an experiment is called and where it runs: the first row of its declaration."""

    key: str
    figure: str
    title: str
    scene: str
    sensors: SensorKind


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
    own: str = Field(
        default="",
        description="The settings this experiment uses on its own, in words, for its verdict.",
    )
    extra: tuple[tuple[str, dict[str, Any]], ...] = Field(
        default=(),
        description="Named settings of this experiment's own, each run and judged beside the "
        "headline (HEADLINE_SETTINGS) as an extra row: (name, SessionConfig values).",
    )
    judge: Judge = Field(description="Module-level (or partial of one): workers unpickle it.")
    figures: tuple[tuple[str, Draw], ...] = Field(
        default=(),
        description="(file name, draw function) of each figure shown beside the verdict.",
    )

    @classmethod
    def of(cls, case: Case, **fields: Any) -> Experiment:
        """The experiment ``case`` with the rest of its fields (validated here, at import)."""
        return cls(**case._asdict(), **fields)

    def duration(self, quick: bool) -> float:
        """Simulated seconds per seed: short runs for a quick smoke test."""
        return self.quick_seconds if quick else self.seconds

    def config(self, seed: int, controller: BaseModel | None = None) -> SessionConfig:
        """The session config of this experiment for ``seed``; a ``controller`` given replaces
        the experiment's own controller settings (the whole study with another rule)."""
        settings = dict(self.settings)
        start = {"scene": self.scene, "seed": seed}
        if "robot_preset" in settings:  # the era's robot under the defaults, not over them
            start["robot_preset"] = settings["robot_preset"]
        base = SessionConfig.model_validate(start).model_dump()
        base["sensors"]["kind"] = self.sensors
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
# The one parameter set of every claim's headline verdict, stated once: the defaults, i.e. the
# paper's rule at HomeokineticConfig's rates (eps_C 0.03, eps_A 0.1, lambda 0.001, updates of
# C and H clipped to 0.01) with SensorConfig's noise. What an experiment was tuned to on its
# own runs beside it as a named extra row (``Experiment.extra``), never in its place.
HEADLINE_SETTINGS: dict[str, Any] = {}
HEADLINE_WORDS = (
    "the paper's rule at its defaults (eps_C 0.03, eps_A 0.1, lambda 0.001, update clip 0.01)"
)
QUICK_SECONDS = 90.0  # simulated seconds per seed of every experiment's quick run


def headline(case: Case, **fields: Any) -> Experiment:
    """The experiment ``case`` judged at HEADLINE_SETTINGS, quick runs QUICK_SECONDS long."""
    return Experiment.of(case, quick_seconds=QUICK_SECONDS, settings=HEADLINE_SETTINGS, **fields)


def comparison(
    case: Case, settings: dict[str, Any], seconds: tuple[float, float], words: str
) -> Experiment:
    """A case that judges no claim (a study's or a comparison's): ``words`` stand as its claim,
    ``seconds`` are its simulated seconds per seed (full run, quick run)."""
    full, quick = seconds
    return Experiment.of(
        case, seconds=full, quick_seconds=quick, claim=words, settings=settings, judge=judge_none
    )


EXPERIMENTS: tuple[Experiment, ...] = (
    headline(
        Case("free_axis", "Fig. 2", "Free space, axis sensors", "plane", "axis"),
        seconds=200 * 60.0,
        claim="Rolling emerges from 'do nothing, know nothing'; the trajectories show passages "
        "of straight rolling as well as curvy behaviour.",
        tried="With the authors' servo and noise the paper's rule rolls straight at 3 to 4 "
        "diameters/s and hardly ever curves (eps_C 0.1 as well: straightness 0.97 over 20 min). "
        "The authors' own sphere is much the same: LpzRobots with InvertMotorNStep set A, 5 seeds "
        "x 200 min on their plane, is straight in {lpz:fig2_study/set_a/axis:straight_share_30s} "
        "of its 30 s stretches and curvy in {lpz:fig2_study/set_a/axis:curvy_share_30s:.3f} "
        "(set B: {lpz:fig2_study/set_b/axis:straight_share_30s} and "
        "{lpz:fig2_study/set_b/axis:curvy_share_30s:.3f}), and InvertMotorNStep set A here gives "
        "0.83 and 0.03: at 30 s neither simulator shows the curvy passages. At the figure's "
        "scale (windows of 1,000 to 5,000 d of path, the judge's) theirs does: set A is "
        "straight in {lpz:fig2_study/set_a/axis:straight_share_figure} of the windows and "
        "curvy in {lpz:fig2_study/set_a/axis:curvy_share_figure}, set B "
        "{lpz:fig2_study/set_b/axis:straight_share_figure} and "
        "{lpz:fig2_study/set_b/axis:curvy_share_figure} (the fig2_study entries of "
        "experiments/lpz_measured.py).",
        judge=judge_straight_and_curvy,
        figures=(
            ("fig2_free_axis.png", draw_trajectories),
            ("feedback_free_axis.png", draw_feedback),
        ),
    ),
    headline(
        Case("basin_axis", "Fig. 3", "Basin, axis sensors", "basin", "axis"),
        seconds=4 * 60.0,
        claim="After noise-driven random movement the sphere starts rolling, first crossing "
        "the bottom of the basin, later repeatedly circling at a roughly constant height.",
        tried="With the authors' servo and noise (5 seeds x 4 min each): eps_C 0.03 (the "
        "default) crossed the bottom in 2/5 seeds and circled 0.09 of the time; 0.1 crossed in "
        "3/5 and circled 0.29; 0.3 crossed in 4/5 and circled 0.29; 0.1 with noise 0.1 circled "
        "0.45 but crossed in 2/5. InvertMotorNStep stays near the bottom (set A circled 0.01, "
        "set B 0.05). Under the older, stiffer servo eps_C 0.03 circled 0.50. Some seeds circle "
        "most of the time, others rock at the bottom: the spread is wide.",
        extra=(("the paper's rule at eps_C 0.1", {"controller": {"eps_c": 0.1}}),),
        judge=judge_basin_circling,
        figures=(("fig3_basin.png", draw_basin),),
    ),
    headline(
        Case("free_ir", "Fig. 4", "Free space, IR sensors", "plane", "ir"),
        seconds=60 * 60.0,
        claim="Rolling emerges with IR sensors too; the sphere rolls straighter than with "
        "axis sensors.",
        tried="IR is not straighter than axis in the authors' simulator either (LpzRobots, 10 "
        "seeds x 20 min: {lpz:fig4_study/set_a/ir:straightness} against "
        "{lpz:fig4_study/set_a/axis:straightness} with set A, "
        "{lpz:fig4_study/set_b/ir:straightness} against "
        "{lpz:fig4_study/set_b/axis:straightness} with set B). With the "
        "paper's rule, eps_C 0.1 rolled IR at straightness 0.53, 0.03 (the default) at 0.80, "
        "0.02 at 0.76, regularization 0.01 or 0.1 at 0.72 / 0.75 (6 seeds x 20 min); rays "
        "starting 0.02 inside the shell, as theirs do, gave 0.80 against 0.76. The Fig. 4 study "
        "below compares both controllers.",
        judge=partial(judge_straighter_than, other="free_axis"),
        figures=(("fig4_free_ir.png", draw_trajectories),),
    ),
    headline(
        Case(
            "corridor_axis", "Fig. 5 (top)", "Circular corridor, axis sensors", "corridor", "axis"
        ),
        seconds=20 * 60.0,
        claim="With axis sensors the sphere is much less successful at going round.",
        tried="The paper's rule (homeokinetic) flips the claim: its axis sphere goes round "
        "longest, 21 laps in a row on average against 6 with IR (10 seeds), though in 3 of the 10 "
        "seeds it does not get round twice. The study below runs both rules and five "
        "InvertMotorNStep settings, as LpzRobots did.",
        extra=(("InvertMotorNStep set B", CORRIDOR_SETTINGS),),
        judge=partial(judge_fewer_laps_than, other="corridor_ir"),
        figures=(("fig5_corridor.png", partial(draw_corridor, other="corridor_ir")),),
    ),
    headline(
        Case("corridor_ir", "Fig. 5 (bottom)", "Circular corridor, IR sensors", "corridor", "ir"),
        seconds=20 * 60.0,
        claim="With IR sensors the sphere follows the corridor, passing several rounds in a "
        "row smoothly.",
        tried="See the Fig. 5 parameter study below: with InvertMotorNStep set B, epsA 0.005 or "
        "steps 2 the IR sphere goes round 10 to 11 laps in a row against 2 to 4 for axis sensors; "
        "set A is even, and adapted epsC 0.01 and rootE 3 flip it, as they do in LpzRobots.",
        extra=(("InvertMotorNStep set B", CORRIDOR_SETTINGS),),
        judge=partial(judge_laps_in_a_row, other="corridor_axis"),
    ),
    headline(
        Case("hills_axis", "Abstract", "Hilly landscape, axis sensors", "hills", "axis"),
        seconds=10 * 60.0,
        claim="In a hilly landscape the sphere is capable of maneuvering out of the wells.",
        tried="Wells 0.7 deep from saddle to bottom (slopes up to 12 degrees) held the sphere "
        "for minutes; at 0.4 deep (7 degrees, what the masses can climb) it travels between wells. "
        "With the authors' servo, seeds left their first well in 2/5 at the default eps_C 0.03, "
        "1/5 at 0.1, 4/5 (5/10 over 10 seeds) at 0.3, and 8/10 at eps_C 0.1 with eps_A 0.02, "
        "which this experiment uses; InvertMotorNStep: set A 0/5, set B 4/5.",
        extra=(
            (
                "the paper's rule at eps_C 0.1, eps_A 0.02",
                {"controller": {"eps_c": 0.1, "eps_a": 0.02}},
            ),
        ),
        judge=judge_wells_escaped,
        figures=(("hills.png", draw_hills),),
    ),
)


def extra_key(key: str, name: str) -> str:
    """The results key of an experiment's extra row ``name``."""
    return f"{key}+{''.join(c if c.isalnum() else '_' for c in name.lower()).strip('_')}"


def extra_experiments(experiment: Experiment) -> list[Experiment]:
    """Each named extra row of ``experiment`` as an experiment of its own (no figures); a
    judge comparing with another experiment compares with that one's row of the same name,
    when it has one."""
    rows = []
    others = {e.key: e for e in EXPERIMENTS}
    for name, settings in experiment.extra:
        judge = experiment.judge
        if isinstance(judge, partial) and "other" in judge.keywords:
            other = others.get(judge.keywords["other"])
            if other is not None and name in dict(other.extra):
                other_key = extra_key(other.key, name)
                judge = partial(judge.func, *judge.args, **{**judge.keywords, "other": other_key})
        rows.append(
            experiment.model_copy(
                update={
                    "key": extra_key(experiment.key, name),
                    "title": f"{experiment.title}, {name}",
                    "settings": settings,
                    "extra": (),
                    "figures": (),
                    "judge": judge,
                }
            )
        )
    return rows


EXTRA_EXPERIMENTS: tuple[Experiment, ...] = tuple(
    row for experiment in EXPERIMENTS for row in extra_experiments(experiment)
)
