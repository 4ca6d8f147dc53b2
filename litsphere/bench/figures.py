"""The accuracy figures quoted in the README and docs, measured by one function each.

``tools/figures.py`` prints them; the tests assert bounds just above them, so a drift shows.
Each takes the lit sphere under test as linear-light float32 (R, R, 3) (load PNGs with
``litsphere.core.files.images.load_sphere_png``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from litsphere.bench.metrics import disk_radius
from litsphere.bench.render_knobs import sphere_mesh
from litsphere.core.baking.bake import bake_sphere
from litsphere.core.files.colour import linear_to_srgb8
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry import synthetic
from litsphere.core.projectfile.model import Sphere
from litsphere.render.camera import FIT_MARGIN, OrbitCamera

#: Figures are taken inside this disk radius (the outermost texels are half outside the disk).
INNER_DISK = 0.97


class StepError(NamedTuple):
    """RMS and max |difference| in 8-bit sRGB steps (unrounded) over the inner disk."""

    rms: float
    max: float


class CodeError(NamedTuple):
    """Error in 8-bit sRGB codes over the inner disk."""

    mean: float
    rms: float
    p99: float
    max: float


class AngleError(NamedTuple):
    """Angle between decoded and true normals, degrees."""

    median: float
    p95: float


def _code_error(got: np.ndarray, want: np.ndarray, inside: np.ndarray) -> CodeError:
    err = np.abs(got.astype(np.int32) - want.astype(np.int32))[inside].astype(np.float64)
    return CodeError(float(err.mean()), float(np.sqrt(np.mean(err**2))),
                     float(np.percentile(err, 99)), float(err.max()))


def self_capture(rgb: np.ndarray, rings: int = 12, sectors: int = 48) -> StepError:
    """A lit sphere captured from its own image by rings × sectors triangles whose planar points
    are the normals' own sphere-map positions (midpoints at the projected arc midpoints), baked
    at its own size: how far the bake lands from the image."""
    r = rgb.shape[0]
    art = SourceImage(rgb, np.ones(rgb.shape[:2], np.float32), None, "lit")
    planar, spherical = synthetic.exact_capture(
        synthetic.rings_sectors(rings, sectors), r / 2.0, (r / 2.0, r / 2.0), "lit", midpoints="projected")
    got = bake_sphere(Sphere(r, 0.0, "pull-push", planar, spherical), {"lit": art}).rgb
    inside = disk_radius(r) <= 1.0
    return StepError(*synthetic.disk_error(got, rgb, inside, rim=INNER_DISK))


def identity(renderer, rgb: np.ndarray, subdivisions: int = 6) -> CodeError:
    """An orthographic unit sphere whose disk spans the image, texel for pixel, rendered with
    ``rgb`` (no MSAA): the render against the lit sphere's own codes (the identity of §1)."""
    size = rgb.shape[0]
    mesh = sphere_mesh(subdivisions)
    renderer.set_meshes([mesh])
    renderer.set_sphere("s", rgb)
    renderer.assign(0, "*", "s")
    cam = OrbitCamera(ortho=True, distance_scale=1 / FIT_MARGIN).fit(mesh.centre, mesh.radius)
    renderer.render(cam, (size, size), msaa=1)
    return _code_error(renderer.read(), linear_to_srgb8(rgb), disk_radius(size) < INNER_DISK)


def pixel_rays(camera: OrbitCamera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel view-space ray origins and unit directions, each (H, W, 3) float64.

    Pixel (i, j): column i from the left, row j from the top, through its centre.
    """
    w, h = size
    ndc_x = (np.arange(w) + 0.5) / w * 2 - 1
    ndc_y = 1 - (np.arange(h) + 0.5) / h * 2
    x, y = np.meshgrid(ndc_x, ndc_y)
    if camera.ortho:
        hw, hh = camera.half_extents(w / h)
        origin = np.stack([x * hw, y * hh, np.zeros_like(x)], axis=-1)
        direction = np.broadcast_to([0.0, 0.0, -1.0], origin.shape).copy()
    else:
        tx, ty = camera.tan_half_fovs(w / h)
        direction = np.stack([x * tx, y * ty, -np.ones_like(x)], axis=-1)
        direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
        origin = np.zeros_like(direction)
    return origin, direction


def sphere_view_normals(camera: OrbitCamera, size, centre=(0, 0, 0), radius=1.0):
    """Exact view-space normals of a sphere per pixel: (normals (H, W, 3), hit (H, W) bool)."""
    view = camera.view()
    c = view[:3, :3] @ np.asarray(centre, np.float64) + view[:3, 3]
    o, d = pixel_rays(camera, size)
    oc = o - c
    b = (oc * d).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - radius * radius)
    hit = disc > 0
    t = -b - np.sqrt(np.where(hit, disc, 0))
    p = o + t[..., None] * d
    return (p - c) / radius, hit


def silhouette_pixels(hit: np.ndarray) -> np.ndarray:
    """Pixels inside the mask that touch a pixel outside it (4-neighbours): the silhouette."""
    pad = np.pad(hit, 1, constant_values=False)
    inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    return hit & ~inner


def normal_decode(renderer, rgb: np.ndarray, ortho: bool, size: int = 256) -> AngleError:
    """A unit sphere (yaw 20°, pitch 10°) rendered with a normal-encoding lit sphere (Blender's
    check_normal+y: code/255 = n·½ + ½): the decoded colours against the sphere's exact
    view-space normals, away from the silhouette."""
    renderer.set_meshes([sphere_mesh(5)])
    renderer.set_sphere("n", rgb)
    renderer.assign(0, "*", "n")
    cam = OrbitCamera(yaw=20, pitch=10, ortho=ortho).fit((0, 0, 0), 1.0)
    renderer.render(cam, (size, size), lookup="plain", msaa=1)
    dec = renderer.read().astype(np.float64) / 255 * 2 - 1
    dec /= np.linalg.norm(dec, axis=-1, keepdims=True)
    normals, hit = sphere_view_normals(cam, (size, size))
    inner = hit & ~silhouette_pixels(hit)
    angle = np.degrees(np.arccos(np.clip((dec * normals).sum(-1), -1, 1)))[inner]
    return AngleError(float(np.median(angle)), float(np.percentile(angle, 95)))
