"""The project file's schema (conventions §4), defined once: every field's type, bounds, default
and whether a bake reads it.

The reader (``core.project_read``) checks a file against these fields, the writer
(``Project.save``) runs that same reader over what it is about to write (so nothing is saved that
loading would refuse), the editor's verbs clamp to the same bounds (:func:`clamp`), the CLI flags
that set the same values check with :func:`check_resolution`, and the bake key
(``core.bake_key``) is derived from the fields marked ``bake``.

A field lives at a ``level`` (``top``, ``image``, ``sphere``, ``planar``, ``spherical``,
``mesh``, ``stick`` (a part's entry of ``stick_detail``), ``capture`` (an entry of
``captures``)). ``attr`` is the model attribute that holds it; a field without one is an
*optional key* of version 1, kept in the model's ``extra`` dict and written only when used.
Pure Python (no numpy), so that the CLI's ``--help`` can show the bounds cheaply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from litsphere.core.geometry.circle_density import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    RINGS_RANGE,
    SECTORS_RANGE,
)
from litsphere.core.projectfile.options import (
    DEFAULT_FILL,
    DEFAULT_RESOLUTION,
    FILE_FILLS,
    MAX_RESOLUTION,
    MIN_RESOLUTION,
)
from litsphere.errors import short

#: A required field has no default.
REQUIRED = object()
#: Planar pixel coordinates are within ±this (about 100 times the side of the largest image a
#: reader accepts; far beyond, the subdivision's arithmetic overflows).
MAX_COORDINATE = 1.0e7
#: Spherical normals are directions at most this long (they are normalized when baked).
MAX_NORMAL_LENGTH = 1.0e6
#: Soft seams: degrees on the sphere (``core.seams``).
MAX_SEAM_WIDTH = 45.0
#: A stick_detail view: |pitch| <= 90 degrees, |yaw| <= this.
MAX_YAW = 1.0e6
#: Longer integers are refused by the JSON reader (Python's own limit, 4300, would give a message
#: about Python); the writer refuses them in unknown keys too.
MAX_INT_DIGITS = 400
_LONG_INT = 10 ** (MAX_INT_DIGITS - 1)


@dataclass(frozen=True)
class Field:
    """One key of the file.

    kind: ``version``, ``int``, ``number``, ``choice``, ``name`` (a non-empty string), ``ref``
    (the name of another entry), ``path``, ``vectors`` (``shape`` rows of numbers within
    ±``hi``), ``list``, ``object`` or ``swatch``. ``hi`` may be the key of a sibling field
    (blur <= resolution). ``bake``: a bake of the sphere reads it (the bake key covers it).
    """

    level: str
    key: str
    kind: str
    default: Any = REQUIRED
    lo: float | None = None
    hi: float | str | None = None
    choices: tuple = ()
    shape: tuple[int, ...] = ()
    bake: bool = False
    attr: str | None = None
    unit: str = ""
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def optional_key(self) -> bool:
        """Kept in the model's ``extra`` dict, written only when set (conventions §4)."""
        return self.attr is None

    def get(self, obj: Any) -> Any:
        """The field's value on a model object (its default when an optional key is absent)."""
        if self.attr is not None:
            return getattr(obj, self.attr)
        extra = getattr(obj, "extra", None)
        return extra.get(self.key, self.default) if isinstance(extra, dict) else self.default


FIELDS: tuple[Field, ...] = (
    Field("top", "litsphere", "version", attr=None, doc="the file version, the integer 1"),
    Field("top", "images", "object", {}, attr="images", doc="name -> image"),
    Field("top", "spheres", "object", {}, attr="spheres", doc="name -> sphere"),
    Field("top", "meshes", "list", [], attr="meshes", doc="list of meshes"),
    Field("image", "path", "path", None, attr="path", bake=True,
          doc="an image file; its content identity is in the bake key"),
    Field("image", "swatch", "swatch", None, attr="swatch", bake=True,
          doc="a generated swatch (core.swatches.validate_swatch)"),
    Field("sphere", "resolution", "int", DEFAULT_RESOLUTION, MIN_RESOLUTION, MAX_RESOLUTION,
          bake=True, attr="resolution", unit="texels", doc="texels on a side"),
    Field("sphere", "blur", "number", 0.0, 0.0, "resolution", bake=True, attr="blur",
          unit="(a Gaussian sigma in texels; 0 is off)", doc="Gaussian sigma, texels"),
    Field("sphere", "fill", "choice", DEFAULT_FILL, choices=FILE_FILLS, bake=True, attr="fill",
          doc="hole fill"),
    Field("sphere", "seam_width", "number", 0.0, 0.0, MAX_SEAM_WIDTH, bake=True,
          unit="degrees", doc="soft seams, degrees (core.seams); 0: off"),
    Field("sphere", "captures", "object", {}, doc="the editor's circle capture sets, by id "
          "prefix (editor.captures); not read by a bake"),
    Field("sphere", "planar", "list", [], bake=True, attr="planar", doc="planar triangles"),
    Field("sphere", "spherical", "list", [], bake=True, attr="spherical",
          doc="spherical triangles, in drawing order"),
    Field("planar", "id", "name", bake=True, attr="id", doc="unique within the sphere"),
    Field("planar", "image", "ref", bake=True, attr="image", doc="a key of images"),
    Field("planar", "points", "vectors", hi=MAX_COORDINATE, shape=(3, 2), bake=True,
          attr="points", unit="pixels", doc="P0, P1, P2 in source pixels"),
    Field("planar", "midpoints", "vectors", (0.5, 0.5, 0.5), 0.0, 1.0, shape=(3,), bake=True,
          attr="midpoints", doc="t01, t12, t20"),
    Field("spherical", "planar", "ref", bake=True, attr="planar", doc="a planar id"),
    Field("spherical", "normals", "vectors", hi=MAX_NORMAL_LENGTH, shape=(3, 3), bake=True,
          attr="normals", doc="S0, S1, S2; front-facing, normalized when baked"),
    Field("mesh", "path", "path", attr="path", doc="a mesh file"),
    Field("mesh", "parts", "object", {}, attr="parts", doc="part name -> sphere name"),
    Field("mesh", "stick_detail", "object", {}, doc="part -> {yaw, pitch} (core.stick)"),
    Field("mesh", "colour", "object", {}, doc="part -> [R, G, B] 0-255 or \"#RRGGBB\", sRGB: the "
          "part's tint, diffuse x colour + specular (core.part_colour); not read by a bake"),
    Field("stick", "yaw", "number", 0.0, -MAX_YAW, MAX_YAW, attr="yaw", unit="degrees"),
    Field("stick", "pitch", "number", 0.0, -90.0, 90.0, attr="pitch", unit="degrees"),
    Field("capture", "image", "ref", attr=None, doc="the image the circle is in"),
    Field("capture", "circle", "vectors", hi=MAX_COORDINATE, shape=(5,),
          doc="cx, cy, r, ry (pixels), angle (degrees)"),
    Field("capture", "rings", "int", DEFAULT_RINGS, *RINGS_RANGE, doc="clamped when used"),
    Field("capture", "sectors", "int", DEFAULT_SECTORS, *SECTORS_RANGE, doc="clamped when used"),
)

_BY_KEY = {(f.level, f.key): f for f in FIELDS}


def field(level: str, key: str) -> Field:
    return _BY_KEY[(level, key)]


def fields(level: str | None = None, bake: bool | None = None) -> tuple[Field, ...]:
    """The fields of ``level`` (all levels: None), those a bake reads (``bake=True``) or not."""
    return tuple(f for f in FIELDS if (level is None or f.level == level)
                 and (bake is None or f.bake == bake))


def model_keys(level: str) -> tuple[str, ...]:
    """The keys of ``level`` that the model holds in attributes (not in ``extra``)."""
    return tuple(f.key for f in fields(level) if not f.optional_key)


RESOLUTION = field("sphere", "resolution")
BLUR = field("sphere", "blur")
FILL = field("sphere", "fill")
SEAM_WIDTH = field("sphere", "seam_width")


# -- numbers ----------------------------------------------------------------------------------
def as_float(value: Any) -> float | None:
    """A JSON (or numpy) number as a float, inf when an integer is beyond float range; None when
    it is not a number (bools are not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not _np_number(value):
        return None
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _np_number(value: Any) -> bool:
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    return kind in ("i", "u", "f") and getattr(value, "shape", None) == ()


def range_text(lo: float | None, hi: float | None, unit: str = "") -> str:
    """'from 0 to 1', 'at least 0 texels', ... for a message."""
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"from {lo:g} to {hi:g}{u}"
    if lo is not None:
        return f"at least {lo:g}{u}"
    return f"at most {hi:g}{u}"


def number_problem(value: Any, lo: float | None, hi: float | None, unit: str = "") -> str | None:
    """What is wrong with ``value`` as a finite number in [lo, hi] (a message), or None."""
    v = as_float(value)
    if v is None:
        return f"must be a number, got {short(value)}"
    if not math.isfinite(v):
        return f"must be a finite number, got {short(value)}"
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        return f"must be {range_text(lo, hi, unit)}, got {short(value)}"
    return None


def is_int(value: Any) -> bool:
    """An integer as a file holds one (not a bool, not a float; numpy integers count)."""
    if isinstance(value, bool):
        return False
    return isinstance(value, int) or getattr(getattr(value, "dtype", None), "kind", "") in "iu" \
        and getattr(value, "shape", None) == ()


def check_resolution(value: Any, what: str = "resolution") -> int:
    """A sphere resolution (an integer from 16 to 8192) or ValueError naming ``what``: the one
    range of the file, the bake, the CLI's ``--resolution`` and the editor."""
    if not is_int(value) or not RESOLUTION.lo <= value <= RESOLUTION.hi:
        raise ValueError(f"{what} must be an integer from {RESOLUTION.lo:g} to "
                         f"{RESOLUTION.hi:g}, got {value!r}")
    return int(value)


def blur_at(blur: float, resolution: int, new_resolution: int | None = None) -> float:
    """The one owner of "blur <= resolution": a sphere's blur (sigma, texels at ``resolution``)
    for a bake at ``new_resolution`` (scaled by new/old, so the look is kept: the CLI's
    ``--resolution`` and the editor's drag previews), within the bounds the file accepts
    (0 to the resolution; NaN: 0)."""
    b = float(blur)
    if math.isnan(b):
        return 0.0
    if new_resolution is not None and new_resolution != resolution:
        b = b * float(new_resolution) / float(resolution)
        resolution = new_resolution
    return min(max(b, 0.0), float(resolution))


def clamp(f: Field, value: Any, siblings: dict[str, Any] | None = None) -> Any:
    """``value`` made one the file accepts for number field ``f`` (or one component of a
    ``vectors`` field; the editor's verbs): clipped to its bounds (``hi`` a sibling's key: that sibling's value in ``siblings``), integers
    rounded; NaN or not a number: the default. Raises ValueError for a field of another kind."""
    if f.kind not in ("int", "number", "vectors"):
        raise ValueError(f"field {f.key!r} is not a number")
    hi = siblings[f.hi] if isinstance(f.hi, str) else f.hi
    lo = -hi if f.kind == "vectors" and f.lo is None else f.lo  # vectors: a component, ±hi
    v = as_float(value)
    if v is None or math.isnan(v):
        return f.default
    if lo is not None:
        v = max(v, float(lo))
    if hi is not None:
        v = min(v, float(hi))
    return int(round(v)) if f.kind == "int" else v


# -- JSON values ------------------------------------------------------------------------------
def json_problem(value: Any, max_depth: int) -> str | None:
    """What keeps ``value`` from being JSON that the reader reads back equal (a message), or
    None: dict keys must be strings; values dicts, lists (tuples are written as lists), strings,
    bools, None, integers of at most ``MAX_INT_DIGITS`` digits, floats; no circular reference;
    nested at most ``max_depth`` deep. Iterative (no recursion however deep the value)."""
    stack: list[tuple[Any, int, bool]] = [(value, 1, False)]
    on_path: set[int] = set()
    while stack:
        v, depth, leaving = stack.pop()
        if leaving:
            on_path.discard(id(v))
            continue
        if isinstance(v, (dict, list, tuple)):
            if id(v) in on_path:
                return "holds a circular reference (a list or object inside itself)"
            if depth > max_depth:
                return f"is nested more than {max_depth} levels deep"
            on_path.add(id(v))
            stack.append((v, depth, True))
            if isinstance(v, dict):
                for k in v:
                    if type(k) is not str:
                        return f"has a key that is not a string: {k!r}"
                items = v.values()
            else:
                items = v
            stack.extend((x, depth + 1, False) for x in items)
        elif isinstance(v, bool) or v is None or isinstance(v, (str, float)):
            continue
        elif isinstance(v, int):
            if abs(v) >= _LONG_INT and len(str(v)) > MAX_INT_DIGITS:
                return f"holds an integer of more than {MAX_INT_DIGITS} digits"
        else:
            return f"holds a {type(v).__name__}, which JSON cannot hold"
    return None
