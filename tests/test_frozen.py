"""The frozen switch on every rule: the null control learns nothing, alone and in a batch."""

from __future__ import annotations

import numpy as np
import pytest

from letitroll.cli.options import OneLineParser
from letitroll.cli.session_flags import SESSION_OPTIONS, add_session_options, session_config
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.registry import LEARNING_RULE_NAMES, controller_config
from letitroll.core.session.batch import run_many
from letitroll.core.session.session import Session

LEARNED = ("C", "H", "A", "B")


def config_of(rule: str, frozen: bool, seed: int = 3) -> SessionConfig:
    controller = controller_config(rule).model_copy(update={"frozen": frozen})
    return SessionConfig(seed=seed, controller=controller)


def first_step(config: SessionConfig) -> Session:
    """A session of ``config`` one control step in (DEP makes its C from C_u there)."""
    session = Session(config)
    session.advance(1)
    return session


def learned(session: Session) -> dict[str, np.ndarray]:
    return {name: getattr(session.arrays, name).copy() for name in LEARNED}


@pytest.mark.parametrize("rule", LEARNING_RULE_NAMES)
def test_a_frozen_rule_keeps_its_matrices_bit_identical_and_a_learning_one_does_not(
    rule: str,
) -> None:
    for frozen in (True, False):
        session = Session(config_of(rule, frozen))
        session.advance(5)  # DEP makes its C from C_u on the first step: compare from here
        before = learned(session)
        session.run(3.0)
        after = learned(session)
        same = [np.array_equal(before[name], after[name]) for name in LEARNED]
        if frozen:
            changed = [name for name, kept in zip(LEARNED, same, strict=True) if not kept]
            assert all(same), f"{rule} frozen changed {changed}"
        else:
            assert not all(same), f"{rule} learning changed none of C, H, A, B"
        assert session.recorder.trajectory().t[-1] > 2.9  # the sphere did run


def test_frozen_holds_in_a_batch_and_can_be_switched_off_live() -> None:
    configs = [config_of(rule, True) for rule in LEARNING_RULE_NAMES]
    starts = [learned(first_step(c)) for c in configs]  # a rule may make C at its first step
    for k, session, _ in run_many(configs, [2.0] * len(configs), threads=1):
        after = learned(session)
        kept = all(np.array_equal(starts[k][n], after[n]) for n in LEARNED)
        assert kept, LEARNING_RULE_NAMES[k]
        session.config.controller = session.config.controller.model_copy(update={"frozen": False})
        before = learned(session)
        session.run(2.0)
        assert not all(np.array_equal(before[n], learned(session)[n]) for n in LEARNED)


def test_frozen_is_a_flag_and_kept_in_the_config_dump() -> None:
    parser = OneLineParser()
    add_session_options(parser, SESSION_OPTIONS)
    config = session_config(parser.parse_args(["--frozen", "--rule", "sox"]))
    assert config.controller.frozen and config.controller.rule == "sox"
    assert not session_config(parser.parse_args([])).controller.frozen
    again = SessionConfig.model_validate(config.model_dump(mode="json"))
    assert again.controller.frozen
