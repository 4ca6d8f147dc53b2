"""GPU bake of a Sphere (issue 5): moderngl rasterizes the spherical 4-1 pieces into the sphere map.

The result matches ``litsphere.core.baking.bake.bake_sphere`` within ``TOL.gpu_bake_agreement``: the
GPU does the per-sub-sample work on the (R k)² grid (normal from disk position, inside test,
which piece, exact gnomonic map by the piece's homography, bilinear sample of the premultiplied
source, compositing "over" in list order by blending), in double precision up to the source
taps; the texel means (``core.bake.box_average``), the fill, the blur and the soft seams are
the core's own, run on the read-back coverage and colour by a CPU backend: :class:`GpuBackend`
is a backend of the core's one bake pipeline (``core.bake.bake_sphere``), and :data:`GPU` is
what ``core.bake_policy.choose`` needs to offer it.

Geometry per spherical triangle: its three arcs, tessellated and projected onto the disk (the
projection of an arc is an elliptical arc, not a chord), the convex hull of those points grown
by a margin that bounds the chord sagitta plus two sub-samples, fan-triangulated. The fragment
shader decides exactly which sub-samples belong, so the geometry only has to cover the piece.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from litsphere.core.baking import backend as backends
from litsphere.core.baking import bake_policy, raster, raster_setup
from litsphere.core.baking.backend import Backend
from litsphere.core.baking.bake import BakeSettings, LayerInput, bake_sphere, box_average
from litsphere.core.geometry import synthetic
from litsphere.core.projectfile import limits
from litsphere.errors import LitsphereError
from litsphere.render import context
from litsphere.render.context import create_headless_context, with_current_context
from litsphere.render.shaders import build_program
from litsphere.tolerances import TOL

#: Segments per arc when tessellating a spherical triangle's outline.
ARC_SEGMENTS = 16
_SHADER = "gpu_bake.glsl"


# --------------------------------------------------------------------------- geometry (numpy)


def triangle_outline(normals: np.ndarray, segments: int = ARC_SEGMENTS) -> tuple[np.ndarray, float]:
    """Disk-space outline of a spherical triangle and a bound on the chord sagitta.

    normals : (3, 3) float64 unit vertices. Returns (points (3*segments, 2) float64, sagitta)
    where ``sagitta`` bounds how far the projected arcs stray from the polyline.
    """
    pts = []
    worst = 0.0
    for k in range(3):
        a, b = normals[k], normals[(k + 1) % 3]
        theta = float(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0)))
        worst = max(worst, theta)
        t = np.arange(segments)[:, None] / segments
        if theta < 1e-9:
            arc = np.repeat(a[None], segments, axis=0)
        else:  # slerp
            arc = (np.sin((1 - t) * theta) * a + np.sin(t * theta) * b) / np.sin(theta)
        pts.append(arc[:, :2])
    # 3D sagitta of a chord over angle theta/segments; projection is 1-Lipschitz.
    sagitta = 1.0 - np.cos(worst / (2 * segments))
    return np.concatenate(pts), float(sagitta)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of (n, 2) points -> (h, 2) float64 (Qhull via scipy).

    Fewer than three distinct points, or all on a line, give the bounding box's corners instead
    (still a convex cover).
    """
    from scipy.spatial import ConvexHull, QhullError

    p = np.asarray(points, dtype=np.float64)
    try:
        return p[ConvexHull(p).vertices]
    except (QhullError, ValueError):
        lo, hi = p.min(axis=0), p.max(axis=0)
        return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def covering_fan(normals: np.ndarray, margin: float) -> np.ndarray:
    """Triangles (m*3, 2) float32 in disk space that cover the triangle's projection + margin.

    The hull is grown by ``margin`` (a Minkowski sum with an octagon around every hull vertex,
    whose inradius is ``margin``), then fanned from its first vertex.
    """
    outline, sagitta = triangle_outline(normals)
    r = (margin + sagitta) / np.cos(np.pi / 8)
    ang = np.arange(8) * (np.pi / 4)
    ring = r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    hull = convex_hull((convex_hull(outline)[:, None, :] + ring[None]).reshape(-1, 2))
    fan = np.stack([np.repeat(hull[:1], len(hull) - 2, axis=0), hull[1:-1], hull[2:]], axis=1)
    return fan.reshape(-1, 2).astype(np.float32)


# --------------------------------------------------------------------------- GL


@dataclass
class RasterJob:
    """One spherical triangle to rasterize, as the core bakes it.

    normals : (3, 3) S0, S1, S2 (any length, as in the project; checked beforehand by
    ``capture.spherical_problem``); points : (3, 2) planar vertices (source pixels);
    midpoints : (3,) t01, t12, t20; image : key into the ``sources`` of :meth:`GpuBaker.rasterize`.
    """

    normals: np.ndarray
    points: np.ndarray
    midpoints: np.ndarray
    image: str

    def key(self) -> bytes:
        return b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                        for a in (self.normals, self.points, self.midpoints))


class GpuBaker:
    """Holds a program and uploaded source textures for one moderngl context."""

    def __init__(self, ctx):
        import moderngl

        self.ctx = ctx
        self._moderngl = moderngl
        ctx.__enter__()  # the program must be made in this context (see with_current_context)
        self.program = build_program(ctx, _SHADER)
        self._textures: dict[str, tuple[object, object]] = {}
        self._rgba: dict[str, tuple[object, np.ndarray]] = {}
        self._geometry: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def clear_cache(self) -> None:
        """Forget the prepared triangles (the next bake prepares every one: a bake from scratch)."""
        self._geometry.clear()

    @with_current_context
    def release(self) -> None:
        for tex, _ in self._textures.values():
            tex.release()
        self._textures.clear()  # the program is cached per context by the shader loader

    def cached_rgba(self, key: str, image) -> np.ndarray:
        """The (H, W, 4) float32 array of a SourceImage, reused while the image object is."""
        hit = self._rgba.get(key)
        if hit is None or hit[0] is not image:
            hit = self._rgba[key] = (image, _rgba(image))
        return hit[1]

    def _check_size(self, n: int, what: str) -> None:
        limit = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 0) or 0)
        if limit and n > limit:
            raise LitsphereError(f"GPU bake: {what} exceeds this GPU's largest texture ({limit}); use the numpy bake")

    def _texture(self, key: str, rgba: np.ndarray):
        cached = self._textures.get(key)
        if cached is not None and cached[1] is rgba:
            return cached[0]
        if cached is not None:
            cached[0].release()
        h, w = rgba.shape[:2]
        self._check_size(max(w, h), f"source image {key!r} ({w}x{h})")
        tex = self.ctx.texture((w, h), 4, np.ascontiguousarray(rgba, dtype=np.float32).tobytes(), dtype="f4")
        tex.filter = (self._moderngl.NEAREST, self._moderngl.NEAREST)
        self._textures[key] = (tex, rgba)
        return tex

    @with_current_context
    def rasterize(
        self,
        jobs: Sequence[RasterJob],
        sources: Mapping[str, np.ndarray],
        resolution: int,
        supersample: int = 1,
        filter: str = "bilinear",
    ) -> tuple[np.ndarray, np.ndarray]:
        """Composite the jobs in order; return (premultiplied rgb (R, R, 3), coverage (R, R)).

        sources : name -> (H, W, 4) float32 premultiplied (rgb·α, α), row 0 the top of the image.
        The triangles composite "over" per sub-sample on the (R k)² grid, then each texel takes
        the mean of its k×k sub-samples (as ``core.bake.composite``).
        """
        ctx, mgl = self.ctx, self._moderngl
        size = resolution * supersample
        self._check_size(size, f"a {size}x{size} sub-sample grid")
        colour = ctx.texture((size, size), 4, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[colour])
        margin = 2.0 * 2.0 / size
        try:
            fbo.use()
            ctx.viewport = (0, 0, size, size)
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
            ctx.enable(mgl.BLEND)
            ctx.blend_func = (mgl.ONE, mgl.ONE_MINUS_SRC_ALPHA)
            ctx.blend_equation = mgl.FUNC_ADD
            self.program["u_resolution"].value = int(resolution)
            self.program["u_slack"].value = TOL.inside_slack_f32
            self.program["u_slack64"].value = TOL.inside_slack
            self.program["u_supersample"].value = int(supersample)
            self.program["u_nearest"].value = int(filter == "nearest")
            if "u_source" in self.program:
                self.program["u_source"].value = 0
            start = 0
            while start < len(jobs):  # one draw per run of consecutive jobs on one image
                stop = start
                while stop < len(jobs) and jobs[stop].image == jobs[start].image:
                    stop += 1
                self._draw(jobs[start:stop], sources, margin)
                start = stop
            ctx.finish()
            raw = np.frombuffer(colour.read(), dtype=np.float32).reshape(size, size, 4)
        finally:
            fbo.release()
            colour.release()
            ctx.disable(mgl.BLEND)
        grid = raw[::-1].transpose(2, 0, 1)  # GL rows run bottom-up; row 0 is the top
        if supersample > 1:
            grid = box_average(np.ascontiguousarray(grid), supersample)
        return np.ascontiguousarray(grid[:3].transpose(1, 2, 0)), np.ascontiguousarray(grid[3])

    def _prepared(self, jobs: Sequence[RasterJob], margin: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """(SSBO rows (19, 4), covering fan (m, 2)) per job, cached by content; the jobs not in
        the cache are set up together by ``core.raster_setup.prepare``."""
        keys = [(job.key(), margin) for job in jobs]
        todo = [i for i, k in enumerate(keys) if k not in self._geometry]
        if todo:
            if len(self._geometry) + len(todo) > 65536:
                self._geometry.clear()
            rows = job_data([jobs[i] for i in todo])
            for i, data, s in zip(todo, *rows, strict=True):
                self._geometry[keys[i]] = (data, covering_fan(s, margin))
        return [self._geometry[k] for k in keys]

    def _draw(self, jobs: Sequence[RasterJob], sources: Mapping[str, np.ndarray], margin: float) -> None:
        ctx = self.ctx
        prepared = self._prepared(jobs, margin)
        data = np.ascontiguousarray(np.stack([d for d, _ in prepared]), dtype=np.float64)  # (T, 19, 4) dvec4
        verts = [v for _, v in prepared]
        tris = [np.full(len(v), t, dtype=np.int32) for t, v in enumerate(verts)]
        src = sources[jobs[0].image]
        tex = self._texture(jobs[0].image, src)
        self.program["u_source_size"].value = (int(src.shape[1]), int(src.shape[0]))
        ssbo = ctx.buffer(data.tobytes())
        vbo = ctx.buffer(np.concatenate(verts).tobytes())
        ibo = ctx.buffer(np.concatenate(tris).tobytes())
        vao = ctx.vertex_array(self.program, [(vbo, "2f", "in_disk"), (ibo, "1i", "in_tri")])
        try:
            ssbo.bind_to_storage_buffer(0)
            tex.use(0)
            vao.render(self._moderngl.TRIANGLES)
        finally:
            vao.release()
            vbo.release()
            ibo.release()
            ssbo.release()


def job_data(jobs: Sequence[RasterJob]) -> tuple[np.ndarray, np.ndarray]:
    """The shader's per-triangle rows and the unit vertices of several jobs.

    Returns (rows (T, 19, 4) float64 in the SSBO layout of shaders/gpu_bake.glsl, s (T, 3, 3)
    float64), both from ``core.raster_setup.prepare`` -- the very planes and homographies the numpy
    bake uses.
    """
    prep = raster_setup.prepare(np.stack([np.asarray(j.normals, np.float64) for j in jobs]),
                          np.stack([np.asarray(j.points, np.float64) for j in jobs]),
                          np.stack([np.asarray(j.midpoints, np.float64) for j in jobs]))
    t = len(jobs)
    out = np.zeros((t, 19, 4), dtype=np.float64)
    tests = prep.tests.transpose(0, 2, 1)  # (T, 4, 3): e0, e1, e2, S0 + S1 + S2
    small = np.asarray(getattr(prep, "size", np.ones(t)) < getattr(raster, "SMALL_TRIANGLE", 0.0))
    # The core tests the edges of small triangles in float64, of the others in float32.
    out[:, :3, :3] = np.where(small[:, None, None], tests[:, :3], tests[:, :3].astype(np.float32))
    out[:, 18, :3] = tests[:, 3]
    out[:, 18, 3] = small
    out[:, 3:6, :3] = prep.corners.transpose(0, 2, 1)  # g0, g1, g2
    out[:, 6:18, :3] = prep.hom.transpose(0, 1, 3, 2).reshape(t, 12, 3)  # columns of each H_p
    return out, prep.s


def _rgba(image) -> np.ndarray:
    """(H, W, 4) float32 premultiplied rgb·α, α of a SourceImage, as the core samples it
    (non-finite pixels are holes, values clamped to [0, 1])."""
    return np.ascontiguousarray(image.premultiplied(), dtype=np.float32)


_BAKERS: dict[int, GpuBaker] = {}


def baker_for(ctx) -> GpuBaker:
    """The GpuBaker (program, textures, prepared triangles) kept for a moderngl context."""
    baker = _BAKERS.get(id(ctx))
    if baker is None or baker.ctx is not ctx:
        baker = _BAKERS[id(ctx)] = GpuBaker(ctx)
    return baker


class GpuBackend:
    """The bake's backend on the GPU: the raster and composite on ``ctx``, everything after on
    the CPU backend ``cpu`` (``core.backend``). Passed to ``core.bake.bake_sphere``."""

    name = "GPU"

    def __init__(self, ctx, cpu: Backend) -> None:
        self.ctx = ctx
        self.cpu = cpu

    def composite(self, items: Sequence[LayerInput], settings, sampler=None) -> np.ndarray:
        """``core.backend.Backend.composite`` on the GPU -> (R, R, 4) premultiplied, clamped to
        [0, 1] (a bake with a sampler runs on the numpy reference: ``core.backend.resolve``)."""
        baker = baker_for(self.ctx)
        sources: dict[str, np.ndarray] = {}
        jobs = []
        for item in items:
            key = item.planar.image
            if key not in sources:
                sources[key] = baker.cached_rgba(key, item.source)
            jobs.append(RasterJob(item.normals, item.planar.points, item.planar.midpoints, key))
        premult, coverage = baker.rasterize(jobs, sources, settings.resolution,
                                            settings.supersample, settings.filter)
        return np.clip(np.concatenate([premult, coverage[..., None]], axis=2), 0.0, 1.0)


def gpu_bake(sphere, images: Mapping, settings=None, *, ctx=None, cpu: Backend | None = None):
    """Bake a sphere on the GPU: ``core.bake.bake_sphere`` on a :class:`GpuBackend`, the same
    contract and, within ``TOL.gpu_bake_agreement``, the same result.

    ctx : a moderngl context (default: a headless one, created once). cpu : the CPU backend of
    the fill and the blur (None: the one chosen now, ``core.backend.cpu``).
    """
    limits.check_bake_memory(settings or BakeSettings.for_sphere(sphere))  # before any GL
    if ctx is None:
        ctx = _default_context(create_headless_context)
    return bake_sphere(sphere, images, settings, backend=GpuBackend(ctx, backends.resolve(cpu)))


class _Gpu:
    """``core.bake_policy.Gpu``: the GPU this module offers to the policy."""

    def context(self):
        return _default_context(context.create_headless_context)

    def renderer(self, ctx) -> str:
        """The GL renderer string of a moderngl context ('?' when it cannot be read)."""
        try:
            return str(ctx.info["GL_RENDERER"])
        except Exception:  # noqa: BLE001 - any driver: the choice then keys on '?'
            return "?"

    def trial(self, ctx, cpu: Backend) -> tuple[float, float]:
        """(best CPU bake ms, best GPU bake ms) of the 84-triangle capture at
        bake_policy.TRIAL_RESOLUTION with the fill, the GPU's on ``ctx`` (current here)."""
        res = bake_policy.TRIAL_RESOLUTION
        sph, images = synthetic.synthetic_sphere(4, 12, res, 256)
        st = BakeSettings(resolution=res)
        on_gpu = GpuBackend(ctx, cpu)
        return (bake_policy.best_ms(lambda: bake_sphere(sph, images, st, backend=cpu)),
                bake_policy.best_ms(lambda: bake_sphere(sph, images, st, backend=on_gpu)))

    def backend(self, ctx, cpu: Backend) -> GpuBackend:
        return GpuBackend(ctx, cpu)


#: The GPU, as ``core.bake_policy.choose(gpu=...)`` takes it.
GPU = _Gpu()


_CONTEXT: list = []


def _default_context(factory):
    if not _CONTEXT:
        _CONTEXT.append(factory())
    return _CONTEXT[0]
