"""GL objects of the editor: textures of the source images and lit spheres, the preview renderer.

Everything here runs on the GUI thread, inside the runner's OpenGL context (moderngl attaches to
it with ``moderngl.create_context()``); after drawing into a framebuffer we hand the screen back
to ImGui with ``ctx.screen.use()``. Only the reading of big mesh files (numpy, no GL) runs on a
background thread, so that the editor keeps drawing and shows what it loads.
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8_rgba
from litsphere.errors import LitsphereError
from litsphere.render.meshio.meshes import load_mesh
from litsphere.render.renderer import SceneRenderer

#: Mesh files larger than this (bytes) load on a background thread, the editor drawing on and
#: saying so; smaller ones (the demo's figure: 0.7 MB) load at once. The bundled 2.6 MB
#: bunny reads in 0.1-0.3 s here; a mesh of millions of faces takes seconds.
ASYNC_BYTES = 1 << 20


class _Job(NamedTuple):
    future: Future
    started: float


#: Mesh files whose parse began before the GL context existed (:func:`prefetch_meshes`).
_prefetched: dict[Path, _Job] = {}
_prefetch_pool: ThreadPoolExecutor | None = None


def prefetch_meshes(paths: list[Path]) -> None:
    """Start parsing ``paths`` on a background thread now (the editor's first frame): the parse
    overlaps the first bakes (the demo's meshes were loaded ~0.5 s after its spheres showed;
    started before the window, the parse delayed the first frame by 0.15 s). :meth:`Gpu.sync_meshes`
    takes each job over; an error shows there, as for any mesh load."""
    global _prefetch_pool
    for p in paths:
        if p not in _prefetched:
            if _prefetch_pool is None:
                _prefetch_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mesh-prefetch")
            _prefetched[p] = _Job(_prefetch_pool.submit(load_mesh, p), time.monotonic())


def per_loaded_part(meshes, loaded_index: list[int | None], read) -> dict:
    """{(renderer mesh index, part): value} of a per-part table of each project mesh
    (``read(ref.extra) -> {part: value}``), for the meshes the renderer has (``loaded_index``:
    each project mesh's index there or None). A table that cannot be read counts as empty: it
    was checked when loaded, and an edit in the editor cannot make it bad."""
    out = {}
    for ref, loaded in zip(meshes, loaded_index, strict=True):
        if loaded is None:
            continue
        try:
            table = read(ref.extra)
        except ValueError:
            table = {}
        out.update({(loaded, part): value for part, value in table.items()})
    return out


def _file_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0  # missing: loaded at once, so that the error shows now


def _mesh_error(exc: Exception) -> str:
    if isinstance(exc, (LitsphereError, OSError, ValueError)):
        return str(exc)
    return f"{exc.__class__.__name__}: {exc}"


class Gpu:
    """Textures and the scene renderer, created lazily inside the GUI's GL context."""

    def __init__(self):
        import moderngl

        self.ctx = moderngl.create_context()
        self._renderer = None
        self.sphere_tex: dict[str, object] = {}
        self.image_tex: dict[str, tuple[int, object]] = {}
        self.meshes: dict[Path, object] = {}
        self.mesh_errors: dict[Path, str] = {}
        self._mesh_list: list[tuple[Path, int]] | None = None
        self._loading: dict[Path, _Job] = {}
        self._pool: ThreadPoolExecutor | None = None
        self._transparent: dict[int, bool] = {}
        self.uploads = 0  # counts sphere uploads, so the preview knows when to render again

    @property
    def renderer(self):
        if self._renderer is None:
            self._renderer = SceneRenderer(self.ctx)
            self._renderer.passes.background = True  # tints and the light: split off the GUI thread
        return self._renderer

    # ------------------------------------------------------------------ textures
    def _texture(self, old, data: np.ndarray, components: int):
        h, w = data.shape[:2]
        if old is not None and old.size == (w, h) and old.components == components:
            old.write(np.ascontiguousarray(data))  # the buffer itself: no bytes copy
            return old
        if old is not None:
            old.release()
        tex = self.ctx.texture((w, h), components, np.ascontiguousarray(data))
        tex.filter = (self.ctx.LINEAR, self.ctx.LINEAR)
        tex.swizzle = "RGB1" if components == 3 else "RGBA"
        return tex

    def upload_sphere(self, name: str, rgb_linear: np.ndarray, draft: bool = False) -> None:
        """Show the baked sphere rgb_linear : (R, R, 3) float32 in the hemisphere and preview
        (``draft``: a drag frame; a sticky part keeps its lighting fit, render.stick)."""
        codes = linear_to_srgb8_rgba(rgb_linear)  # once, for both textures (alpha 255)
        self.sphere_tex[name] = self._texture(self.sphere_tex.get(name), codes, 4)
        self.renderer.set_sphere(name, rgb_linear, srgb8=codes, draft=draft)
        self.uploads += 1

    def image_texture(self, name: str, image) -> object:
        """The texture of a SourceImage (rgb (H, W, 3) linear, alpha (H, W)), made once."""
        key = id(image)
        have = self.image_tex.get(name)
        if have is not None and have[0] == key:
            return have[1]
        rgba = image.srgb8_rgba()
        tex = self._texture(have[1] if have else None, rgba, 4)
        self.image_tex[name] = (key, tex)
        return tex

    def has_transparency(self, image) -> bool:
        """Whether a SourceImage has any pixel with alpha < 1 (worth a backdrop), cached."""
        key = id(image)
        if key not in self._transparent:
            self._transparent[key] = not image.opaque
        return self._transparent[key]

    # ------------------------------------------------------------------ meshes
    def sync_meshes(self, paths: list[Path]) -> list[str]:
        """Load (once) and hand the renderer the meshes at ``paths``; returns new error lines.

        A file over ASYNC_BYTES loads on a background thread while the editor keeps drawing
        (:meth:`loading` says which and for how long); the renderer gets it the frame it is done.
        """
        errors = []
        for p in paths:
            if p in self.meshes or p in self.mesh_errors:
                continue
            if p not in self._loading and p in _prefetched:
                self._loading[p] = _prefetched.pop(p)
            if p in self._loading:
                job = self._loading[p]
                if job.future.done():
                    del self._loading[p]
                    try:
                        self.meshes[p] = job.future.result()
                    except Exception as exc:  # noqa: BLE001 - a bad file, said once, not retried
                        self.mesh_errors[p] = _mesh_error(exc)
                        errors.append(self.mesh_errors[p])
                continue
            if _file_size(p) > ASYNC_BYTES:
                self._loading[p] = _Job(self._executor().submit(load_mesh, p), time.monotonic())
                continue
            try:
                self.meshes[p] = load_mesh(p)
            except (LitsphereError, OSError, ValueError) as exc:
                self.mesh_errors[p] = str(exc)
                errors.append(str(exc))
        for p in [p for p, job in self._loading.items() if p not in paths and job.future.done()]:
            del self._loading[p]  # removed from the project while it loaded
        shown = [(p, id(self.meshes[p])) for p in paths if p in self.meshes]
        if shown != self._mesh_list:
            self._mesh_list = shown
            self.renderer.set_meshes([self.meshes[p] for p in paths if p in self.meshes])
        return errors

    def loading(self) -> list[tuple[str, float]]:
        """The meshes loading in the background: (file name, seconds so far)."""
        now = time.monotonic()
        return [(p.name, now - job.started) for p, job in self._loading.items()]

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mesh-load")
        return self._pool

    def loaded_index(self, paths: list[Path]) -> list[int | None]:
        """For each project mesh, its index in the renderer's list (None when it failed)."""
        out, k = [], 0
        for p in paths:
            if p in self.meshes:
                out.append(k)
                k += 1
            else:
                out.append(None)
        return out
