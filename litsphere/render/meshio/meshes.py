"""Meshes for the renderer: loading (OBJ parts, glTF nodes, PLY/STL/OFF), checks, recentring, normals.

Arrays: vertices ``(n, 3) float64`` while loading; a :class:`MeshPart` holds ``positions (n, 3)
float32`` recentred on the mesh centre (in float64 first, so coordinates offset by 1e6 keep their
precision), ``normals (n, 3) float32`` unit length and ``indices (m, 3) uint32``.

Parts: OBJ faces are grouped by (group or object, material) -- the part's ``name`` is the group
(the material when the file has no groups) and ``material`` the material, so a project can name
either (conventions §4). glTF/GLB parts are the scene's nodes, with their material. PLY, STL and
OFF give one part named after the file.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from litsphere.core import arguments
from litsphere.errors import DegenerateWarning, InputError, require_file
from litsphere.render.meshio.meshfiles import check_mesh_size, read_bounded, read_off, read_stl
from litsphere.render.meshio.objfile import read_obj
from litsphere.tolerances import TOL

SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
#: Coordinates the renderer draws faithfully: positions and the camera are float32 on the GPU,
#: whose range ends near 3e38 and whose normal numbers begin near 1e-38 (a mesh of extent 1e-40
#: or 1e38 draws blank). A mesh beyond these bounds is refused, with the bound named.
MAX_COORDINATE = 1e30
MIN_RADIUS = 1e-30


@dataclass
class MeshPart:
    """One drawable piece of a mesh, with its own lit sphere.

    name : str
        Part name (OBJ group, glTF node, or the file stem).
    positions : (n, 3) float32
        Vertex positions relative to the owning mesh's ``centre``.
    normals : (n, 3) float32
        Unit vertex normals (facet normals, vertices unshared, when the mesh is flat).
    indices : (m, 3) uint32
        Triangles, counter-clockwise seen from outside.
    material : str or None
        Material name, a second name a project may assign a sphere by.
    closed : bool
        Watertight and consistently wound outwards (see :func:`is_closed`): its back faces are
        always hidden, so the renderer may cull them.
    """

    name: str
    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    material: str | None = None
    closed: bool = False

    @property
    def face_count(self) -> int:
        return int(self.indices.shape[0])


@dataclass
class Mesh:
    """A loaded mesh: parts around a common centre.

    centre : (3,) float64
        Middle of the axis-aligned bounds of all vertices in use (model space).
    radius : float
        Largest distance of a vertex from ``centre`` (conventions §2).
    flat : bool
        Facet shading asked for: the renderer derives normals per fragment.
    """

    parts: list[MeshPart]
    centre: np.ndarray
    radius: float
    path: Path | None = None
    flat: bool = False

    @property
    def face_count(self) -> int:
        return sum(p.face_count for p in self.parts)

    def part_names(self) -> list[str]:
        return [p.name for p in self.parts]


# -- normals -------------------------------------------------------------------------------------
def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted face normals ``(m, 3) float64``: the cross product, length = twice the area."""
    v = vertices[faces]
    return np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])


def smooth_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals ``(n, 3) float64``, the area-weighted mean of the adjacent faces.

    One ``np.bincount`` per axis (much faster than ``np.add.at``). A vertex whose faces cancel
    out, or that no face uses, gets +z rather than NaN.
    """
    n = vertices.shape[0]
    fn = face_normals(vertices, faces)
    idx = faces.ravel()
    acc = np.empty((n, 3))
    for k in range(3):
        acc[:, k] = np.bincount(idx, weights=np.repeat(fn[:, k], 3), minlength=n)
    length = np.linalg.norm(acc, axis=1)
    bad = length <= 0
    length[bad] = 1.0
    acc /= length[:, None]
    acc[bad] = (0.0, 0.0, 1.0)
    return acc


def is_closed(faces: np.ndarray) -> bool:
    """Whether triangles ``faces (m, 3)`` form closed surfaces, consistently wound.

    True when every directed edge (a, b) occurs exactly once and its reverse (b, a) exactly once:
    each edge is shared by two faces that traverse it in opposite directions.
    """
    f = np.asarray(faces, dtype=np.int64)
    if not len(f):
        return False
    a = f.ravel()
    b = np.roll(f, -1, axis=1).ravel()
    n = int(f.max()) + 1
    directed = np.sort(a * n + b)
    if np.any(directed[1:] == directed[:-1]):
        return False
    reverse = np.sort(b * n + a)
    return bool(np.array_equal(directed, reverse))


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume enclosed by closed triangles (positive when wound outwards)."""
    v = vertices[faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


# -- assembling -----------------------------------------------------------------------------------
def _clean_part(name: str, vertices, faces, path: Path | None) -> tuple[np.ndarray, np.ndarray]:
    """Checked ``vertices (n, 3) float64`` and ``faces (m, 3) int64`` of one part."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise InputError(f"part {name!r}: vertices must have shape (n, 3), got {v.shape}", path)
    if f.size == 0:
        return v, np.zeros((0, 3), np.int64)
    if f.ndim != 2 or f.shape[1] != 3:
        raise InputError(f"part {name!r}: faces must be triangles (m, 3), got {f.shape}", path)
    if not np.issubdtype(f.dtype, np.integer):
        raise InputError(f"part {name!r}: face indices must be integers, got {f.dtype}", path)
    f = f.astype(np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise InputError(
            f"part {name!r}: face index out of range (0..{len(v) - 1}): {f.min()}..{f.max()}", path
        )
    used, remapped = np.unique(f, return_inverse=True)
    v = v[used]  # compact: only the vertices this part uses
    bad = ~np.all(np.isfinite(v), axis=1)
    if bad.any():
        raise InputError(
            f"part {name!r}: {int(bad.sum())} vertices have NaN or infinite coordinates", path
        )
    return v, remapped.reshape(-1, 3).astype(np.int64)


def _extent(points: np.ndarray, path: Path | None) -> tuple[np.ndarray, float]:
    """(centre (3,), radius) of finite ``points (n, 3)``; InputError when out of the drawable range."""
    biggest = float(np.abs(points).max())
    if biggest > MAX_COORDINATE:
        raise InputError(
            f"coordinates up to {biggest:.3g} are too large to draw (at most {MAX_COORDINATE:g}): "
            "rescale the model",
            path,
        )
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2.0
    radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
    if radius <= 0:
        raise InputError("all vertices coincide (the mesh has no extent)", path)
    if radius < MIN_RADIUS:
        raise InputError(
            f"the mesh's radius is {radius:.3g}, too small to draw (at least {MIN_RADIUS:g}): "
            "rescale the model",
            path,
        )
    return centre, radius


def build_mesh(
    parts: list[tuple[str, np.ndarray, np.ndarray, str | None]],
    path: str | Path | None = None,
    *,
    flat: bool = False,
) -> Mesh:
    """A :class:`Mesh` from ``(name, vertices (n, 3), faces (m, 3), material)`` tuples.

    Checks every part (InputError naming ``path``), drops zero-area faces with a
    :class:`DegenerateWarning`, recentres in float64, then stores float32.
    """
    path = None if path is None else Path(path)
    cleaned = []
    for name, vertices, faces, material in parts:
        v, f = _clean_part(name, vertices, faces, path)
        if len(f):
            cleaned.append((name, v, f, material))
    if not cleaned:
        raise InputError("the mesh has no faces", path)
    used_pts = np.concatenate([v for _, v, _, _ in cleaned])
    centre, radius = _extent(used_pts, path)

    out: list[MeshPart] = []
    dropped = 0
    for name, v, f, material in cleaned:
        local = v - centre  # float64: 1e6 offsets cancel here, before float32
        fn = face_normals(local, f)
        twice_area = np.linalg.norm(fn, axis=1)
        keep = twice_area > TOL.mesh_face_area * radius * radius
        dropped += int((~keep).sum())
        f = f[keep]
        if not len(f):
            continue
        closed = is_closed(f)
        if closed and signed_volume(local, f) < 0:
            f = f[:, ::-1]  # wound inwards: turn it outwards, so normals and culling agree
        if flat:
            pos = local[f].reshape(-1, 3)
            nrm = np.repeat(fn[keep] / twice_area[keep, None], 3, axis=0)
            idx = np.arange(len(pos), dtype=np.uint32).reshape(-1, 3)
        else:
            if keep.all():
                pos = local  # already compact (_clean_part)
            else:
                used, remapped = np.unique(f, return_inverse=True)
                pos, f = local[used], remapped.reshape(-1, 3)
            nrm, idx = smooth_normals(pos, f), f.astype(np.uint32)
        out.append(
            MeshPart(
                name=name,
                positions=np.ascontiguousarray(pos, dtype=np.float32),
                normals=np.ascontiguousarray(nrm, dtype=np.float32),
                indices=np.ascontiguousarray(idx, dtype=np.uint32),
                material=material,
                closed=closed,
            )
        )
    if dropped:
        warnings.warn(
            f"{path if path is not None else 'mesh'}: skipped {dropped} zero-area faces",
            DegenerateWarning,
            stacklevel=2,
        )
    if not out:
        raise InputError("every face of the mesh has zero area", path)
    return Mesh(parts=out, centre=centre, radius=radius, path=path, flat=flat)


# -- loading ---------------------------------------------------------------------------------------
def _trimesh_parts(path: Path) -> list[tuple[str, np.ndarray, np.ndarray, str | None]]:
    """Parts of a non-OBJ file through trimesh: scene nodes (glTF) or the one mesh."""
    import trimesh

    kind = path.suffix.lower().lstrip(".").upper()
    check_mesh_size(path.stat().st_size, path)  # trimesh reads it whole
    if kind == "PLY":
        _check_ply_counts(path, None)
    lengths = _gltf_buffer_lengths(path) if kind == "GLTF" else {}
    try:
        loaded = trimesh.load(str(path), process=False, force="scene",
                              resolver=_regular_files_resolver(path, lengths))
    except SidecarError as exc:
        raise InputError(f"cannot read {kind}: {exc}", path) from None
    except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds on corrupt files
        # Its text fallbacks fail with ImportError (a missing charset module) on binary junk:
        # the truth for the user is that the file is damaged, not that a package is missing.
        detail = "" if isinstance(exc, ImportError) else f": {type(exc).__name__}: {str(exc)[:120]}"
        raise InputError(f"cannot read {kind}: the file is corrupt, truncated or not {kind}{detail}",
                         path) from exc
    parts = []
    graph = loaded.graph
    for node in graph.nodes_geometry:
        transform, geom_name = graph[node]
        geom = loaded.geometry.get(geom_name)
        if geom is None or not hasattr(geom, "faces"):
            continue  # point clouds, paths: nothing to shade
        v = np.asarray(geom.vertices, dtype=np.float64)
        t = np.asarray(transform, dtype=np.float64)
        if not np.allclose(t, np.eye(4)):
            v = v @ t[:3, :3].T + t[:3, 3]
            if np.linalg.det(t[:3, :3]) < 0:  # mirrored node: keep faces counter-clockwise
                geom_faces = np.asarray(geom.faces)[:, ::-1]
            else:
                geom_faces = np.asarray(geom.faces)
        else:
            geom_faces = np.asarray(geom.faces)
        material = getattr(getattr(geom.visual, "material", None), "name", None)
        name = path.stem if len(graph.nodes_geometry) == 1 and kind == "PLY" else str(node)
        parts.append((name, v, geom_faces, material))
    if kind == "PLY":
        _check_ply_counts(path, parts)
    return parts


class SidecarError(OSError):
    """A file that a mesh file names (a glTF buffer or texture) cannot be read safely."""


def _gltf_buffer_lengths(path: Path) -> dict[str, int]:
    """A .gltf's external buffers: uri -> byteLength (what the resolver reads of each file,
    however large the file is). Unreadable JSON: {} (trimesh then says what is wrong)."""
    import json
    from urllib.parse import unquote

    try:
        doc = json.loads(read_bounded(path))
        buffers = doc.get("buffers", []) if isinstance(doc, dict) else []
    except (ValueError, RecursionError):
        return {}
    out = {}
    for b in buffers if isinstance(buffers, list) else []:
        uri, n = (b.get("uri"), b.get("byteLength")) if isinstance(b, dict) else (None, None)
        if isinstance(uri, str) and not uri.startswith("data:") and type(n) is int and n >= 0:
            out[uri] = out[unquote(uri)] = n
    return out


def _regular_files_resolver(path: Path, lengths: dict[str, int] | None = None):
    """trimesh's resolver of the files a glTF (buffers, textures) or PLY (``TextureFile``)
    names beside it, refusing any that is not a regular file: reading a FIFO would block for
    ever, a device never end. (trimesh already refuses names that leave the folder.) A glTF
    buffer of ``lengths`` (uri -> byteLength) is read to its byteLength only, whatever the
    file's size; any other file is refused beyond MAX_MESH_BYTES."""
    from trimesh.resolvers import FilePathResolver

    lengths = lengths or {}

    class RegularFiles(FilePathResolver):
        def get(self, name: str):
            for candidate in (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1]):
                try:
                    target = self.absolute(candidate)
                except ValueError:
                    continue
                if target.exists():  # the one that FilePathResolver.get would read
                    if not target.is_file():
                        raise SidecarError(f"it names {name!r} beside it, which is not a "
                                           "regular file (a folder, FIFO or device)")
                    try:
                        return read_bounded(target, lengths.get(name), f"{name!r}")
                    except InputError as exc:
                        raise SidecarError(f"it names {name!r} beside it, which {exc.reason}") from None
            return super().get(name)

    return RegularFiles(str(path))


def _check_ply_counts(path: Path, parts: list | None) -> None:
    """Refuse a PLY file that holds fewer vertices or faces than its header declares: before
    loading (``parts`` None), a header whose counts the file's size cannot hold (every element
    takes a byte at least), so no count in a header makes trimesh allocate; after, what was read
    (trimesh reads a truncated ASCII file silently)."""
    with open(path, "rb") as fh:
        head = fh.read(4096).split(b"end_header", 1)[0].decode("ascii", errors="replace")
    declared = dict(re.findall(r"element\s+(vertex|face)\s+(\d+)", head))
    want_v, want_f = int(declared.get("vertex", 0)), int(declared.get("face", 0))
    if parts is None:
        size = path.stat().st_size
        if want_v + want_f > size:
            raise InputError(
                f"cannot read PLY: truncated, the header declares {want_v} vertices and {want_f} "
                f"faces, more than a file of {size} bytes can hold",
                path,
            )
        return
    got_v = sum(len(v) for _, v, _, _ in parts)
    got_f = sum(len(f) for _, _, f, _ in parts)
    if got_v < want_v or got_f < want_f:
        raise InputError(
            f"cannot read PLY: truncated, the header declares {want_v} vertices and {want_f} faces, "
            f"the file holds {got_v} and {got_f}",
            path,
        )


def merge_duplicates(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices with identical coordinates: ``(vertices (k, 3), faces (m, 3))``.

    STL stores three vertices per face, so without this every face would be its own island:
    smooth normals would come out flat and no part would be closed.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    unique, inverse = np.unique(v, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)[np.asarray(faces)]


def load_mesh(path: str | Path, *, flat: bool = False) -> Mesh:
    """Load a mesh file into parts ready for the GPU.

    Parameters
    ----------
    path : str or Path
        ``.obj`` (parts by group and material), ``.gltf``/``.glb`` (parts by node),
        ``.ply``, ``.stl``, ``.off`` (one part).
    flat : bool
        Facet normals instead of smooth ones.

    Raises
    ------
    InputError
        Missing or unreadable file, unknown format, no faces, non-finite coordinates, indices out
        of range, or only zero-area faces; the message names the file.
    """
    path = require_file(arguments.file_path(path), "a mesh file", "no such mesh file")
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"unknown mesh format {suffix!r} (expected one of {', '.join(SUFFIXES)})", path)
    if suffix == ".obj":
        parts = read_obj(path)
    elif suffix == ".stl":
        v, f = merge_duplicates(*read_stl(path))  # STL never shares a vertex
        parts = [(path.stem, v, f, None)]
    elif suffix == ".off":
        parts = [(path.stem, *read_off(path), None)]
    else:
        parts = _trimesh_parts(path)
    with np.errstate(all="ignore"):  # overflow is checked, not warned about
        return build_mesh(parts, path, flat=flat)
