"""How much more memory this process may allocate now: the lowest of what the system, its
address-space limit and its control group allow (Linux; elsewhere what the system says).

- the system: ``MemAvailable`` of ``/proc/meminfo``;
- the address space: the soft ``RLIMIT_AS`` (``ulimit -v``) less the process's ``VmSize``: an
  allocation beyond it fails however much memory is free;
- the control group (a container, a systemd slice): v2 ``memory.max`` less ``memory.current``,
  v1 ``memory.limit_in_bytes`` less ``memory.usage_in_bytes``, of its cgroup and each parent.

Each is read like a user's file (bounded, a missing or odd one ignored): :func:`headroom` returns
the lowest known with what set it, or (None, "") when none can be read (then nothing is refused).
The roots are parameters, so that tests plant every case.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: Bytes read of a /proc or /sys file (they are small; a planted huge one is cut).
READ_BYTES = 1 << 16
#: A cgroup v1 limit at or above this is "no limit" (the kernel writes 2^63 rounded to pages).
V1_UNLIMITED = 1 << 60


def _read(path: Path) -> str | None:
    try:  # regular files only (/proc's are), looked at before opening: a FIFO would block
        if not os.path.isfile(path):
            return None
        with open(path, "rb") as fh:
            return fh.read(READ_BYTES).decode("ascii", "replace")
    except (OSError, ValueError):
        return None


def _int(text: str | None) -> int | None:
    if text is None:
        return None
    text = text.strip()
    return int(text) if text.isascii() and text.isdigit() and len(text) <= 20 else None


def system_available(proc: Path) -> int | None:
    """MemAvailable in bytes, or None."""
    for line in (_read(proc / "meminfo") or "").splitlines():
        if line.startswith("MemAvailable:"):
            fields = line.split()
            n = _int(fields[1]) if len(fields) > 1 else None
            return None if n is None else n * 1024
    return None


def address_space_left(proc: Path, limit: int | None = None) -> int | None:
    """The soft RLIMIT_AS (or ``limit``) less VmSize, in bytes; None when unlimited or unknown."""
    if limit is None:
        try:
            import resource

            limit = resource.getrlimit(resource.RLIMIT_AS)[0]
            if limit == resource.RLIM_INFINITY:
                return None
        except (ImportError, OSError, ValueError):
            return None
    used = 0
    for line in (_read(proc / "self" / "status") or "").splitlines():
        if line.startswith("VmSize:"):
            fields = line.split()
            used = (_int(fields[1]) if len(fields) > 1 else None) or 0
            used *= 1024
    return max(0, int(limit) - used)


def cgroup_left(proc: Path, root: Path) -> int | None:
    """The tightest cgroup memory limit less its usage, over this process's cgroup and its
    parents (v2 and v1), in bytes; None when no limit is set or none can be read."""
    best = None
    for line in (_read(proc / "self" / "cgroup") or "").splitlines()[:64]:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, rel = parts
        if controllers == "":
            base, files = root, ("memory.max", "memory.current")
        elif "memory" in controllers.split(","):
            base, files = root / "memory", ("memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        rel = Path(rel.strip().lstrip("/"))
        folders = [base / rel, *[base / p for p in rel.parents]]
        for folder in folders[:64]:
            limit = _int(_read(folder / files[0]))  # "max" (v2) reads as None: no limit
            if limit is None or limit >= V1_UNLIMITED:
                continue
            usage = _int(_read(folder / files[1])) or 0
            left = max(0, limit - usage)
            best = left if best is None else min(best, left)
    return best


def headroom(proc: str | Path = "/proc", cgroup_root: str | Path = "/sys/fs/cgroup",
             rlimit_as: int | None = None) -> tuple[int | None, str]:
    """(bytes this process may still allocate, what sets it), or (None, "") when unknown."""
    proc, root = Path(proc), Path(cgroup_root)
    known = [
        (system_available(proc), "available on this machine"),
        (address_space_left(proc, rlimit_as), "left under the process's address-space limit "
                                              "(ulimit -v)"),
        (cgroup_left(proc, root), "left under its control group's memory limit"),
    ]
    known = [(n, what) for n, what in known if n is not None]
    if not known and sys.platform != "win32" and hasattr(os, "sysconf"):
        try:
            known = [(int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE")),
                      "available on this machine")]
        except (OSError, ValueError):
            pass
    if not known:
        return None, ""
    return min(known, key=lambda k: k[0])
