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

from litsphere.bench.figures import pixel_rays, silhouette_pixels, sphere_view_normals  # noqa: F401 (re-exported)
from litsphere.render.meshio.meshes import Mesh, build_mesh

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
