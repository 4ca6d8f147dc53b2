"""The compiled texel kernels (``kernel.c``): building, caching, loading, and when to use them.

``kernel.c`` is compiled once per machine by the system C compiler (``$CC``, else ``cc``,
``gcc`` or ``clang``) into ``<user cache>/kernels/`` (``$LITSPHERE_CACHE_DIR``, else
``$XDG_CACHE_HOME/litsphere``, else ``~/.cache/litsphere``), named by a hash of the source, the
flags, the compiler and the CPU, and loaded with ctypes: about 1 ms once built (0.3-1 s to build,
in a subprocess, so no Python thread waits on the GIL). A broken cached file is rebuilt; a cache
that cannot be written, no compiler or a failed build leaves the numpy code in charge
(``status()`` says why). The results are the
numpy code's bit for bit (tests/test_core_kernels.py).

Who builds: nobody implicitly. :func:`get` loads an already built library (cheap) but never
compiles; :func:`ensure` compiles when needed (the editor calls it from a background thread at
start, the CLI only when the bake is predicted to take longer than building, the bench and the
tests up front). ``LITSPHERE_KERNEL=numpy`` turns the kernels off, ``=compiled`` makes
:func:`get` build when needed; :func:`using` does the same for a block (tests, bench).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import platform
import secrets
import shutil
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path

from litsphere.core.atomic import atomic_write_bytes, ensure_folder, temp_prefix
from litsphere.errors import InputError

SOURCE = Path(__file__).with_name("kernel.c")
#: No fused multiply-add and no fast-math (bit-identity with numpy); -march=native is safe
#: because the library is built on, and named after, the machine that runs it.
FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math",
         "-fPIC", "-shared", "-std=c99")
if platform.machine().lower() in ("x86_64", "amd64"):  # AVX-512 machines: 8 doubles a step
    FLAGS = (*FLAGS, "-mprefer-vector-width=512")
FALLBACK_FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99")
MODES = ("auto", "numpy", "compiled")
#: Seconds a build may take before it is given up.
BUILD_TIMEOUT_S = 120.0

_lock = threading.Lock()  # held only for moments: get() never waits on a build
_build_lock = threading.Lock()  # one build at a time
_lib: ctypes.CDLL | None = None
_tried_load = False  # get() looked in the cache once (found nothing or something broken)
_failure: str | None = None  # why ensure() could not build (then the numpy code runs)
_mode: str | None = None  # using(); None: LITSPHERE_KERNEL
_warm: threading.Thread | None = None

_P = ctypes.c_void_p
_I = ctypes.c_int64
SIGNATURES = {
    "ls_raster": [_I, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P, ctypes.c_int,
                  ctypes.c_double, ctypes.c_float, _P, _I, _I, _P, _P],
    "ls_over": [_I, _P, _P, _P],
    "ls_reduce2": [_P, _I, _I, _I, _I, _I, _I, _P, _I, _I, _P],
    "ls_clamp": [_P, _I, _I, _I],
    "ls_up2_blend": [_P, _I, _I, _I, _I, _P, _I, _I, _P, _I, _P, _I, _I, _I, _I, _P],
    "ls_pull_levels": [_P, _I, _I, _P, _P, _P],
    "ls_pull_scaled": [_P, _P, _I, _I, _P, _P, _P],
    "ls_pull_dirty": [_P, _I, _I, _P, _P, _P, _P, _P],
    "ls_push_disk_levels": [_P, _P, _P, _I, _I, _P, _P, _P],
    "ls_push_levels": [_P, _I, _I, _P, _P, _P, _P, _P, _P],
    "ls_push_holes": [_P, _I, _I, _I, _I, _I, _I, _P, _P, _P, _I],
    "ls_push_final": [_P, _I, _I, _I, _P, _I, _I, _P, _I, _P, _I, _I, _P, _I, _I, _I,
                      ctypes.c_int, _I, _I, _P],
    "ls_srgb8_rgba": [_P, _I, _I, _P, _P],
    "ls_gaussian": [_P, _I, _I, _I, _I, _I, _P, _I, _P, _I, _P, _I, _I, _P, _I, _I, _I, _P,
                    _P],
    "ls_push_disk": [_P, _I, _I, _I, _I, _P, _P, _P, _I, _I, _I],
}


def cache_dir() -> Path:
    """``$LITSPHERE_CACHE_DIR``, else ``$XDG_CACHE_HOME/litsphere``, else ``~/.cache/litsphere``."""
    own = os.environ.get("LITSPHERE_CACHE_DIR", "").strip()
    if own:
        return Path(own)
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "litsphere"


def mode() -> str:
    """'auto' (use a built library when there is one), 'numpy' or 'compiled' (build if needed)."""
    if _mode is not None:
        return _mode
    raw = os.environ.get("LITSPHERE_KERNEL", "auto").strip().lower()
    return raw if raw in MODES else "auto"


@contextlib.contextmanager
def using(m: str) -> Iterator[None]:
    """``with using("numpy"): ...`` runs the block on the numpy code ('compiled': the kernels,
    built if needed; 'auto': whatever is loaded)."""
    global _mode
    if m not in MODES:
        raise ValueError(f"kernel mode must be one of {MODES}, got {m!r}")
    old, _mode = _mode, m
    try:
        yield
    finally:
        _mode = old


def _compiler() -> str | None:
    cc = os.environ.get("CC", "").strip()
    if cc and shutil.which(cc.split()[0]):
        return cc
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return name
    return None


def _cpu_tag() -> str:
    """What -march=native depends on: the CPU model and flags (Linux), else the machine name."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return platform.machine()
    keep = [ln for ln in text.splitlines() if ln.startswith(("model name", "flags", "Features"))]
    return platform.machine() + "\n" + "\n".join(sorted(set(keep)))


def library_name(cc: str, flags: tuple[str, ...]) -> str:
    """File name of the built library: a hash of source, flags, compiler and CPU."""
    h = hashlib.sha256(SOURCE.read_bytes())
    for part in (cc, " ".join(flags), _cpu_tag(), platform.python_implementation()):
        h.update(b"\0" + part.encode())
    return f"litsphere-kernel-{h.hexdigest()[:16]}.so"


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    for name, args in SIGNATURES.items():
        fn = getattr(lib, name)
        fn.argtypes = args
        fn.restype = None
    return lib


def _open(path: Path) -> ctypes.CDLL | None:
    try:
        return _declare(ctypes.CDLL(str(path)))
    except (OSError, AttributeError):
        return None  # truncated, foreign or stale: rebuilt by ensure()


def _cached_path() -> Path | None:
    cc = _compiler()
    if cc is None:
        return None
    return cache_dir() / "kernels" / library_name(cc, FLAGS)


def get() -> ctypes.CDLL | None:
    """The kernels if they are to be used now: None in mode 'numpy'; in 'auto' the library if it
    is loaded or already built in the cache (never compiles); in 'compiled' built if needed."""
    global _lib, _tried_load
    m = mode()
    if m == "numpy":
        return None
    if _lib is not None:
        return _lib
    if m == "compiled":
        return ensure()
    if not _tried_load and _lock.acquire(blocking=False):  # busy: whatever is ready (nothing)
        try:
            if _lib is None and not _tried_load:
                path = _cached_path()
                if path is not None and path.is_file():
                    _lib = _open(path)
                _tried_load = True
        finally:
            _lock.release()
    return _lib


def ready() -> bool:
    """Whether the kernels are loaded (without loading, building or waiting)."""
    return _lib is not None


def _build(cc: str, target: Path) -> str | None:
    """Compile SOURCE into target; None on success, else why not. The compiler writes a temp
    file of ours beside the target (``atomic.temp_prefix``), which then goes in through the one
    atomic writer (two processes building at once never see half a library). -march=native is
    dropped if the compiler refuses it. Raises WriteError when the folder cannot be written."""
    ensure_folder(target.parent)
    tmp = target.parent / f"{temp_prefix(target)}{os.getpid()}-{secrets.token_hex(4)}.so"
    why = "?"
    try:
        for flags in (FLAGS, FALLBACK_FLAGS):
            cmd = [*cc.split(), *flags, "-o", str(tmp), str(SOURCE), "-lm"]
            try:
                run = subprocess.run(cmd, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
            except (OSError, subprocess.TimeoutExpired) as exc:
                why = f"{cc}: {exc}"
                continue
            if run.returncode == 0:
                atomic_write_bytes(target, tmp.read_bytes())
                return None
            why = f"{cc} failed: {(run.stderr or run.stdout).strip().splitlines()[-1:]}"
        return why
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def ensure() -> ctypes.CDLL | None:
    """Load the kernels, building them first when they are not in the cache (blocking: 0.3-1 s).
    Returns None, and leaves the reason in ``status()``, when they cannot be had."""
    global _lib, _failure, _tried_load
    if _lib is not None:
        return _lib
    with _build_lock:
        if _lib is not None or _failure is not None:
            return _lib
        lib, failure = _load_or_build()
        with _lock:
            _lib, _failure, _tried_load = lib, failure, True
        return _lib


def _load_or_build() -> tuple[ctypes.CDLL | None, str | None]:
    """(library, None) or (None, why not): the cached library, else built into the cache. A cache
    that cannot be written, or whose library cannot be loaded, leaves the numpy code in charge
    (a predictable folder elsewhere could be planted by another user: none is tried)."""
    cc = _compiler()
    if cc is None:
        return None, "no C compiler (cc, gcc or clang) found"
    path = cache_dir() / "kernels" / library_name(cc, FLAGS)
    lib = _open(path) if path.is_file() else None
    if lib is not None:
        return lib, None
    try:
        why = _build(cc, path)
    except (OSError, InputError) as exc:  # the cache cannot be written
        return None, f"the cache cannot be written: {exc}"
    if why is not None:
        return None, why
    lib = _open(path)
    return (lib, None) if lib is not None else (None, f"{path}: cannot be loaded")


def warm_async() -> threading.Thread:
    """Start (once) a daemon thread that runs :func:`ensure`; returns it. The compiler runs in a
    subprocess, so the caller's frames do not wait on it."""
    global _warm
    with _lock:
        if _warm is None and mode() == "numpy":
            _warm = threading.Thread(target=lambda: None, name="litsphere-kernel-warm")
            _warm.start()  # nothing to warm: the kernels are off
        elif _warm is None:
            _warm = threading.Thread(target=ensure, name="litsphere-kernel-warm", daemon=True)
            _warm.start()
        return _warm


def settled() -> bool:
    """Whether the bake path is decided for this process: the kernels are loaded, cannot be had,
    or are off (the GPU trial waits for this, so that it times the CPU path that will bake)."""
    return mode() == "numpy" or _lib is not None or _failure is not None


def label() -> str:
    """A word for the status bar: 'kernels' when the compiled kernels bake, else 'numpy'."""
    return "kernels" if mode() != "numpy" and _lib is not None else "numpy"


def status() -> str:
    """One line for the UI and the CLI: which code bakes."""
    if mode() == "numpy":
        return "numpy (LITSPHERE_KERNEL=numpy)"
    if _lib is not None:
        return "compiled kernels"
    if _failure is not None:
        return f"numpy ({_failure})"
    return "numpy (kernels not built yet)"


def _reset_for_tests() -> None:
    """Forget the loaded library and any failure (tests of the cache handling)."""
    global _lib, _tried_load, _failure, _warm
    with _build_lock, _lock:
        _lib, _tried_load, _failure, _warm = None, False, None, None
