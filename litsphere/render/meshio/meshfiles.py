"""Readers for STL (binary and ASCII) and OFF files, with messages that say what is wrong.

trimesh reads these too, but on a damaged file it says things that are not true (a corrupt binary
STL reports a missing ``charset_normalizer`` module; a half-truncated OFF or ASCII STL loads
silently with what is there, or as "no faces"). Both formats are simple enough to read here, with
counts checked against the header: a file that ends early is called truncated.

Each reader returns ``(vertices (n, 3) float64, faces (m, 3) int64)``; STL vertices are not
shared (the caller merges duplicates). Memory is bounded by the file's size, never by a count
in its header, and the file's size by MAX_MESH_BYTES: a larger file (a 20 GB sparse one too) is
refused from its ``stat`` before a byte is read (:func:`read_bounded`, used by every mesh reader).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from litsphere.errors import InputError

#: Largest mesh file read (bytes): ~20 million STL triangles, ~30 million OBJ faces; reading one
#: peaks near twice its size (its bytes, then its numbers).
MAX_MESH_BYTES = 1 << 30

_STL_RECORD = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Binary or ASCII STL -> (vertices (3m, 3), faces (m, 3)). InputError naming the file."""
    data = _read(path)
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        if len(data) == 84 + 50 * count:  # the binary layout, exactly (even if it says "solid")
            records = np.frombuffer(data, _STL_RECORD, count=count, offset=84)
            v = records["v"].reshape(-1, 3).astype(np.float64)
            return v, np.arange(len(v), dtype=np.int64).reshape(-1, 3)
    if data.lstrip()[:5].lower() == b"solid":
        return _read_ascii_stl(data, path)
    if len(data) < 84:
        raise InputError(f"cannot read STL: only {len(data)} bytes, not an STL file", path)
    count = int.from_bytes(data[80:84], "little")
    raise InputError(
        f"cannot read STL: a binary STL with {count} triangles needs {84 + 50 * count} bytes, "
        f"the file has {len(data)} (truncated or corrupt)",
        path,
    )


def _read_ascii_stl(data: bytes, path: Path) -> tuple[np.ndarray, np.ndarray]:
    facets = len(re.findall(rb"\bendfacet\b", data))
    opened = len(re.findall(rb"\bfacet\b", data))
    found = _VERTEX.findall(data)
    if opened != facets or len(found) != 3 * facets or not re.search(rb"\bendsolid\b", data):
        raise InputError(
            f"cannot read STL: the ASCII file is truncated or corrupt ({opened} facets begun, "
            f"{facets} complete, {len(found)} vertices, "
            f"{'an' if re.search(rb'endsolid', data) else 'no'} 'endsolid')",
            path,
        )
    try:
        v = np.array(found, dtype=np.float64).reshape(-1, 3)
    except ValueError as exc:
        raise InputError(f"cannot read STL: a vertex that is not a number ({str(exc)[:80]})", path) from exc
    return v, np.arange(len(v), dtype=np.int64).reshape(-1, 3)


def read_off(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """OFF (also COFF, NOFF, ...: extra per-vertex values are ignored) -> (vertices, faces).

    Polygons are fan-triangulated. A file with fewer vertices or faces than its header declares
    is refused as truncated.
    """
    text = _read(path).decode("utf-8", errors="replace")
    lines = [s for s in (line.split("#", 1)[0].strip() for line in text.splitlines()) if s]
    if not lines or not lines[0].split()[0].upper().endswith("OFF"):
        raise InputError("cannot read OFF: the file does not start with 'OFF'", path)
    first = lines[0].split()
    if "BINARY" in (t.upper() for t in first):
        raise InputError("cannot read OFF: binary OFF files are not supported", path)
    rest = first[1:]
    body = 1
    if not rest:
        if len(lines) < 2:
            raise InputError("cannot read OFF: no vertex and face counts after 'OFF'", path)
        rest, body = lines[1].split(), 2
    try:
        nv, nf = int(rest[0]), int(rest[1])
    except (ValueError, IndexError) as exc:
        raise InputError(f"cannot read OFF: bad counts line {' '.join(rest)!r}", path) from exc
    if nv < 0 or nf < 0:
        raise InputError(f"cannot read OFF: negative counts {nv} {nf}", path)
    vlines = lines[body : body + nv]
    flines = lines[body + nv : body + nv + nf]
    if len(vlines) < nv or len(flines) < nf:
        raise InputError(
            f"cannot read OFF: truncated, the header declares {nv} vertices and {nf} faces, "
            f"the file holds {len(vlines)} and {max(0, len(flines))}",
            path,
        )
    return _off_vertices(vlines, body, path), _off_faces(flines, body + nv, nv, path)


def _off_vertices(vlines: list[str], first: int, path: Path) -> np.ndarray:
    try:
        flat = np.array(" ".join(vlines).split(), dtype=np.float64)
        if flat.size == 3 * len(vlines):
            return flat.reshape(-1, 3)
    except ValueError:
        pass
    out = np.empty((len(vlines), 3))
    for k, line in enumerate(vlines):
        fields = line.split()
        try:
            out[k] = [float(fields[0]), float(fields[1]), float(fields[2])]
        except (ValueError, IndexError) as exc:
            raise InputError(f"cannot read OFF: vertex {k + 1}: bad line {line!r}", path) from exc
    return out


def _off_faces(flines: list[str], first: int, nv: int, path: Path) -> np.ndarray:
    tri = None
    try:
        flat = np.array(" ".join(flines).split(), dtype=np.int64)
        if flat.size == 4 * len(flines) and (flat[::4] == 3).all():
            tri = flat.reshape(-1, 4)[:, 1:]
    except (ValueError, OverflowError):  # OverflowError: an index beyond int64
        pass
    if tri is None:  # polygons, colours or bad tokens: line by line, with line numbers
        out: list[tuple[int, int, int]] = []
        for k, line in enumerate(flines):
            try:
                fields = [int(t) for t in line.split()[: int(line.split()[0]) + 1]]
            except (ValueError, IndexError) as exc:
                raise InputError(f"cannot read OFF: face {k + 1}: bad line {line!r}", path) from exc
            n, idx = fields[0], fields[1:]
            if n < 3 or len(idx) != n:
                raise InputError(f"cannot read OFF: face {k + 1}: bad line {line!r}", path)
            bad = next((i for i in idx if not 0 <= i < nv), None)
            if bad is not None:  # before int64 arrays, which an index beyond them overflows
                raise InputError(f"cannot read OFF: a face refers to vertex {bad}, the file has "
                                 f"{nv}", path)
            out.extend((idx[0], idx[j], idx[j + 1]) for j in range(1, n - 1))
        tri = np.asarray(out, dtype=np.int64).reshape(-1, 3)
    if tri.size and (tri.min() < 0 or tri.max() >= nv):
        raise InputError(
            f"cannot read OFF: a face refers to vertex {int(tri.max() if tri.max() >= nv else tri.min())}, "
            f"the file has {nv}",
            path,
        )
    return tri


def check_mesh_size(size: int, path: Path, what: str = "a mesh file") -> None:
    """InputError when ``size`` bytes is more than MAX_MESH_BYTES."""
    if size > MAX_MESH_BYTES:
        raise InputError(f"is {size / 1e9:.1f} GB; {what} may be at most "
                         f"{MAX_MESH_BYTES / 1e9:.1f} GB", path)


def read_bounded(path: Path, limit: int | None = None, what: str = "a mesh file") -> bytes:
    """A regular file's bytes (its first ``limit`` when given), refused by its size beyond
    MAX_MESH_BYTES before anything is read; InputError naming the file."""
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            want = size if limit is None else min(size, limit)
            check_mesh_size(want, path, what)
            return fh.read(want)
    except OSError as exc:
        raise InputError(f"cannot read the mesh ({exc.strerror or exc})", path) from exc
    except MemoryError:
        raise InputError("not enough memory to read it", path) from None


def _read(path: Path) -> bytes:
    return read_bounded(path)
