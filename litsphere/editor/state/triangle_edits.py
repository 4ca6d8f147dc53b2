"""The triangle edits of :class:`litsphere.editor.state.state.EditorState`: add, instance, delete, and
move the vertices and midpoints of the selected triangles.

A mixin: its methods read the state's project, selection and coverage and record through
``changed``/``commit``. Every verb returns whether it changed the project; a verb that changes
nothing (no selection, an unusable value, the value already there) bumps no revision, so a drag
that applies the same mouse twice in a frame bakes once. ``commit=False`` (drag frames, a widget
still being edited) leaves the change live for a later ``commit``/``end_drag``: one undo step.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.projectfile import schema
from litsphere.core.projectfile.limits import MAX_COORDINATE
from litsphere.core.projectfile.model import PlanarTriangle, SphericalTriangle
from litsphere.editor.state import geometry

_MIDPOINTS = schema.field("planar", "midpoints")


class TriangleEdits:
    """Verbs on the edited sphere's planar (image pixels) and spherical (unit normals) triangles."""

    def _recorded(self, label: str, commit: bool) -> None:
        if commit:
            self.commit(label)
        else:
            self.changed()

    # ------------------------------------------------------------------ add, instance, delete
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
        sphere = self.sphere
        if sphere is None or self.image_name is None:
            self.error("Add a lit sphere and an image first")
            return None
        pts = np.asarray(points, dtype=np.float64).reshape(3, 2)
        pid = self._new_id()
        sphere.planar.append(PlanarTriangle(id=pid, image=self.image_name, points=pts,
                                            midpoints=np.full(3, 0.5)))
        sphere.spherical.append(SphericalTriangle(planar=pid, normals=self._free_normals(pts)))
        self.select_spherical(len(sphere.spherical) - 1)
        self.commit("Add triangle")
        return pid

    def instance(self) -> int | None:
        """Make another spherical triangle from the selected planar one (paper, Figure 5c)."""
        planar = self.planar
        if planar is None:
            self.warn("Select a planar triangle to instance")
            return None
        sphere = self.sphere
        sphere.spherical.append(SphericalTriangle(planar=planar.id,
                                                  normals=self._free_normals(planar.points)))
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

    # ------------------------------------------------------------------ the planar triangle
    def move_planar_vertex(self, index: int, point, *, commit: bool = True) -> bool:
        """Put vertex ``index`` (0..2) of the selected planar triangle at ``point`` (2,) image
        pixels ("Move vertex")."""
        planar = self.planar
        if planar is None:
            return False
        points = planar.points.copy()
        points[index] = np.asarray(point, dtype=np.float64).reshape(2)
        return self._set_planar(planar, points, planar.midpoints, "Move vertex", commit)

    def move_planar(self, points, *, commit: bool = True) -> bool:
        """Put the selected planar triangle's vertices at ``points`` (3, 2) image pixels
        ("Move triangle")."""
        planar = self.planar
        if planar is None:
            return False
        points = np.asarray(points, dtype=np.float64).reshape(3, 2)
        return self._set_planar(planar, points, planar.midpoints, "Move triangle", commit)

    def set_midpoint(self, index: int, t: float, *, commit: bool = True) -> bool:
        """Slide the midpoint of edge ``index`` (0: P0-P1, 1: P1-P2, 2: P2-P0) of the selected
        planar triangle to parameter ``t``, clipped to [0, 1] ("Slide midpoint")."""
        planar = self.planar
        t = float(t)
        if planar is None or not np.isfinite(t):
            return False
        mids = planar.midpoints.copy()
        mids[index] = schema.clamp(_MIDPOINTS, t)
        return self._set_planar(planar, planar.points, mids, "Slide midpoint", commit)

    def _set_planar(self, planar, points: np.ndarray, mids: np.ndarray, label: str,
                    commit: bool) -> bool:
        """Write points (3, 2) and midpoints (3,) into ``planar``'s arrays (in place), when
        the points are finite and within what a file accepts (``core.limits``)."""
        if not np.all(np.abs(points) <= MAX_COORDINATE):  # NaN fails too
            return False
        if np.array_equal(points, planar.points) and np.array_equal(mids, planar.midpoints):
            return False
        planar.points[:], planar.midpoints[:] = points, mids
        self._recorded(label, commit)
        return True

    def set_planar_image(self, image: str) -> bool:
        """Give the selected planar triangle another of the project's images ("Change image");
        the Source art window shows that image."""
        planar = self.planar
        if planar is None or image not in self.project.images or image == planar.image:
            return False
        planar.image = image
        self.image_name = image
        self.commit("Change image")
        return True

    # ------------------------------------------------------------------ the spherical triangle
    def move_spherical_vertex(self, index: int, normal, *, commit: bool = True) -> bool:
        """Put vertex ``index`` (0..2) of the selected spherical triangle at ``normal`` (3,), any
        direction: stored as the unit normal with z >= 0 (``geometry.front_unit``); a zero or
        non-finite one changes nothing ("Move spherical vertex")."""
        sph = self.spherical
        n = geometry.front_unit(normal)
        if sph is None or n is None:
            return False
        normals = sph.normals.copy()
        normals[index] = n
        return self._set_spherical(sph, normals, "Move spherical vertex", commit)

    def move_spherical(self, normals, *, commit: bool = True) -> bool:
        """Put the selected spherical triangle's vertices at ``normals`` (3, 3), each made a unit
        normal with z >= 0 as in :meth:`move_spherical_vertex` ("Move spherical triangle")."""
        sph = self.spherical
        rows = [geometry.front_unit(n) for n in np.asarray(normals, dtype=np.float64).reshape(3, 3)]
        if sph is None or any(n is None for n in rows):
            return False
        return self._set_spherical(sph, np.stack(rows), "Move spherical triangle", commit)

    def _set_spherical(self, sph, normals: np.ndarray, label: str, commit: bool) -> bool:
        if np.array_equal(normals, sph.normals):
            return False
        sph.normals[:] = normals
        self._recorded(label, commit)
        return True
