"""Known answers for the diffuse/specular split and the turned light (issue 23).

A :class:`LobeCase` paints a sphere as Lambert (a coloured albedo, an ambient term) plus a white
Blinn-Phong lobe, in linear light, in the capture's view frame (+z to the viewer, +y up). Its
painting (``core.synthetic.painted_sphere``) is captured as ``litsphere capture`` does (a
circle capture of the round region, default density, pull-push fill) and baked; the split of
that bake is compared with the case's own diffuse and specular terms (:func:`split_rows`), and
the light-turned render with the case painted under the turned light (:func:`light_rows`).

Errors: RMS over the disk (radius <= ``INNER``) of linear light x 255 for the passes (they are
added, not encoded), and of 8-bit sRGB codes for renders (what a viewer sees).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from litsphere.bench.metrics import RIM_RADIUS
from litsphere.bench.report import Row
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.geometry.circle import circle_sphere, find_circle
from litsphere.core.geometry.spheremap import texel_centres, texel_normals
from litsphere.core.geometry.synthetic import painted_sphere
from litsphere.core.shading.light import light_rotation, turn_light
from litsphere.core.shading.specular import DEFAULT_ITERATIONS, DEFAULT_ORDER, split_specular

INNER = 0.97
ORDERS = (2, 3, 4, 6, 8)
ITERATIONS = (0, 2, 6, 12)
ANGLES = (0, 15, 30, 45, 60)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class LobeCase:
    """Lambert + ambient + white Blinn-Phong: ``ambient + albedo·max(n·l, 0) + ks·max(n·h, 0)^e``
    with h = normalize(l + v), v = +z. Values stay below 1 (nothing clips)."""

    name: str
    light: tuple[float, float, float]
    albedo: tuple[float, float, float]
    ambient: tuple[float, float, float]
    ks: float
    exponent: float

    def turned(self, yaw: float, pitch: float) -> LobeCase:
        """The same case with its light turned by :func:`core.light.light_rotation`."""
        lt = light_rotation(yaw, pitch) @ _unit(self.light)
        return replace(self, light=tuple(float(x) for x in lt))

    def diffuse(self, n: np.ndarray) -> np.ndarray:
        """(..., 3) unit normals -> (..., 3) linear."""
        lam = np.clip(np.asarray(n) @ _unit(self.light), 0.0, None)[..., None]
        return np.asarray(self.ambient) + np.asarray(self.albedo) * lam

    def specular(self, n: np.ndarray) -> np.ndarray:
        h = _unit(_unit(self.light) + np.array([0.0, 0.0, 1.0]))
        s = self.ks * np.clip(np.asarray(n) @ h, 0.0, None) ** self.exponent
        return np.repeat(s[..., None], 3, axis=-1)

    def shading(self, n: np.ndarray) -> np.ndarray:
        return np.clip(self.diffuse(n) + self.specular(n), 0.0, 1.0)


#: The measured cases: three light directions, exponents 10 to 200, coloured albedos.
CASES = (
    LobeCase("key upper left, e=40", (-0.45, 0.55, 0.70), (0.62, 0.30, 0.16), (0.04, 0.05, 0.08),
             0.32, 40.0),
    LobeCase("front, e=10", (0.0, 0.1, 1.0), (0.20, 0.45, 0.60), (0.03, 0.03, 0.05), 0.35, 10.0),
    LobeCase("right, e=200", (0.6, 0.2, 0.77), (0.50, 0.55, 0.20), (0.06, 0.04, 0.03), 0.38, 200.0),
)


def disk_select(r: int, inner: float = INNER, outer_of: float = 0.0) -> np.ndarray:
    """(R, R) bool: texels of the disk with outer_of <= |xy| <= inner."""
    xy = texel_centres(r)
    rho = np.hypot(xy[..., 0], xy[..., 1])
    return (rho <= inner) & (rho >= outer_of)


def capture_case(case: LobeCase, resolution: int = 256, art: int = 512) -> np.ndarray:
    """The case painted, captured as ``litsphere capture`` does and baked: (R, R, 3) linear."""
    source = painted_sphere(art, shading=case.shading, name="art")
    sphere = circle_sphere("art", find_circle(source), resolution=resolution, name=case.name)
    return bake_sphere(sphere, {"art": source}, BakeSettings.for_sphere(sphere)).rgb


def pass_rms(got: np.ndarray, truth: np.ndarray, sel: np.ndarray) -> float:
    """RMS of linear light x 255 over ``sel``."""
    return float(np.sqrt(np.mean(((got - truth)[sel] * 255.0) ** 2)))


def code_rms(got: np.ndarray, truth: np.ndarray, sel: np.ndarray, stat: str = "rms") -> float:
    """RMS (or ``stat="max"``: largest) difference of 8-bit sRGB codes (both rounded) over
    ``sel``."""
    a = np.round(linear_to_srgb(np.clip(got, 0, 1)) * 255.0)
    b = np.round(linear_to_srgb(np.clip(truth, 0, 1)) * 255.0)
    d = (a - b)[sel]
    return float(np.abs(d).max()) if stat == "max" else float(np.sqrt(np.mean(d**2)))


def split_errors(case: LobeCase, baked: np.ndarray, order: int, iterations: int,
                 outer_of: float = 0.0):
    """(diffuse RMS, specular RMS, ms) of one split of ``baked`` against the case's terms, over
    the disk (``outer_of``: its ring from that radius out)."""
    r = baked.shape[0]
    n, inside = texel_normals(r)
    sel = inside & disk_select(r, outer_of=outer_of)
    t0 = time.perf_counter()
    split = split_specular(baked, order, iterations)
    ms = 1000.0 * (time.perf_counter() - t0)
    return (pass_rms(split.diffuse, case.diffuse(n), sel),
            pass_rms(split.specular, case.specular(n), sel), ms)


def split_rows(quick: bool = False, resolution: int | None = None) -> list[Row]:
    """One row per (case, order) at the default iterations, and per iterations at the default
    order: ``rms`` is the diffuse error, ``max`` the specular error (both linear x 255), and
    ``rim_rms`` / ``rim_max`` the same on the disk's outer ring (radius RIM_RADIUS out)."""
    res = resolution or (128 if quick else 256)
    rows = []
    for case in CASES[:1] if quick else CASES:
        baked = capture_case(case, res, 2 * res)
        knobs = [(o, DEFAULT_ITERATIONS) for o in ORDERS]
        knobs += [(DEFAULT_ORDER, i) for i in ITERATIONS if i != DEFAULT_ITERATIONS]
        for order, its in knobs:
            d, s, ms = split_errors(case, baked, order, its)
            rd, rs, _ = split_errors(case, baked, order, its, RIM_RADIUS)
            default = order == DEFAULT_ORDER and its == DEFAULT_ITERATIONS
            rows.append(Row(f"split: {case.name}", f"order {order}, {its} iterations", default,
                            d, s, rd, rs, ms,
                            measure="RMS: diffuse, max: specular (linear x 255)"))
    return rows


def light_errors(case: LobeCase, baked: np.ndarray, angles=ANGLES, axis: str = "yaw",
                 order: int | None = None, full: bool = False) -> list[tuple]:
    """(angle, 8-bit RMS of the turned lit sphere against the case painted under the turned
    light, ms) per angle (``full``: then max, rim RMS and rim max too, before ms). The turned
    lit sphere is what an orthographic render of a sphere shows (one texel per normal), so
    this is the render's error without its rasterisation."""
    r = baked.shape[0]
    n, inside = texel_normals(r)
    sel = inside & disk_select(r)
    rim = inside & disk_select(r, outer_of=RIM_RADIUS)
    split = split_specular(baked, order or DEFAULT_ORDER)
    out = []
    for a in angles:
        yaw, pitch = (a, 0.0) if axis == "yaw" else (0.0, a)
        t0 = time.perf_counter()
        got = turn_light(split, yaw, pitch).combined()
        ms = 1000.0 * (time.perf_counter() - t0)
        truth = case.turned(yaw, pitch).shading(n)
        more = (code_rms(got, truth, sel, "max"), code_rms(got, truth, rim),
                code_rms(got, truth, rim, "max")) if full else ()
        out.append((float(a), code_rms(got, truth, sel), *more, ms))
    return out


def light_rows(quick: bool = False, resolution: int | None = None) -> list[Row]:
    """One row per (case, axis, angle): ``rms`` the 8-bit error of the turned lit sphere."""
    res = resolution or (128 if quick else 256)
    rows = []
    for case in CASES[:1] if quick else CASES:
        baked = capture_case(case, res, 2 * res)
        for axis in ("yaw",) if quick else ("yaw", "pitch"):
            for a, rms, mx, rim_rms, rim_max, ms in light_errors(case, baked, axis=axis,
                                                                 full=True):
                rows.append(Row(f"light {axis}: {case.name}", f"{axis} {a:g}°", a == 0, rms,
                                mx, rim_rms, rim_max, max(ms, 1e-3),
                                measure="turned lit sphere vs painted truth"))
    return rows
