"""The compiled texel kernels (``kernel.c``): which build is loaded, whether to use it, and why not.

``kernel.c`` is compiled when litsphere is installed (setup.py), into cffi extension modules
inside this package: ``_kernel_portable`` (any CPU of the architecture) and, on x86-64,
``_kernel_avx2`` (x86-64-v3) and ``_kernel_avx512`` (x86-64-v4), the best the CPU runs loaded
at the first :func:`get` (``LITSPHERE_KERNEL_ISA=portable``, ``avx2`` or ``avx512`` forces one;
:func:`using_isa` for a block).
Nothing is compiled at run time and nothing is loaded from a cache: before a module is loaded
its size and SHA-256 are checked against the ones the build wrote (``_kernels.json``), so a
damaged file is refused (the numpy code bakes, :func:`status` says why) instead of crashing the
process. The results are the numpy code's bit for bit on both builds (tests/test_core_kernels.py).

``LITSPHERE_KERNEL=numpy`` turns the kernels off; ``auto`` and ``compiled`` both use them when
installed (``compiled`` is kept for scripts that ask for them); :func:`using` does the same for a
block (tests, bench). :func:`get` returns a :class:`Library` or None.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import os
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

HERE = Path(__file__).parent
NOTE = HERE / "_kernels.json"
#: The most bytes of the build's note that are read (a planted huge file is refused).
NOTE_LIMIT = 64 * 1024
#: The most bytes of a kernel module that are read to check it.
MODULE_LIMIT = 64 * 1024 * 1024
MODES = ("auto", "numpy", "compiled")
ISAS = ("auto", "portable", "avx2", "avx512")
#: The x86-64 builds, best first, with what their names are in status lines.
TIERS = (("avx512", "AVX-512"), ("avx2", "AVX2"))

_lock = threading.Lock()
_lib: Library | None = None
_failure: str | None = None  # why the kernels cannot be had (then the numpy code runs)
_tried = False
_mode: str | None = None  # using(); None: LITSPHERE_KERNEL
_isa: str | None = None  # using_isa(); None: LITSPHERE_KERNEL_ISA
_loaded: dict[str, Library] = {}
_warm: threading.Thread | None = None
_degraded: str | None = None  # why the AVX-512 build is not the one loaded on an AVX-512 CPU


class Library(NamedTuple):
    """One loaded build: ``c`` its functions (``c.ls_raster(...)``, typed by kernel.h), ``ffi``
    its cffi FFI (pointer casts), ``isa`` 'portable', 'avx2' or 'avx512'."""

    c: object
    ffi: object
    isa: str


def cache_dir() -> Path:
    """``$LITSPHERE_CACHE_DIR``, else ``$XDG_CACHE_HOME/litsphere``, else ``~/.cache/litsphere``
    (the bake-choice file; no code is kept there)."""
    own = os.environ.get("LITSPHERE_CACHE_DIR", "").strip()
    if own:
        return Path(own)
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "litsphere"


def mode() -> str:
    """'auto' or 'compiled' (use the installed kernels) or 'numpy' (do not)."""
    if _mode is not None:
        return _mode
    raw = os.environ.get("LITSPHERE_KERNEL", "auto").strip().lower()
    return raw if raw in MODES else "auto"


def isa_wanted() -> str:
    """'auto' (the best build the CPU runs), 'portable', 'avx2' or 'avx512'
    (``LITSPHERE_KERNEL_ISA``)."""
    if _isa is not None:
        return _isa
    raw = os.environ.get("LITSPHERE_KERNEL_ISA", "auto").strip().lower()
    return raw if raw in ISAS else "auto"


@contextlib.contextmanager
def using(m: str) -> Iterator[None]:
    """``with using("numpy"): ...`` runs the block on the numpy code ('compiled' / 'auto': the
    kernels when installed)."""
    global _mode
    if m not in MODES:
        raise ValueError(f"kernel mode must be one of {MODES}, got {m!r}")
    old, _mode = _mode, m
    try:
        yield
    finally:
        _mode = old


@contextlib.contextmanager
def using_isa(name: str) -> Iterator[None]:
    """``with using_isa("portable"): ...`` bakes the block on that build (tests of both paths);
    a build this CPU cannot run gives None from :func:`get`."""
    global _isa
    if name not in ISAS:
        raise ValueError(f"kernel instruction set must be one of {ISAS}, got {name!r}")
    with _lock:
        old, _isa = _isa, name
        _forget()
    try:
        yield
    finally:
        with _lock:
            _isa = old
            _forget()


def _forget() -> None:
    global _lib, _failure, _tried
    _lib, _failure, _tried = None, None, False


def _read_note() -> dict:
    """The build's note, read like a user's file: a regular file, bounded, a JSON object."""
    try:
        st = os.stat(NOTE)
    except FileNotFoundError:
        raise LookupError("not built when litsphere was installed (no C compiler then? "
                          "'pip install --force-reinstall litsphere' with one builds them)") from None
    if not stat.S_ISREG(st.st_mode) or st.st_size > NOTE_LIMIT:
        raise LookupError(f"{NOTE.name}: not the build's note")
    try:
        note = json.loads(NOTE.read_bytes())
    except (OSError, ValueError, RecursionError) as exc:
        raise LookupError(f"{NOTE.name}: unreadable ({exc.__class__.__name__})") from None
    if not isinstance(note, dict) or not isinstance(note.get("modules"), dict):
        raise LookupError(f"{NOTE.name}: not the build's note")
    return note


def _verified(isa: str, note: dict) -> Path:
    """The module file for ``isa`` once its size and SHA-256 match the note; else LookupError."""
    entry = note["modules"].get(isa)
    if not isinstance(entry, dict):
        failed = note.get("failed", {}).get(isa) if isinstance(note.get("failed"), dict) else None
        raise LookupError(f"the {isa} build failed at install: {failed}" if failed
                          else f"no {isa} build was installed")
    name, size, digest = entry.get("file"), entry.get("size"), entry.get("sha256")
    if not (isinstance(name, str) and name == Path(name).name and name.startswith("_kernel_")
            and isinstance(size, int) and isinstance(digest, str)):
        raise LookupError(f"{NOTE.name}: not the build's note")
    path = HERE / name
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size != size or size > MODULE_LIMIT:
            raise LookupError(f"{name}: damaged ({st.st_size} bytes, the build wrote {size}): "
                              "not loaded; reinstall litsphere")
        data = path.read_bytes()
    except OSError as exc:
        raise LookupError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    if len(data) != size or hashlib.sha256(data).hexdigest() != digest:
        raise LookupError(f"{name}: damaged (its checksum is not the build's): not loaded; "
                          "reinstall litsphere")
    return path


def _import(isa: str, note: dict) -> Library:
    if isa in _loaded:
        return _loaded[isa]
    path = _verified(isa, note)
    name = f"litsphere.core.native._kernel_{isa}"
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except (ImportError, OSError) as exc:  # e.g. cffi missing
        raise LookupError(f"{path.name}: cannot be loaded ({exc})") from None
    lib = _loaded[isa] = Library(module.lib, module.ffi, isa)
    return lib


def _load_or_build() -> tuple[Library | None, str | None]:
    """(library, None) or (None, why not): the installed build for this CPU (the best of
    AVX-512, AVX2 and portable it runs, or the one ``isa_wanted()`` names), verified, loaded. A
    better build that is refused leaves the next one in charge (:func:`status` says why)."""
    global _degraded
    _degraded = None
    try:
        note = _read_note()
        portable = _import("portable", note)
    except LookupError as exc:
        return None, str(exc)
    want = isa_wanted()
    if want == "portable":
        return portable, None
    has = {"avx512": portable.c.ls_cpu_avx512() == 1, "avx2": portable.c.ls_cpu_avx2() == 1}
    if want != "auto":
        if not has[want]:
            return None, f"this CPU cannot run the {want} build (LITSPHERE_KERNEL_ISA={want})"
        try:
            return _import(want, note), None
        except LookupError as exc:
            return None, str(exc)
    for isa, _ in TIERS:
        if not has[isa]:
            continue  # not for this CPU
        try:
            return _import(isa, note), None
        except LookupError as exc:
            _degraded = _degraded or f"{dict(TIERS)[isa]}: {exc}"
    return portable, None


def get() -> Library | None:
    """The kernels if they are to be used now: None in mode 'numpy' or when not installed (or
    refused: :func:`status` says why); else the loaded build (loaded at the first call, ~1 ms)."""
    global _lib, _failure, _tried
    if mode() == "numpy":
        return None
    if _tried or not _lock.acquire(blocking=False):  # loading elsewhere: numpy meanwhile
        return _lib
    try:
        if not _tried:
            _lib, _failure = _load_or_build()
            _tried = True
        return _lib
    finally:
        _lock.release()


def ensure() -> Library | None:
    """:func:`get` regardless of the mode (scripts, the bench): the build or None."""
    global _lib, _failure, _tried
    with _lock:
        if not _tried:
            _lib, _failure = _load_or_build()
            _tried = True
        return _lib


def ready() -> bool:
    """Whether the kernels are loaded (without loading or waiting)."""
    return _lib is not None


def warm_async() -> threading.Thread:
    """Start (once) a daemon thread that loads the kernels (:func:`ensure`); returns it."""
    global _warm
    with _lock:
        if _warm is None:
            target = (lambda: None) if mode() == "numpy" else ensure
            _warm = threading.Thread(target=target, name="litsphere-kernel-warm", daemon=True)
            _warm.start()
        return _warm


def settled() -> bool:
    """Whether the bake path is decided for this process: the kernels are loaded, cannot be had,
    or are off (the GPU trial waits for this, so that it times the CPU path that will bake)."""
    return mode() == "numpy" or _tried


def label() -> str:
    """A word for the status bar: 'kernels' when the compiled kernels bake, else 'numpy'."""
    return "kernels" if mode() != "numpy" and _lib is not None else "numpy"


def status() -> str:
    """One line for the UI and the CLI (``litsphere --version``): which code bakes, and why."""
    if mode() == "numpy":
        return "numpy (LITSPHERE_KERNEL=numpy)"
    if not _tried:
        ensure()
    if _lib is not None:
        name = dict(TIERS).get(_lib.isa, "portable")
        return f"compiled kernels ({name}" + (f"; {_degraded})" if _degraded else ")")
    return f"numpy (compiled kernels: {_failure})"


def _reset_for_tests() -> None:
    """Forget the loaded build and any failure (tests of the loading)."""
    global _warm
    with _lock:
        _forget()
        _loaded.clear()
        _warm = None
