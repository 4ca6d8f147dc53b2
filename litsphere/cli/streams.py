"""The CLI's standard streams, whatever they are: any encoding, a closed pipe, a full disk.

For one command, :func:`install` puts a :class:`Guarded` proxy in front of ``sys.stdout`` and
``sys.stderr``:

- text the stream's encoding cannot spell (``PYTHONIOENCODING=ascii``, ``LC_ALL=C`` with UTF-8
  mode off, a sphere or file name in another script) is written with backslash escapes, never a
  UnicodeEncodeError after the work is done;
- a write or flush that fails (stdout or stderr on ``/dev/full``, a revoked terminal) is
  remembered, not raised: the command goes on, and :meth:`Guard.finish` reports it. A closed pipe
  on stdout (``litsphere ... | head``) still raises BrokenPipeError (the CLI stops quietly).

:meth:`Guard.finish` gives the exit status: a command that succeeded but whose stdout could not be
written says so on stderr (``error: standard output: cannot write: ...``) and exits 2, like any
file it could not write; a failure already reported keeps its status (2 stays 2 when stderr is
``/dev/full``). A stream that failed is pointed at the null device afterwards, so that Python's
own flush at exit cannot fail again and turn the status into 120.
"""

from __future__ import annotations

import os
import sys

from litsphere.core.files.atomic import PROBLEMS


class Guarded:
    """A text stream that escapes what it cannot encode and remembers (not raises) OSError."""

    def __init__(self, stream, pipe_raises: bool):
        self._stream = stream
        self._pipe_raises = pipe_raises
        self.failure: OSError | None = None

    def _call(self, fn, *args):
        try:
            return fn(*args)
        except BrokenPipeError:
            if self._pipe_raises:
                raise
            self.failure = self.failure or BrokenPipeError()
        except OSError as exc:
            self.failure = self.failure or exc
        return None

    def write(self, text: str) -> int:
        if self.failure is not None:
            return len(text)
        try:
            self._call(self._stream.write, text)
        except UnicodeEncodeError:
            encoding = getattr(self._stream, "encoding", None) or "ascii"
            safe = text.encode(encoding, "backslashreplace").decode(encoding, "replace")
            self._call(self._stream.write, safe)
        return len(text)

    def flush(self) -> None:
        if self.failure is None:
            self._call(self._stream.flush)

    def __getattr__(self, name):  # isatty, fileno, encoding, buffer...: the stream's own
        return getattr(self._stream, name)


def problem(exc: OSError) -> str:
    """What the user reads for a stream's OSError."""
    return PROBLEMS.get(exc.errno) or exc.strerror or type(exc).__name__


def _point_at_null(stream) -> None:
    """Point a failed stream's file descriptor at the null device (its buffer then drains)."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, stream.fileno())
        os.close(null)
        stream.flush()
    except (OSError, ValueError, AttributeError):  # no descriptor (tests capture the stream)
        pass


class Guard:
    """The two proxies of one command; :meth:`finish` restores the streams."""

    def __init__(self):
        self.stdout_raw, self.stderr_raw = sys.stdout, sys.stderr
        self.stdout = Guarded(sys.stdout, pipe_raises=True)
        self.stderr = Guarded(sys.stderr, pipe_raises=False)
        sys.stdout, sys.stderr = self.stdout, self.stderr

    def finish(self, status: int) -> int:
        """Flush, report a stream that could not be written, restore; the exit status."""
        try:
            self.stdout.flush()
        except BrokenPipeError:
            self.stdout.failure = BrokenPipeError()
            status = status or 1
        out = self.stdout.failure
        if out is not None and not isinstance(out, BrokenPipeError):
            self.stderr.write(f"error: standard output: cannot write: {problem(out)}\n")
            status = status or 2
        self.stderr.flush()
        sys.stdout, sys.stderr = self.stdout_raw, self.stderr_raw
        if out is not None:
            _point_at_null(self.stdout_raw)
        if self.stderr.failure is not None:
            _point_at_null(self.stderr_raw)
        return status


def install() -> Guard:
    """Guard ``sys.stdout`` and ``sys.stderr`` until :meth:`Guard.finish`."""
    return Guard()
