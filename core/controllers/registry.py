"""The rules a session can run, by name: derived from the one list ``ALL_RULES``.

Each rule module exports one ``RULE`` (``rule.py``'s ``Rule``) carrying everything about the
rule; this list is the one place that names them, and the config's union, the command line's
help, the lab's charts and the tests are read from it. DESIGN.md ("Adding a rule") says step
by step how to add one: its own files and one line here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from . import dep, homeokinetic, invertmotornstep, sine, sox
from .rule import Controller, Rule, RuleMatrix, response_eigenvalues

__all__ = ["Controller", "Rule", "RuleMatrix", "response_eigenvalues"]

# Every rule, one line each; the first is the default. A new rule is one more line here.
ALL_RULES: tuple[Rule, ...] = (
    homeokinetic.RULE,
    invertmotornstep.RULE,
    sox.RULE,
    dep.RULE,
    sine.RULE,
)
DEFAULT_RULE = ALL_RULES[0].name  # the paper's, and what a config that names no rule runs


def rules_by_name(rules: Sequence[Rule]) -> dict[str, Rule]:
    """The rules by name; a name given twice, or a config whose tag is not its rule's name,
    is an error at import."""
    by_name: dict[str, Rule] = {}
    for rule in rules:
        if rule.name in by_name:
            raise ImportError(f"two rules are named {rule.name!r}")
        tag = rule.config.model_fields["rule"].default
        if tag != rule.name:
            raise ImportError(f"rule {rule.name!r} has a config tagged {tag!r}")
        by_name[rule.name] = rule
    return by_name


RULES: dict[str, Rule] = rules_by_name(ALL_RULES)
RULE_NAMES: tuple[str, ...] = tuple(RULES)
LEARNING_RULE_NAMES: tuple[str, ...] = tuple(name for name, rule in RULES.items() if rule.learns)


def rates() -> tuple[str, ...]:
    """Every rule's learning rates, each once: what a switch of rule keeps."""
    return tuple(dict.fromkeys(name for rule in ALL_RULES for name in rule.rates))


def log_fields() -> dict[str, str]:
    """The fields shown on a log slider in any rule, by their label."""
    return {name: label for rule in ALL_RULES for name, label in rule.log_fields.items()}


def rule_help(many: bool = False, rules: Sequence[Rule] = ALL_RULES) -> str:
    """The command line's help of --rule, from each rule's summary."""
    said = ", ".join(f"{rule.name} {rule.summary}" for rule in rules)
    return f"The learning rule{'s, comma-separated' if many else ''}: {said}."


def presets(rule: str) -> dict[str, Callable[[], Any]]:
    """Named parameter sets of a rule (its defaults are always 'default')."""
    return {"default": RULES[rule].config, **RULES[rule].presets}


def controller_config(rule: str, preset: str = "default") -> Any:
    """A fresh config of ``rule`` with one of its named parameter sets; ValueError names the
    known rules or presets when one is unknown."""
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r} (known: {', '.join(RULES)})")
    named = presets(rule)
    if preset not in named:
        raise ValueError(f"unknown preset {preset!r} of {rule} (known: {', '.join(named)})")
    return named[preset]()


def state_width(controllers: Sequence[Any], n: int, m: int) -> int:
    """Floats per robot the stacked rule state needs when robot r runs ``controllers[r]``."""
    return max((RULES[c.rule].state_size(n, m, c) for c in controllers), default=0)


def draws_per_step(controllers: Sequence[Any], n: int, m: int) -> int:
    """Random numbers per robot and step beyond the sensor noise, for the hungriest rule."""
    return max((RULES[c.rule].draws(n, m) for c in controllers), default=0)
