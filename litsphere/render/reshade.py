"""The lookup buffer of a re-shadable frame and the re-shade pass that colours it (no mesh drawn).

``SceneRenderer.render(..., reuse_geometry=True)`` draws its meshes once into a per-sample
*lookup buffer* (``matcap.glsl`` with ``LOOKUP_BUFFER``): an ``RG32UI`` texture, multisampled
like the frame, holding per sample

- x: the sphere-map ``uv`` after the plain/perspective/flat lookup, two unorm16 (u in the high
  half; 1/65535 is 0.03 texel of a 2048² sphere);
- y: the part id in the high 16 bits (``1 + parts of the meshes before + part index``; 0:
  background) and in the low 16 the uv *footprint* ``rho = max(|d(uv)/dx|, |d(uv)/dy|)`` as a
  bfloat16 (the top half of a float32, rounded: 0.4% relative, a mip level off by < 0.006). It
  is in uv units -- not a lod, since the lit sphere's resolution may change between frames --
  and taken from the derivatives ``texture()`` uses for its level of detail, so that
  ``textureGrad(uv, (rho, 0), (0, rho))`` picks the mip level of the normal pass on a square
  sphere (GL's lod is log2 of the longer gradient in texels). The full gradients fit in an
  RGBA32UI buffer; the two-word one is measurably cheaper to fetch on llvmpipe and gave the same
  images here.

A later frame with the same :func:`geometry_key` draws no mesh: ``shaders/reshade.glsl`` runs
one full-screen triangle that maps part id -> sphere through the current assignment (a bit mask
of part ids per sphere, or for more than 31 parts a table; uniforms written per frame), samples the part's sphere, and with MSAA shades each distinct sample,
quantises it to sRGB8 as the multisample target of the normal pass stores it, averages in
linear light (the resolve) and encodes once, into the frame's plain RGBA8 texture. Pixels of
background only are not written: the target is cleared to the background as in the normal pass.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.files.colour import srgb_to_linear
from litsphere.render.shaders import build_program

PROGRAM = "reshade.glsl"
#: Most lit spheres one re-shaded frame can use (texture units); beyond it render() draws the
#: normal way.
MAX_SPHERES = 8
#: Most part ids (all meshes' parts + 1) the slot table takes; beyond it render() draws the
#: normal way. 512 uints in 128 uvec4s keep within GL 3.3's 1024 fragment uniform components.
MAX_IDS = 512
#: Part ids below this (31 parts) are matched to spheres by bit masks instead of a table.
MASK_IDS = 32
_NEAREST = 0x2600
GL_SRGB8_ALPHA8 = 0x8C43
GL_FRAMEBUFFER_SRGB = 0x8DB9


def geometry_key(view, proj, size, samples, lookup, ortho, generation, meshes) -> tuple:
    """Everything the lookup buffer depends on; equal keys mean the buffer can be re-shaded.

    ``view, proj : (4, 4) float64``; ``generation``: the renderer's ``set_meshes`` count;
    ``meshes``: the renderer's list (each mesh's parts by identity, with what shapes their draw:
    flat, centre, closed).
    """
    parts = tuple(
        (id(m), bool(m.flat), np.asarray(m.centre, np.float64).tobytes(),
         tuple((id(p), bool(getattr(p, "closed", False))) for p in m.parts))
        for m in meshes
    )
    return (np.asarray(view, np.float64).tobytes(), np.asarray(proj, np.float64).tobytes(),
            (int(size[0]), int(size[1])), int(samples), str(lookup), bool(ortho), int(generation),
            id(meshes), parts)


class LookupBuffer:
    """The lookup target of the last re-shadable frame, its key, and the re-shade pass."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.key: tuple | None = None
        self._keep: object = None  # the meshes list the key names by id (kept alive)
        self._size: tuple[int, int, int] | None = None
        self._objects: tuple = ()
        self.fbo = None
        self.texture = None
        self.samples = 1  # samples per pixel the driver actually made (>= the ones asked for)
        self._vaos: dict[int, object] = {}  # id(program) -> empty vertex array
        self._probe: tuple | None = None  # 1x1 sRGB8 framebuffer for _srgb_code
        self._codes: dict[tuple[float, float, float], tuple[int, int, int]] = {}

    def invalidate(self) -> None:
        """Forget the buffer's content (the next re-shadable frame redraws its meshes)."""
        self.key = None
        self._keep = None

    def valid(self, key: tuple) -> bool:
        return self.key is not None and self.key == key

    def target(self, size: tuple[int, int], samples: int):
        """The lookup framebuffer for (size, samples), made or remade as needed (content
        invalidated when remade)."""
        want = (int(size[0]), int(size[1]), int(samples))
        if self._size != want:
            self._release_target()
            tex = self.ctx.texture(size, 2, dtype="u4", samples=samples if samples > 1 else 0)
            if samples == 1:
                tex.filter = (_NEAREST, _NEAREST)
            depth = self.ctx.depth_renderbuffer(size, samples=samples if samples > 1 else 0)
            self.fbo = self.ctx.framebuffer(color_attachments=[tex], depth_attachment=depth)
            self.texture = tex
            self._objects = (self.fbo, tex, depth)
            self._size = want
            self.samples = self._count_samples() if samples > 1 else 1
            self.invalidate()
        return self.fbo

    def _count_samples(self) -> int:
        """Samples per pixel the driver gave the lookup target (a samples-passed query over one
        pixel): the re-shade must fetch all of them, as the normal pass's resolve averages all
        of its target's."""
        program = build_program(self.ctx, PROGRAM, {"COUNT_SAMPLES": True})
        vao = self._vaos.get(id(program))
        if vao is None:
            vao = self._vaos[id(program)] = self.ctx.vertex_array(program, [])
        query = self.ctx.query(samples=True)
        self.fbo.use()
        self.ctx.viewport = (0, 0, 1, 1)
        self.ctx.disable(self.ctx.DEPTH_TEST | self.ctx.CULL_FACE | self.ctx.BLEND)
        with query:
            vao.render(self.ctx.TRIANGLES, vertices=3)
        return max(1, int(query.samples))

    def stored(self, key: tuple, meshes) -> None:
        """Record that the buffer now holds the frame of ``key``."""
        self.key, self._keep = key, meshes

    def shade(self, fbo, size, samples, part_spheres, spheres, background_srgb, solid,
              draft: bool = False) -> None:
        """Re-shade the buffer into ``fbo`` (the frame's plain RGBA8 target).

        draft : with a multisample buffer, shade only its first sample per pixel (the edges
            alias like a single-sample frame; a quarter of the work at 4 samples).

        part_spheres : list of sphere name or None per part id - 1 (None: solid grey)
        spheres : dict name -> sphere texture
        background_srgb : (3,) float
            sRGB-encoded in [0, 1], as ``render()`` takes it; pixels of background only keep the
            clear colour, and multisampled edges mix in the linear value of its 8-bit code.
        solid : (3,) float, linear light
        """
        if samples > 1:  # the code the GPU stores for the linear clear colour of the MSAA pass
            code = self._srgb_code(tuple(float(c) for c in srgb_to_linear(background_srgb)))
            background_srgb = [c / 255.0 for c in code]
        else:  # the code of the plain clear (used only on pixels this pass does not write)
            code = np.clip(np.round(np.asarray(background_srgb, np.float64) * 255.0), 0, 255)
        background = srgb_to_linear(np.asarray(code, np.float64) / 255.0)
        names = list(dict.fromkeys(s for s in part_spheres if s is not None))
        if len(names) > MAX_SPHERES or len(part_spheres) + 1 > MAX_IDS:
            raise ValueError(f"a re-shaded frame takes at most {MAX_SPHERES} lit spheres and "
                             f"{MAX_IDS - 1} parts")
        slot_of = {name: k + 2 for k, name in enumerate(names)}
        defines: dict[str, object] = {"N_SPHERES": len(names), "SAMPLES": self.samples}
        if self.samples > 1:
            defines["SHADE_SAMPLES"] = 1 if draft else self.samples
        if len(part_spheres) < MASK_IDS:  # one bit mask of part ids per sphere
            table = np.zeros(max(1, len(names)), np.uint32)
            for i, name in enumerate(part_spheres, start=1):
                if name is not None:
                    table[slot_of[name] - 2] |= np.uint32(1 << i)
            uniform = "u_mask"
        else:  # a slot per part id, 4 to a uvec4, padded to a power of 2 of uvec4s
            n_slots = 1 << (len(part_spheres) // 4).bit_length()
            table = np.zeros(4 * n_slots, np.uint32)
            table[1 : 1 + len(part_spheres)] = [1 if s is None else slot_of[s]
                                                for s in part_spheres]
            defines["N_SLOTS"], uniform = n_slots, "u_slots"
        program = build_program(self.ctx, PROGRAM, defines)
        vao = self._vaos.get(id(program))
        if vao is None:
            vao = self._vaos[id(program)] = self.ctx.vertex_array(program, [])
        self.texture.use(location=0)
        program.get("u_lookup", _NoUniform).value = 0
        program.get(uniform, _NoUniform).write(table[: len(names)].tobytes() if uniform == "u_mask"
                                               else table.tobytes())
        for k, name in enumerate(names):
            spheres[name].use(location=1 + k)
        if names:
            units = np.arange(1, 1 + len(names), dtype=np.int32)
            program.get("u_sphere", _NoUniform).write(units.tobytes())
        program.get("u_background", _NoUniform).value = tuple(float(c) for c in background)
        program.get("u_solid", _NoUniform).value = tuple(float(c) for c in solid)
        fbo.use()
        self.ctx.viewport = (0, 0, int(size[0]), int(size[1]))
        fbo.clear(*background_srgb, 1.0)  # as the normal pass; pure background is not drawn
        self.ctx.disable(self.ctx.DEPTH_TEST | self.ctx.CULL_FACE | self.ctx.BLEND)
        vao.render(self.ctx.TRIANGLES, vertices=3)

    def _srgb_code(self, linear: tuple[float, float, float]) -> tuple[int, int, int]:
        """The sRGB8 code the GPU stores when an sRGB target is cleared to ``linear`` (at a
        rounding tie it need not be ours); read back once per colour, then cached."""
        code = self._codes.get(linear)
        if code is None:
            if self._probe is None:
                tex = self.ctx.texture((1, 1), 4, internal_format=GL_SRGB8_ALPHA8)
                self._probe = (self.ctx.framebuffer(color_attachments=[tex]), tex)
            fbo = self._probe[0]
            self.ctx.enable_direct(GL_FRAMEBUFFER_SRGB)
            fbo.clear(*linear, 1.0)
            self.ctx.disable_direct(GL_FRAMEBUFFER_SRGB)
            code = tuple(int(c) for c in fbo.read(components=3)[:3])
            if len(self._codes) > 64:
                self._codes.clear()
            self._codes[linear] = code
        return code

    def _release_target(self) -> None:
        for obj in self._objects:
            obj.release()
        self._objects = ()
        self.fbo = self.texture = None
        self._size = None

    def release(self) -> None:
        """Free the buffer, the slot table and the pass's vertex array."""
        self._release_target()
        for obj in (*self._vaos.values(), *(self._probe or ())):
            obj.release()
        self._probe = None
        self._vaos.clear()
        self.invalidate()


class _NoUniform:
    """Stands for a uniform the compiler dropped (unused in this variant)."""

    value = None

    @staticmethod
    def write(data) -> None:
        pass
