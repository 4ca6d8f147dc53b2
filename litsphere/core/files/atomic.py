"""The one atomic writer: every file litsphere saves goes through :func:`atomic_write_bytes`.

A save writes a temporary file next to the target, fsyncs it, then renames it over the target
(``os.replace``), so the target is always either the previous file or the new one, whatever
fails (disk full, a kill, a power cut). The temporary file has a name of ours,
``.<target name>.litsphere-tmp-<pid>-<8 hex>``; a writer killed between write and rename leaves
it behind, and the next save of the same target removes it once its process is gone
(:func:`clean_stale_temps`). Nothing else is ever removed.

Every ``OSError`` of a write becomes a :class:`WriteError` (an ``InputError``): one line naming
the target and the problem, which the CLI prints as ``error: <file>: <problem>`` (exit 2) and the
editor shows as a message.
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import shutil
import stat
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from litsphere.errors import InputError, link_problem

TEMP_MARK = ".litsphere-tmp-"
#: Longest file name most file systems take (bytes); the temp name is shortened to fit.
NAME_MAX = 255
#: Temp files of the writer before this one (``tempfile.mkstemp(prefix=".<name>.",
#: suffix=".tmp")``, no pid in the name) are removed when older than this (seconds).
LEGACY_STALE_SECONDS = 600.0

#: What the user reads for the errno values a save meets in practice (else ``strerror``).
PROBLEMS = {
    errno.ENOSPC: "no space left on the disk",
    errno.EDQUOT: "disk quota exceeded",
    errno.EFBIG: "file too large (over the file-size limit, e.g. ulimit -f)",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EROFS: "read-only file system",
    errno.ENOENT: "the folder does not exist",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
    errno.EISDIR: "is a folder, not a file",
    errno.EEXIST: "is a file, not a folder",
    errno.ENAMETOOLONG: "file name too long",
    errno.EIO: "input/output error",
}


class WriteError(InputError):
    """A file could not be written. ``path`` is the target, ``errno`` the cause (or None)."""

    def __init__(self, problem: str, path: str | Path, err: int | None = None):
        super().__init__(f"cannot write: {problem}", path)
        self.errno = err


def write_error(path: str | Path, exc: OSError) -> WriteError:
    """``OSError`` of writing ``path`` -> a ``WriteError`` naming ``path`` and the problem."""
    problem = PROBLEMS.get(exc.errno) or exc.strerror or str(exc) or type(exc).__name__
    return WriteError(problem, path, exc.errno)


def temp_prefix(path: Path) -> str:
    """``.<name>.litsphere-tmp-``, the name shortened so that the whole temp name fits NAME_MAX."""
    room = NAME_MAX - len(TEMP_MARK) - 1 - 30  # the dot, then pid (<=20) - 8 hex
    name = path.name
    while len(os.fsencode(name)) > room:
        name = name[:-1]
    return f".{name}{TEMP_MARK}"


_TEMP_TAIL = re.compile(r"(\d+)-[0-9a-f]{8}")
_LEGACY_TAIL = re.compile(r"[a-z0-9_]{8}\.tmp")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True  # ours: maybe another thread's save in flight
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # a process of another user
    except (OSError, OverflowError):
        return False
    return True


def clean_stale_temps(path: str | Path) -> list[Path]:
    """Remove the temp files of ours for ``path`` whose writer process is gone; returns them.

    Ours: ``.<name>.litsphere-tmp-<pid>-<8 hex>`` with no such process, or the previous
    writer's ``.<name>.<8 chars>.tmp`` older than LEGACY_STALE_SECONDS. Errors are ignored
    (a folder we cannot list has nothing we could remove).
    """
    path = Path(path)
    folder = path.parent
    prefix, legacy = temp_prefix(path), f".{path.name}."
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        name = entry.name
        if name.startswith(prefix):
            m = _TEMP_TAIL.fullmatch(name[len(prefix):])
            stale = m is not None and not _alive(int(m.group(1)))
        elif name.startswith(legacy) and _LEGACY_TAIL.fullmatch(name[len(legacy):]):
            try:
                stale = now - entry.stat(follow_symlinks=False).st_mtime > LEGACY_STALE_SECONDS
            except OSError:
                stale = False
        else:
            continue
        try:
            if stale and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            pass
    return removed


def _mode_for(path: Path) -> int | None:
    """The permission bits an existing regular file has (kept by the save), else None."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return stat.S_IMODE(st.st_mode) if stat.S_ISREG(st.st_mode) else None


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_output_file(path: str | Path) -> Path:
    """``path`` as a Path if a save may put a file there; else a WriteError naming what it is.

    Refused: a folder; a FIFO, device or socket (or a symlink to one: nothing that is not a file
    of ours is replaced without being asked); a symlink loop (at the path or in its folders);
    a dangling symlink as the folder. A symlink to a regular file, or a dangling one, is
    replaced by the save (never followed).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    why = link_problem(folder)
    if why is not None:  # (a missing folder, or a file as one: the save's own error names it)
        raise WriteError(why, folder, errno.ELOOP if "loop" in why else errno.ENOENT)
    why = link_problem(path)
    if why is not None and "loop" in why:
        raise WriteError(why, path, errno.ELOOP)
    try:
        st = os.stat(path)
    except (OSError, ValueError):  # nothing there (or a dangling link): the save makes the file
        return path
    if stat.S_ISDIR(st.st_mode):
        raise WriteError("is a folder, not a file", path, errno.EISDIR)
    if not stat.S_ISREG(st.st_mode):
        raise WriteError(f"is {_kind(st.st_mode)}; not replaced by a file", path)
    return path


def check_output_path(path: str | Path) -> Path:
    """:func:`check_output_file`, and the folder must exist now (the CLI's check before any
    work): "output folder does not exist" or "is a file, not a folder", naming the folder."""
    path = check_output_file(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not is_folder(folder):
        exists = os.path.lexists(folder)
        raise InputError("is a file, not a folder" if exists else "output folder does not exist",
                         folder)
    return path


def atomic_write_bytes(path: str | Path, data: bytes, *, own: bool = False) -> None:
    """Write ``data`` to ``path`` atomically: temp file of ours beside it, fsync, ``os.replace``.

    What is at ``path`` is checked first (:func:`check_output_file`: a FIFO, device or socket is
    refused, not replaced); ``own`` (the program's own cache and config files, ours by name)
    replaces whatever is there but a folder.

    The file keeps the permissions it had; a new one gets those of a plain ``open`` (0666 less
    the umask). On any failure the target is untouched, the temp file removed, and the error is
    a :class:`WriteError` naming ``path``. A symlink at ``path`` is replaced, never followed.
    """
    path = Path(path) if own else check_output_file(path)
    folder = path.parent if str(path.parent) else Path(".")
    clean_stale_temps(path)
    tmp = folder / f"{temp_prefix(path)}{os.getpid()}-{secrets.token_hex(4)}"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as exc:
        raise write_error(path, exc) from exc
    except ValueError as exc:  # a NUL byte in the path
        raise WriteError(f"not a usable file name ({exc})", path) from exc
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            _fsync(fd)
        finally:
            os.close(fd)
        mode = _mode_for(path)
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise write_error(path, exc) from exc
        raise
    _fsync_folder(folder)


def _fsync(fd: int) -> None:
    """fsync, except where the file system cannot (EINVAL / ENOTSUP: nothing more to do there)."""
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
            raise


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable (best effort: not every system can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def is_folder(path: str | Path) -> bool:
    """``Path.is_dir`` that says False, not raises, for a path it cannot look at (too long...)."""
    try:
        return Path(path).is_dir()
    except (OSError, ValueError):
        return False


def ensure_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and its parents) for output; a ``WriteError`` naming it on failure."""
    folder = Path(folder)
    why = link_problem(folder)
    if why is not None:
        raise WriteError(f"{why}, not a folder" if why.startswith("is ") else why, folder)
    try:
        if folder.exists() and not folder.is_dir():
            raise WriteError("is a file, not a folder", folder, errno.EEXIST)
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise write_error(folder, exc) from exc
    return folder


def check_writable(folder: str | Path) -> None:
    """Fail early (before minutes of work) when ``folder`` cannot take a new file."""
    folder = Path(folder)
    probe = folder / f"{temp_prefix(folder / 'probe')}{os.getpid()}-{secrets.token_hex(4)}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise write_error(folder, exc) from exc
    os.close(fd)
    try:
        os.unlink(probe)
    except OSError:
        pass


@contextmanager
def scratch_file(name: str) -> Iterator[Path]:
    """A path ``name`` in a private folder of ours (mode 700, in the system's temp folder) for a
    library that can only write to a file name (OpenEXR): read it back, then hand the bytes to
    :func:`atomic_write_bytes`. The folder and what it holds are removed on leaving."""
    folder = Path(tempfile.mkdtemp(prefix="litsphere-scratch-"))
    try:
        yield folder / Path(name).name
    finally:
        shutil.rmtree(folder, ignore_errors=True)
