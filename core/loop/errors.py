"""The one error of the compiled loop's loading, importable without loading it."""

from __future__ import annotations


class NativeLoopError(ImportError):
    """The compiled loop is missing or was built for another MuJoCo."""
