"""Reading and validating a project file (conventions §4): bytes -> JSON -> the data model.

Every refusal is an InputError naming the file, the sphere, the triangle and the field; every
bound comes from ``core.limits``. Reading never blocks (a FIFO or device is refused before it is
opened for reading), never recurses without a bound and costs linear time in the triangles.
Duplicate keys in one JSON object warn (``DegenerateWarning``) naming the key and the file; the
last value is used, as JSON readers do.
"""

from __future__ import annotations

import copy
import gc
import json
import math
import os
import stat
import warnings
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core import limits
from litsphere.core.model import ImageRef, MeshRef, PlanarTriangle, Sphere, SphericalTriangle
from litsphere.core.options import (
    DEFAULT_FILL,
    DEFAULT_RESOLUTION,
    FILE_FILLS,
    MAX_RESOLUTION,
    MIN_RESOLUTION,
    choice_text,
)
from litsphere.core.seams import seam_width
from litsphere.core.stick import read_stick
from litsphere.core.swatches import validate_swatch
from litsphere.errors import DegenerateWarning, InputError, link_problem, short
from litsphere.tolerances import TOL

VERSION = 1
TOP_KEYS = ("litsphere", "images", "spheres", "meshes")
SPHERE_KEYS = ("resolution", "blur", "fill", "planar", "spherical")


@contextmanager
def paused_gc() -> Iterator[None]:
    """No cyclic garbage collection inside: building or writing a big project makes millions of
    small containers, none of them garbage, and the collector's passes over them cost more than
    the work (64k triangles: JSON parse 5.2 s -> 0.4 s, save 3.8 s -> 1.8 s)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


# -- bytes and JSON ---------------------------------------------------------------------------
def read_bytes(path: Path) -> bytes:
    """The bytes of a regular file of at most ``limits.MAX_PROJECT_BYTES``. Anything else (a
    FIFO, a device, a socket, a folder) is refused from its ``stat``, before it is opened, so
    reading never blocks."""
    try:
        st = os.stat(path)
    except FileNotFoundError:  # (or a dangling symlink: named as one)
        raise InputError(link_problem(path) or "project file not found", path) from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        why = link_problem(path) if isinstance(exc, OSError) else None  # a symlink loop
        raise InputError(why or f"cannot read project file ({_os_reason(exc)})", path) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("is a folder, not a project file", path)
    if not stat.S_ISREG(st.st_mode):
        raise InputError("is not a regular file (a FIFO, device or socket), not a project file", path)
    cap = limits.MAX_PROJECT_BYTES
    if st.st_size > cap:
        raise InputError(f"is {st.st_size / 1e6:.0f} MB; a project file may be at most "
                         f"{cap / 1e6:.0f} MB", path)
    try:  # the stat above refused FIFOs and devices before any open (which could block)
        with open(path, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise InputError("is not a regular file, not a project file", path)
            data = fh.read(cap + 1)
    except OSError as exc:
        raise InputError(f"cannot read project file ({_os_reason(exc)})", path) from None
    if len(data) > cap:
        raise InputError(f"a project file may be at most {cap / 1e6:.0f} MB", path)
    return data


#: Longer integers are refused (Python's own limit, 4300, would give a message about Python).
MAX_INT_DIGITS = 400


class _TooLong(ValueError):
    pass


def _os_reason(exc: Exception) -> str:
    return getattr(exc, "strerror", None) or str(exc)


def parse_json(data: bytes, path: Path | None) -> Any:
    """UTF-8 JSON (a byte-order mark allowed) -> Python values, nested at most
    ``limits.MAX_NESTING`` deep; warns once per duplicated key."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                         path) from None
    if not text.strip():
        raise InputError("is empty, not a project file", path)
    duplicates: list[str] = []

    def pairs(items: list[tuple[str, Any]]) -> dict:
        out = dict(items)
        if len(out) != len(items):
            seen: set[str] = set()
            duplicates.extend(k for k, _ in items if k in seen or seen.add(k))
        return out

    def integer(digits: str) -> int:
        if len(digits) > MAX_INT_DIGITS:
            raise _TooLong(f"not a project file: a number of {len(digits)} digits")
        return int(digits)

    try:
        value = json.loads(text, object_pairs_hook=pairs, parse_int=integer)
    except _TooLong as exc:
        raise InputError(str(exc), path) from None
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                         path) from None
    except RecursionError:
        raise InputError(f"not a project file: nested more than {limits.MAX_NESTING} levels "
                         "deep", path) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise InputError(f"not a project file: {exc}", path) from None
    for key in dict.fromkeys(duplicates):
        warnings.warn(f"{path}: key {key!r} appears twice in one object; the last value is used",
                      DegenerateWarning, stacklevel=3)
    return value


def check_nesting(value: Any, path: Path | None) -> None:
    """InputError when lists and objects nest more than ``limits.MAX_NESTING`` deep (iterative:
    as deep as the data goes, no recursion)."""
    stack = [(value, 1)]
    while stack:
        v, depth = stack.pop()
        if depth > limits.MAX_NESTING:
            raise InputError(f"not a project file: nested more than {limits.MAX_NESTING} levels "
                             "deep", path)
        if isinstance(v, dict):
            stack.extend((x, depth + 1) for x in v.values() if isinstance(x, (dict, list)))
        elif isinstance(v, list):
            stack.extend((x, depth + 1) for x in v if isinstance(x, (dict, list)))


# -- validation --------------------------------------------------------------------------------
class Checker:
    """Raises InputError naming the file and where in it (``where``) the problem is."""

    def __init__(self, source: Path | None):
        self.source = source

    def fail(self, where: str, message: str):
        raise InputError(f"{where}: {message}" if where else message, self.source)

    def obj(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"must be an object, got {short(value)}")
        return value

    def list(self, value: Any, where: str) -> list:
        if not isinstance(value, list):
            self.fail(where, f"must be a list, got {short(value)}")
        return value

    def number(self, value: Any, where: str, lo: float | None = None, hi: float | None = None,
               unit: str = "") -> float:
        """A finite float in [lo, hi]; the message says the range in words."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"must be a number, got {short(value)}")
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if not math.isfinite(v):
            self.fail(where, f"must be a finite number, got {short(value)}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(where, f"must be {range_text(lo, hi, unit)}, got {short(value)}")
        return v

    def vectors(self, value: Any, where: str, rows: int, cols: int, bound: float,
                unit: str = "") -> np.ndarray:
        """(rows, cols) float64 of finite numbers within ±bound."""
        if (
            not isinstance(value, list)
            or len(value) != rows
            or not all(isinstance(r, list) and len(r) == cols for r in value)
        ):
            self.fail(where, f"must be {rows} lists of {cols} numbers, got {short(value)}")
        flat = [v for r in value for v in r]
        if all(type(v) is float or type(v) is int for v in flat):  # the common case, at once
            try:
                arr = np.array(flat, dtype=np.float64)
            except OverflowError:  # an integer beyond float64
                arr = None
            if arr is not None and bool(np.all(np.abs(arr) <= bound)):  # NaN fails too
                return arr.reshape(rows, cols)
        for v in flat:  # the first bad number, named
            self.number(v, where, -bound, bound, unit)
        return np.array(flat, dtype=np.float64).reshape(rows, cols)

    def path(self, value: Any, where: str) -> Path:
        if not isinstance(value, str) or not value:
            self.fail(where, f"must be a file path, got {short(value)}")
        if "\0" in value:
            self.fail(where, "must be a file path, got one with a NUL character")
        try:
            os.fsencode(value)  # a lone UTF-16 surrogate ("\ud800") names no file anywhere
        except UnicodeEncodeError as exc:
            self.fail(where, f"must be a file path, got one with a character no file name can "
                             f"hold ({value[exc.start]!r} at position {exc.start})")
        return Path(value)


def range_text(lo: float | None, hi: float | None, unit: str = "") -> str:
    """'from 0 to 1', 'at least 0 texels', ... for a message."""
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"from {lo:g} to {hi:g}{u}"
    if lo is not None:
        return f"at least {lo:g}{u}"
    return f"at most {hi:g}{u}"


def known(data: dict, keys: Iterable[str], source: Path | None = None) -> dict[str, Any]:
    """The entries of ``data`` whose keys are not in ``keys`` (copied): unknown keys to keep.
    They may nest at most ``limits.MAX_NESTING`` deep (the known keys' shapes are checked)."""
    skip = set(keys)
    out = {k: v for k, v in data.items() if k not in skip}
    if not out:
        return out
    check_nesting(out, source)
    return copy.deepcopy(out)


def check_version(ck: Checker, data: dict) -> None:
    if "litsphere" not in data:
        ck.fail("", "not a litsphere project (no 'litsphere' version key)")
    version = data["litsphere"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        ck.fail("field 'litsphere'", f"must be the file version 1, got {short(version)}")
    if version > VERSION:
        ck.fail("", f"written by a newer litsphere (file version {version}; "
                    f"this reader knows {VERSION})")


def read_images(ck: Checker, value: Any) -> dict[str, ImageRef]:
    images: dict[str, ImageRef] = {}
    for name, spec in ck.obj(value, "field 'images'").items():
        where = f"image {name!r}"
        if isinstance(spec, str):
            if not spec:
                ck.fail(where, "path is empty")
            images[name] = ImageRef(path=ck.path(spec, where))
        else:
            check_nesting(spec, ck.source)
            images[name] = ImageRef(swatch=copy.deepcopy(validate_swatch(spec, where, ck.source)))
    return images


def read_meshes(ck: Checker, value: Any, spheres: dict[str, Sphere]) -> list[MeshRef]:
    meshes: list[MeshRef] = []
    for i, md in enumerate(ck.list(value, "field 'meshes'")):
        where = f"mesh {i}"
        ck.obj(md, where)
        mpath = ck.path(md.get("path"), f"{where}, field 'path'")
        parts = ck.obj(md.get("parts", {}), f"{where}, field 'parts'")
        for part, sname in parts.items():
            if not isinstance(sname, str) or sname not in spheres:
                ck.fail(f"{where} ({mpath.as_posix()}), part {part!r}",
                        f"names sphere {short(sname)}, which the project does not have")
        meshes.append(MeshRef(mpath, dict(parts), known(md, ("path", "parts"), ck.source)))
        read_stick(meshes[-1].extra, f"{where} ({mpath.as_posix()})", ck.source)  # optional key
    return meshes


def read_sphere(ck: Checker, name: str, sd: Any, images: dict[str, ImageRef]) -> Sphere:
    """One sphere's JSON -> Sphere, in time linear in its triangles."""
    where = f"sphere {name!r}"
    ck.obj(sd, where)
    res = sd.get("resolution", DEFAULT_RESOLUTION)
    if isinstance(res, bool) or not isinstance(res, int) or not MIN_RESOLUTION <= res <= MAX_RESOLUTION:
        ck.fail(f"{where}, field 'resolution'", f"must be a whole number of texels from "
                f"{MIN_RESOLUTION} to {MAX_RESOLUTION}, got {short(res)}")
    blur_at = f"{where}, field 'blur'"
    blur = ck.number(sd.get("blur", 0.0), blur_at, 0.0, None, "(a Gaussian sigma in texels; 0 is off)")
    if blur > res:
        ck.fail(blur_at, f"must be at most the sphere's resolution, {res} texels (a wider blur "
                         f"makes the whole sphere one flat colour), got {short(sd['blur'])}")
    fill = sd.get("fill", DEFAULT_FILL)
    if fill not in FILE_FILLS:
        ck.fail(f"{where}, field 'fill'", f"must be {choice_text(FILE_FILLS)}, got {short(fill)}")
    planar: list[PlanarTriangle] = []
    ids: set[str] = set()
    for i, pd in enumerate(ck.list(sd.get("planar", []), f"{where}, field 'planar'")):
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
        pts = ck.vectors(pd.get("points"), f"{pw}, field 'points'", 3, 2, limits.MAX_COORDINATE,
                          "pixels")
        mids = pd.get("midpoints", [0.5, 0.5, 0.5])
        if not isinstance(mids, list) or len(mids) != 3:
            ck.fail(f"{pw}, field 'midpoints'", f"must be 3 numbers from 0 to 1, got {short(mids)}")
        mid = np.array([ck.number(t, f"{pw}, field 'midpoints'", 0.0, 1.0) for t in mids])
        planar.append(PlanarTriangle(pid, img, pts, mid,
                                     known(pd, ("id", "image", "points", "midpoints"), ck.source)))
    spherical: list[SphericalTriangle] = []
    for i, td in enumerate(ck.list(sd.get("spherical", []), f"{where}, field 'spherical'")):
        spherical.append(read_spherical(ck, f"{where}, spherical triangle {i}", td, ids, name))
    return Sphere(res, blur, fill, planar, spherical, name, known(sd, SPHERE_KEYS, ck.source))


def read_spherical(ck: Checker, tw: str, td: Any, ids: set[str], sphere: str) -> SphericalTriangle:
    ck.obj(td, tw)
    ref = td.get("planar")
    if not isinstance(ref, str) or ref not in ids:
        ck.fail(f"{tw}, field 'planar'",
                f"names planar triangle {short(ref)}, which sphere {sphere!r} does not have")
    at = f"{tw}, field 'normals'"
    nrm = ck.vectors(td.get("normals"), at, 3, 3, limits.MAX_NORMAL_LENGTH)
    length = np.linalg.norm(nrm, axis=1)
    for k in range(3):
        if length[k] < TOL.zero_normal:
            ck.fail(at, f"normal {k} is zero")
        if length[k] > limits.MAX_NORMAL_LENGTH:
            ck.fail(at, f"normal {k} is {length[k]:.3g} long; a direction may be at most "
                        f"{limits.MAX_NORMAL_LENGTH:g} long (it is normalized)")
        if nrm[k, 2] / length[k] < -TOL.back_facing_z:
            ck.fail(at, f"normal {k} {nrm[k].tolist()} faces away from the viewer (z < 0)")
    return SphericalTriangle(ref, nrm, known(td, ("planar", "normals"), ck.source))


def read_project_dict(data: Any, source: Path | None):
    """Validated parts of a project's JSON: (images, spheres, meshes, extra)."""
    ck = Checker(source)
    ck.obj(data, "")
    check_version(ck, data)
    images = read_images(ck, data.get("images", {}))
    spheres = {name: read_sphere(ck, name, sd, images)
               for name, sd in ck.obj(data.get("spheres", {}), "field 'spheres'").items()}
    for sphere in spheres.values():
        seam_width(sphere, ck.source)  # the optional soft-seams key
    meshes = read_meshes(ck, data.get("meshes", []), spheres)
    return images, spheres, meshes, known(data, TOP_KEYS, source)
