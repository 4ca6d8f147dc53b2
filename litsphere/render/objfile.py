"""A small Wavefront OBJ reader that keeps both group and material of every face.

trimesh's OBJ loader drops either the ``g`` group names or the material split (see
stack-notes), and drops material names when the ``.mtl`` file is missing; parts need both.
Only geometry is read: ``v``, ``f`` (polygons fan-triangulated, ``i``, ``i/j``, ``i/j/k``,
``i//k``, negative indices), ``g``, ``o`` and ``usemtl``; other statements are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from litsphere.errors import InputError


def read_obj(path: str | Path) -> list[tuple[str, np.ndarray, np.ndarray, str | None]]:
    """Parts of an OBJ file as ``(name, vertices (n, 3) float64, faces (m, 3) int64, material)``.

    Faces are grouped by (group, material); ``name`` is the group (``g``, else ``o``), or the
    material when the file names no group, or the file stem. Every part shares the file's
    vertex array. Raises :class:`InputError` naming the file and line on malformed input.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"cannot read the mesh ({exc.strerror or exc})", path) from exc
    verts: list[list[float]] = []
    groups: dict[tuple[str | None, str | None], list[tuple[int, int, int]]] = {}
    group: str | None = None
    obj: str | None = None
    material: str | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        head, _, rest = line.partition(" ")
        if head == "v":
            fields = rest.split()
            try:
                verts.append([float(fields[0]), float(fields[1]), float(fields[2])])
            except (ValueError, IndexError) as exc:
                raise InputError(f"line {lineno}: bad vertex {line!r}", path) from exc
        elif head == "f":
            n = len(verts)
            try:
                idx = [int(tok.split("/", 1)[0]) for tok in rest.split()]
            except ValueError as exc:
                raise InputError(f"line {lineno}: bad face {line!r}", path) from exc
            if len(idx) < 3:
                raise InputError(f"line {lineno}: a face needs at least 3 vertices", path)
            idx = [i - 1 if i > 0 else n + i for i in idx]
            if min(idx) < 0 or max(idx) >= n:
                raise InputError(f"line {lineno}: face refers to a vertex that does not exist", path)
            bucket = groups.setdefault((group if group is not None else obj, material), [])
            for k in range(1, len(idx) - 1):
                bucket.append((idx[0], idx[k], idx[k + 1]))
        elif head == "g":
            group = rest.strip() or None
        elif head == "o":
            obj, group = rest.strip() or None, None
        elif head == "usemtl":
            material = rest.strip() or None
    if not verts:
        raise InputError("the OBJ file has no vertices", path)
    vertices = np.asarray(verts, dtype=np.float64)
    parts = []
    for (grp, mat), faces in groups.items():
        name = grp if grp is not None else (mat if mat is not None else path.stem)
        parts.append((name, vertices, np.asarray(faces, dtype=np.int64), mat))
    return parts
