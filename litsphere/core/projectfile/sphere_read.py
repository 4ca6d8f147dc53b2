"""Reading one sphere of a project file (conventions §4): its JSON -> ``Sphere``, every field
checked against ``core.schema``, in time linear in its triangles.

The triangles' numbers are checked in batches (one numpy array of all of a sphere's points, one
of its normals): a file that passes costs one array per field, not one per triangle. When a batch
fails, the triangles are checked one by one, so the message names the first bad one exactly.
"""

from __future__ import annotations

from itertools import chain
from typing import Any

import numpy as np

from litsphere.core.projectfile import schema
from litsphere.core.projectfile.file_check import Checker, known
from litsphere.core.projectfile.model import ImageRef, PlanarTriangle, Sphere, SphericalTriangle
from litsphere.core.projectfile.options import choice_text
from litsphere.core.projectfile.schema import BLUR, FILL, RESOLUTION, SEAM_WIDTH
from litsphere.errors import short
from litsphere.tolerances import TOL

__all__ = ["read_sphere"]

_POINTS = schema.field("planar", "points")
_MIDPOINTS = schema.field("planar", "midpoints")
_NORMALS = schema.field("spherical", "normals")
_CAPTURE_NUMBERS = ("rings", "sectors")


def read_sphere(ck: Checker, name: str, sd: Any, images: dict[str, ImageRef],
                build: bool = True) -> Sphere:
    """One sphere's JSON -> Sphere (without its triangles unless ``build``: a check only)."""
    where = f"sphere {name!r}"
    ck.obj(sd, where)
    res = ck.field(RESOLUTION, sd, where)
    blur_at = f"{where}, field 'blur'"
    blur = ck.number(sd.get("blur", BLUR.default), blur_at, BLUR.lo, None, BLUR.unit)
    if blur > res:  # BLUR.hi is the resolution
        ck.fail(blur_at, f"must be at most the sphere's resolution, {res} texels (a wider blur "
                         f"makes the whole sphere one flat colour), got {short(sd['blur'])}")
    fill = sd.get("fill", FILL.default)
    if fill not in FILL.choices:
        ck.fail(f"{where}, field 'fill'", f"must be {choice_text(FILL.choices)}, got {short(fill)}")
    ck.field(SEAM_WIDTH, sd, where)
    read_captures(ck, sd.get("captures"), where)
    planar, ids = read_planar(ck, ck.list(sd.get("planar", []), f"{where}, field 'planar'"),
                              where, images, build)
    spherical = read_spherical(ck, ck.list(sd.get("spherical", []),
                                           f"{where}, field 'spherical'"), where, ids, name, build)
    return Sphere(res, blur, fill, planar, spherical, name,
                  known(sd, schema.model_keys("sphere"), ck.source, where))


def read_captures(ck: Checker, value: Any, where: str) -> None:
    """The editor's optional ``captures`` key: entries it cannot use are ignored there (files
    with them keep loading), but a number no arithmetic can take (an infinity, an integer beyond
    float range) is refused here, naming the entry."""
    if not isinstance(value, dict):
        return
    for prefix, entry in value.items():
        if not isinstance(entry, dict):
            continue
        at = f"{where}, field 'captures', entry {prefix!r}"
        for key in _CAPTURE_NUMBERS:
            v = entry.get(key)
            if schema.as_float(v) is not None:
                ck.number(v, f"{at}, field {key!r}")
        circle = entry.get("circle")
        if isinstance(circle, list):
            for v in circle:
                if schema.as_float(v) is not None:
                    ck.number(v, f"{at}, field 'circle'")


def read_planar(ck: Checker, items: list, where: str, images: dict,
                build: bool = True) -> tuple[list[PlanarTriangle], set[str]]:
    """The planar triangles (none unless ``build``) and their ids."""
    ids: set[str] = set()
    wheres = []
    for i, pd in enumerate(items):
        pw = f"{where}, planar triangle {i}"
        ck.obj(pd, pw)
        pid = pd.get("id")
        if not isinstance(pid, str) or not pid:
            ck.fail(f"{pw}, field 'id'", f"must be a non-empty string, got {short(pid)}")
        pw = f"{where}, planar triangle {i} ({pid!r})"
        if pid in ids:
            ck.fail(f"{pw}, field 'id'", "is used by an earlier planar triangle too")
        ids.add(pid)
        img = pd.get("image")
        if not isinstance(img, str) or img not in images:
            ck.fail(f"{pw}, field 'image'",
                    f"names image {short(img)}, which the project does not have")
        wheres.append(pw)
    points = _batch([pd.get("points") for pd in items], _POINTS.shape, -_POINTS.hi, _POINTS.hi)
    if points is None:
        points = [ck.vectors(pd.get("points"), f"{pw}, field 'points'", 3, 2, _POINTS.hi,
                             _POINTS.unit) for pd, pw in zip(items, wheres, strict=True)]
    default = list(_MIDPOINTS.default)
    mids = _batch([pd.get("midpoints", default) for pd in items], _MIDPOINTS.shape,
                  _MIDPOINTS.lo, _MIDPOINTS.hi)
    if mids is None:
        mids = [_midpoints(ck, pd.get("midpoints", default), f"{pw}, field 'midpoints'")
                for pd, pw in zip(items, wheres, strict=True)]
    keys = schema.model_keys("planar")
    extras = [known(pd, keys, ck.source, pw) for pd, pw in zip(items, wheres, strict=True)]
    if not build:
        return [], ids
    return [PlanarTriangle(pd["id"], pd["image"], pts, mid, extra)
            for pd, pts, mid, extra in zip(items, points, mids, extras, strict=True)], ids


def _midpoints(ck: Checker, mids: Any, at: str) -> np.ndarray:
    if not isinstance(mids, list) or len(mids) != 3:
        ck.fail(at, f"must be 3 numbers from 0 to 1, got {short(mids)}")
    return np.array([ck.number(t, at, _MIDPOINTS.lo, _MIDPOINTS.hi) for t in mids])


def read_spherical(ck: Checker, items: list, where: str, ids: set[str], sphere: str,
                   build: bool = True) -> list[SphericalTriangle]:
    wheres = []
    for i, td in enumerate(items):
        tw = f"{where}, spherical triangle {i}"
        ck.obj(td, tw)
        ref = td.get("planar")
        if not isinstance(ref, str) or ref not in ids:
            ck.fail(f"{tw}, field 'planar'",
                    f"names planar triangle {short(ref)}, which sphere {sphere!r} does not have")
        wheres.append(tw)
    bound = _NORMALS.hi
    normals = _batch([td.get("normals") for td in items], _NORMALS.shape, -bound, bound)
    if normals is not None and len(items):
        length = np.sqrt(np.einsum("nij,nij->ni", normals, normals))
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = ((length >= TOL.zero_normal) & (length <= bound)
                  & (normals[..., 2] / length >= -TOL.back_facing_z)).all(axis=1)
        if not ok.all():
            normals = None
    if normals is None:
        normals = [_normals(ck, td.get("normals"), f"{tw}, field 'normals'")
                   for td, tw in zip(items, wheres, strict=True)]
    keys = schema.model_keys("spherical")
    extras = [known(td, keys, ck.source, tw) for td, tw in zip(items, wheres, strict=True)]
    if not build:
        return []
    return [SphericalTriangle(td["planar"], nrm, extra)
            for td, nrm, extra in zip(items, normals, extras, strict=True)]


def _normals(ck: Checker, value: Any, at: str) -> np.ndarray:
    bound = _NORMALS.hi
    nrm = ck.vectors(value, at, 3, 3, bound)
    length = np.linalg.norm(nrm, axis=1)
    for k in range(3):
        if length[k] < TOL.zero_normal:
            ck.fail(at, f"normal {k} is zero")
        if length[k] > bound:
            ck.fail(at, f"normal {k} is {length[k]:.3g} long; a direction may be at most "
                        f"{bound:g} long (it is normalized)")
        if nrm[k, 2] / length[k] < -TOL.back_facing_z:
            ck.fail(at, f"normal {k} {nrm[k].tolist()} faces away from the viewer (z < 0)")
    return nrm


def _batch(values: list, shape: tuple[int, ...], lo: float, hi: float) -> np.ndarray | None:
    """(n, *shape) float64 of ``values`` (n JSON lists nested as ``shape``) when every one is
    such a list of numbers (ints or floats, not bools) within [lo, hi]; else None (then check
    them one by one for the message)."""
    if not values:
        return np.zeros((0, *shape))
    rows = values
    for _ in shape:  # every level a list, then numbers only
        if set(map(type, rows)) != {list}:
            return None
        rows = list(chain.from_iterable(rows))
    if not set(map(type, rows)) <= {float, int}:
        return None
    try:
        arr = np.array(values, dtype=np.float64)
    except (OverflowError, ValueError):  # an integer beyond float64, ragged lists
        return None
    if arr.shape != (len(values), *shape) or not bool(np.all((arr >= lo) & (arr <= hi))):
        return None  # NaN fails the bounds too
    return arr
