"""The editor's state in plain objects: project, selection, tool, undo history, messages.

The GUI functions only read and write an :class:`EditorState`; every edit goes through one of
its methods, so the same edits can be made (and tested) without a window.
"""

from __future__ import annotations

import copy
import time
from collections import deque
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core.limits import blur_in_bounds
from litsphere.core.options import (
    DEFAULT_FILL,
    DEFAULT_RESOLUTION,
    LOOKUPS,
    MAX_RESOLUTION,
    MIN_RESOLUTION,
)
from litsphere.editor import geometry
from litsphere.editor.history import History


class Tool(str, Enum):
    SELECT = "select"
    ADD_TRIANGLE = "add"
    CIRCLE = "circle"


@dataclass
class Message:
    level: str  # "info" | "warning" | "error"
    text: str
    time: float = field(default_factory=time.time)


@dataclass
class Drag:
    """What the mouse is dragging: a handle of the selection, or the view itself."""

    kind: str  # "planar_vertex" | "planar_mid" | "spherical_vertex" | "planar_move" | ...
    index: int = 0
    start: Any = None


@dataclass
class CircleGesture:
    """The circle tool's drag in image pixels: from the centre ``start`` (2,) to ``end`` (2,);
    ``ellipse`` (Shift held) takes the two radii from the drag's x and y separately."""

    start: np.ndarray
    end: np.ndarray
    ellipse: bool = False

    def radii(self) -> tuple[float, float]:
        d = np.abs(np.asarray(self.end, float) - np.asarray(self.start, float))
        if self.ellipse:
            return float(d[0]), float(d[1])
        r = float(np.hypot(d[0], d[1]))
        return r, r


@dataclass
class ViewSettings:
    """Preview and bake knobs that are not part of the project file."""

    supersample: int = 1
    drag_resolution: int = -1  # bake resolution while dragging (0: full, < 0: auto)
    lookup: str = LOOKUPS[0]
    ortho: bool = False
    yaw: float = 25.0
    pitch: float = 10.0
    distance_scale: float = 1.0
    pan: tuple[float, float] = (0.0, 0.0)
    background: tuple[float, float, float] = (0.16, 0.16, 0.18)
    default_shape: str = "sphere"  # what the preview shows with no mesh: "sphere" | "bunny"


def _core():
    from litsphere.core import capture, project

    return capture, project


class EditorState:
    """Everything the editor knows, outside of GL objects and ImGui."""

    def __init__(self, project, *, sphere: str | None = None):
        self.messages: deque[Message] = deque(maxlen=200)
        self.view = ViewSettings()
        self.tool = Tool.SELECT
        self.pending: list[tuple[float, float]] = []  # clicks of the add-triangle tool
        self.gesture: CircleGesture | None = None  # the circle tool's drag, while it lasts
        self.drag: Drag | None = None
        self.revision = 0  # bumped on every change of the live project (drag frames included)
        self.coverage: dict[str, np.ndarray] = {}  # last bake's coverage per sphere (placement)
        self.warnings: dict[str, list[str]] = {}
        self.bake_ms = 0.0
        self.frame_ms = 0.0
        self.close_requested = False
        self.exit_now = False
        self.set_project(project, sphere=sphere)

    # ------------------------------------------------------------------ project
    def set_project(self, project, *, sphere: str | None = None) -> None:
        """Start editing ``project`` (new or opened): history and selection are reset."""
        self.project = project
        snap = project.to_dict()
        self.history = History(snap)
        self.saved: bytes | None = self.history.packed  # None: never saved (recovered work)
        names = list(project.spheres)
        self.sphere_name = sphere if sphere in project.spheres else (names[0] if names else "")
        self.selected_planar: str | None = None
        self.selected_spherical: int | None = None
        self.image_name = self._default_image()
        self.pending.clear()
        self.gesture = None
        self.drag = None
        self.coverage.clear()
        self.changed()

    def _default_image(self) -> str | None:
        sphere = self.sphere
        if sphere is not None and sphere.planar:
            return sphere.planar[0].image
        return next(iter(self.project.images), None)

    @property
    def path(self) -> Path | None:
        return self.project.path

    @property
    def sphere(self):
        return self.project.spheres.get(self.sphere_name)

    @property
    def dirty(self) -> bool:
        return self.saved != self.history.packed or self.drag is not None

    def mark_saved(self) -> None:
        self.saved = self.history.packed

    def changed(self) -> None:
        """The live project changed (a drag frame, an edit): re-bake and redraw."""
        self.revision += 1

    def commit(self, label: str) -> bool:
        """Record the live project as one undo step named ``label``."""
        self.changed()
        return self.history.commit(self.project.to_dict(), label)

    def _restore(self, snap: dict | None) -> bool:
        if snap is None:
            return False
        _, project_mod = _core()
        old = self.project
        new = project_mod.Project.from_dict(snap, old.base_dir, source=old.path)
        new.path = old.path
        self.project = new
        if self.sphere_name not in new.spheres:
            self.sphere_name = next(iter(new.spheres), "")
        self._check_selection()
        self.changed()
        return True

    def undo(self) -> bool:
        self.drag = None
        label = self.history.undo_label
        ok = self._restore(self.history.undo())
        if ok:
            self.info(f"Undid: {label}")
        return ok

    def redo(self) -> bool:
        self.drag = None
        label = self.history.redo_label
        ok = self._restore(self.history.redo())
        if ok:
            self.info(f"Redid: {label}")
        return ok

    # ------------------------------------------------------------------ messages
    def info(self, text: str) -> None:
        self.messages.append(Message("info", text))

    def warn(self, text: str) -> None:
        self.messages.append(Message("warning", text))

    def error(self, text: str) -> None:
        self.messages.append(Message("error", text))

    @property
    def last_message(self) -> Message | None:
        return self.messages[-1] if self.messages else None

    # ------------------------------------------------------------------ selection
    def _check_selection(self) -> None:
        sphere = self.sphere
        if sphere is None:
            self.selected_planar, self.selected_spherical = None, None
            return
        if self.selected_planar is not None and sphere.planar_by_id(self.selected_planar) is None:
            self.selected_planar = None
        if self.selected_spherical is not None and not (
            0 <= self.selected_spherical < len(sphere.spherical)
        ):
            self.selected_spherical = None

    def select_sphere(self, name: str) -> None:
        if name in self.project.spheres and name != self.sphere_name:
            self.sphere_name = name
            self.selected_planar, self.selected_spherical = None, None
            self.pending.clear()
            image = self._default_image()
            if image is not None:
                self.image_name = image
            self.changed()

    def select_planar(self, pid: str | None) -> None:
        self.selected_planar = pid
        sphere = self.sphere
        if pid is None or sphere is None:
            self.selected_spherical = None
            return
        planar = sphere.planar_by_id(pid)
        if planar is not None:
            self.image_name = planar.image
        cur = self.selected_spherical
        if cur is None or cur >= len(sphere.spherical) or sphere.spherical[cur].planar != pid:
            idx = [i for i, s in enumerate(sphere.spherical) if s.planar == pid]
            self.selected_spherical = idx[0] if idx else None

    def select_spherical(self, index: int | None) -> None:
        sphere = self.sphere
        if index is None or sphere is None or not 0 <= index < len(sphere.spherical):
            self.selected_spherical = None
            return
        self.selected_spherical = index
        self.selected_planar = sphere.spherical[index].planar
        planar = sphere.planar_by_id(self.selected_planar)
        if planar is not None:
            self.image_name = planar.image

    @property
    def planar(self):
        sphere = self.sphere
        if sphere is None or self.selected_planar is None:
            return None
        return sphere.planar_by_id(self.selected_planar)

    @property
    def spherical(self):
        sphere = self.sphere
        if sphere is None or self.selected_spherical is None:
            return None
        if not 0 <= self.selected_spherical < len(sphere.spherical):
            return None
        return sphere.spherical[self.selected_spherical]

    # ------------------------------------------------------------------ triangle edits
    def _new_id(self) -> str:
        used = {p.id for s in self.project.spheres.values() for p in s.planar}
        k = 0
        while f"t{k}" in used:
            k += 1
        return f"t{k}"

    def _free_normals(self, points) -> np.ndarray:
        centre, radius = geometry.free_spot(self.coverage.get(self.sphere_name))
        return geometry.place_like(points, centre, radius)

    def add_planar(self, points) -> str | None:
        """Add a planar triangle on the shown image, with a spherical triangle placed over
        normals not yet covered. points : (3, 2) image pixels. Returns its id."""
        capture, _ = _core()
        sphere = self.sphere
        if sphere is None or self.image_name is None:
            self.error("Add a lit sphere and an image first")
            return None
        pts = np.asarray(points, dtype=np.float64).reshape(3, 2)
        pid = self._new_id()
        sphere.planar.append(
            capture.PlanarTriangle(id=pid, image=self.image_name, points=pts,
                                   midpoints=np.full(3, 0.5))
        )
        sphere.spherical.append(
            capture.SphericalTriangle(planar=pid, normals=self._free_normals(pts))
        )
        self.select_spherical(len(sphere.spherical) - 1)
        self.commit("Add triangle")
        return pid

    def instance(self) -> int | None:
        """Make another spherical triangle from the selected planar one (paper, Figure 5c)."""
        capture, _ = _core()
        planar = self.planar
        if planar is None:
            self.warn("Select a planar triangle to instance")
            return None
        sphere = self.sphere
        sphere.spherical.append(
            capture.SphericalTriangle(planar=planar.id,
                                      normals=self._free_normals(planar.points))
        )
        self.select_spherical(len(sphere.spherical) - 1)
        self.commit("Instance triangle")
        return self.selected_spherical

    def delete_selected(self) -> bool:
        """Delete the selected spherical triangle; its planar one goes with its last instance.
        With only a planar triangle selected, delete it and all its instances."""
        sphere = self.sphere
        if sphere is None:
            return False
        if self.spherical is not None:
            pid = sphere.spherical[self.selected_spherical].planar
            del sphere.spherical[self.selected_spherical]
            if not any(s.planar == pid for s in sphere.spherical):
                sphere.planar[:] = [p for p in sphere.planar if p.id != pid]
        elif self.planar is not None:
            pid = self.selected_planar
            sphere.spherical[:] = [s for s in sphere.spherical if s.planar != pid]
            sphere.planar[:] = [p for p in sphere.planar if p.id != pid]
        else:
            return False
        self.selected_planar, self.selected_spherical = None, None
        self.commit("Delete triangle")
        return True

    def set_resolution(self, resolution: int) -> None:
        """The edited sphere's resolution, clamped to what the file accepts (16..8192); its blur
        is lowered with it when it would exceed the new resolution (``core.limits``)."""
        sphere = self.sphere
        if sphere is None:
            return
        res = int(min(max(int(resolution), MIN_RESOLUTION), MAX_RESOLUTION))
        if res != sphere.resolution:
            sphere.resolution = res
            sphere.blur = blur_in_bounds(sphere.blur, res)
            self.commit("Set resolution")

    def set_sphere_field(self, name: str, value) -> None:
        sphere = self.sphere
        if sphere is not None and getattr(sphere, name) != value:
            setattr(sphere, name, value)
            self.commit(f"Set {name}")

    # ------------------------------------------------------------------ spheres, parts
    def unique_sphere_name(self, base: str) -> str:
        name, k = base, 2
        while name in self.project.spheres:
            name, k = f"{base}_{k}", k + 1
        return name

    def add_sphere(self, base: str = "sphere") -> str:
        _, project_mod = _core()
        name = self.unique_sphere_name(base)
        self.project.spheres[name] = project_mod.Sphere(
            resolution=DEFAULT_RESOLUTION, blur=0.0, fill=DEFAULT_FILL, planar=[], spherical=[], name=name
        )
        self.select_sphere(name)
        self.commit("Add lit sphere")
        return name

    def duplicate_sphere(self) -> str | None:
        if self.sphere is None:
            return None
        name = self.unique_sphere_name(self.sphere_name)
        self.project.spheres[name] = copy.deepcopy(self.sphere)
        self.project.spheres[name].name = name
        self.select_sphere(name)
        self.commit("Duplicate lit sphere")
        return name

    def rename_sphere(self, old: str, new: str) -> bool:
        new = new.strip()
        if not new or new == old or new in self.project.spheres or old not in self.project.spheres:
            if new in self.project.spheres and new != old:
                self.error(f"A lit sphere named {new!r} already exists")
            return False
        self.project.spheres = {(new if k == old else k): v for k, v in self.project.spheres.items()}
        self.project.spheres[new].name = new
        for mesh in self.project.meshes:
            mesh.parts = {p: (new if s == old else s) for p, s in mesh.parts.items()}
        if self.sphere_name == old:
            self.sphere_name = new
        self.commit("Rename lit sphere")
        return True

    def delete_sphere(self, name: str) -> bool:
        if name not in self.project.spheres or len(self.project.spheres) <= 1:
            self.warn("A project keeps at least one lit sphere")
            return False
        del self.project.spheres[name]
        fallback = next(iter(self.project.spheres))
        for mesh in self.project.meshes:
            mesh.parts = {p: (fallback if s == name else s) for p, s in mesh.parts.items()}
        if self.sphere_name == name:
            self.sphere_name = ""
            self.select_sphere(fallback)
        self.commit("Delete lit sphere")
        return True

    def assign_part(self, mesh_index: int, part: str, sphere: str | None = None) -> bool:
        sphere = sphere or self.sphere_name
        if not 0 <= mesh_index < len(self.project.meshes) or sphere not in self.project.spheres:
            return False
        mesh = self.project.meshes[mesh_index]
        if mesh.parts.get(part) == sphere:
            return False
        mesh.parts[part] = sphere
        self.commit(f"Give {part} the lit sphere {sphere}")
        return True

