"""Keeping freed memory in the process, so that a bake does not pay the kernel for fresh pages.

A bake allocates and frees tens of megabytes of arrays (the composite, the fill's pyramid, the
result). glibc returns big freed blocks to the system at once (``mmap`` above 128 kB-32 MB,
heap trimming above twice that), so the next bake's arrays fault in fresh pages that the kernel
must zero first: measured on the 2-core box (``perf``), 25-45 % of a 512² bake's time was
``clear_page_erms``. :func:`keep_freed_memory` raises both thresholds, so freed blocks stay in
the heap and are reused; the process keeps its peak footprint until it exits (the editor's and
the CLI's bakes come back to the same sizes). Arrays over :data:`MMAP_THRESHOLD` are still
mapped and unmapped on their own. It changes no result.

Only our own processes call it (``litsphere`` entry points, the benches): a library user's
process keeps its own allocator policy. A libc without ``mallopt`` (macOS, musl) is left alone.
"""

from __future__ import annotations

import ctypes
import ctypes.util

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
#: Blocks at least this big are still mmapped (and returned when freed): glibc's own ceiling for
#: the dynamic threshold on 64-bit, 4·1024²·sizeof(long).
MMAP_THRESHOLD = 32 * 1024 * 1024
#: Free memory at the top of the heap above this is given back.
TRIM_THRESHOLD = 512 * 1024 * 1024

_done: bool | None = None


def keep_freed_memory() -> bool:
    """Raise glibc's trim and mmap thresholds once per process; True if they were set."""
    global _done
    if _done is None:
        _done = False
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
            mallopt = libc.mallopt
        except (OSError, AttributeError):
            return False
        mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
        mallopt.restype = ctypes.c_int
        _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
            mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
        )
    return _done
