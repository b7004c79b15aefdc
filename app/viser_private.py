"""The private parts of viser the lab reaches into, checked before use.

viser is pinned to the minor version these reaches were written against (pyproject.toml).
Should a user's viser differ anyway, each reach checks the shape of what it touches first;
where it differs, the lab says so in one warning and goes on without that one feature
(the input guard, the loop-safe buffers) rather than failing at start.
"""

from __future__ import annotations

import warnings

import viser

TESTED_VISER = "1.1"  # the minor version the private reaches were checked on
_warned: set[str] = set()


def shape_differs(part: str, feature: str) -> None:
    """Warn once that ``part`` of viser is not as expected, so ``feature`` is left out."""
    if part in _warned:
        return
    _warned.add(part)
    warnings.warn(
        f"letitroll: viser {viser.__version__} differs from {TESTED_VISER} in {part}; the lab "
        f"goes on without {feature}",
        RuntimeWarning,
        stacklevel=3,
    )
