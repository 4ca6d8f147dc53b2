"""Helpers of the renderer tests: test meshes and lit spheres, analytic sphere normals, golden images.

Golden images: ``compare_golden(name, image)`` compares with ``tests/golden/<name>.png``; on a
failure it writes ``tests/_failed/<name>_{actual,expected,diff}.png``. Set
``LITSPHERE_APPROVE_GOLDEN=1`` to (re)write the references instead (then look at them and commit).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image

from litsphere.render.camera import OrbitCamera
from litsphere.render.meshes import Mesh, build_mesh

TESTS = Path(__file__).resolve().parent
GOLDEN = TESTS / "golden"
FAILED = TESTS / "_failed"
APPROVE_ENV = "LITSPHERE_APPROVE_GOLDEN"


def icosphere_mesh(subdivisions: int = 5, radius: float = 1.0, offset=(0.0, 0.0, 0.0)) -> Mesh:
    """A tessellated sphere as a one-part :class:`Mesh` (trimesh's icosphere)."""
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    v = np.asarray(s.vertices, dtype=np.float64) + np.asarray(offset, dtype=np.float64)
    return build_mesh([("sphere", v, np.asarray(s.faces), None)])


def normal_matcap(resolution: int = 256) -> np.ndarray:
    """A lit sphere whose colour encodes the normal: linear rgb = n * 0.5 + 0.5 (R, R, 3).

    Outside the disk the rim normal is extended outwards (conventions §1 fill).
    """
    c = (np.arange(resolution) + 0.5) / resolution
    x = 2 * c[None, :] - 1
    y = 1 - 2 * c[:, None]
    x, y = np.broadcast_arrays(x, y)
    rr = np.hypot(x, y)
    scale = np.where(rr > 1, 1 / np.maximum(rr, 1e-12), 1.0)
    x, y = x * scale, y * scale
    z = np.sqrt(np.clip(1 - x * x - y * y, 0, 1))
    return (np.stack([x, y, z], axis=-1) * 0.5 + 0.5).astype(np.float32)


def uniform_matcap(rgb, resolution: int = 16) -> np.ndarray:
    """A lit sphere of one linear colour (R, R, 3)."""
    return np.broadcast_to(np.asarray(rgb, np.float32), (resolution, resolution, 3)).copy()


def pixel_rays(camera: OrbitCamera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel view-space ray origins and unit directions, each (H, W, 3) float64.

    Pixel (i, j): column i from the left, row j from the top, through its centre.
    """
    w, h = size
    ndc_x = (np.arange(w) + 0.5) / w * 2 - 1
    ndc_y = 1 - (np.arange(h) + 0.5) / h * 2
    X, Y = np.meshgrid(ndc_x, ndc_y)
    if camera.ortho:
        hw, hh = camera.half_extents(w / h)
        origin = np.stack([X * hw, Y * hh, np.zeros_like(X)], axis=-1)
        direction = np.broadcast_to([0.0, 0.0, -1.0], origin.shape).copy()
    else:
        tx, ty = camera.tan_half_fovs(w / h)
        direction = np.stack([X * tx, Y * ty, -np.ones_like(X)], axis=-1)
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
    n = (p - c) / radius
    return n, hit


def silhouette_pixels(hit: np.ndarray) -> np.ndarray:
    """Pixels inside the mask that touch a pixel outside it (4-neighbours): the silhouette."""
    pad = np.pad(hit, 1, constant_values=False)
    inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    return hit & ~inner


def compare_golden(
    name: str,
    image: np.ndarray,
    *,
    px_threshold: int = 24,
    max_bad_fraction: float = 0.004,
    max_mean: float = 1.5,
) -> None:
    """Compare ``image (H, W, 3) uint8`` with the reference ``tests/golden/<name>.png``.

    Fails when more than ``max_bad_fraction`` of the pixels differ by more than ``px_threshold``
    levels in any channel, or the mean absolute difference exceeds ``max_mean`` levels. Writes
    actual/expected/diff images to ``tests/_failed/`` on failure.
    """
    import pytest

    ref_path = GOLDEN / f"{name}.png"
    if os.environ.get(APPROVE_ENV) == "1":
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(image).save(ref_path, optimize=True)
        return
    if not ref_path.is_file():
        pytest.fail(f"no golden image {ref_path}; run with {APPROVE_ENV}=1 to create it", pytrace=False)
    ref = np.asarray(Image.open(ref_path).convert("RGB"))
    problems = []
    if ref.shape != image.shape:
        problems.append(f"shape {image.shape} != reference {ref.shape}")
    else:
        diff = np.abs(ref.astype(np.int16) - image.astype(np.int16))
        bad = (diff.max(axis=2) > px_threshold).mean()
        mean = diff.mean()
        if bad > max_bad_fraction:
            problems.append(f"{bad:.2%} of pixels differ by > {px_threshold} (allowed {max_bad_fraction:.2%})")
        if mean > max_mean:
            problems.append(f"mean difference {mean:.2f} levels (allowed {max_mean})")
    if problems:
        FAILED.mkdir(exist_ok=True)
        Image.fromarray(image).save(FAILED / f"{name}_actual.png")
        Image.fromarray(ref).save(FAILED / f"{name}_expected.png")
        if ref.shape == image.shape:
            amp = np.clip(np.abs(ref.astype(np.int16) - image.astype(np.int16)) * 4, 0, 255)
            Image.fromarray(amp.astype(np.uint8)).save(FAILED / f"{name}_diff.png")
        pytest.fail(f"golden {name}: " + "; ".join(problems) + f" (images in {FAILED})", pytrace=False)
