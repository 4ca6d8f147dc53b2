"""The bench's bake-side knobs: resolution, density, supersampling, filter, colour, fill, blur, GPU."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from litsphere.bench.cases import Case, exact_painting, grid_capture, painting, truth_map
from litsphere.bench.footprint import footprint_bake
from litsphere.bench.metrics import Error, disk_radius, interleaved_ms, map_error
from litsphere.bench.report import Row
from litsphere.core.baking import parallel
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import angular_blur, disk_blur
from litsphere.core.native import kernels
from litsphere.render.gpu_bake import baker_for, gpu_bake


@dataclass(frozen=True)
class Config:
    """Sizes of one bench run. ``resolution`` is the default map size of the run."""

    quick: bool
    resolution: int
    source: int  # painting size (pixels on a side): 4x the default map, so pieces minify it
    repeats: int
    resolutions: tuple[int, ...]
    densities: tuple[tuple[int, int], ...]
    eval_resolution: int  # grid on which a map's bilinear look-up is compared with the truth
    blur_resolution: int
    blur_sigma: float  # radians
    render_size: int
    render_ss: int  # reference renders: this many times the size, box-averaged
    rings: int = 8
    sectors: int = 16

    @staticmethod
    def make(quick: bool, repeats: int | None = None) -> Config:
        if quick:
            return Config(True, 256, 1024, repeats or 2, (64, 128, 256), ((2, 4), (4, 8), (8, 16)),
                          512, 48, 0.08, 160, 3)
        return Config(False, 512, 2048, repeats or 5, (128, 256, 512, 1024, 2048),
                      ((2, 4), (4, 8), (8, 16), (16, 32), (32, 64)), 2048, 96, 0.08, 384, 4)


class Inputs:
    """Paintings, captures and truths of one run, made once and shared by the knobs."""

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.ortho = painting(cfg.source)
        self.default_case = grid_capture(cfg.rings, cfg.sectors, self.ortho, cfg.resolution)
        self.exact = exact_painting(self.default_case, cfg.source)
        self.case = Case(self.default_case.sphere, {"painting": self.exact}, self.default_case.stripes)
        self._truth: dict[int, np.ndarray] = {}

    def truth(self, r: int) -> np.ndarray:
        if r not in self._truth:
            self._truth[r] = truth_map(r)
        return self._truth[r]


def lookup(rgb: np.ndarray, r_eval: int) -> np.ndarray:
    """Bilinear look-up of a sphere map at the texel centres of an r_eval map (as a GL texture
    with clamp-to-edge does): (R, R, C) -> (r_eval, r_eval, C) float32."""
    r = rgb.shape[0]
    c = (np.arange(r_eval) + 0.5) / r_eval * r - 0.5
    i0 = np.clip(np.floor(c).astype(int), 0, r - 1)
    i1 = np.clip(i0 + 1, 0, r - 1)
    t = np.clip(c - np.floor(c), 0.0, 1.0).astype(np.float32)
    rows = rgb[i0] * (1 - t)[:, None, None] + rgb[i1] * t[:, None, None]
    return rows[:, i0] * (1 - t)[None, :, None] + rows[:, i1] * t[None, :, None]


def _row(group: str, setting: str, default: bool, err: Error, ms: float, measure: str, note: str = "") -> Row:
    return Row(group, setting, default, err.rms, err.max, err.rim_rms, err.rim_max, ms, measure, note=note)


def _bake_rows(inp: Inputs, group: str, variants: list[tuple[str, bool, Callable[[], object]]],
               truth: np.ndarray, measure: str = "sphere map vs analytic") -> Iterator[Row]:
    timed = interleaved_ms([fn for _, _, fn in variants], inp.cfg.repeats)
    for (label, default, _), (ms, res) in zip(variants, timed, strict=True):
        yield _row(group, label, default, map_error(res.rgb, truth), ms, measure)


def resolution_rows(inp: Inputs) -> Iterator[Row]:
    cfg = inp.cfg
    truth = inp.truth(cfg.eval_resolution)
    fns = [lambda r=r: bake_sphere(inp.case.sphere, inp.case.images, BakeSettings(resolution=r))
           for r in cfg.resolutions]
    for r, (ms, res) in zip(cfg.resolutions, interleaved_ms(fns, cfg.repeats), strict=True):
        err = map_error(lookup(res.rgb, cfg.eval_resolution), truth)
        yield _row("resolution", str(r), r == cfg.resolution, err, ms, f"look-up at {cfg.eval_resolution}² vs analytic")


def density_rows(inp: Inputs) -> Iterator[Row]:
    cfg = inp.cfg
    st = BakeSettings(resolution=cfg.resolution)
    cases = [grid_capture(rings, sectors, inp.ortho, cfg.resolution) for rings, sectors in cfg.densities]
    timed = interleaved_ms([lambda c=c: bake_sphere(c.sphere, c.images, st) for c in cases], cfg.repeats)
    for (rings, sectors), case, (ms, res) in zip(cfg.densities, cases, timed, strict=True):
        n = len(case.sphere.spherical)
        yield _row("density (rings×sectors)", f"{rings}×{sectors} ({n} tri)", (rings, sectors) == (cfg.rings, cfg.sectors),
                   map_error(res.rgb, inp.truth(cfg.resolution)), ms, "orthographic painting vs analytic")


def knob_rows(inp: Inputs) -> Iterator[Row]:
    """Supersampling, source filter, colour arithmetic and fill, on the exact capture."""
    cfg, case = inp.cfg, inp.case
    base = BakeSettings(resolution=cfg.resolution)
    truth = inp.truth(cfg.resolution)

    def bake(st: BakeSettings, c: Case = case) -> Callable[[], object]:
        return lambda: bake_sphere(c.sphere, c.images, st)

    yield from _bake_rows(inp, "supersample", [
        (f"{k}×{k}", k == 1, bake(replace(base, supersample=k))) for k in (1, 2, 4)], truth)
    yield from _bake_rows(inp, "source filter", [
        ("bilinear", True, bake(base)),
        ("nearest", False, bake(replace(base, filter="nearest"))),
        ("footprint (mip)", False, lambda: footprint_bake(case.sphere, case.images, base)),
    ], truth)
    yield from _bake_rows(inp, "colour", [
        ("linear", True, bake(base)),
        ("naive sRGB", False, bake(replace(base, colour="srgb"))),
        ("linear, 2×2", False, bake(replace(base, supersample=2))),
        ("naive sRGB, 2×2", False, bake(replace(base, supersample=2, colour="srgb"))),
    ], truth)
    sigma = 4.0 * cfg.resolution / 512  # a visible blur, 4 px at 512²
    blurred_truth = disk_blur(truth, sigma)
    yield from _bake_rows(inp, "colour, blurred", [
        (f"linear, blur σ={sigma:g} px", True, bake(replace(base, blur=sigma))),
        (f"naive sRGB, blur σ={sigma:g} px", False, bake(replace(base, blur=sigma, colour="srgb"))),
    ], blurred_truth, "vs analytic blurred in linear light")
    holes = grid_capture(cfg.rings, cfg.sectors, inp.ortho, cfg.resolution, drop_every=7)
    holes = Case(holes.sphere, {"painting": inp.exact}, holes.stripes)
    yield from _bake_rows(inp, "fill (1 in 7 triangles missing)", [
        ("pull-push", True, bake(base, holes)),
        ("nearest", False, bake(replace(base, fill="nearest"), holes)),
    ], truth, "holes filled vs analytic")


def blur_rows(inp: Inputs) -> Iterator[Row]:
    """Image-space Gaussian vs angular Gaussian, against the angular blur of the analytic map."""
    cfg = inp.cfg
    r, sigma = cfg.blur_resolution, cfg.blur_sigma
    truth = inp.truth(r)
    inside = int((disk_radius(r) <= 1.0).sum())
    ref = angular_blur(truth, sigma, samples=inside)
    baked = bake_sphere(inp.case.sphere, inp.case.images, BakeSettings(resolution=r)).rgb
    px = sigma * r / 2.0
    rows = [
        (f"image-space σ={px:.1f} px", True, lambda: disk_blur(baked, px)),
        ("angular, 1024 samples", False, lambda: angular_blur(baked, sigma, samples=1024)),
        (f"angular, all {inside}", False, lambda: angular_blur(baked, sigma, samples=inside)),
    ]
    timed = interleaved_ms([fn for _, _, fn in rows], max(1, min(cfg.repeats, 2)))
    for (label, default, _), (ms, out) in zip(rows, timed, strict=True):
        yield _row("blur", label, default, map_error(out, ref), ms,
                   f"{r}² map vs angular σ={np.degrees(sigma):.1f}° of analytic")


def gpu_rows(inp: Inputs, ctx) -> Iterator[Row]:
    """The numpy bake against the GPU bake: error of each, agreement, speed ratio."""
    def from_scratch(st: BakeSettings):
        baker_for(ctx).clear_cache()  # the numpy bake_sphere prepares every triangle too
        return gpu_bake(case.sphere, case.images, st, ctx=ctx)

    cfg, case = inp.cfg, inp.case
    truth = inp.truth(cfg.resolution)
    for k in (1, 2):
        st = BakeSettings(resolution=cfg.resolution, supersample=k)
        from_scratch(st)  # compile the program, upload the source
        (ms_np, a), (ms_gl, b) = interleaved_ms(
            [lambda st=st: bake_sphere(case.sphere, case.images, st), lambda st=st: from_scratch(st)], cfg.repeats)
        agree = 255.0 * float(np.abs(a.rgb - b.rgb).max())
        renderer = ctx.info.get("GL_RENDERER", "?")
        group = f"GPU bake, {k}×{k}"
        yield _row(group, "numpy", True, map_error(a.rgb, truth), ms_np, "sphere map vs analytic")
        yield _row(group, "GPU (moderngl)", False, map_error(b.rgb, truth), ms_gl, "sphere map vs analytic",
                   note=f"max |GPU − numpy| = {agree:.3f}/255 (linear); {renderer}")


def kernel_rows(inp: Inputs) -> Iterator[Row]:
    """The default bake (with a blur σ = 2) on numpy (serial, the default), on the compiled
    kernels serial and on two threads: the same bits, so the same error, at another time.
    Nothing when the kernels cannot be built here."""
    if kernels.ensure() is None:
        return
    cfg, case = inp.cfg, inp.case
    st = BakeSettings(resolution=cfg.resolution, blur=2.0 * cfg.resolution / 512)
    truth = disk_blur(inp.truth(cfg.resolution), st.blur)

    def on(mode: str, threads: int) -> Callable[[], object]:
        def run():
            with kernels.using(mode), parallel.using_threads(threads):
                return bake_sphere(case.sphere, case.images, st)
        return run

    yield from _bake_rows(inp, "bake code", [
        ("numpy", True, on("numpy", 1)),
        ("compiled kernels", False, on("compiled", 1)),
        ("kernels, 2 threads", False, on("compiled", 2)),
    ], truth, "vs analytic blurred (bit-identical bakes)")
