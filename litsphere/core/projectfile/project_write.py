"""Writing a project (conventions §4): the model -> the file's JSON, and the check before a save.

``to_dict`` turns the model into the JSON of the file without judging it (the editor's undo
snapshots call it on every edit, and a snapshot of a half-typed value must not fail).
``check_for_save`` is what makes ``Project.save`` refuse, before anything is written, every
project that ``Project.load`` would refuse: it checks the Python types that the JSON would hide
(a sphere replaced by a string, an ``extra`` that is not a dict) and then runs the reader itself
(``core.project_read.read_project_dict``, every bound from ``core.schema``) over the JSON about
to be written. One definition of what a file may hold, used both ways.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core.projectfile.model import (
    ImageRef,
    MeshRef,
    PlanarTriangle,
    Sphere,
    SphericalTriangle,
)
from litsphere.core.projectfile.project_read import VERSION, read_project_dict
from litsphere.core.projectfile.schema import is_int
from litsphere.errors import InputError

__all__ = ["check_for_save", "check_model", "to_dict"]


def _int(v: Any) -> Any:
    """An integer field as JSON: numpy integers as int; anything else as it is (refused later)."""
    return int(v) if is_int(v) else v


def _float(v: Any) -> Any:
    """A number field as JSON: a float; anything else as it is (the check names it)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        return v
    try:
        return float(v)
    except OverflowError:  # an integer beyond float range: kept, the check refuses it
        return int(v)


def _array(v: Any) -> Any:
    """A (k, m) or (k,) array field as JSON lists; anything not a numeric array as it is."""
    if isinstance(v, np.ndarray) and v.dtype.kind in "fiu":
        return v.tolist()
    return v


def _extra(v: Any) -> dict:
    return copy.deepcopy(v) if isinstance(v, dict) and v else {}


def to_dict(project, rel: Callable[[Path, Path], str], target: Path) -> dict[str, Any]:
    """The JSON of conventions §4 for ``project``; ``rel(path, target)`` writes a path."""
    images = {}
    for name, ref in project.images.items():
        if isinstance(ref, ImageRef) and ref.swatch is not None:
            images[name] = copy.deepcopy(ref.swatch)
        elif isinstance(ref, ImageRef) and isinstance(ref.path, Path):
            images[name] = rel(ref.path, target)
        else:
            images[name] = ref
    spheres = {}
    for name, s in project.spheres.items():
        if not isinstance(s, Sphere):
            spheres[name] = s
            continue
        sd: dict[str, Any] = {"resolution": _int(s.resolution), "blur": _float(s.blur),
                              "fill": s.fill}
        sd["planar"] = [
            {"id": p.id, "image": p.image, "points": _array(p.points),
             "midpoints": _array(p.midpoints), **_extra(p.extra)}
            if isinstance(p, PlanarTriangle) else p
            for p in s.planar
        ] if isinstance(s.planar, list) else s.planar
        sd["spherical"] = [
            {"planar": t.planar, "normals": _array(t.normals), **_extra(t.extra)}
            if isinstance(t, SphericalTriangle) else t
            for t in s.spherical
        ] if isinstance(s.spherical, list) else s.spherical
        sd.update(_extra(s.extra))
        spheres[name] = sd
    meshes = [
        {"path": rel(m.path, target), "parts": dict(m.parts), **_extra(m.extra)}
        if isinstance(m, MeshRef) and isinstance(m.path, Path) and isinstance(m.parts, dict)
        else m
        for m in project.meshes
    ]
    out: dict[str, Any] = {"litsphere": VERSION, "images": images, "spheres": spheres,
                           "meshes": meshes}
    out.update(_extra(project.extra))
    return out


def check_model(project) -> str | None:
    """What in the model's Python types the JSON would hide or lose (a message), or None."""
    for what, table in (("images", project.images), ("spheres", project.spheres)):
        if not isinstance(table, dict):
            return f"project.{what} must be a dict, got {type(table).__name__}"
    if not isinstance(project.meshes, list):
        return f"project.meshes must be a list, got {type(project.meshes).__name__}"
    kinds = ((project.images, ImageRef, "image"), (project.spheres, Sphere, "sphere"))
    for table, cls, what in kinds:
        for name, value in table.items():
            if not isinstance(value, cls):
                return f"{what} {name!r} must be a {cls.__name__}, got {type(value).__name__}"
    for name, s in project.spheres.items():
        where = f"sphere {name!r}"
        for attr, cls in (("planar", PlanarTriangle), ("spherical", SphericalTriangle)):
            items = getattr(s, attr)
            if not isinstance(items, list):
                return f"{where}, field {attr!r} must be a list, got {type(items).__name__}"
            for i, t in enumerate(items):
                if not isinstance(t, cls):
                    return (f"{where}, {attr} triangle {i} must be a {cls.__name__}, got "
                            f"{type(t).__name__}")
                if not isinstance(t.extra, dict):
                    return f"{where}, {attr} triangle {i}: extra must be a dict"
        if not isinstance(s.extra, dict):
            return f"{where}: extra must be a dict, got {type(s.extra).__name__}"
    for i, m in enumerate(project.meshes):
        if not isinstance(m, MeshRef):
            return f"mesh {i} must be a MeshRef, got {type(m).__name__}"
        if not isinstance(m.parts, dict) or not isinstance(m.extra, dict):
            return f"mesh {i}: parts and extra must be dicts"
        if not isinstance(m.path, Path):
            return f"mesh {i}: path must be a Path, got {type(m.path).__name__}"
    for name, ref in project.images.items():
        if ref.swatch is None and not isinstance(ref.path, Path):
            return f"image {name!r}: path must be a Path, got {type(ref.path).__name__}"
    if not isinstance(project.extra, dict):
        return f"project.extra must be a dict, got {type(project.extra).__name__}"
    return None


def check_for_save(project, data: dict, target: Path) -> None:
    """InputError naming ``target`` ("not saved: sphere 'skin', field 'fill': ...") when the
    project, or ``data`` (its JSON about to be written), holds what loading would refuse."""
    problem = check_model(project)
    if problem is not None:
        raise InputError(f"not saved: {problem}", target)
    try:
        read_project_dict(data, target, build=False)
    except InputError as exc:
        raise InputError(f"not saved: {exc.reason}", target) from None
