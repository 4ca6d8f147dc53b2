"""Keeps every lit sphere of the project baked: incremental re-bakes of what an edit touched."""

from __future__ import annotations

import copy
import time
import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from typing import NamedTuple

import numpy as np

from litsphere.core.baking import bake_policy
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.native import kernels
from litsphere.core.projectfile import schema
from litsphere.core.projectfile.bake_key import sphere_key  # what a bake reads, from the schema
from litsphere.render import gpu_bake as gpu_module  # looked up per call (tests replace it)


class BakeKey(NamedTuple):
    """What a sphere's shown bake is of: ``core.bake_key.sphere_key``, the bake knobs (sorted (name,
    value) pairs), and the drag resolution it was baked at (False: the sphere's own)."""

    sphere: tuple
    knobs: tuple
    drag_level: int | bool


class BakeJob(NamedTuple):
    """The exact bake in flight in the worker thread: its future, of sphere ``name`` by the
    baker in ``slot``, what it bakes (``key``), and the sphere's bake generation it started in
    (a synchronous bake since supersedes it)."""

    future: Future
    name: str
    slot: str
    key: BakeKey
    generation: int


class Baking:
    """One IncrementalBaker per sphere; a sphere is re-baked only when its JSON or knobs change.

    While the user drags a handle only the edited sphere changes, so only it is re-baked, and
    of it only the triangle being dragged (the baker keeps the other layers). Drag bakes are
    synchronous: the frame that moved the handle shows the re-baked sphere (the editor calls
    :meth:`update` after applying the frame's mouse, before drawing). With
    ``state.view.drag_resolution`` set (e.g. 256), a drag bakes the edited sphere at that
    resolution (blur scaled to match) and the release bakes it at its own resolution again.

    With ``drag_resolution`` < 0 (auto) the drag resolution follows the frame budget, see
    :meth:`drag_resolution`.

    With ``asynchronous`` (the default) that exact bake after a drag runs in a worker thread
    (numpy releases the GIL): the drag's image stays on screen until the exact one is in, a
    frame or a few later, so releasing the mouse costs no long frame. A worker result that a
    newer bake of the same sphere superseded is dropped. Every other bake (undo, a typed value,
    a new triangle, a new knob) is synchronous and exact.
    """

    #: The frame time a drag should stay under (issue 4: 33 ms), and the smallest drag bake.
    FRAME_BUDGET_MS = 33.0
    #: The share of it that auto mode plans for: the rest is headroom for the jitter of a shared
    #: machine (with 0.9, the 99th percentile went over).
    BUDGET_SHARE = 0.75
    MIN_DRAG_RESOLUTION = 128
    #: Predicted cost of a level against the next coarser one, before it was measured: four
    #: times the texels. (On numpy a bake's fixed costs made it 2-3x; on the compiled kernels a
    #: 512² drag bake in the editor is 3.5-4x the 256² one, and 3 let auto try 512 and miss.)
    LEVEL_COST_RATIO = 4.0
    #: What a drag frame adds to an idle one besides the bake (uploads, the re-shade), until
    #: drag frames have been measured.
    DRAG_EXTRA_MS = 5.0
    #: A sphere's first bake (opening a project, a new sphere) is a draft this size, made now;
    #: its own resolution follows in the worker, one sphere after another (issue 21: the demo
    #: at once, not after nine full bakes on the GUI thread).
    FIRST_RESOLUTION = 128

    def __init__(self, asynchronous: bool = True, warm: bool = True):
        self.other_ms = 15.0  # what a drag frame costs besides the bake (see note_frame)
        self._frames: dict[bool, list[float]] = {False: [], True: []}
        self.drag_levels: dict[str, int] = {}  # auto mode: the drag resolution of each sphere
        self.level_ms: dict[str, dict[int, float]] = {}  # auto: median drag bake by level
        self.exact_ms: dict[str, float] = {}  # the last bake of each sphere at its own size
        self._drag_seen: tuple[int, str] | None = None  # (id of the Drag, sphere) being tracked
        self._drag_ms: list[float] = []  # bake times of the current drag at its level
        self._over = 0  # consecutive drag bakes over budget
        self.bakers: dict[str, object] = {}
        self.keys: dict[str, BakeKey] = {}
        self.results: dict[str, object] = {}
        self.images_id: int | None = None
        self.last_ms: dict[str, float] = {}
        self.revision = -1
        self.failed: set[str] = set()
        self.asynchronous = asynchronous
        self.worker_ms = 0.0  # worker-thread bake time of the results the last update took in
        #: The bakers' own time in the last update, on this thread (not the uploads): what
        #: note_frame takes off a frame, so the uploads count with the rest of the frame.
        self.baked_ms = 0.0
        self._pool: ThreadPoolExecutor | None = None
        self._job: BakeJob | None = None  # the exact bake in flight, if any
        self._generation: dict[str, int] = {}  # bumped by every synchronous bake of a sphere
        self._unreported: list[str] = []  # spheres re-baked outside update() (exact_rgb)
        # The compiled kernels are built or loaded in a background thread (a compile runs in a
        # subprocess: no frame waits on it); bakes use them from the frame they are ready in.
        self._path = kernels.label()
        self.last_path = self._path  #: what baked the last result taken in (the status bar)
        #: The CPU-or-GPU decision (core.bake_policy), made once the CPU path is settled.
        self.choice = None
        #: With the GPU chosen: fn(sphere, images, settings) -> BakeResult, run synchronously.
        self.gpu_bake = None
        if warm:
            kernels.warm_async()

    @property
    def busy(self) -> bool:
        """Whether an exact bake is running in the worker (its result comes in a later update)."""
        return self._job is not None

    def wait(self) -> None:
        """Block until the bake in flight (if any) has finished; its result is taken next update."""
        if self._job is not None:
            self._job.future.result()

    def _take_job(self, state, changed: list[str], block: bool = False) -> None:
        """Take in the finished worker bake, unless a synchronous bake superseded it."""
        job = self._job
        if job is None or not (block or job.future.done()):
            return
        self._job = None
        name, key = job.name, job.key
        result, exc, ms = job.future.result()
        if job.generation != self._generation.get(name, 0) or name not in state.project.spheres:
            return  # outdated by a newer bake (or the sphere is gone)
        if exc is not None:
            self._fail(state, name, key, exc)
            return
        self._accept(state, name, key, result, ms)
        self.worker_ms += ms
        changed.append(name)

    def _accept(self, state, name: str, key: BakeKey, result, ms: float,
                path: str | None = None) -> None:
        self.failed.discard(name)
        self.last_path = path or self.path
        self.last_ms[name] = ms
        if not key.drag_level:
            self.exact_ms[name] = ms
        self.keys[name] = key
        self.results[name] = result
        state.coverage[name] = result.coverage
        state.warnings[name] = list(result.warnings)

    def _fail(self, state, name: str, key: BakeKey, exc: Exception) -> None:
        state.error(f"lit sphere {name!r} could not be baked: {exc}")
        self.keys[name] = key
        self.failed.add(name)  # reported once; tried again when the sphere changes

    def update(self, state, images: dict) -> list[str]:
        """Bake what changed; returns the names of the spheres whose image changed."""
        changed, self._unreported = self._unreported, []  # results taken in since: upload them
        self.worker_ms = 0.0
        self.baked_ms = 0.0
        if id(images) != self.images_id:
            if self._job is not None:
                self._job.future.result()
                self._job = None  # baked from the old images: dropped
            self.bakers.clear()
            self.keys.clear()
            self.images_id = id(images)
            self.revision = -1
        self._take_job(state, changed)
        if (state.revision == self.revision and self._job is None and not self.drafts()
                and name_set(state) == set(self.results) | set(self.failed)):
            return list(dict.fromkeys(changed))
        self._note_path()
        spheres = state.project.spheres
        if state.drag is not None and state.sphere_name in spheres:
            # A drag edits only its own sphere: the others are not looked at (their keys cost
            # ~0.1 ms each), and the next frame after the drag looks at them all again.
            self.revision = -1
            spheres = {state.sphere_name: spheres[state.sphere_name]}
        else:
            self.revision = state.revision
        for name, sphere in spheres.items():
            self._update_sphere(state, images, name, sphere, changed)
        for name in list(self.results):
            if name not in state.project.spheres:
                self.results.pop(name, None)
                for slot in [k for k in self.bakers if k == name or k.startswith(name + "\0")]:
                    self.bakers.pop(slot)
                self.keys.pop(name, None)
                for memo in (self.drag_levels, self.level_ms, self.exact_ms):
                    memo.pop(name, None)
        self.failed &= name_set(state)
        if changed:
            state.bake_ms = sum(self.last_ms.get(n, 0.0) for n in changed)
        return list(dict.fromkeys(changed))  # an update may take a worker's bake, then bake

    def exact_rgb(self, state, images: dict, name: str) -> np.ndarray | None:
        """The sphere ``name`` at its own resolution as it is now, for exports: the result
        shown when it is that, else the exact bake, waited for (the worker's) or made now."""
        sphere = state.project.spheres.get(name)
        if sphere is None:
            return None
        if not self._exact_shown(name, sphere):
            self._take_job(state, self._unreported, block=True)
        if not self._exact_shown(name, sphere):
            self._update_sphere(state, images, name, sphere, self._unreported, synchronous=True)
        return self.rgb(name) if self._exact_shown(name, sphere) else None

    def drafts(self) -> list[str]:
        """The spheres shown as a smaller bake (a drag's or a first draft) than their own."""
        return [n for n, k in self.keys.items() if k.drag_level and n in self.results]

    def _exact_shown(self, name: str, sphere) -> bool:
        key = self.keys.get(name)
        return self.full(name) and key is not None and key.sphere == sphere_key(sphere)

    def _update_sphere(self, state, images, name: str, sphere, changed: list[str],
                       synchronous: bool = False) -> None:
        knobs = {"supersample": int(state.view.supersample)}
        dragged = state.drag is not None and name == state.sphere_name and not synchronous
        first = (not dragged and not synchronous and self.asynchronous and self.gpu_bake is None
                 and name not in self.results and name not in self.failed)
        lod = (self.drag_resolution(state, name, sphere) if dragged
               else self.FIRST_RESOLUTION if first else 0)
        fast = bool(lod) and sphere.resolution > lod
        key = BakeKey(sphere_key(sphere), tuple(sorted(knobs.items())), lod if fast else False)
        if self.keys.get(name) == key and (name in self.results or name in self.failed):
            return
        slot = f"{name}\0{lod}" if fast else name  # each level keeps its layers cached
        if self._job is not None and self._job.name == name:
            if self._job.key == key:
                return  # that very bake is running
            if self._job.slot == slot:
                self._take_job(state, changed, block=True)  # the baker is ours again
                if self.keys.get(name) == key:
                    return
        try:
            settings = BakeSettings.for_sphere(sphere, **knobs)
            if fast:
                settings = BakeSettings(resolution=lod, fill=sphere.fill, **knobs,
                                        blur=schema.blur_at(sphere.blur, sphere.resolution, lod))
        except Exception as exc:  # noqa: BLE001 - a bad sphere must not stop the editor
            self._fail(state, name, key, exc)
            return
        baker = self.bakers.get(slot)
        if baker is None:
            baker = self.bakers[slot] = IncrementalBaker(images)
        if self.gpu_bake is not None:  # the GPU bakes on this (the GL) thread, from scratch
            gpu = self.gpu_bake
            baker = _Whole(lambda sphere, st: gpu(sphere, images, st))
        shown = self.keys.get(name)
        after_drag = (not dragged and shown is not None and bool(shown.drag_level)
                      and name in self.results)
        if after_drag and self.asynchronous and not synchronous and self.gpu_bake is None:
            if self._job is not None:
                return  # the worker bakes another sphere: this one's draft stays till then
            if self._pool is None:
                self._pool = ThreadPoolExecutor(1, thread_name_prefix="litsphere-bake")
            job = self._pool.submit(_bake, baker, copy.deepcopy(sphere), settings)
            self._job = BakeJob(job, name, slot, key, self._generation.get(name, 0))
            return
        self._generation[name] = self._generation.get(name, 0) + 1
        path = self.path  # the kernels may come in during the bake: say what it started on
        result, exc, ms = _bake(baker, sphere, settings)
        self.baked_ms += ms
        if exc is not None:
            self._fail(state, name, key, exc)
            return
        self._accept(state, name, key, result, ms, path)
        changed.append(name)
        if dragged and state.view.drag_resolution < 0:
            self._adapt(name, sphere, lod or sphere.resolution, ms)

    @property
    def path(self) -> str:
        """What bakes now: 'GPU', 'kernels' (compiled) or 'numpy' (shown in the status bar)."""
        return "GPU" if self.gpu_bake is not None else kernels.label()

    def choose_bake(self, ctx, trial=None, gpu=None) -> None:
        """Once the CPU path is settled (the kernels loaded, or not to be had): take the GPU bake
        if it measured faster here (``core.bake_policy.choose``: remembered per GL renderer,
        else a short trial on ``ctx`` on this thread, about 0.1 s once). trial: () -> (cpu ms,
        gpu ms), gpu: a ``bake_policy.Gpu`` in place of ``render.gpu_bake.GPU`` (tests)."""
        if self.choice is not None or not kernels.settled():
            return
        self.choice = bake_policy.choose(gpu=gpu or gpu_module.GPU, ctx=ctx, trial=trial)
        if trial is None and self.choice.measured:
            ctx.screen.use()  # the trial bound its own framebuffers
        if self.choice.use_gpu:
            backend = self.choice.backend
            self.gpu_bake = lambda sphere, images, st: bake_sphere(sphere, images, st,
                                                                   backend=backend)
            self.level_ms.clear()
            self.exact_ms.clear()

    def _note_path(self) -> None:
        """When the kernels come in, the bake times measured so far are stale: auto mode
        learns the drag levels again (it then reaches the finer ones)."""
        path = kernels.label()
        if path != self._path:
            self._path = path
            self.level_ms.clear()
            self.exact_ms.clear()

    # ------------------------------------------------------------------ drag resolution
    def note_frame(self, frame_ms: float, bake_ms: float, dragging: bool) -> None:
        """Measure what a drag frame costs besides its bake (``bake_ms``: the bakers' own time,
        :attr:`baked_ms`; the upload of what they made is the rest of the frame's, as it grows
        with the resolution the bake chose too): the median of the last 30 drag
        frames once there are 5, else of the last 30 other frames plus DRAG_EXTRA_MS (medians:
        a slow frame, a file load or the first bakes, does not throw it off)."""
        recent = self._frames[bool(dragging)]
        recent.append(frame_ms - bake_ms)
        del recent[:-30]
        drags = self._frames[True]
        if len(drags) >= 5:
            self.other_ms = float(np.median(drags))
        elif self._frames[False]:
            self.other_ms = float(np.median(self._frames[False])) + self.DRAG_EXTRA_MS

    @property
    def budget_ms(self) -> float:
        """What one drag bake may take so that the frame stays under FRAME_BUDGET_MS."""
        return max(2.0, self.BUDGET_SHARE * self.FRAME_BUDGET_MS - self.other_ms)

    def levels(self, sphere) -> list[int]:
        """Drag resolutions of a sphere, finest first: its own, halved down to the minimum."""
        out = [int(sphere.resolution)]
        while out[-1] // 2 >= self.MIN_DRAG_RESOLUTION:
            out.append(out[-1] // 2)
        return out

    def drag_resolution(self, state, name: str, sphere) -> int:
        """The resolution the edited sphere bakes at during the current drag (0: its own).

        ``view.drag_resolution`` > 0 fixes it, 0 means always the sphere's own, < 0 (auto)
        keeps the frame in budget: a drag starts at the finest level whose bake is predicted
        to fit (:meth:`_choose`) and drops a level when two bakes in a row take more than the
        budget.
        """
        fixed = int(state.view.drag_resolution)
        if fixed >= 0:
            return fixed
        levels = self.levels(sphere)
        drag_id = (id(state.drag), name)
        if self._drag_seen != drag_id:
            self._drag_seen, self._drag_ms, self._over = drag_id, [], 0
            self.drag_levels[name] = self._choose(name, levels)
        level = self.drag_levels.get(name, levels[-1])
        return 0 if level == levels[0] else level

    def _choose(self, name: str, levels: list[int]) -> int:
        """The finest level whose predicted drag bake fits the budget. Predicted, coarse to
        fine: the median of the last drag at that level when there was one, else
        LEVEL_COST_RATIO times the next coarser level's, else the level's share of the last
        exact bake (an upper bound: a drag re-bakes only what it touched)."""
        known = self.level_ms.get(name, {})
        exact = self.exact_ms.get(name)
        predicted: dict[int, float] = {}
        for k in range(len(levels) - 1, -1, -1):
            level = levels[k]
            if level in known:
                predicted[level] = known[level]
            elif k + 1 < len(levels):
                predicted[level] = self.LEVEL_COST_RATIO * predicted[levels[k + 1]]
            elif exact is not None:
                predicted[level] = exact * (level / levels[0]) ** 2
        if not predicted:
            return levels[min(1, len(levels) - 1)]
        for level in levels:
            if predicted[level] <= self.budget_ms:
                return level
        return levels[-1]

    def _adapt(self, name: str, sphere, level: int, ms: float) -> None:
        """After a drag bake at ``level``: remember its cost, drop a level when two bakes in a
        row were over budget."""
        self._drag_ms.append(ms)
        self.level_ms.setdefault(name, {})[level] = float(np.median(self._drag_ms))
        self._over = self._over + 1 if ms > self.budget_ms else 0
        levels = self.levels(sphere)
        if self._over >= 2 and level in levels and level != levels[-1]:
            self.drag_levels[name] = levels[levels.index(level) + 1]
            self._drag_ms, self._over = [], 0

    def full(self, name: str) -> bool:
        """Whether the result of ``name`` is at the sphere's own resolution (not a drag preview)."""
        result = self.results.get(name)
        key = self.keys.get(name)
        return result is not None and key is not None and not key.drag_level

    def rgb(self, name: str) -> np.ndarray | None:
        result = self.results.get(name)
        return None if result is None else result.rgb


class _Whole:
    """A bake function with IncrementalBaker's ``bake(sphere, settings)`` (the GPU bake)."""

    def __init__(self, fn):
        self.bake = fn


def _bake(baker, sphere, settings) -> tuple[object, Exception | None, float]:
    """(result, None, ms) or (None, exception, ms): runs on the GUI thread or the worker."""
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = baker.bake(sphere, settings)
    except Exception as exc:  # noqa: BLE001 - a bad sphere must not stop the editor
        return None, exc, (time.perf_counter() - t0) * 1000.0
    return result, None, (time.perf_counter() - t0) * 1000.0


def name_set(state) -> set[str]:
    return set(state.project.spheres)
