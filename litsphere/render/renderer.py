"""SceneRenderer: meshes shaded by their view-space normals through lit spheres, offscreen or live.

Colour flow: a lit sphere arrives as linear float32, is encoded to sRGB8 once in numpy and
uploaded as an ``SRGB8_ALPHA8`` texture (the GPU decodes before filtering and mipmapping); the
fragment shader encodes its linear sample exactly once into a plain RGBA8 target, which the
editor shows as is (``imgui.image``) and :meth:`SceneRenderer.read` returns as uint8.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8_rgba, srgb_to_linear
from litsphere.render.camera import OrbitCamera
from litsphere.render.context import with_current_context
from litsphere.render.features import PROGRAM, ScenePlan, Variant, check_lookup, plan_scene
from litsphere.render.meshio.meshes import Mesh
from litsphere.render.parts import PartTable, part_id, part_of_id
from litsphere.render.reshade import MAX_IDS, MAX_SPHERES, LookupBuffer, geometry_key
from litsphere.render.shaders import build_program
from litsphere.render.stick import SplitTextures, view_to_ref
from litsphere.render.targets import GL_LINEAR, GL_SRGB8_ALPHA8, PickTarget, Target, TargetCache
from litsphere.render.tint import PassTextures, check_light

GL_FRAMEBUFFER_SRGB = 0x8DB9
GL_LINEAR_MIPMAP_LINEAR = 0x2703
#: Colour of parts that have no lit sphere (linear light).
SOLID_GREY = (0.18, 0.18, 0.18)


def cache_friendly(indices: np.ndarray) -> np.ndarray:
    """indices : (m, 3) -> the same faces, uint32, ordered by their lowest vertex index.

    Software GL shades vertices per batch of consecutive faces; neighbouring faces share
    vertices, so this order shades each vertex about once instead of about twice (the 75k-face
    bunny draws in 4.6 ms instead of 7.8 ms on llvmpipe). The image is the same: depth testing
    does not depend on the face order except between coincident faces.
    """
    idx = np.asarray(indices).reshape(-1, 3)
    order = np.argsort(idx.min(axis=1), kind="stable")
    return np.ascontiguousarray(idx[order], dtype=np.uint32)


def _mipmapped(tex) -> None:
    """Build the mipmaps of a lit-sphere texture and sample them (trilinear)."""
    tex.build_mipmaps()
    tex.filter = (GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR)


class LastFrame(NamedTuple):
    """What the last :meth:`SceneRenderer.render` drew with: ``view`` (4, 4) and ``projection``
    (4, 4) float64, ``size`` (W, H) and its :class:`~litsphere.render.targets.Target` (what
    :meth:`SceneRenderer.read` and :meth:`SceneRenderer.pick` work on)."""

    view: np.ndarray
    projection: np.ndarray
    size: tuple[int, int]
    target: Target


class SceneRenderer:
    """Draws meshes with one lit sphere per part.

    Parameters
    ----------
    ctx : moderngl.Context
        A context (headless from :func:`litsphere.render.context.create_headless_context`, or
        the editor's window context).
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self.meshes: list[Mesh] = []
        self._buffers: list[list[tuple[object, object, object]]] = []
        self._vaos: dict[tuple[int, int, Variant], object] = {}
        self._spheres: dict[str, object] = {}
        self.parts = PartTable()  # which sphere each part wears, which parts stick
        self._targets = TargetCache(ctx)
        self._pick_target: PickTarget | None = None
        self._last: LastFrame | None = None
        self._bounds: tuple[np.ndarray, float] | None = None
        self._pick_valid = False
        self.last_plan: ScenePlan | None = None
        self._lookup: LookupBuffer | None = None  # made by the first reuse_geometry frame
        self._generation = 0  # set_meshes count (part of the lookup buffer's key)
        self.splits = SplitTextures(ctx)  # lighting/detail of spheres worn by sticky parts
        self.passes = PassTextures(ctx)  # diffuse/specular of spheres worn by tinted parts
        self.light: tuple[float, float] | None = None  # set_light
        self._drafts: set[str] = set()  # spheres uploaded without mipmaps (set_sphere's draft)

    # -- scene content ------------------------------------------------------------------------------
    @with_current_context
    def set_meshes(self, meshes: list[Mesh]) -> None:
        """Replace the scene's meshes (uploads their buffers; releases the old ones)."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for parts in self._buffers:
            for bufs in parts:
                for b in bufs:
                    b.release()
        self.meshes = list(meshes)
        self._generation += 1
        if self._lookup is not None:
            self._lookup.invalidate()
        self._bounds = None
        self._buffers = [
            [
                (
                    self.ctx.buffer(p.positions.astype(np.float32).tobytes()),
                    self.ctx.buffer(p.normals.astype(np.float32).tobytes()),
                    self.ctx.buffer(cache_friendly(p.indices).tobytes()),
                )
                for p in m.parts
            ]
            for m in self.meshes
        ]
        self._pick_valid = False

    @with_current_context
    def set_sphere(self, name: str, rgb_linear: np.ndarray, srgb8: np.ndarray | None = None,
                   *, draft: bool = False) -> None:
        """Upload (or replace) lit sphere ``name``: ``rgb_linear (R, R, 3) float32`` in [0, 1].

        ``srgb8 (R, R, 3) or (R, R, 4) uint8``: its sRGB codes (RGBA: used as they are), when the
        caller has them already (the editor encodes once for its own texture too). Reuses the
        texture when the resolution is unchanged; builds mipmaps.

        ``draft`` (a drag frame): no mipmaps (software GL builds them in ~2 ms at 512², a tenth
        of a drag frame); the base level is sampled alone, which on a lit sphere minified little
        looks the same but for a little aliasing on far-away parts, until the next exact upload
        or the next frame rendered without ``draft`` (a drag at full resolution ends with no new
        upload); a part whose detail sticks keeps the sphere's last lighting fit
        (:mod:`litsphere.render.stick`).
        """
        rgb = np.asarray(rgb_linear)
        if rgb.ndim != 3 or rgb.shape[2] not in (3, 4) or rgb.shape[0] != rgb.shape[1]:
            raise ValueError(f"rgb_linear must have shape (R, R, 3), got {rgb.shape}")
        if not np.all(np.isfinite(rgb)):
            raise ValueError(f"rgb_linear of sphere {name!r} holds NaN or infinite values")
        r = rgb.shape[0]
        if srgb8 is None:
            data = linear_to_srgb8_rgba(rgb[..., :3])
        elif srgb8.shape == (r, r, 4):
            data = np.ascontiguousarray(srgb8)  # RGBA already (colour.linear_to_srgb8_rgba)
        else:
            data = np.empty((r, r, 4), np.uint8)
            data[..., :3] = srgb8
            data[..., 3] = 255
        tex = self._spheres.get(name)
        if tex is None or tex.size != (r, r):
            if tex is not None:
                tex.release()
            tex = self.ctx.texture((r, r), 4, data, internal_format=GL_SRGB8_ALPHA8)
            tex.repeat_x = tex.repeat_y = False  # clamp to edge
            self._spheres[name] = tex
        else:
            tex.write(data)  # the buffer itself: no bytes copy
        if draft:  # the base level alone (see above)
            tex.filter = (GL_LINEAR, GL_LINEAR)
            self._drafts.add(name)
        else:
            _mipmapped(tex)
            self._drafts.discard(name)
        self.splits.sphere_set(name, rgb, draft)
        self.passes.sphere_set(name, rgb)

    def set_passes(self, name: str, diffuse: np.ndarray, specular: np.ndarray) -> None:
        """The diffuse and specular passes tinted parts wearing sphere ``name`` use (set after
        :meth:`set_sphere`; else the sphere is split when a tinted part first draws it)."""
        self.passes.set_passes(name, diffuse, specular)

    def set_light(self, light: tuple[float, float] | None) -> None:
        """Turn the light by (yaw, pitch) degrees relative to the camera (core/shading/light.py), on the
        GPU for every textured part; None: the lit spheres as captured (no code for it)."""
        self.light = check_light(light)

    def tint(self, mesh_index: int | None, part_name: str, colour) -> None:
        """Shade a part as ``diffuse · colour + specular`` (colour: 3 linear floats; None:
        untinted). Parts resolve as in :meth:`assign`."""
        self.parts.tint(mesh_index, part_name, colour)

    def assign(self, mesh_index: int | None, part_name: str, sphere_name: str | None) -> None:
        """Give part ``part_name`` of mesh ``mesh_index`` the lit sphere ``sphere_name``.

        ``part_name`` may be a part's name, its material, or ``"*"`` (the default for parts not
        named); ``mesh_index=None`` applies to every mesh. ``sphere_name=None`` removes it.
        """
        self.parts.assign(mesh_index, part_name, sphere_name)

    def stick_detail(self, mesh_index: int | None, part_name: str, reference) -> None:
        """Make the detail of a part stick to the surface (issue 13, :mod:`render.stick`):
        ``reference (3, 3)`` is the world-to-view rotation of the view at which it was glued
        (``core.stick.StickView.rotation()``); None: the ordinary lookup again. Parts resolve
        as in :meth:`assign` (name, material, ``"*"``; ``mesh_index=None``: every mesh)."""
        self.parts.stick(mesh_index, part_name, reference)

    def stick_of(self, mesh_index: int, part) -> tuple[float, ...] | None:
        """The reference rotation (9 floats) of a sticky part, or None."""
        return self.parts.stick_of(mesh_index, part)

    def sphere_of(self, mesh_index: int, part) -> str | None:
        """The lit sphere a part is drawn with (name, material, mesh's ``*``, global ``*``)."""
        return self.parts.sphere_of(mesh_index, part, self._spheres)

    def bounds(self) -> tuple[np.ndarray, float]:
        """Scene centre ``(3,) float64`` (middle of the bounds) and radius (§2); cached per
        :meth:`set_meshes`."""
        if not self.meshes:
            raise ValueError("no meshes set")
        if self._bounds is None:
            pts = [m.centre + p.positions.astype(np.float64) for m in self.meshes for p in m.parts]
            allp = np.concatenate(pts)
            centre = (allp.min(axis=0) + allp.max(axis=0)) / 2.0
            radius = float(np.sqrt(((allp - centre) ** 2).sum(axis=1).max()))
            self._bounds = (centre, radius)
        return self._bounds[0].copy(), self._bounds[1]

    # -- drawing ------------------------------------------------------------------------------------
    def plan(self, camera: OrbitCamera, lookup: str = "plain", msaa: int = 4, pick: bool = False):
        """The :class:`ScenePlan` a frame with these settings uses."""
        return plan_scene(
            self.meshes, self.sphere_of, lookup=lookup, ortho=camera.ortho, msaa=msaa, pick=pick,
            stick_of=self.stick_of if self.parts.sticks else None,
            tint_of=self.parts.tint_of if self.parts.tints else None, light=self.light is not None,
        )

    def _vao(self, mi: int, pi: int, variant: Variant, program):
        key = (mi, pi, variant)
        vao = self._vaos.get(key)
        if vao is None:
            pos, nrm, ibo = self._buffers[mi][pi]
            content = [(pos, "3f", "in_position")]
            if variant.needs_normals:
                content.append((nrm, "3f", "in_normal"))
            vao = self.ctx.vertex_array(program, content, index_buffer=ibo, index_element_size=4)
            self._vaos[key] = vao
        return vao

    def _draw(self, plan: ScenePlan, view: np.ndarray, proj: np.ndarray) -> None:
        proj32 = proj.astype("f4").T.tobytes()
        for d in plan.draws:
            program = build_program(self.ctx, PROGRAM, d.variant.defines())
            mesh = self.meshes[d.mesh]
            model = np.eye(4)
            model[:3, 3] = mesh.centre
            modelview = view @ model  # float64: large offsets cancel before float32
            program["u_modelview"].write(modelview.astype("f4").T.tobytes())
            program["u_projection"].write(proj32)
            if d.variant.pick:
                program["u_id"].value = float(part_id(self.meshes, d.mesh, d.part))
            elif d.variant.lookup_buffer:
                program["u_part"].value = part_id(self.meshes, d.mesh, d.part)
            elif d.variant.solid:
                program["u_colour"].value = SOLID_GREY
            elif d.variant.tint or d.variant.light:
                self.passes.bind(program, d, self.light, self._spheres[d.sphere])
            elif d.variant.stick:
                lighting, detail = self.splits.textures(d.sphere)
                lighting.use(location=0)
                detail.use(location=1)
                program["u_sphere"].value = 0
                program["u_detail"].value = 1
                program["u_view_to_ref"].write(view_to_ref(d.stick, view).astype("f4").T.tobytes())
            else:
                self._spheres[d.sphere].use(location=0)
                program["u_sphere"].value = 0
            if d.cull:
                self.ctx.enable(self.ctx.CULL_FACE)
            else:
                self.ctx.disable(self.ctx.CULL_FACE)
            self._vao(d.mesh, d.part, d.variant, program).render()

    @with_current_context
    def render(
        self,
        camera: OrbitCamera,
        size: tuple[int, int] = (512, 512),
        lookup: str = "plain",
        msaa: int = 4,
        background: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        reuse_geometry: bool = False,
        draft: bool = False,
    ):
        """Draw the scene; returns the colour ``moderngl.Texture`` (RGBA8, sRGB-encoded values).

        The texture of a given (size, samples) is the same object from frame to frame.

        Parameters
        ----------
        camera : OrbitCamera
            Fitted to :meth:`bounds` first if it was never fitted.
        size : (W, H)
        lookup : ``"plain"`` or ``"perspective"``
        msaa : int
            Samples per pixel (1: no multisampling, no resolve pass); clamped to the driver's max
            and rounded down to a power of two.
        background : (3,) float
            sRGB-encoded colour in [0, 1].
        reuse_geometry : bool
            Keep a per-sample lookup buffer (:mod:`litsphere.render.reshade`); a later such frame
            whose geometry (view, projection, size, samples, lookup, ortho, meshes and their
            parts) is unchanged draws no mesh and only re-shades it through the current spheres
            and assignment. False: the normal frame, no lookup buffer.
        draft : bool
            With ``reuse_geometry`` and msaa > 1: re-shade one sample per pixel instead of all
            (edges alias; the editor's drag frames). Ignored otherwise. A frame without it
            first builds the mipmaps of spheres uploaded as drafts (:meth:`set_sphere`).
        """
        check_lookup(lookup)
        if not draft:
            for name in self._drafts & self._spheres.keys():
                _mipmapped(self._spheres[name])
            self._drafts.clear()
        w, h = int(size[0]), int(size[1])
        top = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384))
        if not (1 <= w <= top and 1 <= h <= top):
            raise ValueError(f"size must be (W, H) within 1..{top} on this GL, got {size!r}")
        if camera.centre is None:
            camera.fit(*(self.bounds() if self.meshes else ((0.0, 0.0, 0.0), 1.0)))
        # A power of two (drivers refuse 3 samples), at most the driver's maximum.
        samples = 1 << (max(1, min(int(msaa), int(self.ctx.max_samples))).bit_length() - 1)
        plan = self.plan(camera, lookup, samples)
        view, proj = camera.view(), camera.projection(w / h)
        target = self._targets.get((w, h), samples)
        if reuse_geometry and not any(d.variant.stick or d.variant.tint or d.variant.light
                                      for d in plan.draws):
            # (a sticky or tinted part needs two lookups: such frames are drawn the normal way)
            key = geometry_key(view, proj, (w, h), samples, lookup, camera.ortho,
                               self._generation, self.meshes)
            done = self._reshade_frame(plan, key, (lookup, camera.ortho), view, proj, (w, h),
                                       samples, target, background, draft)
            if done is not None:
                return self._finish(done, view, proj, (w, h), target)
        bg = [float(c) for c in background]
        if samples > 1:
            # Linear colour into an sRGB multisample target: the GPU encodes each sample and the
            # resolve averages in linear light; then the encoded bytes are copied as they are
            # (FRAMEBUFFER_SRGB off) into the plain texture the editor shows.
            self.ctx.enable_direct(GL_FRAMEBUFFER_SRGB)
            fbo, bg = target.ms_fbo, [float(c) for c in srgb_to_linear(bg)]
        else:
            fbo = target.fbo  # the shader encodes (ENCODE_SRGB)
        fbo.use()
        self.ctx.viewport = (0, 0, w, h)
        fbo.clear(*bg, 1.0, depth=1.0)
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self._draw(plan, view, proj)
        self.ctx.disable(self.ctx.CULL_FACE)
        if samples > 1:
            self.ctx.copy_framebuffer(target.mid_fbo, target.ms_fbo)
            self.ctx.disable_direct(GL_FRAMEBUFFER_SRGB)
            self.ctx.copy_framebuffer(target.fbo, target.mid_fbo)
        return self._finish(plan, view, proj, (w, h), target)

    def _finish(self, plan, view, proj, size, target):
        self.last_plan = plan
        self._last = LastFrame(view, proj, size, target)
        self._pick_valid = False
        return target.colour

    def _reshade_frame(self, plan, key, lookup_ortho, view, proj, size, samples, target, background,
                       draft=False):
        """A re-shadable frame into ``target``: the meshes into the lookup buffer unless ``key``
        is the buffer's, then the re-shade pass. Returns its plan, or None when the scene uses
        more lit spheres or parts than the pass takes (the caller draws the normal way)."""
        if len(plan.textures) > MAX_SPHERES or len(plan.draws) + 1 > MAX_IDS:
            if self._lookup is not None:
                self._lookup.invalidate()
            return None
        if self._lookup is None:
            self._lookup = LookupBuffer(self.ctx)
        buf = self._lookup
        fbo = buf.target(size, samples)
        geometry = not buf.valid(key)
        lookup, ortho = lookup_ortho
        plan = plan_scene(self.meshes, self.sphere_of, lookup=lookup, ortho=ortho, msaa=samples,
                          reshade=True, geometry=geometry)
        if geometry:
            fbo.use()
            self.ctx.viewport = (0, 0, size[0], size[1])
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            self.ctx.enable(self.ctx.DEPTH_TEST)
            self._draw(plan, view, proj)
            self.ctx.disable(self.ctx.CULL_FACE)
            buf.stored(key, self.meshes)
        spheres = [d.sphere for d in plan.draws]  # one per part id - 1, in draw order
        buf.shade(target.fbo, size, samples, spheres, self._spheres, background, SOLID_GREY, draft)
        return plan

    @with_current_context
    def read(self) -> np.ndarray:
        """The last rendered frame, ``(H, W, 3) uint8`` sRGB, row 0 at the top."""
        if self._last is None:
            raise ValueError("render() has not been called")
        (w, h), target = self._last.size, self._last.target
        raw = target.fbo.read(components=3, alignment=1)
        return np.frombuffer(raw, np.uint8).reshape(h, w, 3)[::-1].copy()

    # -- picking ------------------------------------------------------------------------------------
    @with_current_context
    def pick(self, x: float, y: float) -> tuple[int, str] | None:
        """(mesh index, part name) under pixel (x, y) of the last frame (origin top-left), or None.

        Draws an id pass (once per frame, only when asked) at the last frame's size and camera.
        """
        if self._last is None:
            raise ValueError("render() has not been called")
        view, proj, (w, h), _ = self._last
        xi, yi = int(x), int(y)
        if not (0 <= xi < w and 0 <= yi < h):
            return None
        if not self._pick_valid:
            pt = self._pick_target
            if pt is None or pt.size != (w, h):
                if pt is not None:
                    pt.release()
                self._pick_target = pt = PickTarget.make(self.ctx, (w, h))
            fbo = pt.fbo
            fbo.use()
            self.ctx.viewport = (0, 0, w, h)
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            self.ctx.enable(self.ctx.DEPTH_TEST)
            self._draw(plan_scene(self.meshes, self.sphere_of, pick=True), view, proj)
            self.ctx.disable(self.ctx.CULL_FACE)
            self._pick_valid = True
        raw = self._pick_target.fbo.read(viewport=(xi, h - 1 - yi, 1, 1), components=1, dtype="f4")
        pid = int(round(float(np.frombuffer(raw, np.float32)[0])))
        return part_of_id(self.meshes, pid)

    @with_current_context
    def release(self) -> None:
        """Free every GL object this renderer made (not the context)."""
        self.set_meshes([])
        for tex in self._spheres.values():
            tex.release()
        self._spheres.clear()
        self.splits.release()
        self.passes.release()
        self._targets.release()
        if self._pick_target is not None:
            self._pick_target.release()
            self._pick_target = None
        if self._lookup is not None:
            self._lookup.release()
            self._lookup = None
