"""GPU side of texture that sticks (issue 13): a sticky part's two textures and its rotation.

A part whose detail sticks (``SceneRenderer.stick_detail``) samples, instead of its lit
sphere, the sphere's lighting layer (``SRGB8_ALPHA8``, as any sphere) by the view-space normal
and its signed detail layer (``RGBA16F``, linear) by the normal as seen from the part's
reference view (:mod:`litsphere.core.shading.detail`, ``shaders/matcap.glsl`` ``STICK_DETAIL``). The
split is made lazily, the first time a sticky part is drawn after the sphere was set, and only
for spheres that a sticky part wears: a scene with no sticky part never splits, uploads or
binds anything here. A *draft* set (the editor's drag frames) keeps the last lighting fit and
only recomputes the detail (``sphere - lighting``: exact at full size), since the fit costs
~0.3-2 s at 512² on this loaded machine; the next full set refits. Minified, such a draft is off
by up to 9 codes (mean 1.2 over a 96² frame) from today's render, for a reason not found yet: the
textures and every mip level were read back and add up to the new sphere within 0.011.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8
from litsphere.core.shading.detail import DEFAULT_ORDER, SplitSphere, split_sphere

GL_SRGB8_ALPHA8 = 0x8C43
GL_LINEAR_MIPMAP_LINEAR = 0x2703
GL_LINEAR = 0x2601


def view_to_ref(reference: tuple[float, ...], view: np.ndarray) -> np.ndarray:
    """The rotation taking view-space normals to the reference view's: ``R_ref · R_viewᵀ``
    (both world-to-view). reference : 9 floats row by row; view : (4, 4) -> (3, 3) float64."""
    ref = np.asarray(reference, dtype=np.float64).reshape(3, 3)
    return ref @ np.asarray(view, dtype=np.float64)[:3, :3].T


def mipmapped_texture(ctx, data: np.ndarray, internal_format=None, dtype: str = "f1"):
    """A clamped, mipmapped (R, R, 4) texture of ``data`` (uint8 codes, or float16 with dtype
    "f2"): the lit-sphere passes of sticky and tinted parts."""
    r = data.shape[0]
    kw = {"internal_format": internal_format} if internal_format is not None else {}
    tex = ctx.texture((r, r), 4, np.ascontiguousarray(data).tobytes(), dtype=dtype, **kw)
    tex.repeat_x = tex.repeat_y = False
    tex.filter = (GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR)
    tex.build_mipmaps()
    return tex


class SplitTextures:
    """Lighting and detail textures per lit sphere, made on first use after each set."""

    def __init__(self, ctx, order: int = DEFAULT_ORDER):
        self.ctx = ctx
        self.order = order
        self._rgb: dict[str, np.ndarray] = {}
        self._tex: dict[str, tuple[object, object]] = {}
        self._lighting: dict[str, np.ndarray] = {}  # the last fit per sphere (for drafts)
        self._pending: dict[str, bool] = {}  # sphere set since its textures were made: draft?
        #: How many lighting fits were made (tests and the bench read it).
        self.splits = 0

    def sphere_set(self, name: str, rgb: np.ndarray, draft: bool = False) -> None:
        """Sphere ``name`` now holds ``rgb (R, R, 3)`` linear (kept by reference; split later
        only if a sticky part draws it). ``draft``: keep the last lighting fit if it fits."""
        self._rgb[name] = rgb
        if name in self._tex or name in self._pending:
            self._pending[name] = draft and self._pending.get(name, True)

    def _drop(self, name: str) -> None:
        for tex in self._tex.pop(name, ()):
            tex.release()

    def textures(self, name: str) -> tuple[object, object]:
        """(lighting, detail) textures of sphere ``name``, splitting it now if needed."""
        have = self._tex.get(name)
        draft = self._pending.pop(name, None)
        if have is not None and draft is None:
            return have
        rgb = self._rgb[name][..., :3]
        old = self._lighting.get(name)
        if have is not None and draft and old is not None and old.shape == rgb.shape:
            detail = np.zeros(rgb.shape[:2] + (4,), np.float16)
            detail[..., :3] = np.clip(rgb, 0.0, 1.0) - old
            have[1].write(detail.tobytes())
            have[1].build_mipmaps()
            return have
        self._drop(name)
        split: SplitSphere = split_sphere(rgb, self.order)
        self._lighting[name] = split.lighting
        r = split.lighting.shape[0]
        light = np.full((r, r, 4), 255, np.uint8)
        light[..., :3] = linear_to_srgb8(split.lighting)  # exact: the lighting is 8-bit
        detail = np.zeros((r, r, 4), np.float16)
        detail[..., :3] = split.detail
        have = (mipmapped_texture(self.ctx, light, GL_SRGB8_ALPHA8),
                mipmapped_texture(self.ctx, detail, None, "f2"))
        self._tex[name] = have
        self.splits += 1
        return have

    @property
    def uploaded(self) -> tuple[str, ...]:
        """Spheres whose split textures exist now."""
        return tuple(self._tex)

    def release(self) -> None:
        for name in list(self._tex):
            self._drop(name)
        self._rgb.clear()
        self._lighting.clear()
        self._pending.clear()
