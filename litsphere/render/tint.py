"""GPU side of tints (issue 23): a tinted part's diffuse and specular textures.

A part given a colour (``SceneRenderer.tint``) is shaded as Blender's Workbench shades a
two-pass MatCap: ``diffuse · colour + specular`` (``shaders/matcap.glsl`` ``TINT``), sampling
its sphere's two passes instead of the sphere. The passes are the ones set with the sphere
(``SceneRenderer.set_passes``: an EXR MatCap's, or a split already made), or else the sphere's
split (:func:`litsphere.core.shading.specular.split_specular`), made lazily the first time a tinted part
draws it after it was set. A scene with no tinted part never splits, uploads or binds anything
here. Both are ``SRGB8_ALPHA8`` textures, values in [0, 1], like any lit sphere.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8_rgba
from litsphere.core.shading.light import highlight_normal, light_rotation, lobe_rotation
from litsphere.core.shading.specular import DEFAULT_ORDER, fit_sphere, split_specular
from litsphere.render.parts import check_colour  # noqa: F401 (re-exported)

GL_SRGB8_ALPHA8 = 0x8C43
GL_LINEAR_MIPMAP_LINEAR = 0x2703
GL_LINEAR = 0x2601


def _texture(ctx, rgb: np.ndarray):
    r = rgb.shape[0]
    data = linear_to_srgb8_rgba(np.clip(rgb[..., :3], 0.0, 1.0).astype(np.float32))
    tex = ctx.texture((r, r), 4, data, internal_format=GL_SRGB8_ALPHA8)
    tex.repeat_x = tex.repeat_y = False
    tex.filter = (GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR)
    tex.build_mipmaps()
    return tex


class PassTextures:
    """Diffuse and specular textures per lit sphere, made on first use after each set."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._rgb: dict[str, np.ndarray] = {}
        self._given: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._tex: dict[str, tuple[object, object]] = {}
        #: Per sphere whose textures exist: its diffuse fit (25, 3) and highlight normal (3,)
        #: or None, what a turned light needs (made with the textures, for every sphere).
        self.fits: dict[str, tuple[np.ndarray, np.ndarray | None]] = {}
        #: How many splits were made (tests read it: a scene with no tint makes none).
        self.splits = 0

    def sphere_set(self, name: str, rgb: np.ndarray) -> None:
        """Sphere ``name`` now holds ``rgb (R, R, 3)``: its passes are split again when a tinted
        part next draws it (passes given with :meth:`set_passes` are forgotten)."""
        self._rgb[name] = rgb
        self._given.pop(name, None)
        self._drop(name)

    def set_passes(self, name: str, diffuse: np.ndarray, specular: np.ndarray) -> None:
        """Use these passes (each ``(R, R, 3)`` linear) for sphere ``name``'s tinted parts."""
        d, s = np.asarray(diffuse), np.asarray(specular)
        if d.shape != s.shape or d.ndim != 3 or d.shape[0] != d.shape[1] or d.shape[2] < 3:
            raise ValueError(f"diffuse and specular must both be (R, R, 3), got {d.shape} and "
                             f"{s.shape}")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(s))):
            raise ValueError(f"the passes of sphere {name!r} hold NaN or infinite values")
        self._drop(name)
        self._given[name] = (d, s)

    def _drop(self, name: str) -> None:
        self.fits.pop(name, None)
        for tex in self._tex.pop(name, ()):
            tex.release()

    def textures(self, name: str) -> tuple[object, object]:
        """(diffuse, specular) textures of sphere ``name``, splitting it now if needed."""
        have = self._tex.get(name)
        if have is not None:
            return have
        passes = self._given.get(name)
        if passes is None:
            split = split_specular(self._rgb[name][..., :3])
            passes, coef = (split.diffuse, split.specular), split.coef
            self.splits += 1
        else:
            coef = fit_sphere(passes[0], DEFAULT_ORDER)
        self.fits[name] = (coef, highlight_normal(passes[1]))
        have = (_texture(self.ctx, passes[0]), _texture(self.ctx, passes[1]))
        self._tex[name] = have
        return have

    def bind(self, program, draw, light: tuple[float, float] | None) -> None:
        """Bind a tinted or light-turned draw's two textures and set its uniforms."""
        diffuse, specular = self.textures(draw.sphere)
        diffuse.use(location=0)
        specular.use(location=1)
        program["u_sphere"].value = 0
        program["u_specular"].value = 1
        if draw.variant.tint:
            program["u_tint"].value = draw.tint
        if draw.variant.light:
            light_uniforms(program, light, *self.fits[draw.sphere])

    @property
    def uploaded(self) -> tuple[str, ...]:
        """Spheres whose pass textures exist now."""
        return tuple(self._tex)

    def release(self) -> None:
        for name in list(self._tex):
            self._drop(name)
        self._rgb.clear()
        self._given.clear()
        self.fits.clear()


def check_light(light) -> tuple[float, float] | None:
    """(yaw, pitch) degrees as floats, or None (ValueError naming yaw or pitch when bad)."""
    if light is None:
        return None
    yaw, pitch = light
    light_rotation(yaw, pitch)
    return float(yaw), float(pitch)


def light_uniforms(program, light: tuple[float, float], coef: np.ndarray,
                   h0: np.ndarray | None) -> None:
    """Set ``TURN_LIGHT``'s uniforms: u_turn (Lᵀ), u_lobe (Q; identity without a highlight,
    whose specular is 0 anyway) and u_sh (the order-4 fit, 25 x vec3)."""
    rot = light_rotation(*light)
    q = lobe_rotation(h0, rot)
    if q is None:  # no highlight, or none can be seen: read the specular off the map's back
        q = np.diag([1.0, 1.0, -1.0])
    program["u_turn"].write(rot.T.astype("f4").T.tobytes())
    program["u_lobe"].write(q.astype("f4").T.tobytes())
    program["u_sh"].write(np.asarray(coef, dtype="f4").tobytes())
