"""Keeps every lit sphere of the project baked: incremental re-bakes of what an edit touched."""

from __future__ import annotations

import time

import numpy as np


class Baking:
    """One IncrementalBaker per sphere; a sphere is re-baked only when its JSON or knobs change.

    While the user drags a handle only the edited sphere changes, so only it is re-baked, and
    of it only the triangle being dragged (the baker keeps the other layers). With
    ``state.view.drag_resolution`` set (default 256), a drag bakes the edited sphere at that
    resolution (blur scaled to match) and the release bakes it at its own resolution again.
    """

    def __init__(self):
        self.bakers: dict[str, object] = {}
        self.keys: dict[str, tuple] = {}
        self.results: dict[str, object] = {}
        self.images_id: int | None = None
        self.last_ms: dict[str, float] = {}
        self.revision = -1
        self.failed: set[str] = set()

    def update(self, state, images: dict) -> list[str]:
        """Bake what changed; returns the names of the spheres whose image changed."""
        from litsphere.core.bake import BakeSettings, IncrementalBaker

        if id(images) != self.images_id:
            self.bakers.clear()
            self.keys.clear()
            self.images_id = id(images)
            self.revision = -1
        if state.revision == self.revision and name_set(state) == set(self.results) | set(self.failed):
            return []
        self.revision = state.revision
        knobs = {"supersample": int(state.view.supersample)}
        lod = state.view.drag_resolution if state.drag is not None else 0
        changed = []
        for name, sphere in state.project.spheres.items():
            fast = bool(lod) and name == state.sphere_name and sphere.resolution > lod
            key = (sphere_key(sphere), tuple(sorted(knobs.items())), fast)
            if self.keys.get(name) == key and (name in self.results or name in self.failed):
                continue
            slot = name + "\0lod" if fast else name  # the full-resolution layers stay cached
            baker = self.bakers.get(slot)
            if baker is None:
                baker = self.bakers[slot] = IncrementalBaker(images)
            t0 = time.perf_counter()
            try:
                settings = BakeSettings.for_sphere(sphere, **knobs)
                if fast:
                    scale = lod / sphere.resolution
                    settings = BakeSettings(resolution=lod, blur=sphere.blur * scale,
                                            fill=sphere.fill, **knobs)
                import warnings

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    result = baker.bake(sphere, settings)
            except Exception as exc:  # noqa: BLE001 - a bad sphere must not stop the editor
                state.error(f"lit sphere {name!r} could not be baked: {exc}")
                self.keys[name] = key
                self.failed.add(name)  # reported once; tried again when the sphere changes
                continue
            self.failed.discard(name)
            self.last_ms[name] = (time.perf_counter() - t0) * 1000.0
            self.keys[name] = key
            self.results[name] = result
            state.coverage[name] = result.coverage
            state.warnings[name] = list(result.warnings)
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
        return changed

    def full(self, name: str) -> bool:
        """Whether the result of ``name`` is at the sphere's own resolution (not a drag preview)."""
        result = self.results.get(name)
        key = self.keys.get(name)
        return result is not None and key is not None and not key[2]

    def rgb(self, name: str) -> np.ndarray | None:
        result = self.results.get(name)
        return None if result is None else result.rgb


def name_set(state) -> set[str]:
    return set(state.project.spheres)


def sphere_key(sphere) -> tuple:
    """Everything of a sphere that its bake depends on, cheaply (no JSON), exactly (raw bytes)."""
    return (
        int(sphere.resolution), float(sphere.blur), sphere.fill,
        tuple((p.id, p.image, p.points.tobytes(), p.midpoints.tobytes()) for p in sphere.planar),
        tuple((t.planar, t.normals.tobytes()) for t in sphere.spherical),
    )
