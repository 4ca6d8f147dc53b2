"""A small Wavefront OBJ reader that keeps both group and material of every face.

trimesh's OBJ loader drops either the ``g`` group names or the material split (see
stack-notes), and drops material names when the ``.mtl`` file is missing; parts need both.
Only geometry is read: ``v``, ``f`` (polygons fan-triangulated, ``i``, ``i/j``, ``i/j/k``,
``i//k``, negative indices), ``g``, ``o`` and ``usemtl``; other statements are ignored.
Runs of faces are parsed in bulk with numpy (about 1 s per million faces here); a run with
polygons or a bad token is parsed line by line, so errors name their line.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from litsphere.errors import InputError
from litsphere.render.meshio.meshfiles import read_bounded

_SLASHES = re.compile(r"/\S*")

Key = tuple[str | None, str | None]


def _parse_face_line(line: str, lineno: int, n: int, path: Path) -> list[tuple[int, int, int]]:
    """Triangles of one ``f`` line (fan), indices resolved against ``n`` vertices so far."""
    try:
        idx = [int(tok.split("/", 1)[0]) for tok in line.split()[1:]]
    except ValueError as exc:
        raise InputError(f"line {lineno}: bad face {line.strip()!r}", path) from exc
    if len(idx) < 3:
        raise InputError(f"line {lineno}: a face needs at least 3 vertices", path)
    idx = [i - 1 if i > 0 else n + i for i in idx]
    if min(idx) < 0 or max(idx) >= n:
        raise InputError(f"line {lineno}: face refers to a vertex that does not exist", path)
    return [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]


def _parse_run(lines: list[str], first: list[int], n: int, path: Path) -> np.ndarray:
    """Faces ``(m, 3) int64`` of consecutive ``f`` lines (``first``: their line numbers)."""
    body = " ".join(line[2:].split("#", 1)[0] for line in lines)
    try:
        flat = np.array(_SLASHES.sub("", body).split(), dtype=np.int64)
    except (ValueError, OverflowError):  # OverflowError: an index beyond int64
        flat = None
    if flat is not None and flat.size == 3 * len(lines):
        tri = np.where(flat > 0, flat - 1, n + flat).reshape(-1, 3)
        if tri.size and (tri.min() >= 0 and tri.max() < n):
            return tri
    # polygons, bad tokens or bad indices: line by line, with line numbers in the errors
    out: list[tuple[int, int, int]] = []
    for line, lineno in zip(lines, first, strict=True):
        out.extend(_parse_face_line(line.split("#", 1)[0], lineno, n, path))
    return np.asarray(out, dtype=np.int64).reshape(-1, 3)


def _parse_vertices(lines: list[str], numbers: list[int], path: Path) -> np.ndarray:
    flat = None
    try:
        flat = np.array(" ".join(line[2:].split("#", 1)[0] for line in lines).split(), dtype=np.float64)
    except ValueError:
        pass
    if flat is not None and flat.size == 3 * len(lines):
        return flat.reshape(-1, 3)
    out = []
    for line, lineno in zip(lines, numbers, strict=True):
        fields = line.split("#", 1)[0].split()
        try:
            out.append([float(fields[1]), float(fields[2]), float(fields[3])])
        except (ValueError, IndexError) as exc:
            raise InputError(f"line {lineno}: bad vertex {line.strip()!r}", path) from exc
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)


def read_obj(path: str | Path) -> list[tuple[str, np.ndarray, np.ndarray, str | None]]:
    """Parts of an OBJ file as ``(name, vertices (n, 3) float64, faces (m, 3) int64, material)``.

    Faces are grouped by (group, material); ``name`` is the group (``g``, else ``o``), or the
    material when the file names no group, or the file stem. Every part shares the file's
    vertex array. Raises :class:`InputError` naming the file and line on malformed input.
    """
    path = Path(path)
    text = read_bounded(path).decode("utf-8", errors="replace")  # size-checked first
    vlines: list[str] = []
    vnums: list[int] = []
    buckets: dict[Key, list[np.ndarray]] = {}
    group: str | None = None
    obj: str | None = None
    material: str | None = None
    run: list[str] = []
    run_nums: list[int] = []
    run_key: Key = (None, None)

    def flush() -> None:
        if run:
            faces = _parse_run(run, run_nums, len(vlines), path)
            buckets.setdefault(run_key, []).append(faces)
            run.clear()
            run_nums.clear()

    for lineno, line in enumerate(text.splitlines(), start=1):
        head = line[:2]
        if head == "f " or head == "f\t":
            if not run:
                run_key = (group if group is not None else obj, material)
            run.append(line)
            run_nums.append(lineno)
            continue
        if head == "v " or head == "v\t":
            flush()  # negative indices of later faces count these vertices
            vlines.append(line)
            vnums.append(lineno)
            continue
        stripped = line.split("#", 1)[0].strip()
        if not stripped:
            continue
        word, _, rest = stripped.partition(" ")
        if word in ("g", "o", "usemtl"):
            flush()
            if word == "g":
                group = rest.strip() or None
            elif word == "o":
                obj, group = rest.strip() or None, None
            else:
                material = rest.strip() or None
    flush()
    if not vlines:
        raise InputError("the OBJ file has no vertices", path)
    vertices = _parse_vertices(vlines, vnums, path)
    parts = []
    for (grp, mat), chunks in buckets.items():
        name = grp if grp is not None else (mat if mat is not None else path.stem)
        parts.append((name, vertices, np.concatenate(chunks), mat))
    return parts
