"""Which backend bakes: the one policy that the CLI, the editor and the API (``Project.bake``)
share. It gives a :class:`Choice` whose ``backend`` is then passed into the bake.

- numpy or compiled: ``core.backend.cpu`` (the kernels when loaded); a bake long enough to pay
  for building them (:data:`BUILD_PAYS_MS`, predicted by :func:`predicted_numpy_ms`) builds them
  first.
- CPU or GPU: only when a GPU is offered (``gpu``: a :class:`Gpu`, ``render.gpu_bake.GPU``; the
  core imports no GL). A short timed trial per GL renderer and CPU path decides once (the GPU
  must beat the CPU by :data:`GPU_MARGIN`); the result is kept in ``<user cache>/bake-choice.json``
  (``kernels.cache_dir()``), read like a user's file (``core.cache_files``: regular files only,
  bounded, no recursion; a broken one is measured again and rewritten). Without a GL context at
  hand (the CLI), one is opened only when a remembered trial chose the GPU or the bake ahead is
  long enough to pay for the context and the trial (:data:`TRIAL_PAYS_MS`).
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from litsphere.core.baking import backend as backends
from litsphere.core.files import cache_files
from litsphere.core.files.atomic import atomic_write_bytes, ensure_folder
from litsphere.core.native import kernels
from litsphere.errors import InputError

FILE = "bake-choice.json"
#: The GPU must beat the CPU by this factor to be chosen (a tie keeps the simpler CPU path).
GPU_MARGIN = 0.9
TRIAL_RESOLUTION = 256
TRIAL_REPEATS = 3
#: What the numpy bake costs per texel (ms, the 2-core machine, quiet): the raster, composite
#: and fill per sub-sample, the blur per texel. Only used to decide what pays.
NUMPY_MS_PER_SAMPLE = 1.2e-4
NUMPY_BLUR_MS_PER_TEXEL = 0.8e-4
#: Predicted numpy time from which building the kernels (0.3-3 s, once per machine) pays off in
#: this very run; from which a GL context and the CPU/GPU trial (about 0.5 s) do.
BUILD_PAYS_MS = 3000.0
TRIAL_PAYS_MS = 5000.0


class Gpu(Protocol):
    """What the policy needs of a GPU (``render.gpu_bake.GPU``)."""

    def context(self) -> Any:
        """A GL context to bake on (raises when there is none)."""

    def renderer(self, ctx) -> str:
        """The GL renderer string that the remembered trials are keyed on."""

    def trial(self, ctx, cpu: backends.Backend) -> tuple[float, float]:
        """(best CPU bake ms on ``cpu``, best GPU bake ms) of the trial bake."""

    def backend(self, ctx, cpu: backends.Backend) -> Any:
        """The GPU backend on ``ctx``, its fill and blur on ``cpu``."""


@dataclass(frozen=True)
class Choice:
    """use_gpu: whether the GPU bakes; cpu_ms, gpu_ms: the trial's best times (0: no trial);
    renderer: the GL renderer string ('' without a GPU); cpu_path: 'kernels' or 'numpy';
    measured: measured by this process (False: read from the cache, or no trial); backend: what
    bakes (a ``core.backend.Backend``, or the GPU's)."""

    use_gpu: bool
    cpu_ms: float
    gpu_ms: float
    renderer: str
    cpu_path: str
    measured: bool = False
    backend: Any = field(default=None, compare=False, repr=False)

    @property
    def label(self) -> str:
        """'GPU' or the CPU path ('kernels', 'numpy'): what the status bar and the CLI say."""
        return "GPU" if self.use_gpu else self.cpu_path


def predicted_numpy_ms(jobs: list[tuple[int, int, float]]) -> float:
    """jobs: (resolution, supersample, blur) per sphere -> predicted numpy bake time, ms."""
    return sum(
        r * r * (k * k * NUMPY_MS_PER_SAMPLE + (NUMPY_BLUR_MS_PER_TEXEL if blur > 0 else 0.0))
        for r, k, blur in jobs
    )


def _path() -> Path:
    return kernels.cache_dir() / FILE


def _key(renderer: str, cpu_path: str) -> str:
    return f"{renderer} | cpu: {cpu_path}"


def _read() -> dict:
    data = cache_files.read_json(_path())
    return data if isinstance(data, dict) else {}


def remembered(renderer: str, cpu_path: str | None = None) -> Choice | None:
    """The choice kept for this renderer and CPU path (default: the current one), or None."""
    cpu_path = cpu_path or backends.cpu().name
    entry = _read().get(_key(renderer, cpu_path))
    try:
        return Choice(bool(entry["use_gpu"]), float(entry["cpu_ms"]), float(entry["gpu_ms"]),
                      renderer, cpu_path)
    except (TypeError, KeyError, ValueError, OverflowError):
        return None


def any_gpu_wins() -> bool:
    """Whether some remembered trial on this machine chose the GPU (the CLI opens a GL context
    only then)."""
    return any(isinstance(v, dict) and v.get("use_gpu") is True for v in _read().values())


def _remember(choice: Choice) -> None:
    """Write the choice into the cache file atomically (a broken file is replaced); a cache
    that cannot be written is left as it is."""
    data = _read()
    data[_key(choice.renderer, choice.cpu_path)] = {
        "use_gpu": choice.use_gpu, "cpu_ms": choice.cpu_ms, "gpu_ms": choice.gpu_ms,
        "renderer": choice.renderer, "cpu_path": choice.cpu_path,
    }
    path = _path()
    with contextlib.suppress(OSError, InputError, ValueError):
        ensure_folder(path.parent)
        if path.is_symlink() or (path.exists() and not path.is_file()):
            path.unlink()  # a link or a FIFO in our own cache: ours to replace, not to follow
        atomic_write_bytes(path, json.dumps(data, indent=1, sort_keys=True).encode("utf-8"))


def choose(
    predicted_ms: float = 0.0,
    *,
    gpu: Gpu | Callable[[], Gpu] | None = None,
    ctx=None,
    trial: Callable[[], tuple[float, float]] | None = None,
) -> Choice:
    """The backend for the bakes ahead.

    predicted_ms : what they would cost on numpy (:func:`predicted_numpy_ms`): decides whether
        building the kernels, and (without ``ctx``) a GL context and a trial, pay.
    gpu : the GPU on offer (a :class:`Gpu`, or a function giving one, called only when a GL
        context is wanted); None: CPU only (the API's default: the core imports no GL).
    ctx : a GL context already made (the editor's): the trial runs on it when nothing is
        remembered, whatever ``predicted_ms``.
    trial : () -> (cpu ms, gpu ms) in place of the GPU's own trial (tests).
    """
    if predicted_ms > BUILD_PAYS_MS and kernels.get() is None:
        kernels.ensure()
    cpu = backends.cpu()
    on_cpu = Choice(False, 0.0, 0.0, "", cpu.name, backend=cpu)
    if gpu is None or (ctx is None and not (any_gpu_wins() or predicted_ms > TRIAL_PAYS_MS)):
        return on_cpu
    try:
        if not hasattr(gpu, "backend"):
            gpu = gpu()
        if ctx is None:
            ctx = gpu.context()
        renderer = gpu.renderer(ctx)
        hit = remembered(renderer, cpu.name)
        if hit is None:
            cpu_ms, gpu_ms = (trial or (lambda: gpu.trial(ctx, cpu)))()
            hit = Choice(gpu_ms < GPU_MARGIN * cpu_ms, cpu_ms, gpu_ms, renderer, cpu.name, True)
            _remember(hit)
        return replace(hit, backend=gpu.backend(ctx, cpu) if hit.use_gpu else cpu)
    except Exception:  # noqa: BLE001 - no GL here (or a trial that failed): the CPU bakes
        return on_cpu


def best_ms(fn: Callable[[], object], repeats: int = TRIAL_REPEATS) -> float:
    """The best of ``repeats`` timed calls of ``fn`` after one warm-up call, in ms (trials)."""
    fn()  # warm: textures, programs, grids
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best * 1e3
