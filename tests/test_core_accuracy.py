"""Issue 2 item 7: accuracy against known answers (analytic painted sphere; self-capture)."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.bench import figures
from litsphere.core.baking.bake import bake_sphere
from litsphere.core.files.images import load_sphere_png
from litsphere.core.geometry import synthetic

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


def test_a_lit_sphere_captured_densely_comes_back_as_itself():
    """tools/figures.py: RMS 0.11, max 0.86 steps at 12×48; 1.7 at 3×12."""
    truth, _ = synthetic.analytic_sphere(128)
    fine = figures.self_capture(truth, 12, 48)
    assert fine.rms < 0.13 and fine.max < 1.0, fine
    coarse = figures.self_capture(truth, 3, 12)
    assert coarse.rms > 10 * fine.rms


def test_a_real_matcap_comes_back_as_itself(test_data):
    """tools/figures.py: RMS 0.22 steps for Blender's jade at 512², 12×48."""
    err = figures.self_capture(load_sphere_png(test_data / "matcaps" / "jade.png"), 12, 48)
    assert err.rms < 0.25, err
