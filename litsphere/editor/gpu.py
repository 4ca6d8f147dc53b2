"""GL objects of the editor: textures of the source images and lit spheres, the preview renderer.

Everything here runs on the GUI thread, inside the runner's OpenGL context (moderngl attaches to
it with ``moderngl.create_context()``); after drawing into a framebuffer we hand the screen back
to ImGui with ``ctx.screen.use()``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from litsphere.core.colour import linear_to_srgb8_fast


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
        self._mesh_list: list[Path] | None = None
        self._transparent: dict[int, bool] = {}
        self.uploads = 0  # counts sphere uploads, so the preview knows when to render again

    @property
    def renderer(self):
        if self._renderer is None:
            from litsphere.render.renderer import SceneRenderer

            self._renderer = SceneRenderer(self.ctx)
        return self._renderer

    # ------------------------------------------------------------------ textures
    def _texture(self, old, data: np.ndarray, components: int):
        h, w = data.shape[:2]
        if old is not None and old.size == (w, h) and old.components == components:
            old.write(np.ascontiguousarray(data).tobytes())
            return old
        if old is not None:
            old.release()
        tex = self.ctx.texture((w, h), components, np.ascontiguousarray(data).tobytes())
        tex.filter = (self.ctx.LINEAR, self.ctx.LINEAR)
        tex.swizzle = "RGB1" if components == 3 else "RGBA"
        return tex

    def upload_sphere(self, name: str, rgb_linear: np.ndarray, draft: bool = False) -> None:
        """Show the baked sphere rgb_linear : (R, R, 3) float32 in the hemisphere and preview
        (``draft``: a drag frame; a sticky part keeps its lighting fit, render.stick)."""
        codes = linear_to_srgb8_fast(rgb_linear)  # once, for both textures
        self.sphere_tex[name] = self._texture(self.sphere_tex.get(name), codes, 3)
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
        """Load (once) and hand the renderer the meshes at ``paths``; returns new error lines."""
        from litsphere.errors import LitsphereError
        from litsphere.render.meshes import load_mesh

        errors = []
        for p in paths:
            if p not in self.meshes and p not in self.mesh_errors:
                try:
                    self.meshes[p] = load_mesh(p)
                except (LitsphereError, OSError, ValueError) as exc:
                    self.mesh_errors[p] = str(exc)
                    errors.append(str(exc))
        if paths != self._mesh_list:
            self._mesh_list = list(paths)
            self.renderer.set_meshes([self.meshes[p] for p in paths if p in self.meshes])
        return errors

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
