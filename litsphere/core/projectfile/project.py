"""Project files (conventions §4): the Project (load, save atomically, bake spheres) and the
writer. Reading and validation are in ``core.project_read``, the data model in ``core.model``
(re-exported here: ``from litsphere.core.projectfile.project import Sphere`` keeps working).

Every message names the file, the sphere, the triangle and the field. Unknown keys are kept in
``extra`` dicts at every level and written back on save; newer file versions are refused.
Load and save take time linear in the triangles (``tools/bench_project.py``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core import arguments
from litsphere.core.baking import bake_policy
from litsphere.core.baking.bake import BakeSettings, bake_sphere, check_bake_arguments
from litsphere.core.files.atomic import WriteError, atomic_write_bytes
from litsphere.core.files.images import SourceImage, load_image
from litsphere.core.projectfile import project_write
from litsphere.core.projectfile.model import (
    ImageRef,
    MeshRef,
    PlanarTriangle,
    Sphere,
    SphericalTriangle,
)
from litsphere.core.projectfile.project_read import (
    VERSION,
    parse_json,
    paused_gc,
    read_bytes,
    read_project_dict,
)
from litsphere.core.projectfile.swatches import make_swatch
from litsphere.errors import InputError

__all__ = ["VERSION", "ImageRef", "MeshRef", "PlanarTriangle", "Project", "Sphere",
           "SphericalTriangle", "dumps"]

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
        self._base_dir = None if base_dir is None else arguments.file_path(base_dir, "base_dir")
        self._base_dir_memo: tuple[tuple, Path] | None = None
        self._image_cache: dict[str, tuple[Any, SourceImage]] = {}

    # -- paths ----------------------------------------------------------------------------------
    @property
    def base_dir(self) -> Path:
        """Folder that relative paths are relative to: the project file's folder (resolved
        once per file path, given folder and working folder: the editor asks several times a
        frame, and resolving costs a file-system call per folder of the path)."""
        key = (self.path, self._base_dir, os.getcwd())
        if self._base_dir_memo is None or self._base_dir_memo[0] != key:
            if self.path is not None:
                folder = self.path.resolve().parent
            else:
                folder = (self._base_dir or Path.cwd()).resolve()
            self._base_dir_memo = (key, folder)
        return self._base_dir_memo[1]

    def resolve(self, path: Path | str) -> Path:
        p = Path(path)
        return p if p.is_absolute() else self.base_dir / p

    # -- reading --------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> Project:
        """Read and validate a project file; raises InputError naming the file and the problem."""
        path = arguments.file_path(path)
        with paused_gc():
            data = parse_json(read_bytes(path), path)
            project = cls.from_dict(data, path.resolve().parent, source=path)
        project.path = path
        return project

    @classmethod
    def from_dict(
        cls, data: Any, base_dir: str | Path | None = None, source: str | Path | None = None
    ) -> Project:
        """Build a project from parsed JSON; ``source`` names the file in error messages."""
        with paused_gc():
            images, spheres, meshes, extra = read_project_dict(
                data, None if source is None else arguments.file_path(source, "source")
            )
        return cls(images, spheres, meshes, None, extra,
                   base_dir=None if base_dir is None else arguments.file_path(base_dir, "base_dir"))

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
        with paused_gc():
            return self._to_dict(base_dir)

    def _to_dict(self, base_dir: str | Path | None) -> dict[str, Any]:
        target = self.base_dir if base_dir is None else arguments.file_path(base_dir, "base_dir").resolve()
        return project_write.to_dict(self, self._rel, target)

    def save(self, path: str | Path | None = None) -> Path:
        """Write the project atomically (temp file in the same folder, fsync, rename)."""
        target = arguments.file_path(path) if path is not None else self.path
        if target is None:
            raise ValueError("save() needs a path: this project has never been saved")
        try:
            folder = target.resolve().parent
        except ValueError as exc:  # a NUL or a lone surrogate: no file system holds the name
            raise WriteError(f"not a usable file name ({exc})", target) from None
        if not folder.is_dir():
            raise InputError("folder does not exist", target.parent)
        problem = project_write.check_model(self)
        if problem is not None:  # set through the API: checked before touching the fields
            raise InputError(f"not saved: {problem}", target)
        with paused_gc():
            data = self.to_dict(folder)
            # What load would refuse is refused here, before the file is touched: the reader
            # itself runs over the JSON (every bound from core.schema).
            project_write.check_for_save(self, data, target)
            text = dumps(data) + "\n"
        atomic_write_bytes(target, text.encode("utf-8"))
        if self.path is None or target.resolve() != self.path.resolve():
            self._image_cache.clear()
            self.path = target
            # Relative image and mesh paths now point from the new folder: take them as written.
            for name, ref in self.images.items():
                if ref.path is not None:
                    ref.path = Path(data["images"][name])
            for m, md in zip(self.meshes, data["meshes"], strict=True):
                m.path = Path(md["path"])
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
                except (OSError, ValueError):  # ValueError: a path no file system can hold
                    raise InputError(f"image {name!r} not found", full) from None
                key = ("file", str(full), stamp)
            hit = self._image_cache.get(name)
            if hit is None or hit[0] != key:
                if ref.swatch is not None:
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

    def bake_result(self, name: str, settings=None, *, backend=None):
        """Bake sphere ``name`` -> BakeResult (rgb, coverage, warnings, skipped). A bake the
        machine cannot hold (``limits.check_bake_memory``) is an InputError naming the project
        file and the sphere. backend: a ``core.backend`` (or the GPU's); None: the one
        ``core.bake_policy.choose`` gives (the CPU's: the core offers no GPU)."""
        sphere = self.sphere(name)
        check_bake_arguments(sphere, {}, settings)  # TypeError naming what is not a Sphere...
        used = {p.image for p in sphere.planar}
        images = self.source_images(used)
        try:
            if backend is None:
                st = settings if isinstance(settings, BakeSettings) else BakeSettings.for_sphere(sphere)
                backend = bake_policy.choose(bake_policy.predicted_numpy_ms(
                    [(st.resolution, st.supersample, st.blur)])).backend
            return bake_sphere(sphere, images, settings, backend=backend)
        except InputError as exc:
            raise exc.about(self.path, f"sphere {name!r}") from None

    def bake(self, name: str, settings=None, *, backend=None) -> np.ndarray:
        """Bake sphere ``name`` -> (R, R, 3) float32 linear RGB in [0, 1] (backend: as
        :meth:`bake_result`)."""
        return self.bake_result(name, settings, backend=backend).rgb


_NUMBERS = frozenset((int, float))


def dumps(data: Any, indent: int = 2) -> str:
    """JSON with short lists of numbers (points, normals) on one line; linear in the size.

    A list of numbers, or of lists of numbers, is written by ``repr``, which for ints and finite
    floats is exactly what ``json.dumps`` writes (one C call instead of an encoder per list);
    a text with an "n" in it held a NaN or an infinity and goes through ``json.dumps``."""
    key_text = json.encoder.encode_basestring_ascii  # what json.dumps does with a str, in C

    def numbers(v: list) -> bool:
        kinds = set(map(type, v))
        return kinds <= _NUMBERS or (kinds == {list} and all(set(map(type, x)) <= _NUMBERS
                                                              for x in v))

    def enc(v: Any, level: int) -> str:
        t = type(v)
        if t is str:
            return key_text(v)
        if t is dict and v:
            pad = " " * (indent * (level + 1))
            items = [f"{pad}{key_text(k) if type(k) is str else json.dumps(k)}: {enc(x, level + 1)}"
                     for k, x in v.items()]
            return "{\n" + ",\n".join(items) + "\n" + " " * (indent * level) + "}"
        if t is list and v:
            if numbers(v):
                text = repr(v)
                return text if "n" not in text else json.dumps(v)
            pad = " " * (indent * (level + 1))
            return ("[\n" + ",\n".join(pad + enc(x, level + 1) for x in v) + "\n"
                    + " " * (indent * level) + "]")
        return json.dumps(v)

    return enc(data, 0)
