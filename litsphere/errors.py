"""Exceptions that carry a user-facing message; the CLI maps them to exit codes (conventions §5)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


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
        super().__init__(f"{shown(self.path)}: {message}" if self.path is not None else message)

    def about(self, path: str | Path | None, what: str) -> InputError:
        """This error said of ``what`` (e.g. "sphere 'skin'") in the file at ``path``, when it
        names no file yet (one raised below the layer that knows the file); else itself."""
        if self.path is not None or path is None:
            return self
        return InputError(f"{what}: {self.reason}", path)


class SetupError(LitsphereError):
    """What this machine lacks for a command (no usable OpenGL: no EGL, no driver, too old a GL
    version): neither bad input nor our bug. The CLI prints ``error: <message>`` and exits 2."""


def short(value: Any) -> str:
    """A value from a file as JSON, cut to 60 characters, for a message."""
    try:
        text = json.dumps(value) if not isinstance(value, float) else repr(value)
    except (TypeError, ValueError, RecursionError):
        text = repr(type(value).__name__)
    return text if len(text) <= 60 else text[:57] + "..."


def shown(path: str | Path) -> str:
    """A path for a one-line message: as it is, or its repr when it holds a newline, an escape
    or another unprintable character (a path from a file could split or forge the line)."""
    text = str(path)
    return text if text.isprintable() else repr(text)


def one_line(text: str) -> str:
    """A message as one terminal line: runs of whitespace (newlines too) become one space, any
    other unprintable character (an escape, a bidi override) its backslash form."""
    text = " ".join(str(text).split())
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class DegenerateWarning(UserWarning):
    """A triangle (or other geometry) was skipped or clamped because it is degenerate."""


def link_problem(path: str | Path) -> str | None:
    """What is wrong with ``path`` as a symlink: "is a symlink loop", "is a dangling symlink (to
    '<target>')"; None when it is no symlink or one that leads somewhere (a loop further up the
    path is named too: "a part of the path is a symlink loop")."""
    import errno
    import os

    try:
        os.stat(path)
        return None
    except OSError as exc:
        err = exc.errno
    except ValueError:  # a NUL byte
        return None
    try:
        is_link = os.path.islink(path)
        target = os.readlink(path) if is_link else None
    except (OSError, ValueError):
        is_link, target = False, None
    if err == errno.ELOOP:
        return "is a symlink loop" if is_link else "a part of the path is a symlink loop"
    if is_link and err == errno.ENOENT:
        return f"is a dangling symlink (to {shown(target)!r}, which does not exist)"
    return None


def require_file(path: str | Path, kind: str, missing: str) -> Path:
    """``path`` as a Path if it is a regular file; else InputError naming it: ``missing`` when
    nothing is there, what is wrong with it as a symlink (a loop, dangling), "is a folder, not a
    <kind>" or "is not a regular file ..., not a <kind>" (reading a FIFO or a device would block
    or never end)."""
    path = Path(path)
    if not path.exists():
        raise InputError(link_problem(path) or missing, path)
    if path.is_dir():
        raise InputError(f"is a folder, not {kind}", path)
    if not path.is_file():
        raise InputError(f"is not a regular file (a device, pipe or socket), not {kind}", path)
    return path
