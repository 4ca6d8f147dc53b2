"""Every writer of litsphere, callable the same way, for the fault-injection tests (issue 9, item 8).

``WRITERS[name].write(folder, version)`` writes the writer's file (``folder / .filename``) with a
content that depends on ``version``, through the real code path (project save, autosave, PNG
export, screenshot, turntable, bench outputs). Child processes import this module too, to be
killed between write and rename (``python -m write_helpers NAME FOLDER VERSION``).

:class:`Faults` replaces functions of the ``os`` module *as core/files/atomic.py sees it* (and only
there), to make a write fail with a given errno without touching the rest of the process.
"""

from __future__ import annotations

import errno
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from litsphere.core.files.atomic import TEMP_MARK

SWATCH = {"swatch": "gradient", "colors": [[1, 0, 0], [0, 0, 1]], "size": [32, 16]}


def project_dict(version: int) -> dict:
    sphere = {"resolution": 16 + version, "planar": [{"id": "g", "image": "sw",
                                                      "points": [[0, 0], [31, 0], [0, 15]]}],
              "spherical": [{"planar": "g", "normals": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]}
    return {"litsphere": 1, "images": {"sw": SWATCH}, "spheres": {"skin": sphere}, "meshes": []}


def rgb(version: int, size: int = 24) -> np.ndarray:
    """(size, size, 3) float32 linear: a ramp that differs per version."""
    ramp = np.linspace(0.0, 1.0, size, dtype=np.float32)
    img = np.stack([ramp[None, :].repeat(size, 0), ramp[:, None].repeat(size, 1),
                    np.full((size, size), 0.1 * version, np.float32)], axis=2)
    return np.clip(img, 0.0, 1.0)


def pixels(version: int) -> np.ndarray:
    """(24, 24, 3) uint8 sRGB pixels (a screenshot, a render frame)."""
    return (rgb(version) * 255).astype(np.uint8)


def _project(folder: Path, version: int) -> None:
    from litsphere.core.projectfile.project import Project

    Project.from_dict(project_dict(version), folder).save(folder / "p.litsphere.json")


def _autosave(folder: Path, version: int) -> None:
    from litsphere.editor.state import userdirs

    old = os.environ.get("LITSPHERE_CONFIG_DIR")
    os.environ["LITSPHERE_CONFIG_DIR"] = str(folder)  # the recovery file goes to folder
    try:
        userdirs.write_recovery(project_dict(version), None, folder)
    finally:
        if old is None:
            del os.environ["LITSPHERE_CONFIG_DIR"]
        else:
            os.environ["LITSPHERE_CONFIG_DIR"] = old


def _png(folder: Path, version: int) -> None:
    from litsphere.core.files.images import save_png

    save_png(folder / "skin.png", rgb(version))


def _screenshot(folder: Path, version: int) -> None:
    from litsphere.editor.run import write_screenshot

    write_screenshot(folder / "shot.png", pixels(version))


def _turntable(suffix: str) -> Callable[[Path, int], None]:
    def write(folder: Path, version: int) -> None:
        from litsphere.cli.render import save_animation

        frames = [np.roll(pixels(version), k, axis=1) for k in range(3)]
        save_animation(folder / f"turn{suffix}", frames, 40)

    return write


def _rows(version: int):
    from litsphere.bench.report import Row

    return [Row("bake: resolution", str(64 * version), True, 1.0, 2.0, 3.0, 4.0, 5.0 + version)]


def _bench_md(folder: Path, version: int) -> None:
    from litsphere.bench.bake_knobs import Config
    from litsphere.bench.runner import BenchResult

    BenchResult(_rows(version), "test machine", Config.make(True)).write(folder)


def _bench_csv(folder: Path, version: int) -> None:
    from litsphere.bench.report import write_csv

    write_csv(_rows(version), folder / "bench.csv")


@dataclass(frozen=True)
class Writer:
    filename: str
    write: Callable[[Path, int], None]


WRITERS = {
    "project": Writer("p.litsphere.json", _project),
    "autosave": Writer("recovery.litsphere.json", _autosave),
    "png export": Writer("skin.png", _png),
    "screenshot": Writer("shot.png", _screenshot),
    "turntable gif": Writer("turn.gif", _turntable(".gif")),
    "turntable apng": Writer("turn.png", _turntable(".png")),
    "bench md": Writer("bench.md", _bench_md),
    "bench csv": Writer("bench.csv", _bench_csv),
}


def temps(folder: Path) -> list[Path]:
    """The temp files of ours in ``folder``."""
    return sorted(p for p in Path(folder).iterdir() if TEMP_MARK in p.name)


def oserror(code: int) -> OSError:
    return OSError(code, os.strerror(code))


class Faults:
    """``os`` as core/files/atomic.py sees it, with some functions replaced (install with monkeypatch:
    ``monkeypatch.setattr(litsphere.core.files.atomic, "os", Faults(write=...))``)."""

    def __init__(self, **replaced: Callable):
        self._replaced = replaced

    def __getattr__(self, name: str):
        return self._replaced.get(name) or getattr(os, name)


def fail_on_temp_open(code: int) -> Callable:
    """An ``os.open`` that fails with ``code`` for our temp files (a read-only or full folder)."""
    def opener(path, flags, mode=0o777, *, dir_fd=None):
        if TEMP_MARK in os.fspath(path):
            raise oserror(code)
        return os.open(path, flags, mode, dir_fd=dir_fd)

    return opener


def fail_after(code: int, good_calls: int = 0) -> Callable:
    """An ``os.write`` that writes at most 7 bytes ``good_calls`` times, then fails with ``code``."""
    calls = [0]

    def write(fd, data):
        calls[0] += 1
        if calls[0] > good_calls:
            raise oserror(code)
        return os.write(fd, bytes(data[:7]))

    return write


def always(code: int) -> Callable:
    def fail(*args, **kwargs):
        raise oserror(code)

    return fail


FAULTS: dict[str, Callable[[], Faults]] = {
    "ENOSPC on write": lambda: Faults(write=always(errno.ENOSPC)),
    "ENOSPC after a partial write": lambda: Faults(write=fail_after(errno.ENOSPC, 2)),
    "ENOSPC on fsync": lambda: Faults(fsync=always(errno.ENOSPC)),
    "EIO on close": lambda: Faults(close=_close_then(errno.EIO)),
    "permission denied": lambda: Faults(open=fail_on_temp_open(errno.EACCES)),
    "read-only file system": lambda: Faults(open=fail_on_temp_open(errno.EROFS)),
    "file too large": lambda: Faults(write=always(errno.EFBIG)),
    "EIO on rename": lambda: Faults(replace=always(errno.EIO)),
}


def _close_then(code: int) -> Callable:
    def close(fd):
        os.close(fd)  # the descriptor goes; the error is what NFS reports for a lost write
        raise oserror(code)

    return close


def main(argv: list[str]) -> None:
    """Child process: write once with os.replace killing the process (between write and rename)."""
    name, folder, version = argv[0], Path(argv[1]), int(argv[2])
    os.replace = lambda *a, **k: os.kill(os.getpid(), signal.SIGKILL)
    WRITERS[name].write(folder, version)
    raise SystemExit("the writer returned: os.replace was not reached")


if __name__ == "__main__":
    main(sys.argv[1:])
