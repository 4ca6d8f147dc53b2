"""core.detail: lighting + detail gives the lit sphere back; the lighting is the smooth part."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.core.baking.bake import bake_sphere
from litsphere.core.files.colour import linear_to_srgb8
from litsphere.core.files.images import load_sphere_png
from litsphere.core.geometry.spheremap import texel_normals
from litsphere.core.geometry.synthetic import synthetic_sphere, textured_sphere
from litsphere.core.shading.detail import (
    DEFAULT_ORDER,
    basis,
    detail_paths,
    fit_lighting,
    load_split,
    save_split,
    split_sphere,
)
from litsphere.tolerances import TOL


def _codes_off(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.abs(linear_to_srgb8(a).astype(int) - linear_to_srgb8(b).astype(int)).max())


def _through_files(rgb: np.ndarray, tmp_path) -> np.ndarray:
    light_png, detail_png = save_split(tmp_path / "s.png", split_sphere(rgb))
    assert (light_png, detail_png) == detail_paths(tmp_path / "s.png")
    return load_split(light_png, detail_png).recombine()


@pytest.mark.parametrize("name", ["clay_studio", "metal_shiny", "toon", "jade", "check_normal+y"])
def test_real_matcaps_come_back_from_the_two_pngs(test_data, tmp_path, name):
    rgb = load_sphere_png(test_data / "matcaps" / f"{name}.png")
    back = _through_files(rgb, tmp_path)
    assert _codes_off(back, rgb) <= TOL.detail_reconstruction_codes


def test_a_baked_sphere_comes_back_from_the_two_pngs(tmp_path):
    sphere, images = synthetic_sphere(3, 6, resolution=128)
    rgb = bake_sphere(sphere, images).rgb
    back = _through_files(rgb, tmp_path)
    assert _codes_off(back, rgb) <= TOL.detail_reconstruction_codes
    # in memory the sum is exact up to float32
    s = split_sphere(rgb)
    assert np.abs(s.lighting + s.detail - rgb).max() < 1e-6


def test_lighting_is_8bit_exact_and_bounded():
    sphere, images = synthetic_sphere(2, 4, resolution=64)
    s = split_sphere(bake_sphere(sphere, images).rgb)
    from litsphere.core.files.colour import srgb8_to_linear

    assert np.array_equal(srgb8_to_linear(linear_to_srgb8(s.lighting)), s.lighting)
    assert s.lighting.min() >= 0 and s.lighting.max() <= 1
    assert np.abs(s.detail).max() <= 1


def test_a_low_order_lighting_is_recovered_with_no_detail():
    """Known answer: a sphere that *is* a function of order <= 3 of the normal has no detail."""
    n, inside = texel_normals(96)
    rgb = np.stack([0.4 + 0.3 * n[..., 0] * n[..., 1], 0.3 + 0.2 * n[..., 2] ** 3,
                    0.5 - 0.25 * n[..., 1]], axis=-1).astype(np.float32)
    light = fit_lighting(rgb, 3)
    assert np.abs(light - rgb)[inside].max() < 1e-4


def test_basis_spans_order_squared_functions():
    n, inside = texel_normals(64)
    a = basis(n[inside], 5)
    assert a.shape == (int(inside.sum()), 36)
    assert np.linalg.matrix_rank(a) == 36


def score(est, lighting, detail, original, inside) -> tuple[float, float]:
    """(RMS lighting error, /255 of linear light; correlation of the detail with the truth)."""
    err = (est - lighting)[inside]
    corr = np.corrcoef((original - est)[inside].ravel(), detail[inside].ravel())[0, 1]
    return float(np.sqrt((err**2).mean()) * 255.0), float(corr)


def test_the_default_order_separates_known_lighting_and_detail():
    """The measurement behind DEFAULT_ORDER (tools/detail_split_study.py), smaller: the fit of
    the default order recovers the true lighting better than a low order and keeps most of the
    detail in the detail layer."""
    lighting, detail, inside = textured_sphere(128, 1.0, 0.04)
    original = np.clip(lighting + detail, 0.0, 1.0)
    low = score(fit_lighting(original, 2), lighting, detail, original, inside)
    ours = score(fit_lighting(original, DEFAULT_ORDER), lighting, detail, original, inside)
    assert ours[0] < 0.6 * low[0]
    assert ours[1] > 0.85 > low[1]


@pytest.mark.parametrize("bad", [np.zeros((8, 9, 3)), np.full((8, 8, 3), np.nan), np.zeros((8, 8))])
def test_bad_arrays_are_refused(bad):
    with pytest.raises(ValueError):
        split_sphere(bad)


def test_bad_order_is_refused():
    with pytest.raises(ValueError, match="order"):
        fit_lighting(np.zeros((8, 8, 3), np.float32), 99)


def test_mismatched_pngs_are_an_input_error(tmp_path):
    from litsphere.core.files.images import save_png
    from litsphere.errors import InputError

    save_png(tmp_path / "a.png", np.zeros((16, 16, 3), np.float32))
    save_png(tmp_path / "b.png", np.zeros((32, 32, 3), np.float32), bits=16)
    with pytest.raises(InputError, match="b.png"):
        load_split(tmp_path / "a.png", tmp_path / "b.png")
