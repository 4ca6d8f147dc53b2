"""CPU or GPU bake: whichever measured faster on this machine, remembered per GPU renderer.

A short timed trial (:func:`run_trial`: the 84-triangle capture at 256², fill on, best of three
of each bake) decides once per GPU renderer string and CPU bake path (compiled kernels or numpy);
the result is kept in ``<user cache>/bake-choice.json`` (``kernels.cache_dir()``), so later
starts only read it. A cache that cannot be read is measured again; one that cannot be written
leaves the choice unremembered (the bake is the same either way). The editor measures at start
(its GL context is there anyway); ``litsphere bake`` only reads the remembered choice, and
measures only when the bake ahead is long enough to pay for a GL context and the trial.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from litsphere.core import kernels
from litsphere.core.atomic import atomic_write_bytes, ensure_folder
from litsphere.core.bake import BakeSettings, bake_sphere
from litsphere.errors import InputError

FILE = "bake-choice.json"
#: The GPU must beat the CPU by this factor to be chosen (a tie keeps the simpler CPU path).
GPU_MARGIN = 0.9
TRIAL_RESOLUTION = 256
TRIAL_REPEATS = 3


@dataclass(frozen=True)
class Choice:
    """use_gpu: whether the GPU bake is used; cpu_ms, gpu_ms: the trial's best times; renderer:
    the GL renderer string; cpu_path: 'kernels' or 'numpy'; measured: measured by this process
    (False: read from the cache)."""

    use_gpu: bool
    cpu_ms: float
    gpu_ms: float
    renderer: str
    cpu_path: str
    measured: bool = False

    @property
    def label(self) -> str:
        """'GPU' or the CPU path ('kernels', 'numpy'): what the status bar and the CLI say."""
        return "GPU" if self.use_gpu else self.cpu_path


def _path() -> Path:
    return kernels.cache_dir() / FILE


def _key(renderer: str, cpu_path: str) -> str:
    return f"{renderer} | cpu: {cpu_path}"


def _read() -> dict:
    try:
        data = json.loads(_path().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def remembered(renderer: str, cpu_path: str | None = None) -> Choice | None:
    """The choice kept for this renderer and CPU path (default: the current one), or None."""
    cpu_path = cpu_path or kernels.label()
    entry = _read().get(_key(renderer, cpu_path))
    try:
        return Choice(bool(entry["use_gpu"]), float(entry["cpu_ms"]), float(entry["gpu_ms"]),
                      renderer, cpu_path)
    except (TypeError, KeyError, ValueError):
        return None


def any_gpu_wins() -> bool:
    """Whether some remembered trial on this machine chose the GPU (the CLI opens a GL context
    only then)."""
    return any(isinstance(v, dict) and v.get("use_gpu") is True for v in _read().values())


def _remember(choice: Choice) -> None:
    """Write the choice into the cache file atomically; a cache that cannot be written is left."""
    data = _read()
    entry = asdict(choice)
    entry.pop("measured")
    data[_key(choice.renderer, choice.cpu_path)] = entry
    path = _path()
    with contextlib.suppress(OSError, InputError):
        ensure_folder(path.parent)
        atomic_write_bytes(path, json.dumps(data, indent=1, sort_keys=True).encode("utf-8"))


def choose(renderer: str, trial: Callable[[], tuple[float, float]]) -> Choice:
    """The remembered choice for ``renderer`` and the current CPU path, else ``trial()`` ->
    (cpu ms, gpu ms), decided (GPU when below GPU_MARGIN × CPU) and remembered."""
    cpu_path = kernels.label()
    hit = remembered(renderer, cpu_path)
    if hit is not None:
        return hit
    cpu_ms, gpu_ms = trial()
    choice = Choice(gpu_ms < GPU_MARGIN * cpu_ms, cpu_ms, gpu_ms, renderer, cpu_path, True)
    _remember(choice)
    return choice


def _best_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm: textures, programs, grids
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def run_trial(ctx, repeats: int = TRIAL_REPEATS) -> tuple[float, float]:
    """(best CPU bake ms, best GPU bake ms) of the 84-triangle capture at TRIAL_RESOLUTION with
    the fill, the GPU's on ``ctx`` (a moderngl context, current on this thread)."""
    from litsphere.core import synthetic  # lazy: +12 ms to each `litsphere bake` (few try)
    from litsphere.render.gpu_bake import gpu_bake  # lazy: +11 ms to each `litsphere bake`

    sph, images = synthetic.synthetic_sphere(4, 12, TRIAL_RESOLUTION, 256)
    st = BakeSettings(resolution=TRIAL_RESOLUTION)
    cpu = _best_ms(lambda: bake_sphere(sph, images, st), repeats)
    gpu = _best_ms(lambda: gpu_bake(sph, images, st, ctx=ctx), repeats)
    return cpu, gpu


def renderer_of(ctx) -> str:
    """The GL renderer string of a moderngl context ('?' when it cannot be read)."""
    try:
        return str(ctx.info["GL_RENDERER"])
    except Exception:  # noqa: BLE001 - any driver: the choice then keys on '?'
        return "?"
