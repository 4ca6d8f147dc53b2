"""Circle captures in the editor: one gesture makes a fan and rings of ordinary triangles.

A capture set is the planar and spherical triangles ``litsphere.core.geometry.circle.circle_capture``
made for one circle of one image. They are ordinary triangles (each editable as any other); the
set is remembered in the sphere's optional ``"captures"`` key (conventions §4: unknown keys are
kept), by the id prefix of its planar triangles, so that while one of them is selected its
rings and sectors can be changed (the set is made again, one undo step per change), and so that
undo, redo, save and reopen keep it::

    "captures": {"c0_": {"image": "apple", "circle": [cx, cy, r, ry, angle],
                         "rings": 4, "sectors": 16}}

Circle values are pixels of the image (origin top-left, y down), ``angle`` in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from litsphere.core.geometry.circle import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    Circle,
    circle_capture,
    collinear_count,
)
from litsphere.core.geometry.matcap import MatcapImport
from litsphere.core.projectfile import schema

KEY = "captures"
MIN_RADIUS_PX = 3.0  # a smaller circle is a click, not a capture


@dataclass
class CaptureSet:
    """One circle capture of a sphere: its id ``prefix``, image, circle and density."""

    prefix: str
    image: str
    circle: Circle
    rings: int
    sectors: int

    def to_json(self) -> dict:
        c = self.circle
        ry = c.radius_y
        return {"image": self.image,
                "circle": [round(float(v), 4) for v in (c.cx, c.cy, c.r, ry, c.angle)],
                "rings": int(self.rings), "sectors": int(self.sectors)}


def _clamp(value, key: str, default: int) -> int:
    """``value`` as the set's rings or sectors (``key``), within the schema's bounds; not a
    number (or NaN): ``default``. An infinity clamps (``int()`` of it was an OverflowError,
    "Inspector: OverflowError" every frame)."""
    v = schema.as_float(value)
    if v is None or math.isnan(v):
        return default
    return schema.clamp(schema.field("capture", key), value)


def _from_json(prefix: str, data) -> CaptureSet | None:
    """A set as written in the file, or None when the entry is not one (it is then ignored)."""
    if not isinstance(data, dict) or not isinstance(data.get("image"), str):
        return None
    vals = data.get("circle")
    if not isinstance(vals, list) or len(vals) != 5:
        return None
    try:
        cx, cy, r, ry, angle = (float(v) for v in vals)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer beyond float
        return None
    if not all(math.isfinite(v) for v in (cx, cy, r, ry, angle)) or min(r, ry) <= 0:
        return None
    return CaptureSet(prefix, data["image"], Circle(cx, cy, r, ry=ry, angle=angle),
                      _clamp(data.get("rings"), "rings", DEFAULT_RINGS),
                      _clamp(data.get("sectors"), "sectors", DEFAULT_SECTORS))


def sets_of(sphere) -> dict[str, CaptureSet]:
    """The capture sets of ``sphere`` that still have triangles, by prefix."""
    raw = sphere.extra.get(KEY) if sphere is not None else None
    if not isinstance(raw, dict):
        return {}
    out = {}
    for prefix, data in raw.items():
        cs = _from_json(prefix, data) if isinstance(prefix, str) and prefix else None
        if cs is not None and any(p.id.startswith(prefix) for p in sphere.planar):
            out[prefix] = cs
    return out


def set_of(sphere, planar_id: str | None) -> CaptureSet | None:
    """The capture set the planar triangle ``planar_id`` belongs to, or None."""
    if planar_id is None:
        return None
    return next((cs for p, cs in sets_of(sphere).items() if planar_id.startswith(p)), None)


def selected(state) -> CaptureSet | None:
    """The capture set of the selected planar triangle, if it belongs to one."""
    return set_of(state.sphere, state.selected_planar)


def _new_prefix(state) -> str:
    used = [p.id for s in state.project.spheres.values() for p in s.planar]
    taken = set(state.sphere.extra.get(KEY, {}) or {}) if state.sphere is not None else set()
    k = 0
    while f"c{k}_" in taken or any(u.startswith(f"c{k}_") for u in used):
        k += 1
    return f"c{k}_"


def _place(state, cs: CaptureSet, at: tuple[int, int] | None) -> None:
    """Make the triangles of ``cs`` and put them in the sphere at list positions ``at``
    (planar, spherical), or on top; record the set."""
    sphere = state.sphere
    planar, spherical = circle_capture(cs.image, cs.circle, cs.rings, cs.sectors,
                                       id_prefix=cs.prefix)
    ip, isph = at if at is not None else (len(sphere.planar), len(sphere.spherical))
    sphere.planar[ip:ip] = planar
    sphere.spherical[isph:isph] = spherical
    raw = sphere.extra.get(KEY)
    sphere.extra[KEY] = {**(raw if isinstance(raw, dict) else {}), cs.prefix: cs.to_json()}
    state.select_planar(planar[0].id if planar else None)


def capture(state, circle: Circle, rings: int = DEFAULT_RINGS,
            sectors: int = DEFAULT_SECTORS, label: str = "Circle capture") -> CaptureSet | None:
    """Capture ``circle`` of the shown image into the edited sphere as one undo step."""
    sphere = state.sphere
    if sphere is None or state.image_name is None:
        state.error("Add a lit sphere and an image first")
        return None
    ry = circle.radius_y
    if not (math.isfinite(circle.r) and math.isfinite(ry)) or min(circle.r, ry) < MIN_RADIUS_PX:
        state.warn("Drag out a larger circle to capture it")
        return None
    cs = CaptureSet(_new_prefix(state), state.image_name, circle,
                    _clamp(rings, "rings", DEFAULT_RINGS), _clamp(sectors, "sectors", DEFAULT_SECTORS))
    if _too_small(state, circle, cs.rings, cs.sectors):
        return None
    _place(state, cs, None)
    state.commit(label)
    state.info(f"{label}: {cs.rings} rings x {cs.sectors} sectors, "
               f"{len([p for p in sphere.planar if p.id.startswith(cs.prefix)])} triangles")
    return cs


def _too_small(state, circle: Circle, rings: int, sectors: int) -> bool:
    """Warn and say True when ``circle`` is too small for ``rings`` x ``sectors``: some of its
    triangles would be collinear (``core.circle.collinear_count``, as ``litsphere capture``)."""
    thin = collinear_count(circle, rings, sectors)
    if thin:
        state.warn(f"The circle is too small for {rings} rings x {sectors} sectors: {thin} of "
                   f"its {sectors * (2 * rings - 1)} triangles would be lines "
                   "(a larger circle, or fewer rings and sectors)")
    return bool(thin)


def _remove(sphere, prefix: str) -> tuple[int, int]:
    """Take the set's triangles out; returns where they were (first planar, first spherical)."""
    ids = {p.id for p in sphere.planar if p.id.startswith(prefix)}
    ip = next((i for i, p in enumerate(sphere.planar) if p.id in ids), len(sphere.planar))
    isph = next((i for i, s in enumerate(sphere.spherical) if s.planar in ids),
                len(sphere.spherical))
    sphere.planar[:] = [p for p in sphere.planar if p.id not in ids]
    sphere.spherical[:] = [s for s in sphere.spherical if s.planar not in ids]
    return min(ip, len(sphere.planar)), min(isph, len(sphere.spherical))


def set_density(state, rings: int | None = None, sectors: int | None = None,
                prefix: str | None = None) -> bool:
    """Make the capture set ``prefix`` of the edited sphere (None: the selected triangle's)
    again with other rings or sectors (one undo step), and say so in the status line. Edits
    made to its triangles since are replaced by the new ones."""
    cs = selected(state) if prefix is None else sets_of(state.sphere).get(prefix)
    if cs is None:
        return False
    new_rings = cs.rings if rings is None else _clamp(rings, "rings", cs.rings)
    new_sectors = cs.sectors if sectors is None else _clamp(sectors, "sectors", cs.sectors)
    if (new_rings, new_sectors) == (cs.rings, cs.sectors):
        return False
    if _too_small(state, cs.circle, new_rings, new_sectors):
        return False
    label = ("Set capture density" if new_rings != cs.rings and new_sectors != cs.sectors
             else "Set rings" if new_rings != cs.rings else "Set sectors")
    at = _remove(state.sphere, cs.prefix)
    cs.rings, cs.sectors = new_rings, new_sectors
    _place(state, cs, at)
    done = state.commit(label)
    n = len([p for p in state.sphere.planar if p.id.startswith(cs.prefix)])
    state.info(f"{label}: {cs.rings} rings x {cs.sectors} sectors, {n} triangles")
    return done


def add_matcap(state, imp: MatcapImport) -> str:
    """Add an imported MatCap (core.matcap.import_matcap) to the project: its image, and a new
    lit sphere (unique name) at its size whose circle capture fills the MatCap's inscribed disk,
    remembered as a set (its rings and sectors adjustable). Returns the sphere's name; the
    caller commits."""
    sphere = imp.sphere
    name = state.unique_sphere_name(sphere.name or imp.key)
    state.project.images[imp.key] = imp.image
    state.project.spheres[name] = type(sphere)(
        resolution=sphere.resolution, blur=sphere.blur, fill=sphere.fill, planar=[],
        spherical=[], name=name)
    state.select_sphere(name)
    state.image_name = imp.key
    _place(state, CaptureSet(_new_prefix(state), imp.key, imp.circle, DEFAULT_RINGS,
                             DEFAULT_SECTORS), None)
    return name
