"""Keeps every lit sphere of the project baked: incremental re-bakes of what an edit touched."""

from __future__ import annotations

import copy
import time
import warnings
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np


class Baking:
    """One IncrementalBaker per sphere; a sphere is re-baked only when its JSON or knobs change.

    While the user drags a handle only the edited sphere changes, so only it is re-baked, and
    of it only the triangle being dragged (the baker keeps the other layers). With
    ``state.view.drag_resolution`` set (default 256), a drag bakes the edited sphere at that
    resolution (blur scaled to match) and the release bakes it at its own resolution again.

    With ``asynchronous`` (the default) the drag's re-bakes run in a worker thread (numpy
    releases the GIL), so the GUI thread draws the frame meanwhile: each frame shows the newest
    finished bake, one frame behind the mouse, and a new bake starts from the newest edit. A
    result that an edit outdated while it ran is still shown (it is newer than the last); one
    that a synchronous bake superseded (the release) is dropped. The bake on release is
    synchronous and exact, as is every bake outside a drag.
    """

    def __init__(self, asynchronous: bool = True):
        self.bakers: dict[str, object] = {}
        self.keys: dict[str, tuple] = {}
        self.results: dict[str, object] = {}
        self.images_id: int | None = None
        self.last_ms: dict[str, float] = {}
        self.revision = -1
        self.failed: set[str] = set()
        self.asynchronous = asynchronous
        self.worker_ms = 0.0  # worker-thread bake time of the results the last update took in
        self._pool: ThreadPoolExecutor | None = None
        # the bake in flight: (future, sphere name, baker slot, key, generation of the name)
        self._job: tuple[Future, str, str, tuple, int] | None = None
        self._generation: dict[str, int] = {}  # bumped by every synchronous bake of a sphere

    def wait(self) -> None:
        """Block until the bake in flight (if any) has finished; its result is taken next update."""
        if self._job is not None:
            self._job[0].result()

    def _take_job(self, state, changed: list[str], block: bool = False) -> None:
        """Take in the finished worker bake, unless a synchronous bake superseded it."""
        if self._job is None or not (block or self._job[0].done()):
            return
        future, name, _slot, key, gen = self._job
        self._job = None
        result, exc, ms = future.result()
        if gen != self._generation.get(name, 0) or name not in state.project.spheres:
            return  # outdated by the release bake (or the sphere is gone)
        if exc is not None:
            state.error(f"lit sphere {name!r} could not be baked: {exc}")
            self.keys[name] = key
            self.failed.add(name)
            return
        self._accept(state, name, key, result, ms)
        self.worker_ms += ms
        changed.append(name)

    def _accept(self, state, name: str, key: tuple, result, ms: float) -> None:
        self.failed.discard(name)
        self.last_ms[name] = ms
        self.keys[name] = key
        self.results[name] = result
        state.coverage[name] = result.coverage
        state.warnings[name] = list(result.warnings)

    def update(self, state, images: dict) -> list[str]:
        """Bake what changed; returns the names of the spheres whose image changed."""
        from litsphere.core.bake import BakeSettings, IncrementalBaker

        changed: list[str] = []
        self.worker_ms = 0.0
        if id(images) != self.images_id:
            if self._job is not None:
                self._job[0].result()
                self._job = None  # baked from the old images: dropped
            self.bakers.clear()
            self.keys.clear()
            self.images_id = id(images)
            self.revision = -1
        self._take_job(state, changed)
        if (state.revision == self.revision and self._job is None and not self._behind
                and name_set(state) == set(self.results) | set(self.failed)):
            return changed
        self.revision = state.revision
        self._behind = False
        knobs = {"supersample": int(state.view.supersample)}
        lod = state.view.drag_resolution if state.drag is not None else 0
        for name, sphere in state.project.spheres.items():
            fast = bool(lod) and name == state.sphere_name and sphere.resolution > lod
            key = (sphere_key(sphere), tuple(sorted(knobs.items())), fast)
            if self.keys.get(name) == key and (name in self.results or name in self.failed):
                continue
            slot = name + "\0lod" if fast else name  # the full-resolution layers stay cached
            if self._job is not None and self._job[1] == name:
                if self._job[3] == key:
                    continue  # that very bake is running
                if state.drag is not None and self.asynchronous and self._job[2] == slot:
                    self._behind = True  # start the newest edit once this one is in
                    continue
                self._take_job(state, changed, block=True)  # the baker is ours again
                if self.keys.get(name) == key:
                    continue
            baker = self.bakers.get(slot)
            if baker is None:
                baker = self.bakers[slot] = IncrementalBaker(images)
            try:
                settings = BakeSettings.for_sphere(sphere, **knobs)
                if fast:
                    scale = lod / sphere.resolution
                    settings = BakeSettings(resolution=lod, blur=sphere.blur * scale,
                                            fill=sphere.fill, **knobs)
            except Exception as exc:  # noqa: BLE001 - a bad sphere must not stop the editor
                state.error(f"lit sphere {name!r} could not be baked: {exc}")
                self.keys[name] = key
                self.failed.add(name)  # reported once; tried again when the sphere changes
                continue
            dragged = state.drag is not None and name == state.sphere_name
            if dragged and self.asynchronous and self._job is None:
                if self._pool is None:
                    self._pool = ThreadPoolExecutor(1, thread_name_prefix="litsphere-bake")
                job = self._pool.submit(_bake, baker, copy.deepcopy(sphere), settings)
                self._job = (job, name, slot, key, self._generation.get(name, 0))
                continue
            self._generation[name] = self._generation.get(name, 0) + 1
            result, exc, ms = _bake(baker, sphere, settings)
            if exc is not None:
                state.error(f"lit sphere {name!r} could not be baked: {exc}")
                self.keys[name] = key
                self.failed.add(name)  # reported once; tried again when the sphere changes
                continue
            self._accept(state, name, key, result, ms)
            changed.append(name)
        for name in list(self.results):
            if name not in state.project.spheres:
                self.results.pop(name, None)
                self.bakers.pop(name, None)
                self.bakers.pop(name + "\0lod", None)
                self.keys.pop(name, None)
        self.failed &= name_set(state)
        if changed:
            state.bake_ms = sum(self.last_ms.get(n, 0.0) for n in changed)
        return list(dict.fromkeys(changed))  # a release may take the drag's bake, then bake

    _behind = False  # an edit waits for the worker: look again next frame even if none follows

    def full(self, name: str) -> bool:
        """Whether the result of ``name`` is at the sphere's own resolution (not a drag preview)."""
        result = self.results.get(name)
        key = self.keys.get(name)
        return result is not None and key is not None and not key[2]

    def rgb(self, name: str) -> np.ndarray | None:
        result = self.results.get(name)
        return None if result is None else result.rgb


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


def sphere_key(sphere) -> tuple:
    """Everything of a sphere that its bake depends on, cheaply (no JSON), exactly (raw bytes)."""
    return (
        int(sphere.resolution), float(sphere.blur), sphere.fill,
        tuple((p.id, p.image, p.points.tobytes(), p.midpoints.tobytes()) for p in sphere.planar),
        tuple((t.planar, t.normals.tobytes()) for t in sphere.spherical),
    )
