"""Measure texture that sticks: colour at fixed surface points across a rendered turntable.

For a mesh, a lit sphere S = lighting + detail (:mod:`litsphere.core.shading.detail`) and a turntable
of frames, three renders per frame: today's lookup of S, the sticky one (detail glued at the
first frame's view) and the lighting layer alone by today's lookup. At mesh vertices visible in
a frame (a vertex depth buffer, facing the camera) the *detail* a render shows is its linear
colour less the lighting render's; across frames it should not change for the sticky render,
and it swims with today's. The lighting at the points follows the view: the sticky render less
the detail glued at the reference view is the lighting render, so its change across frames is
the lighting render's change (their correlation is reported).

The renders are compared with each other, never with numpy samples of the maps at the vertex
normals: the GPU's mipmapping averages the detail over each pixel's footprint (on the bunny at
400² the rendered detail differs from the detail at the vertex normal by ~90% of its RMS).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from litsphere.core.baking.sampling import sample
from litsphere.core.files.colour import srgb8_to_linear
from litsphere.core.files.images import SourceImage
from litsphere.core.projectfile.stick import StickView
from litsphere.core.shading.detail import split_sphere
from litsphere.render.camera import OrbitCamera

#: A vertex counts as visible when it faces the camera this much (view-space normal z) ...
FACING = 0.35
#: ... and lies within this fraction of the radius of the nearest depth in its pixel.
DEPTH_SLACK = 0.02
#: Points whose normal faces the reference view this much (z there) are "well inside" the map.
REF_FACING = 0.5


@dataclass
class StickMeasure:
    """Figures of one turntable, in 1/255 of linear light (means over the points).

    ``detail_today`` / ``detail_stuck``: per point, the standard deviation across the frames
    that see it of the detail the render shows; ``lighting``: the same for the lighting render
    (how much the light moves with the view); ``follows_today`` / ``follows_stuck``: the
    correlation, over points and frames, of a render's change from its mean at the point with
    the lighting render's (1: the render changes exactly as the lighting does).
    ``facing`` (< 1): the figures over only the points that face the reference view (normal z
    there > ``REF_FACING``); the others read the map near its rim (stretched, and mipmapped
    more or less coarsely as the view turns) or mirrored (points the reference did not see).
    """

    facing: float
    points: int
    frames: int
    detail_today: float
    detail_stuck: float
    lighting: float
    follows_today: float
    follows_stuck: float


def project(points: np.ndarray, camera: OrbitCamera, size: tuple[int, int]):
    """World points (n, 3) -> (pixel xy (n, 2) from the top-left, view-space depth (n,))."""
    w, h = size
    view, proj = camera.view(), camera.projection(w / h)
    p = np.c_[points, np.ones(len(points))] @ view.T
    clip = p @ proj.T
    ndc = clip[:, :2] / clip[:, 3:4]
    xy = np.c_[(ndc[:, 0] + 1.0) * 0.5 * w, (1.0 - ndc[:, 1]) * 0.5 * h]
    return xy, -p[:, 2]


def visible(xy: np.ndarray, depth: np.ndarray, facing: np.ndarray, size, radius: float):
    """(n,) bool: in the image, facing the camera, and nearest in its pixel (vertex splats)."""
    w, h = size
    ix, iy = np.floor(xy[:, 0]).astype(int), np.floor(xy[:, 1]).astype(int)
    inside = (ix >= 1) & (iy >= 1) & (ix < w - 1) & (iy < h - 1)
    zbuf = np.full((h, w), np.inf)
    np.minimum.at(zbuf, (iy[inside], ix[inside]), depth[inside])
    near = np.zeros(len(xy), bool)
    near[inside] = depth[inside] <= zbuf[iy[inside], ix[inside]] + DEPTH_SLACK * radius
    return inside & near & (facing > FACING)


def _outward(part) -> np.ndarray:
    """A part's vertex normals (n, 3) float64, turned outwards when most point inwards (open
    parts keep their winding, and the renderer flips the back faces it shows; a vertex splat
    cannot hide the far side of a coarse mesh, the facing test can)."""
    n = part.normals.astype(np.float64)
    p = part.positions.astype(np.float64)
    return -n if np.einsum("ij,ij->i", n, p - p.mean(axis=0)).mean() < 0 else n


def _at(image_u8: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear linear-light colour of an (H, W, 3) uint8 sRGB frame at pixel points (n, 3)."""
    lin = srgb8_to_linear(image_u8)
    img = SourceImage(lin, np.ones(lin.shape[:2], np.float32), None, "frame")
    return sample(img, xy)[:, :3]


def measure(renderer, sphere: np.ndarray, frames: int = 24, size=(192, 192), points: int = 3000,
            pitch: float = 10.0, msaa: int = 1) -> list[StickMeasure]:
    """A turntable of the renderer's first mesh (all parts wearing ``sphere (R, R, 3)``), the
    detail glued at its first frame; the figures of all points, then of those facing it."""
    split = split_sphere(sphere)
    renderer.set_sphere("S", sphere)
    renderer.set_sphere("L", split.lighting)
    mesh = renderer.meshes[0]
    pos = np.concatenate([mesh.centre + p.positions.astype(np.float64) for p in mesh.parts])
    nrm = np.concatenate([_outward(p) for p in mesh.parts])
    pick = np.random.default_rng(0).choice(len(pos), min(points, len(pos)), replace=False)
    pos, nrm = pos[pick], nrm[pick] / np.linalg.norm(nrm[pick], axis=1, keepdims=True)
    camera = OrbitCamera(yaw=0.0, pitch=pitch)
    camera.fit(*renderer.bounds())
    ref = StickView(0.0, pitch)
    ref_z = (nrm @ ref.rotation().T)[:, 2]
    shown = {k: [] for k in ("today", "stuck", "light", "stuck_colour", "today_colour")}
    seen = []
    for k in range(frames):
        camera.yaw = 360.0 * k / frames
        xy, depth = project(pos, camera, size)
        facing = (nrm @ camera.view()[:3, :3].T)[:, 2]
        vis = visible(xy, depth, facing, size, renderer.bounds()[1])
        out = {}
        for name, sph, stick in (("today", "S", None), ("stuck", "S", ref.rotation()),
                                 ("light", "L", None)):
            renderer.assign(None, "*", sph)
            renderer.stick_detail(None, "*", stick)
            renderer.render(camera, size, "plain", msaa=msaa)
            out[name] = _at(renderer.read(), xy)
        renderer.stick_detail(None, "*", None)
        shown["today"].append(out["today"] - out["light"])
        shown["stuck"].append(out["stuck"] - out["light"])
        shown["light"].append(out["light"])
        shown["stuck_colour"].append(out["stuck"])
        shown["today_colour"].append(out["today"])
        seen.append(vis)
    seen_a = np.array(seen)  # (frames, n)
    return [_figures(shown, seen_a, seen_a.sum(axis=0) >= 3, 0.0, frames),
            _figures(shown, seen_a, (seen_a.sum(axis=0) >= 3) & (ref_z > REF_FACING),
                     REF_FACING, frames)]


def _figures(shown: dict, seen_a: np.ndarray, keep: np.ndarray, facing: float,
             frames: int) -> StickMeasure:
    """The StickMeasure of the points ``keep`` (n,) bool; ``seen_a`` (frames, n) bool."""

    def spread(series) -> float:
        a = np.array(series)  # (frames, n, 3)
        stds = []
        for i in np.nonzero(keep)[0]:
            stds.append(a[seen_a[:, i], i].std(axis=0).mean())
        return float(np.mean(stds) * 255.0)

    def follows(series) -> float:
        a, light = np.array(series), np.array(shown["light"])
        xs, ys = [], []
        for i in np.nonzero(keep)[0]:
            f = seen_a[:, i]
            xs.append((a[f, i] - a[f, i].mean(axis=0)).ravel())
            ys.append((light[f, i] - light[f, i].mean(axis=0)).ravel())
        return float(np.corrcoef(np.concatenate(xs), np.concatenate(ys))[0, 1])

    return StickMeasure(facing, int(keep.sum()), frames, spread(shown["today"]), spread(shown["stuck"]),
                        spread(shown["light"]), follows(shown["today_colour"]),
                        follows(shown["stuck_colour"]))
