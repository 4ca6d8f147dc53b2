"""One shared thread pool for the bake's data-parallel steps (raster chunks, blur bands, fill
planes), and the switch that turns it off.

numpy's ufuncs and scipy's ``correlate1d`` release the GIL on large arrays, so splitting a big
step into disjoint parts lets a second core work on it. Every split writes disjoint outputs with
the same arithmetic per element as the serial code, so results are bit for bit the same with
threads on or off. Small steps stay serial (a hand-off costs ~50-100 µs); so does any call made
from a pool thread (no nesting, so no deadlock when a bake runs inside a worker of this pool).

Threads: ``os.cpu_count()`` by default; ``LITSPHERE_THREADS=1`` in the environment (read once,
when first needed, and again by ``set_threads(None)``) or :func:`set_threads` (``1`` = serial).
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")

_lock = threading.Lock()
_local = threading.local()
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_threads: int | None = None  # set_threads(); None: LITSPHERE_THREADS or os.cpu_count()
_default: int | None = (
    None  # LITSPHERE_THREADS or os.cpu_count(), read once (cpu_count reads a file)
)
_always = False  # using_threads(..., always=True): split even small steps (tests)


def _env_threads() -> int:
    raw = os.environ.get("LITSPHERE_THREADS", "").strip()
    if raw:
        try:
            return max(int(raw), 1)
        except ValueError:
            pass  # a bad value: the default (the bake must not fail over a tuning knob)
    return os.cpu_count() or 1


def threads() -> int:
    """How many threads a split step uses (1: everything runs serially on the calling thread)."""
    global _default
    if _threads is not None:
        return _threads
    if _default is None:
        _default = _env_threads()
    return _default


def set_threads(n: int | None) -> None:
    """Use n threads from now on (1: serial); None goes back to the default, LITSPHERE_THREADS
    (read again) or os.cpu_count()."""
    global _threads, _default
    if n is not None and int(n) < 1:
        raise ValueError(f"threads must be >= 1, got {n!r}")
    _threads = None if n is None else int(n)
    if n is None:
        _default = None


@contextlib.contextmanager
def using_threads(n: int | None, *, always: bool = False) -> Iterator[None]:
    """``with using_threads(1): ...`` runs the block with n threads (tests, the bench); with
    ``always`` every step that can be split is split, however small (tests of exactness)."""
    global _always, _threads
    old, old_always = _threads, _always
    if n is not None:
        set_threads(n)
    else:
        _threads = None  # the default, without reading the environment again
    _always = always
    try:
        yield
    finally:
        _threads, _always = old, old_always


def always() -> bool:
    """Whether small steps are split too (``using_threads(..., always=True)``)."""
    return _always


def _after_fork_in_child() -> None:
    """A forked child has none of the parent's pool threads: forget the pool (a new one is made
    when needed), or tasks would wait for ever."""
    global _pool, _pool_size, _lock
    _pool, _pool_size, _lock = None, 0, threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def in_pool_thread() -> bool:
    return getattr(_local, "worker", False)


def _mark_worker() -> None:
    _local.worker = True


def _get_pool(n: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < n:
            old = _pool
            _pool = ThreadPoolExecutor(
                max_workers=n, thread_name_prefix="litsphere-bake", initializer=_mark_worker
            )
            _pool_size = n
            if old is not None:
                old.shutdown(wait=False)  # its running tasks finish; new ones go to the new pool
        return _pool


def active() -> int:
    """Threads a split may use from this thread now: 1 inside a pool thread or when off."""
    return 1 if in_pool_thread() else threads()


def run_all(tasks: Sequence[Callable[[], T]]) -> list[T]:
    """Run the tasks, the first on the calling thread and the others on the pool; return their
    results in order. Serial when there is one task, the pool is off or this is a pool thread.
    Every task has finished when this returns (also when one raised: the first error is raised)."""
    if len(tasks) <= 1 or active() <= 1:
        return [t() for t in tasks]
    pool = _get_pool(threads())
    futures = [pool.submit(t) for t in tasks[1:]]
    error: BaseException | None = None
    results: list = []
    try:
        results.append(tasks[0]())
    except BaseException as exc:  # noqa: BLE001 -- re-raised once the others have finished
        error = exc
    for f in futures:
        try:
            results.append(f.result())
        except BaseException as exc:  # noqa: BLE001
            error = error or exc
    if error is not None:
        raise error
    return results


def parts(n: int, work: float, min_work: float) -> int:
    """How many parts to split ``n`` items into: 1 when the step's ``work`` (any unit) is below
    ``min_work`` or threads are off; else up to :func:`active` parts, at most n."""
    k = active()
    if k <= 1 or (work < min_work and not _always) or n < 2:
        return 1
    return min(k, n)


def bands(n: int, k: int, align: int = 1) -> list[tuple[int, int]]:
    """[0, n) cut into k contiguous (start, stop) ranges of about equal size, the cuts at
    multiples of ``align``; empty ranges are left out."""
    cuts = [0]
    for i in range(1, k):
        c = (n * i // k) // align * align
        cuts.append(max(c, cuts[-1]))
    cuts.append(n)
    return [(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def groups(tasks: list, sizes: list[int], n: int) -> list[list]:
    """The tasks cut, in order, into at most n contiguous groups of about equal total size."""
    if n <= 1 or len(tasks) <= 1:
        return [tasks]
    total = float(sum(sizes)) or 1.0
    groups: list[list] = [[]]
    done = 0.0
    for task, size in zip(tasks, sizes, strict=True):
        if groups[-1] and done >= total * len(groups) / n and len(groups) < n:
            groups.append([])
        groups[-1].append(task)
        done += size
    return groups
