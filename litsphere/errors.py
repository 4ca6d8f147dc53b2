"""Exceptions that carry a user-facing message; the CLI maps them to exit codes (conventions §5)."""

from __future__ import annotations

from pathlib import Path


class LitsphereError(Exception):
    """Base class of every error litsphere raises on purpose."""


class InputError(LitsphereError, ValueError):
    """Bad input from the user: a missing, corrupt or invalid file, or a bad argument.

    The message must name the file (when there is one) and what is wrong with it, in one line.
    The CLI prints ``error: <message>`` and exits with status 2.
    """

    def __init__(self, message: str, path: str | Path | None = None):
        self.path = None if path is None else Path(path)
        self.reason = message
        super().__init__(f"{self.path}: {message}" if self.path is not None else message)


class DegenerateWarning(UserWarning):
    """A triangle (or other geometry) was skipped or clamped because it is degenerate."""
