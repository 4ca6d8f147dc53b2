"""GPU side of tints (issue 23): a tinted part's diffuse and specular textures.

A part given a colour (``SceneRenderer.tint``) is shaded as Blender's Workbench shades a
two-pass MatCap: ``diffuse · colour + specular`` (``shaders/matcap.glsl`` ``TINT``), sampling
its sphere's two passes instead of the sphere. The passes are the ones set with the sphere
(``SceneRenderer.set_passes``: an EXR MatCap's, or a split already made), or else the sphere's
split (:func:`litsphere.core.shading.specular.split_specular`), made lazily the first time a tinted part
draws it after it was set. A scene with no tinted part never splits, uploads or binds anything
here. Both are ``SRGB8_ALPHA8`` textures, values in [0, 1], like any lit sphere.

A one-shot render splits when it draws (it waits: the split is the picture). The editor splits
in the background instead (``background=True``, about 0.3 s a sphere at 512²): a sphere keeps
its last passes until the new split is done (:meth:`PassTextures.poll` uploads it), and one with
none yet is drawn from its own texture, untinted by a specular, for those frames.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8_rgba
from litsphere.core.shading.light import highlight_normal, light_rotation, lobe_rotation
from litsphere.core.shading.specular import DEFAULT_ORDER, fit_sphere, split_specular
from litsphere.render.parts import check_colour  # noqa: F401 (re-exported)
from litsphere.render.stick import mipmapped_texture

GL_SRGB8_ALPHA8 = 0x8C43


def _codes(rgb: np.ndarray) -> np.ndarray:
    """(R, R, 4) uint8 sRGB codes of a pass ``rgb (R, R, 3)`` linear, clipped to [0, 1]."""
    return linear_to_srgb8_rgba(np.clip(rgb[..., :3], 0.0, 1.0).astype(np.float32))


def _prepared(rgb: np.ndarray):
    """What a background split hands the GUI thread: (coef, highlight normal, diffuse codes,
    specular codes), so that only the texture upload is left to it."""
    split = split_specular(rgb)
    return split.coef, highlight_normal(split.specular), _codes(split.diffuse), _codes(
        split.specular)


def _texture(ctx, rgb: np.ndarray):
    """A mipmapped sRGB texture of a pass: (R, R, 3) linear or (R, R, 4) uint8 codes."""
    return mipmapped_texture(ctx, rgb if rgb.dtype == np.uint8 else _codes(rgb),
                             internal_format=GL_SRGB8_ALPHA8)


class PassTextures:
    """Diffuse and specular textures per lit sphere, made on first use after each set."""

    def __init__(self, ctx, background: bool = False):
        self.ctx = ctx
        self.background = background
        self._pool: ThreadPoolExecutor | None = None
        self._jobs: dict[str, tuple[int, Future]] = {}  # name -> (version split, the split)
        self._version: dict[str, int] = {}  # name -> how many times it was set
        self._tex_version: dict[str, int] = {}  # name -> the version its textures show
        self._black = None  # a 1 x 1 black texture: the specular of a sphere not split yet
        #: Bumped whenever new pass textures are made (the editor's preview re-renders then).
        self.generation = 0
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
        self._version[name] = self._version.get(name, 0) + 1
        self._given.pop(name, None)
        if not self.background:
            self._drop(name)  # (in the background, the last passes show until the new ones)

    def set_passes(self, name: str, diffuse: np.ndarray, specular: np.ndarray) -> None:
        """Use these passes (each ``(R, R, 3)`` linear) for sphere ``name``'s tinted parts."""
        d, s = np.asarray(diffuse), np.asarray(specular)
        if d.shape != s.shape or d.ndim != 3 or d.shape[0] != d.shape[1] or d.shape[2] < 3:
            raise ValueError(f"diffuse and specular must both be (R, R, 3), got {d.shape} and "
                             f"{s.shape}")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(s))):
            raise ValueError(f"the passes of sphere {name!r} hold NaN or infinite values")
        self._drop(name)
        self._jobs.pop(name, None)
        self._given[name] = (d, s)

    def _drop(self, name: str) -> None:
        self.fits.pop(name, None)
        self._tex_version.pop(name, None)
        for tex in self._tex.pop(name, ()):
            tex.release()

    def _upload(self, name: str, passes, coef, version: int, h0=False) -> tuple[object, object]:
        """passes: two (R, R, 3) linear arrays or (R, R, 4) uint8 codes; h0: the highlight
        normal when known (False: found from the specular pass here)."""
        self._drop(name)
        self.fits[name] = (coef, highlight_normal(passes[1]) if h0 is False else h0)
        have = (_texture(self.ctx, passes[0]), _texture(self.ctx, passes[1]))
        self._tex[name], self._tex_version[name] = have, version
        self.generation += 1
        return have

    def textures(self, name: str) -> tuple[object, object] | None:
        """(diffuse, specular) textures of sphere ``name``, splitting it now if needed; in the
        background: the last ones made (None before the first), a split of the current sphere
        queued when they are not of it."""
        have = self._tex.get(name)
        version = self._version.get(name, 0)
        if have is not None and (self._tex_version.get(name) == version or not self.background):
            return have
        passes = self._given.get(name)
        if passes is not None:
            return self._upload(name, passes, fit_sphere(passes[0], DEFAULT_ORDER), version)
        if not self.background:
            split = split_specular(self._rgb[name][..., :3])
            self.splits += 1
            return self._upload(name, (split.diffuse, split.specular), split.coef, version)
        job = self._jobs.get(name)
        if job is None or job[0] != version:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pass-split")
            self._jobs[name] = (version, self._pool.submit(_prepared, self._rgb[name][..., :3]))
            self.splits += 1
        return have

    def pending(self) -> bool:
        """Whether a background split is still running or not yet uploaded."""
        return bool(self._jobs)

    def poll(self) -> None:
        """Upload the background splits once all are done (of each sphere as it is now; an
        older one is dropped): the GUI thread calls it every frame. All at once, since each
        upload re-renders the preview (~0.2 s on software GL with the light turned)."""
        if not all(job.done() for _, job in self._jobs.values()):
            return
        for name, (version, job) in list(self._jobs.items()):
            del self._jobs[name]
            if version == self._version.get(name) and job.exception() is None:
                coef, h0, diffuse, specular = job.result()
                self._upload(name, (diffuse, specular), coef, version, h0)

    def bind(self, program, draw, light: tuple[float, float] | None, plain=None) -> None:
        """Bind a tinted or light-turned draw's two textures and set its uniforms; ``plain``
        (the sphere's own texture) stands in for the diffuse while a background split runs."""
        have = self.textures(draw.sphere)
        if have is None:
            if self._black is None:
                self._black = self.ctx.texture((1, 1), 4, bytes(4))
            have = (plain, self._black)
        diffuse, specular = have
        diffuse.use(location=0)
        specular.use(location=1)
        program["u_sphere"].value = 0
        program["u_specular"].value = 1
        if draw.variant.tint:
            program["u_tint"].value = draw.tint
        if draw.variant.light:
            coef, h0 = self.fits.get(draw.sphere, (np.zeros((25, 3)), None))
            light_uniforms(program, light, coef, h0)

    @property
    def uploaded(self) -> tuple[str, ...]:
        """Spheres whose pass textures exist now."""
        return tuple(self._tex)

    def release(self) -> None:
        for name in list(self._tex):
            self._drop(name)
        if self._black is not None:
            self._black.release()
            self._black = None
        self._jobs.clear()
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
