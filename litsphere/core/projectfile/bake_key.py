"""One key for everything a sphere's bake reads (issue 19, item 2), derived from ``core.schema``.

The fields a bake reads are those the schema marks ``bake``: the sphere's (its optional keys,
such as ``seam_width``, included), its planar triangles' and its spherical triangles'. No field
is listed here: a field added to the schema with ``bake=True`` is in the key. Arrays enter as
their dtype, shape and bytes (exact: a change of one bit is a new key); the source images, when
given, as the identity of the ``SourceImage`` objects (``Project.source_images`` makes a new one
when a file's time or a swatch's spec changes). Equal keys mean equal bakes.

Users: the editor's bake cache (``editor.baking``, whichever backend bakes, the GPU's too), the
incremental baker's layers and results (``core.incremental``) and, through the editor's key,
the detail thumbnails.
"""

from __future__ import annotations

from collections.abc import Mapping
from operator import attrgetter
from typing import Any

import numpy as np

from litsphere.core.projectfile import schema

__all__ = ["BAKE_FIELDS", "fields_key", "layer_key", "layer_keys", "sphere_key"]

#: Every field a bake reads, by level (what the key covers).
BAKE_FIELDS: dict[str, tuple[schema.Field, ...]] = {
    level: schema.fields(level, bake=True) for level in ("sphere", "planar", "spherical")
}
_LISTS = ("planar", "spherical")  # the sphere's triangle lists: keyed triangle by triangle
_SPHERE = tuple(f for f in BAKE_FIELDS["sphere"] if f.key not in _LISTS)
assert all(f.attr for level in _LISTS for f in BAKE_FIELDS[level]), "triangle fields are attrs"


_GETTERS = {f: attrgetter(f.attr) for level in _LISTS for f in BAKE_FIELDS[level]}
_F64 = np.dtype(np.float64)
_TOBYTES = np.ndarray.tobytes
_DTYPE = attrgetter("dtype")
_SHAPE = attrgetter("shape")


def _frozen(v: Any) -> Any:
    """A hashable, exact stand-in for a field's value."""
    if type(v) is np.ndarray:
        return (v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, (list, tuple)):
        return tuple(map(_frozen, v))
    if isinstance(v, dict):
        return tuple(sorted((str(k), _frozen(x)) for k, x in v.items()))
    if isinstance(v, np.ndarray | np.generic):
        return _frozen(np.asarray(v))
    return (type(v).__name__, v)  # 1 and 1.0 and True bake alike, but keep them apart: exact


def _values(f: schema.Field, items: list) -> list:
    """Field ``f`` of each of ``items`` as an exact, hashable value, in C-level loops (the
    model's float64 arrays of the field's shape: their bytes; anything else ``_frozen``, which
    never equals bytes): a sphere of 112 triangles keys in tens of µs."""
    values = list(map(_GETTERS[f], items))
    if f.kind == "vectors":
        try:  # the model's arrays (float64, the field's shape): their bytes say it all
            if set(map(_DTYPE, values)) <= {_F64} and set(map(_SHAPE, values)) <= {f.shape}:
                return list(map(_TOBYTES, values))
        except AttributeError:  # not arrays (set through the API): one by one, below
            pass
        return list(map(_frozen, values))
    if set(map(type, values)) <= {str}:
        return values
    return list(map(_frozen, values))


def layer_keys(spherical: list, planar: list) -> list[tuple]:
    """What each layer of a bake reads: for spherical triangle ``spherical[i]`` sampling
    ``planar[i]``, the bake fields of both (one tuple per layer)."""
    columns = [_values(f, spherical) for f in BAKE_FIELDS["spherical"]]
    columns += [_values(f, planar) for f in BAKE_FIELDS["planar"]]
    return list(zip(*columns, strict=True))


def layer_key(t, p) -> tuple:
    """:func:`layer_keys` of one layer."""
    return layer_keys([t], [p])[0]


def fields_key(sphere) -> tuple:
    """The sphere's own bake fields (not its triangles'): resolution, blur, fill, seam_width..."""
    return tuple(_frozen(f.get(sphere)) for f in _SPHERE)


def sphere_key(sphere, images: Mapping | None = None) -> tuple:
    """Everything the bake of ``sphere`` reads: its bake fields (optional keys at their defaults
    when absent), each planar and spherical triangle's in list order (field by field over the
    list), and with ``images`` (name -> SourceImage) the identity of each image its triangles
    name. Exact (arrays as bytes, dtypes and shapes) and cheap (no JSON)."""
    head = fields_key(sphere)
    planar = tuple(tuple(_values(f, sphere.planar)) for f in BAKE_FIELDS["planar"])
    spherical = tuple(tuple(_values(f, sphere.spherical)) for f in BAKE_FIELDS["spherical"])
    if images is None:
        return head, planar, spherical
    used = sorted({p.image for p in sphere.planar})
    return head, planar, spherical, tuple((name, id(images.get(name))) for name in used)
