"""The raster's sampler hook (``rasterize_many(..., sampler=)``, ``bake_sphere(..., sampler=)``):
the core's own sample handed in through it bakes the default bake's bits, on one source image
or several, with sub-samples, both filters and the sRGB knob."""

from __future__ import annotations

import numpy as np
import pytest
from test_core_kernels import two_images_sphere

from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.raster_sample import Samples
from litsphere.core.baking.sampling import sample_planes
from litsphere.core.geometry import synthetic


def core_sample(filter: str, seen: list[Samples]):
    def sampler(image, samples: Samples) -> np.ndarray:
        seen.append(samples)
        return sample_planes(image, samples.x, samples.y, filter)

    return sampler


def one_image_sphere(resolution: int):
    return synthetic.synthetic_sphere(3, 8, resolution, 128)


@pytest.mark.parametrize(
    "knobs", [{}, {"supersample": 2}, {"filter": "nearest", "colour": "srgb", "blur": 1.5}]
)
@pytest.mark.parametrize("make", [one_image_sphere, two_images_sphere])
def test_the_core_sample_through_the_hook_bakes_the_default_bits(make, knobs):
    sphere, images = make(96)
    st = BakeSettings(resolution=96, **knobs)
    seen: list[Samples] = []
    want = bake_sphere(sphere, images, st)
    got = bake_sphere(sphere, images, st, sampler=core_sample(st.filter, seen))
    assert np.array_equal(got.rgb, want.rgb) and np.array_equal(got.coverage, want.coverage)
    # it was called, per image, with what the Samples say
    assert len(seen) >= len({p.image for p in sphere.planar})
    for s in seen:
        m = len(s.x)
        assert all(len(a) == m for a in (s.y, s.disk_x, s.disk_y, s.piece))
        assert s.spacing == pytest.approx(2.0 / (96 * st.supersample))
        assert np.all(s.disk_x**2 + s.disk_y**2 <= 1.0)
        assert s.homographies.shape[1:] == (3, 3) and s.piece.max() < len(s.homographies)

