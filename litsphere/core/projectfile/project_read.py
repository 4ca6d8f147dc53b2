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
import os
import stat
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from litsphere.core.projectfile import limits, schema
from litsphere.core.projectfile.file_check import Checker, check_json, known
from litsphere.core.projectfile.model import ImageRef, MeshRef, Sphere
from litsphere.core.projectfile.part_colour import read_colours
from litsphere.core.projectfile.schema import MAX_INT_DIGITS, range_text
from litsphere.core.projectfile.sphere_read import read_sphere
from litsphere.core.projectfile.stick import read_stick
from litsphere.core.projectfile.swatches import validate_swatch
from litsphere.errors import DegenerateWarning, InputError, link_problem, short

__all__ = ["MAX_INT_DIGITS", "VERSION", "Checker", "check_json", "known", "parse_json",
           "paused_gc", "range_text", "read_bytes", "read_project_dict"]

VERSION = 1
TOP_KEYS = tuple(f.key for f in schema.fields("top"))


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


# -- validation --------------------------------------------------------------------------------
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
    for name, spec in ck.names(value, "field 'images'", "image").items():
        where = f"image {name!r}"
        if isinstance(spec, str):
            if not spec:
                ck.fail(where, "path is empty")
            images[name] = ImageRef(path=ck.path(spec, where))
        else:
            check_json(spec, ck.source, where)
            images[name] = ImageRef(swatch=copy.deepcopy(validate_swatch(spec, where, ck.source)))
    return images


def read_meshes(ck: Checker, value: Any, spheres: dict[str, Sphere]) -> list[MeshRef]:
    meshes: list[MeshRef] = []
    for i, md in enumerate(ck.list(value, "field 'meshes'")):
        where = f"mesh {i}"
        ck.obj(md, where)
        mpath = ck.path(md.get("path"), f"{where}, field 'path'")
        parts = ck.names(md.get("parts", {}), f"{where}, field 'parts'", "part")
        for part, sname in parts.items():
            if not isinstance(sname, str) or sname not in spheres:
                ck.fail(f"{where} ({mpath.as_posix()}), part {part!r}",
                        f"names sphere {short(sname)}, which the project does not have")
        extra = known(md, schema.model_keys("mesh"), ck.source, where)
        meshes.append(MeshRef(mpath, dict(parts), extra))
        read_stick(extra, f"{where} ({mpath.as_posix()})", ck.source)  # optional key
        read_colours(extra, f"{where} ({mpath.as_posix()})", ck.source)  # optional key
    return meshes


def read_project_dict(data: Any, source: Path | None, build: bool = True):
    """Validated parts of a project's JSON: (images, spheres, meshes, extra); with ``build``
    False a check only (the spheres come without their triangles: the writer's check)."""
    ck = Checker(source)
    ck.obj(data, "")
    check_version(ck, data)
    images = read_images(ck, data.get("images", {}))
    spheres = {name: read_sphere(ck, name, sd, images, build)
               for name, sd in ck.names(data.get("spheres", {}), "field 'spheres'",
                                        "sphere").items()}
    meshes = read_meshes(ck, data.get("meshes", []), spheres)
    return images, spheres, meshes, known(data, TOP_KEYS, source)
