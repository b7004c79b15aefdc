"""argparse as the command line uses it, without pydantic: one-line errors, help that states
defaults, and flags that note they were given. ``cli/main.py`` builds its parser from this
alone, so ``letitroll --help`` imports no numpy, mujoco or pydantic."""

from __future__ import annotations

import argparse
from typing import Any, NoReturn


class UserError(Exception):
    """A mistake in what the user asked for; its message is shown as one line."""


GIVEN = "given_flags"  # the Namespace attribute: {dest: the flag as the user typed it}


class Given(argparse.Action):
    """Stores a flag's value as argparse does (a switch, ``nargs=0``, stores its ``const``) and
    notes that the user gave it: a value given explicitly wins over a scene's own settings, a
    default does not."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)
        given = dict(getattr(namespace, GIVEN, None) or {})
        given[self.dest] = option_string or self.dest
        setattr(namespace, GIVEN, given)


def given_flags(args: argparse.Namespace) -> dict[str, str]:
    """The flags the user gave explicitly, by their argparse destination."""
    return dict(getattr(args, GIVEN, None) or {})


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written; every option's help ends with its default, when it has one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = (action.help or "").strip()
        hidden = action.default is None or isinstance(action.default, bool)
        if hidden or action.default is argparse.SUPPRESS or not action.option_strings:
            return text
        return f"{text} Default: %(default)s."


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line instead of usage plus error."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")
