"""Issue 2 item 7: accuracy against known answers (analytic painted sphere; self-capture)."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.core import synthetic
from litsphere.core.bake import bake_sphere
from litsphere.core.images import SourceImage, load_sphere_png
from litsphere.core.project import Sphere

DENSITIES = [(2, 6), (3, 9), (4, 12), (6, 18), (8, 24), (12, 36)]


@pytest.mark.parametrize("midpoints", ["half", "projected"])
def test_error_falls_steadily_as_triangles_shrink(midpoints):
    r = 128
    truth, inside = synthetic.analytic_sphere(r)
    errors = []
    for rings, sectors in DENSITIES:
        sph, images = synthetic.synthetic_sphere(
            rings, sectors, resolution=r, art_size=256, midpoints=midpoints
        )
        errors.append(synthetic.disk_error(bake_sphere(sph, images).rgb, truth, inside, rim=0.95))
    rms = np.array([e[0] for e in errors])
    mx = np.array([e[1] for e in errors])
    assert np.all(np.diff(rms) < 0), rms
    assert np.all(np.diff(mx) < 0.5), mx  # max error does not grow either
    assert rms[-1] < 0.25 * rms[0] and rms[-1] < 0.5  # below half an 8-bit step at 12 x 36
    # roughly second order: halving the edge length divides the RMS by 2.5 or more
    assert rms[2] / rms[4] > 2.5, rms


def test_whole_disk_error_falls_too():
    r = 128
    truth, inside = synthetic.analytic_sphere(r)
    e = [
        synthetic.disk_error(
            bake_sphere(*synthetic.synthetic_sphere(a, b, r, 256)).rgb, truth, inside
        )[0]
        for a, b in [(2, 6), (4, 12), (8, 24)]
    ]
    assert e[0] > e[1] > e[2]


def _self_capture(image: SourceImage, rings: int, sectors: int, resolution: int) -> np.ndarray:
    w, h = image.size
    planar, spherical = synthetic.exact_capture(
        synthetic.rings_sectors(rings, sectors),
        w / 2.0,
        (w / 2.0, h / 2.0),
        "lit",
        midpoints="projected",
    )
    return bake_sphere(Sphere(resolution, 0.0, "pull-push", planar, spherical), {"lit": image}).rgb


def test_a_lit_sphere_captured_densely_comes_back_as_itself():
    r = 128
    truth, inside = synthetic.analytic_sphere(r)
    art = SourceImage(truth, np.ones((r, r), np.float32), None, "lit")
    got = _self_capture(art, 12, 48, r)
    rms, mx = synthetic.disk_error(got, truth, inside, rim=0.97)
    assert rms < 0.3 and mx < 3.0, (rms, mx)
    coarse = synthetic.disk_error(_self_capture(art, 3, 12, r), truth, inside, rim=0.97)
    assert coarse[0] > 2 * rms


def test_a_real_matcap_comes_back_as_itself(test_data):
    rgb = load_sphere_png(test_data / "matcaps" / "jade.png")
    r = rgb.shape[0]
    art = SourceImage(rgb, np.ones(rgb.shape[:2], np.float32), None, "lit")
    got = _self_capture(art, 12, 48, r)
    _, inside = synthetic.analytic_sphere(r)
    rms, _ = synthetic.disk_error(got, rgb, inside, rim=0.97)
    assert rms < 1.0, rms
