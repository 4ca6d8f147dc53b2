"""The diffuse/specular split (core/shading/specular.py) and the turned light (core/shading/light.py), against
spheres painted as Lambert + ambient + a white Blinn-Phong lobe and captured like any art."""

import numpy as np
import pytest

from litsphere.bench.split import CASES, LobeCase, capture_case, code_rms, disk_select, pass_rms
from litsphere.core.geometry.spheremap import texel_normals
from litsphere.core.shading.light import light_rotation, shortest_rotation, turn_light
from litsphere.core.shading.specular import evaluate, split_specular
from litsphere.tolerances import TOL

RES = 128


@pytest.fixture(scope="module")
def baked():
    return {c.name: capture_case(c, RES, 2 * RES) for c in CASES}


def _sel(r=RES):
    n, inside = texel_normals(r)
    return n, inside & disk_select(r)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_split_adds_up_and_matches_the_painted_terms(case, baked):
    rgb = baked[case.name]
    split = split_specular(rgb)
    assert np.allclose(split.diffuse + split.specular, np.clip(rgb, 0, None), rtol=0, atol=1e-6)
    assert split.specular.min() >= 0.0 and split.diffuse.min() >= 0.0
    assert np.array_equal(split.specular[..., 0], split.specular[..., 2])  # grey
    n, sel = _sel()
    assert pass_rms(split.diffuse, case.diffuse(n), sel) < TOL.split_diffuse_rms
    assert pass_rms(split.specular, case.specular(n), sel) < TOL.split_specular_rms


def test_grey_art_falls_back_to_the_sh_fit():
    case = LobeCase("grey", (-0.4, 0.5, 0.77), (0.5, 0.5, 0.5), (0.05, 0.05, 0.05), 0.35, 60.0)
    rgb = capture_case(case, RES, 2 * RES)
    n, sel = _sel()
    for method, bound in (("auto", TOL.split_specular_rms), ("sh", TOL.split_specular_rms)):
        split = split_specular(rgb, method=method)
        assert pass_rms(split.specular, case.specular(n), sel) < bound, method
    # the dichromatic fit alone cannot tell grey shading from a grey lobe: a worse answer
    chroma = split_specular(rgb, method="chroma")
    assert pass_rms(chroma.specular, case.specular(n), sel) > pass_rms(
        split_specular(rgb).specular, case.specular(n), sel)


def test_no_highlight_no_specular():
    case = LobeCase("matte", (0.3, 0.4, 0.86), (0.6, 0.3, 0.2), (0.04, 0.04, 0.06), 0.0, 1.0)
    split = split_specular(capture_case(case, RES, 2 * RES))
    _, sel = _sel()
    assert float(split.specular[sel].mean()) < 1.0 / 255.0


def test_bad_input_is_refused():
    rgb = np.zeros((8, 8, 3), np.float32)
    with pytest.raises(ValueError, match="order"):
        split_specular(rgb, order=99)
    with pytest.raises(ValueError, match="iterations"):
        split_specular(rgb, iterations=-1)
    with pytest.raises(ValueError, match="method"):
        split_specular(rgb, method="magic")
    bad = rgb.copy()
    bad[2, 2, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        split_specular(bad)
    with pytest.raises(ValueError, match="shape"):
        split_specular(np.zeros((8, 9, 3)))


def test_light_rotation_conventions():
    z = np.array([0.0, 0.0, 1.0])
    assert np.allclose(light_rotation(90, 0) @ z, [1, 0, 0])
    assert np.allclose(light_rotation(0, 90) @ z, [0, 1, 0])
    r = light_rotation(37.0, -21.0)
    assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
    for bad in (float("nan"), 1e9, True):
        with pytest.raises(ValueError, match="yaw"):
            light_rotation(bad, 0.0)
    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b = rng.normal(size=(2, 3))
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        q = shortest_rotation(a, b)
        assert np.allclose(q @ a, b) and np.allclose(q @ q.T, np.eye(3))
    assert np.allclose(shortest_rotation(z, -z) @ z, -z)


def test_the_diffuse_turns_through_its_fit_past_the_rim(baked):
    split = split_specular(baked[CASES[0].name])
    turned = turn_light(split, 50.0, -10.0)
    n, inside = texel_normals(RES)
    m = n @ light_rotation(50.0, -10.0)
    back = inside & (m[..., 2] < 0.0)  # normals turned past the rim: the fit's values
    assert back.sum() > 100
    want = np.clip(evaluate(split.coef, split.order, m[back]), 0, None)
    assert np.allclose(turned.diffuse[back], want, atol=1e-5)
    # where the turned normal is seen, it is the pass's own texel there (bilinear)
    r, c = RES // 2, RES // 2 - 10
    j, i = np.round((0.5 - 0.5 * m[r, c, 1]) * RES - 0.5), np.round((0.5 + 0.5 * m[r, c, 0]) * RES - 0.5)
    assert np.allclose(turned.diffuse[r, c], split.diffuse[int(j), int(i)], atol=0.02)
    assert turn_light(split, 0, 0) is split  # as captured


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_turned_light_against_the_painted_truth(case, baked):
    rgb = baked[case.name]
    split = split_specular(rgb)
    n, sel = _sel()
    for angle, bound in ((0, TOL.light_rms_0), (30, TOL.light_rms_30), (60, TOL.light_rms_60)):
        for yaw, pitch in ((angle, 0.0), (0.0, -angle)):
            got = turn_light(split, yaw, pitch).combined()
            rms = code_rms(got, case.turned(yaw, pitch).shading(n), sel)
            assert rms < bound, (yaw, pitch, rms)
    # the highlight moves with the half vector: its peak lands where the truth's is
    t = turn_light(split, 30.0, 0.0)
    truth = case.turned(30.0, 0.0).specular(n)[..., 0] * sel
    got = t.specular[..., 0] * sel
    assert np.unravel_index(np.argmax(got), got.shape) == pytest.approx(
        np.unravel_index(np.argmax(truth), truth.shape), abs=3)


@pytest.mark.parametrize("seed", range(4))
def test_other_painted_spheres_colours_and_angles(seed):
    """Seeded random cases: light anywhere in front, albedo and ambient of any colour, exponent
    8-300, the light turned by up to 45 deg in yaw and pitch at once."""
    rng = np.random.default_rng(100 + seed)
    light = rng.normal(size=3)
    light[2] = abs(light[2]) + 0.3
    case = LobeCase(f"random {seed}", tuple(light / np.linalg.norm(light)),
                    tuple(rng.uniform(0.1, 0.6, 3)), tuple(rng.uniform(0.0, 0.08, 3)),
                    float(rng.uniform(0.1, 0.35)), float(np.exp(rng.uniform(np.log(8), np.log(300)))))
    split = split_specular(capture_case(case, RES, 2 * RES))
    n, sel = _sel()
    assert pass_rms(split.diffuse, case.diffuse(n), sel) < TOL.split_diffuse_rms
    assert pass_rms(split.specular, case.specular(n), sel) < TOL.split_specular_rms
    yaw, pitch = rng.uniform(-45, 45, 2)
    got = turn_light(split, yaw, pitch).combined()
    assert code_rms(got, case.turned(yaw, pitch).shading(n), sel) < TOL.light_rms_60
