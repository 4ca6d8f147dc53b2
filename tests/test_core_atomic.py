"""The one atomic writer (core/files/atomic.py) and every writer on top of it (issue 9, item 8).

Each writer (project, autosave, PNG export, screenshot, turntable GIF/APNG, bench outputs) meets
each fault (disk full on write, on fsync or after a partial write, permission denied, read-only,
file too large, EIO on close or rename) and a SIGKILL between write and rename: the previous file
is intact byte for byte every time, the error names the file and the problem, and no temp file
is left (a killed writer's temp file goes at the next save).
"""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from write_helpers import FAULTS, WRITERS, Faults, always, temps

from litsphere.core.files import atomic
from litsphere.core.files.atomic import (
    TEMP_MARK,
    WriteError,
    atomic_write_bytes,
    clean_stale_temps,
    temp_prefix,
)

TESTS = Path(__file__).resolve().parent
PROBLEM = {"ENOSPC on write": "no space left on the disk",
           "ENOSPC after a partial write": "no space left on the disk",
           "ENOSPC on fsync": "no space left on the disk", "EIO on close": "input/output error",
           "permission denied": "permission denied", "read-only file system": "read-only file system",
           "file too large": "file too large (over the file-size limit, e.g. ulimit -f)", "EIO on rename": "input/output error"}


@pytest.mark.parametrize("fault", list(FAULTS))
@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_failed_save_keeps_the_previous_file_and_leaves_nothing(tmp_path, monkeypatch,
                                                                  writer, fault):
    w = WRITERS[writer]
    w.write(tmp_path, 1)
    target = tmp_path / w.filename
    before = target.read_bytes()
    listing = sorted(p.name for p in tmp_path.iterdir())
    monkeypatch.setattr(atomic, "os", FAULTS[fault]())
    with pytest.raises(WriteError) as info:
        w.write(tmp_path, 2)
    monkeypatch.undo()
    assert info.value.path == target
    assert str(info.value) == f"{target}: cannot write: {PROBLEM[fault]}"
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == listing  # no temp file left
    w.write(tmp_path, 2)  # and the next save works
    assert target.read_bytes() != before


@pytest.mark.parametrize("writer", list(WRITERS))
def test_killed_between_write_and_rename_then_the_next_save_cleans_up(tmp_path, writer):
    w = WRITERS[writer]
    w.write(tmp_path, 1)
    target = tmp_path / w.filename
    before = target.read_bytes()
    child = subprocess.run([sys.executable, str(TESTS / "write_helpers.py"), writer, str(tmp_path), "2"],
                           capture_output=True, text=True, timeout=120,
                           env={**os.environ, "LITSPHERE_CONFIG_DIR": str(tmp_path)})
    assert child.returncode == -9, child.stderr
    assert target.read_bytes() == before
    (left,) = temps(tmp_path)  # the killed writer's, complete but never renamed
    assert left.name.startswith(temp_prefix(target)) and left.stat().st_size > 0
    w.write(tmp_path, 3)
    assert temps(tmp_path) == []
    assert target.read_bytes() != before


def test_stale_temps_of_ours_go_and_nothing_else(tmp_path):
    target = tmp_path / "skin.png"
    target.write_bytes(b"old")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    prefix = temp_prefix(target)
    stale = tmp_path / f"{prefix}{dead_pid}-0123abcd"
    live = tmp_path / f"{prefix}{os.getppid()}-0123abcd"  # a process that is running
    mine = tmp_path / f"{prefix}{os.getpid()}-0123abcd"  # this process: maybe a save in flight
    other_target = tmp_path / f"{temp_prefix(tmp_path / 'other.png')}{dead_pid}-0123abcd"
    legacy_old = tmp_path / ".skin.png.ab_cd123.tmp"  # the writer before this one
    legacy_new = tmp_path / ".skin.png.zz_cd123.tmp"
    foreign = [tmp_path / n for n in (".skin.png.swp", "skin.png.tmp", ".skin.png.litsphere-tmp-x",
                                      f"{prefix}{dead_pid}-0123ABCD", f"{prefix}{dead_pid}-012")]
    for p in [stale, live, mine, other_target, legacy_old, legacy_new, *foreign]:
        p.write_bytes(b"x")
    hour_ago = time.time() - 3600
    os.utime(legacy_old, (hour_ago, hour_ago))
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert not stale.exists() and not legacy_old.exists()
    for p in [live, mine, other_target, legacy_new, *foreign]:
        assert p.exists(), p.name
    assert clean_stale_temps(target) == []


def test_temp_name_fits_a_long_target_name(tmp_path):
    target = tmp_path / ("é" * 120 + ".png")  # 244 bytes: the temp name must be cut to fit
    assert len(os.fsencode(target.name)) == 244
    atomic_write_bytes(target, b"data")
    assert target.read_bytes() == b"data" and temps(tmp_path) == []
    assert len(os.fsencode(temp_prefix(target))) + 30 <= atomic.NAME_MAX


def test_permissions_new_file_like_open_existing_file_kept(tmp_path):
    new = tmp_path / "new.json"
    umask = os.umask(0o022)
    try:
        atomic_write_bytes(new, b"{}")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(new.stat().st_mode) == 0o644
    kept = tmp_path / "kept.json"
    kept.write_bytes(b"old")
    kept.chmod(0o640)
    atomic_write_bytes(kept, b"new")
    assert stat.S_IMODE(kept.stat().st_mode) == 0o640 and kept.read_bytes() == b"new"


def test_a_symlink_at_the_target_is_replaced_not_followed(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_bytes(b"precious")
    inside = tmp_path / "out"
    inside.mkdir()
    (inside / "skin.png").symlink_to(outside)
    atomic_write_bytes(inside / "skin.png", b"png")
    assert outside.read_bytes() == b"precious"
    assert not (inside / "skin.png").is_symlink() and (inside / "skin.png").read_bytes() == b"png"


def test_short_writes_are_completed(tmp_path, monkeypatch):
    data = bytes(range(256)) * 40
    monkeypatch.setattr(atomic, "os", Faults(write=lambda fd, b: os.write(fd, bytes(b[:3]))))
    atomic_write_bytes(tmp_path / "f.bin", data)
    monkeypatch.undo()
    assert (tmp_path / "f.bin").read_bytes() == data


def test_fsync_that_the_file_system_cannot_do_is_not_an_error(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "os", Faults(fsync=always(errno.EINVAL)))
    atomic_write_bytes(tmp_path / "f.bin", b"ok")
    monkeypatch.undo()
    assert (tmp_path / "f.bin").read_bytes() == b"ok"


def test_errors_that_are_not_os_errors_still_remove_the_temp(tmp_path, monkeypatch):
    def interrupted(*a):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic, "os", Faults(fsync=interrupted))
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(tmp_path / "f.bin", b"data")
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_target_is_a_folder(tmp_path):
    (tmp_path / "x.png").mkdir()
    with pytest.raises(WriteError, match="x.png: cannot write: is a folder, not a file"):
        atomic_write_bytes(tmp_path / "x.png", b"")
    assert temps(tmp_path) == []


def _try_mount(where: Path, options: str) -> None:
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip()}): the monkeypatched "
                    "faults above cover this")


@pytest.fixture
def small_disk(tmp_path):
    """A real full disk: a 64 KiB tmpfs (needs the right to mount; CI runs as root)."""
    where = tmp_path / "small"
    _try_mount(where, "size=64k")
    yield where
    subprocess.run(["umount", str(where)], check=False)


def test_real_full_disk_keeps_the_previous_file(small_disk):
    target = small_disk / "p.litsphere.json"
    atomic_write_bytes(target, b"previous")
    with pytest.raises(WriteError, match="no space left on the disk"):
        atomic_write_bytes(target, os.urandom(1 << 20))
    assert target.read_bytes() == b"previous" and temps(small_disk) == []


def test_real_read_only_file_system(tmp_path):
    where = tmp_path / "ro"
    _try_mount(where, "ro,size=64k")
    try:
        with pytest.raises(WriteError, match="read-only file system"):
            atomic_write_bytes(where / "x.png", b"png")
    finally:
        subprocess.run(["umount", str(where)], check=False)


def test_temp_names_are_recognisable():
    p = Path("/x/skin.png")
    assert temp_prefix(p) == f".skin.png{TEMP_MARK}"


def test_every_writer_in_the_package_goes_through_the_atomic_writer():
    """No module but core/files/atomic.py opens a file for writing, makes a folder or a temp file (a
    new writer must use atomic_write_bytes / ensure_folder, so that it gets this file's tests)."""
    import re

    import litsphere

    direct = re.compile(r"\.write_(text|bytes)\(|\bopen\([^)]*['\"][wax]b?\+?['\"]|\bos\.(replace|rename)\(|"
                        r"\bos\.open\((?!os\.devnull)(?![^)]*O_RDONLY)|\.mkdir\(|\btempfile\b|\.savefig\((?!png\b)|(\)|\bim\w*(\[\d+\])?)\.save\((?!buf\b)")
    root = Path(litsphere.__file__).parent
    found = [f"{p.relative_to(root)}:{i}: {line.strip()}"
             for p in sorted(root.rglob("*.py")) if p.name != "atomic.py" or p.parent.name != "files"
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if direct.search(line)]
    assert found == []
