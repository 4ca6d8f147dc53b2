"""Project files (conventions §4): load and validate, save atomically, bake spheres.

Every message names the file, the sphere, the triangle and the field. Unknown keys are kept in
``extra`` dicts at every level and written back on save; newer file versions are refused.
"""

from __future__ import annotations

import copy
import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core.atomic import atomic_write_bytes
from litsphere.core.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.images import SourceImage, load_image
from litsphere.errors import InputError
from litsphere.tolerances import TOL

VERSION = 1
FILLS = ("pull-push", "none")


@dataclass(eq=False)
class ImageRef:
    """A source image: a file (``path``, absolute or relative to the project) or a swatch spec."""

    path: Path | None = None
    swatch: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if (self.path is None) == (self.swatch is None):
            raise ValueError("ImageRef needs exactly one of path and swatch")
        if self.path is not None:
            self.path = Path(self.path)


@dataclass(eq=False)
class Sphere:
    """One lit sphere: resolution (texels), blur (sigma, texels), fill, its triangles."""

    resolution: int = 512
    blur: float = 0.0
    fill: str = "pull-push"
    planar: list[PlanarTriangle] = field(default_factory=list)
    spherical: list[SphericalTriangle] = field(default_factory=list)
    name: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def planar_by_id(self, id: str) -> PlanarTriangle | None:
        for p in self.planar:
            if p.id == id:
                return p
        return None


@dataclass(eq=False)
class MeshRef:
    """A mesh file and which sphere each of its parts uses (``"*"``: the default)."""

    path: Path
    parts: dict[str, str] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)


class _Checker:
    """Raises InputError naming the file and where in it (``where``) the problem is."""

    def __init__(self, source: Path | None):
        self.source = source

    def fail(self, where: str, message: str):
        raise InputError(f"{where}: {message}" if where else message, self.source)

    def obj(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"must be an object, got {_short(value)}")
        return value

    def list(self, value: Any, where: str) -> list:
        if not isinstance(value, list):
            self.fail(where, f"must be a list, got {_short(value)}")
        return value

    def number(
        self, value: Any, where: str, lo: float | None = None, hi: float | None = None
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"must be a number, got {_short(value)}")
        v = float(value)
        if not math.isfinite(v):
            self.fail(where, f"must be finite, got {value!r}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(where, f"must be in [{lo}, {hi}], got {value!r}")
        return v

    def vectors(self, value: Any, where: str, rows: int, cols: int) -> np.ndarray:
        if (
            not isinstance(value, list)
            or len(value) != rows
            or not all(isinstance(r, list) and len(r) == cols for r in value)
        ):
            self.fail(where, f"must be {rows} lists of {cols} numbers, got {_short(value)}")
        return np.array([[self.number(v, where) for v in r] for r in value], dtype=np.float64)


def _short(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, float) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _known(data: dict, keys: Iterable[str]) -> dict[str, Any]:
    return {k: copy.deepcopy(v) for k, v in data.items() if k not in set(keys)}


class Project:
    """A whole editing session: images, spheres, meshes (conventions §4, §6)."""

    def __init__(
        self,
        images: dict[str, ImageRef] | None = None,
        spheres: dict[str, Sphere] | None = None,
        meshes: list[MeshRef] | None = None,
        path: Path | None = None,
        extra: dict[str, Any] | None = None,
        base_dir: Path | None = None,
    ):
        self.images = images if images is not None else {}
        self.spheres = spheres if spheres is not None else {}
        self.meshes = meshes if meshes is not None else []
        self.path = None if path is None else Path(path)
        self.extra = extra if extra is not None else {}
        self._base_dir = None if base_dir is None else Path(base_dir)
        self._image_cache: dict[str, tuple[Any, SourceImage]] = {}

    # -- paths ----------------------------------------------------------------------------------
    @property
    def base_dir(self) -> Path:
        """Folder that relative paths are relative to: the project file's folder."""
        if self.path is not None:
            return self.path.resolve().parent
        return (self._base_dir or Path.cwd()).resolve()

    def resolve(self, path: Path | str) -> Path:
        p = Path(path)
        return p if p.is_absolute() else self.base_dir / p

    # -- reading --------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> Project:
        """Read and validate a project file; raises InputError naming the file and the problem."""
        path = Path(path)
        if not path.exists():
            raise InputError("project file not found", path)
        if path.is_dir():
            raise InputError("is a folder, not a project file", path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read project file ({exc})", path) from exc
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(
                f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", path
            ) from exc
        project = cls.from_dict(data, path.resolve().parent, source=path)
        project.path = path
        return project

    @classmethod
    def from_dict(
        cls, data: Any, base_dir: str | Path | None = None, source: str | Path | None = None
    ) -> Project:
        """Build a project from parsed JSON; ``source`` names the file in error messages."""
        ck = _Checker(None if source is None else Path(source))
        ck.obj(data, "")
        if "litsphere" not in data:
            ck.fail("", "not a litsphere project (no 'litsphere' version key)")
        version = data["litsphere"]
        if isinstance(version, bool) or not isinstance(version, int) or version < 1:
            ck.fail("field 'litsphere'", f"must be the file version 1, got {_short(version)}")
        if version > VERSION:
            ck.fail(
                "",
                f"written by a newer litsphere (file version {version}; this reader knows {VERSION})",
            )

        images: dict[str, ImageRef] = {}
        for name, spec in ck.obj(data.get("images", {}), "field 'images'").items():
            where = f"image {name!r}"
            if isinstance(spec, str):
                if not spec:
                    ck.fail(where, "path is empty")
                images[name] = ImageRef(path=Path(spec))
            else:
                from litsphere.core.swatches import validate_swatch

                images[name] = ImageRef(
                    swatch=copy.deepcopy(validate_swatch(spec, where, ck.source))
                )

        spheres: dict[str, Sphere] = {}
        for name, sd in ck.obj(data.get("spheres", {}), "field 'spheres'").items():
            spheres[name] = _read_sphere(ck, name, sd, images)

        meshes: list[MeshRef] = []
        for i, md in enumerate(ck.list(data.get("meshes", []), "field 'meshes'")):
            where = f"mesh {i}"
            ck.obj(md, where)
            mpath = md.get("path")
            if not isinstance(mpath, str) or not mpath:
                ck.fail(f"{where}, field 'path'", f"must be a file path, got {_short(mpath)}")
            parts = ck.obj(md.get("parts", {}), f"{where}, field 'parts'")
            for part, sname in parts.items():
                if not isinstance(sname, str) or sname not in spheres:
                    ck.fail(
                        f"{where} ({mpath}), part {part!r}",
                        f"names sphere {_short(sname)}, which the project does not have",
                    )
            meshes.append(MeshRef(Path(mpath), dict(parts), _known(md, ("path", "parts"))))

        extra = _known(data, ("litsphere", "images", "spheres", "meshes"))
        return cls(
            images,
            spheres,
            meshes,
            None,
            extra,
            base_dir=None if base_dir is None else Path(base_dir),
        )

    # -- writing --------------------------------------------------------------------------------
    def _rel(self, path: Path, target: Path) -> str:
        if not path.is_absolute() and target == self.base_dir:
            return path.as_posix()
        absolute = self.resolve(path)
        try:
            return Path(os.path.relpath(absolute, target)).as_posix()
        except ValueError:  # another drive (Windows)
            return absolute.as_posix()

    def to_dict(self, base_dir: str | Path | None = None) -> dict[str, Any]:
        """The JSON of conventions §4; paths relative to ``base_dir`` (default: the file's folder)."""
        target = self.base_dir if base_dir is None else Path(base_dir).resolve()
        images = {
            name: (
                copy.deepcopy(ref.swatch) if ref.swatch is not None else self._rel(ref.path, target)
            )
            for name, ref in self.images.items()
        }
        spheres = {}
        for name, s in self.spheres.items():
            sd: dict[str, Any] = {
                "resolution": int(s.resolution),
                "blur": float(s.blur),
                "fill": s.fill,
            }
            sd["planar"] = [
                {
                    "id": p.id,
                    "image": p.image,
                    "points": p.points.tolist(),
                    "midpoints": p.midpoints.tolist(),
                    **copy.deepcopy(p.extra),
                }
                for p in s.planar
            ]
            sd["spherical"] = [
                {"planar": t.planar, "normals": t.normals.tolist(), **copy.deepcopy(t.extra)}
                for t in s.spherical
            ]
            sd.update(copy.deepcopy(s.extra))
            spheres[name] = sd
        meshes = [
            {"path": self._rel(m.path, target), "parts": dict(m.parts), **copy.deepcopy(m.extra)}
            for m in self.meshes
        ]
        out: dict[str, Any] = {
            "litsphere": VERSION,
            "images": images,
            "spheres": spheres,
            "meshes": meshes,
        }
        out.update(copy.deepcopy(self.extra))
        return out

    def save(self, path: str | Path | None = None) -> Path:
        """Write the project atomically (temp file in the same folder, fsync, rename)."""
        target = Path(path) if path is not None else self.path
        if target is None:
            raise ValueError("save() needs a path: this project has never been saved")
        if not target.parent.resolve().is_dir():
            raise InputError("folder does not exist", target.parent)
        data = self.to_dict(target.resolve().parent)
        atomic_write_bytes(target, (dumps(data) + "\n").encode("utf-8"))
        if self.path is None or target.resolve() != self.path.resolve():
            self._image_cache.clear()
            self.path = target
            # Relative image paths now point from the new folder.
            fresh = Project.from_dict(data, target.resolve().parent)
            for name, ref in fresh.images.items():
                self.images[name].path = ref.path
            for m, fm in zip(self.meshes, fresh.meshes, strict=True):
                m.path = fm.path
        return target

    # -- images and bakes -----------------------------------------------------------------------
    def source_images(self, names: Iterable[str] | None = None) -> dict[str, SourceImage]:
        """Every image (or those named), loaded once: reloaded when its path, file time or swatch
        spec changes. A missing or unreadable file raises InputError naming it."""
        out: dict[str, SourceImage] = {}
        wanted = None if names is None else set(names)
        for name, ref in self.images.items():
            if wanted is not None and name not in wanted:
                continue
            if ref.swatch is not None:
                key: Any = ("swatch", json.dumps(ref.swatch, sort_keys=True))
            else:
                full = self.resolve(ref.path)
                try:
                    stamp = full.stat().st_mtime_ns
                except OSError:
                    raise InputError(f"image {name!r} not found", full) from None
                key = ("file", str(full), stamp)
            hit = self._image_cache.get(name)
            if hit is None or hit[0] != key:
                if ref.swatch is not None:
                    from litsphere.core.swatches import make_swatch

                    img = make_swatch(ref.swatch, name)
                else:
                    img = load_image(self.resolve(ref.path), name)
                hit = (key, img)
                self._image_cache[name] = hit
            out[name] = hit[1]
        return out

    def sphere(self, name: str) -> Sphere:
        if name not in self.spheres:
            have = ", ".join(repr(n) for n in self.spheres) or "none"
            raise InputError(f"no sphere named {name!r} (the project has: {have})", self.path)
        return self.spheres[name]

    def bake_result(self, name: str, settings=None):
        """Bake sphere ``name`` -> BakeResult (rgb, coverage, warnings, skipped)."""
        from litsphere.core.bake import bake_sphere

        sphere = self.sphere(name)
        used = {p.image for p in sphere.planar}
        return bake_sphere(sphere, self.source_images(used), settings)

    def bake(self, name: str, settings=None) -> np.ndarray:
        """Bake sphere ``name`` -> (R, R, 3) float32 linear RGB in [0, 1]."""
        return self.bake_result(name, settings).rgb


def _read_sphere(ck: _Checker, name: str, sd: Any, images: dict[str, ImageRef]) -> Sphere:
    where = f"sphere {name!r}"
    ck.obj(sd, where)
    res = sd.get("resolution", 512)
    if isinstance(res, bool) or not isinstance(res, int) or not 16 <= res <= 8192:
        ck.fail(
            f"{where}, field 'resolution'", f"must be an integer from 16 to 8192, got {_short(res)}"
        )
    blur = ck.number(sd.get("blur", 0.0), f"{where}, field 'blur'", 0.0, None)
    fill = sd.get("fill", "pull-push")
    if fill not in FILLS:
        ck.fail(f"{where}, field 'fill'", f"must be 'pull-push' or 'none', got {_short(fill)}")
    planar: list[PlanarTriangle] = []
    for i, pd in enumerate(ck.list(sd.get("planar", []), f"{where}, field 'planar'")):
        pw = f"{where}, planar triangle {i}"
        ck.obj(pd, pw)
        pid = pd.get("id")
        if not isinstance(pid, str) or not pid:
            ck.fail(f"{pw}, field 'id'", f"must be a non-empty string, got {_short(pid)}")
        pw = f"{where}, planar triangle {i} ({pid!r})"
        if any(p.id == pid for p in planar):
            ck.fail(f"{pw}, field 'id'", "is used by an earlier planar triangle too")
        img = pd.get("image")
        if not isinstance(img, str) or img not in images:
            ck.fail(
                f"{pw}, field 'image'",
                f"names image {_short(img)}, which the project does not have",
            )
        pts = ck.vectors(pd.get("points"), f"{pw}, field 'points'", 3, 2)
        mids = pd.get("midpoints", [0.5, 0.5, 0.5])
        if not isinstance(mids, list) or len(mids) != 3:
            ck.fail(f"{pw}, field 'midpoints'", f"must be 3 numbers in [0, 1], got {_short(mids)}")
        mid = np.array([ck.number(t, f"{pw}, field 'midpoints'", 0.0, 1.0) for t in mids])
        planar.append(
            PlanarTriangle(pid, img, pts, mid, _known(pd, ("id", "image", "points", "midpoints")))
        )
    spherical: list[SphericalTriangle] = []
    for i, td in enumerate(ck.list(sd.get("spherical", []), f"{where}, field 'spherical'")):
        tw = f"{where}, spherical triangle {i}"
        ck.obj(td, tw)
        ref = td.get("planar")
        if not isinstance(ref, str) or not any(p.id == ref for p in planar):
            ck.fail(
                f"{tw}, field 'planar'",
                f"names planar triangle {_short(ref)}, which sphere {name!r} does not have",
            )
        nrm = ck.vectors(td.get("normals"), f"{tw}, field 'normals'", 3, 3)
        length = np.linalg.norm(nrm, axis=1)
        for k in range(3):
            if length[k] < TOL.zero_normal:
                ck.fail(f"{tw}, field 'normals'", f"normal {k} is zero")
            if nrm[k, 2] / length[k] < -TOL.back_facing_z:
                ck.fail(
                    f"{tw}, field 'normals'",
                    f"normal {k} {nrm[k].tolist()} faces away from the viewer (z < 0)",
                )
        spherical.append(SphericalTriangle(ref, nrm, _known(td, ("planar", "normals"))))
    extra = _known(sd, ("resolution", "blur", "fill", "planar", "spherical"))
    return Sphere(res, blur, fill, planar, spherical, name, extra)


def dumps(data: Any, indent: int = 2) -> str:
    """JSON with short lists of numbers (points, normals) on one line."""

    def flat(v: Any) -> bool:
        return isinstance(v, list) and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in v
        )

    def enc(v: Any, level: int) -> str:
        pad = " " * (indent * (level + 1))
        end = " " * (indent * level)
        if isinstance(v, dict) and v:
            items = [f"{pad}{json.dumps(k)}: {enc(x, level + 1)}" for k, x in v.items()]
            return "{\n" + ",\n".join(items) + "\n" + end + "}"
        if isinstance(v, list) and v and (flat(v) or all(flat(x) for x in v)):
            return json.dumps(v)
        if isinstance(v, list) and v:
            return "[\n" + ",\n".join(pad + enc(x, level + 1) for x in v) + "\n" + end + "]"
        return json.dumps(v)

    return enc(data, 0)
