"""The sphere, part and image edits of :class:`litsphere.editor.state.state.EditorState`: the edited
sphere's fields, adding, duplicating, renaming and deleting spheres, which sphere a mesh part
wears and whether its detail sticks, and swatch colours.

A mixin, as :mod:`litsphere.editor.state.triangle_edits`: each verb returns whether it changed the
project, and records one undo step unless told ``commit=False`` (a slider being dragged).
Values are made ones that the project file accepts: clamped to ``core.schema``'s bounds.
"""

from __future__ import annotations

import copy
import math

from litsphere.core.projectfile import schema
from litsphere.core.projectfile.limits import blur_in_bounds
from litsphere.core.projectfile.model import Sphere
from litsphere.core.projectfile.options import DEFAULT_FILL, DEFAULT_RESOLUTION, FILE_FILLS
from litsphere.core.projectfile.part_colour import read_colours, set_colour
from litsphere.core.projectfile.stick import StickView, read_stick, set_stick

#: The fields :meth:`ProjectEdits.set_sphere_field` sets, and their undo labels.
SPHERE_FIELDS = {"name": "Rename lit sphere", "resolution": "Set resolution", "blur": "Set blur",
                 "fill": "Set fill", "seam_width": "Set soft seams"}


class ProjectEdits:
    """Verbs on the project's lit spheres, mesh parts and images."""

    # ------------------------------------------------------------------ the edited sphere
    def set_resolution(self, resolution: int, *, commit: bool = True) -> bool:
        """The edited sphere's resolution, clamped to what the file accepts (16..8192); its blur
        is lowered with it when it would exceed the new resolution (``core.limits``)."""
        return self.set_sphere_field("resolution", resolution, commit=commit)

    def set_sphere_field(self, field: str, value, *, commit: bool = True) -> bool:
        """Set one of :data:`SPHERE_FIELDS` of the edited sphere:

        - ``name``: :meth:`rename_sphere` (always one undo step);
        - ``resolution``: clamped to 16..8192, the blur lowered with it;
        - ``blur`` (sigma, texels): from 0 to the resolution, NaN 0 (``core.limits``);
        - ``fill``: one of ``core.options.FILE_FILLS`` (another is refused with a message);
        - ``seam_width`` (degrees, the optional key of ``core.seams``): 0..45, rounded to 0.01,
          0 removes the key.
        """
        sphere = self.sphere
        if sphere is None:
            return False
        if field == "name":
            return self.rename_sphere(self.sphere_name, str(value))
        if field == "seam_width":
            return self._set_seam_width(sphere, value, commit)
        if field == "resolution" and not _a_number(value):
            return False
        if field == "resolution":
            res = schema.clamp(schema.RESOLUTION, value)
            changes = {"resolution": res, "blur": blur_in_bounds(sphere.blur, res)}
        elif field == "blur":
            changes = {"blur": blur_in_bounds(value, sphere.resolution)}
        elif field == "fill":
            if value not in FILE_FILLS:
                self.error(f"fill must be one of {', '.join(FILE_FILLS)}, got {value!r}")
                return False
            changes = {"fill": value}
        else:
            raise ValueError(f"not a field of a lit sphere: {field!r}")
        if all(getattr(sphere, k) == v for k, v in changes.items()):
            return False
        for k, v in changes.items():
            setattr(sphere, k, v)
        self._recorded(SPHERE_FIELDS[field], commit)
        return True

    def _set_seam_width(self, sphere: Sphere, value, commit: bool) -> bool:
        if not _a_number(value):
            return False
        width = round(schema.clamp(schema.SEAM_WIDTH, value), 2)
        if width == schema.as_float(schema.SEAM_WIDTH.get(sphere)):
            return False
        if width > 0.0:
            sphere.extra[schema.SEAM_WIDTH.key] = width
        else:
            sphere.extra.pop(schema.SEAM_WIDTH.key, None)
        self._recorded(SPHERE_FIELDS["seam_width"], commit)
        return True

    # ------------------------------------------------------------------ spheres
    def unique_sphere_name(self, base: str) -> str:
        name, k = base, 2
        while name in self.project.spheres:
            name, k = f"{base}_{k}", k + 1
        return name

    def add_sphere(self, base: str = "sphere") -> str:
        name = self.unique_sphere_name(base)
        self.project.spheres[name] = Sphere(resolution=DEFAULT_RESOLUTION, blur=0.0,
                                            fill=DEFAULT_FILL, planar=[], spherical=[], name=name)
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

    # ------------------------------------------------------------------ mesh parts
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

    def stick_detail(self, mesh_index: int, part: str, view: StickView | None) -> bool:
        """Glue the detail of ``part`` of mesh ``mesh_index`` to its surface at ``view``
        (``core.stick``), or unstick it (None)."""
        if not 0 <= mesh_index < len(self.project.meshes):
            return False
        extra = self.project.meshes[mesh_index].extra
        if read_stick(extra).get(part) == view:
            return False
        set_stick(extra, part, view)
        return self.commit(f"{'Stick' if view is not None else 'Unstick'} detail of {part}")

    def set_part_colour(self, mesh_index: int, part: str, colour, *, commit: bool = True) -> bool:
        """Tint ``part`` of mesh ``mesh_index`` with ``colour`` ((R, G, B) sRGB 0-255; the
        project key ``colour``, core/projectfile/part_colour.py), or take its tint away (None)."""
        if not 0 <= mesh_index < len(self.project.meshes):
            return False
        extra = self.project.meshes[mesh_index].extra
        c = None if colour is None else tuple(min(max(int(v), 0), 255) for v in colour)
        if read_colours(extra).get(part) == c:
            return False
        set_colour(extra, part, c)
        if not commit:
            self.changed()
            return True
        return self.commit(f"{'Colour' if c is not None else 'Untint'} {part}")

    def glue_detail(self, parts: list[tuple[int, str]], view: StickView) -> bool:
        """Glue again at ``view`` those of ``parts`` ((mesh index, part) pairs) whose detail
        sticks (one undo step)."""
        for mi, part in parts:
            extra = self.project.meshes[mi].extra if 0 <= mi < len(self.project.meshes) else {}
            if part in read_stick(extra):
                set_stick(extra, part, view)
        return self.commit("Glue detail at the current view")

    # ------------------------------------------------------------------ images
    def set_swatch_colours(self, image: str, colours: list) -> bool:
        """The colours (each (3,) sRGB in [0, 1]) of the swatch image ``image``."""
        ref = self.project.images.get(image)
        if ref is None or ref.swatch is None:
            return False
        ref.swatch = {**ref.swatch, "colors": [list(c) for c in colours]}
        return self.commit(f"Recolour swatch {image}")


def _a_number(value) -> bool:
    """Whether ``value`` is a number the clamp can take (not NaN, not a string)."""
    v = schema.as_float(value)
    return v is not None and not math.isnan(v)
