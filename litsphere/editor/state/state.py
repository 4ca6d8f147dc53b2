"""The editor's state in plain objects: project, selection, tool, undo history, messages.

The GUI functions only read and write an :class:`EditorState`; every edit of the project goes
through one of its methods, so the same edits can be made (and tested) without a window. The
edit verbs live with their concept: triangle edits in :mod:`litsphere.editor.state.triangle_edits`,
sphere, part and image edits in :mod:`litsphere.editor.state.project_edits` (both mixed into
:class:`EditorState`), circle captures in :mod:`litsphere.editor.state.captures`. Every verb changes
the live project, bumps :attr:`EditorState.revision` (what the bake scheduler watches) and, unless
told ``commit=False`` (a drag frame, a widget still being edited), records one undo step.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core.projectfile.options import LOOKUPS
from litsphere.core.projectfile.project import Project
from litsphere.editor.state.history import History
from litsphere.editor.state.project_edits import ProjectEdits
from litsphere.editor.state.triangle_edits import TriangleEdits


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


#: Undo labels of the drags that change the project, by :attr:`Drag.kind`.
DRAG_UNDO_LABELS = {"planar_vertex": "Move vertex", "planar_mid": "Slide midpoint",
                    "planar_move": "Move triangle", "spherical_vertex": "Move spherical vertex",
                    "spherical_move": "Move spherical triangle"}


class EditorState(TriangleEdits, ProjectEdits):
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

    # ------------------------------------------------------------------ drags
    def begin_drag(self, kind: str, index: int = 0, start: Any = None) -> Drag:
        """The mouse grabbed a handle (``kind``, see :class:`Drag`): until :meth:`end_drag`,
        edits are live changes (``commit=False``) and the project counts as unsaved."""
        self.drag = Drag(kind, index, start)
        return self.drag

    def end_drag(self, label: str | None = None) -> bool:
        """The mouse is released: the drag's live changes become one undo step, named ``label``
        or after the drag's kind (a slider's drag records nothing itself: its widget commits).
        Returns whether a step was recorded."""
        drag, self.drag = self.drag, None
        if drag is None:
            return False
        label = label or DRAG_UNDO_LABELS.get(drag.kind)
        if label is None:
            self.changed()  # the exact bake of what the drag showed at the drag resolution
            return False
        return self.commit(label)

    def _restore(self, snap: dict | None) -> bool:
        if snap is None:
            return False
        old = self.project
        new = Project.from_dict(snap, old.base_dir, source=old.path)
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
            sphere = self.sphere  # the art it was captured from; a new one keeps the shown art
            if sphere.planar and sphere.planar[0].image in self.project.images:
                self.image_name = sphere.planar[0].image
            elif self.image_name not in self.project.images:
                self.image_name = self._default_image()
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
