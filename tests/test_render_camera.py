"""OrbitCamera against the closed forms of conventions §2 (pure numpy, no GL)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from litsphere.render.camera import FIT_MARGIN, OrbitCamera

C = np.array([1.0, -2.0, 3.0])
R = 2.5


def to_ndc(cam: OrbitCamera, aspect: float, points: np.ndarray) -> np.ndarray:
    p = np.c_[points, np.ones(len(points))] @ (cam.projection(aspect) @ cam.view()).T
    return p[:, :3] / p[:, 3:]


def sphere_points(n: int = 4000, seed: int = 0) -> np.ndarray:
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return C + R * v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize(
    ("yaw", "pitch", "direction"),
    [(0, 0, (0, 0, 1)), (90, 0, (1, 0, 0)), (180, 0, (0, 0, -1)), (0, 90, (0, 1, 0)), (-90, 0, (-1, 0, 0))],
)
def test_eye_position_and_distance(yaw, pitch, direction):
    cam = OrbitCamera(yaw=yaw, pitch=pitch).fit(C, R)
    d = FIT_MARGIN * R / math.sin(math.radians(15.0))
    np.testing.assert_allclose(cam.eye(), C + d * np.array(direction), atol=1e-12)
    # The centre lies straight ahead, at distance d.
    np.testing.assert_allclose(cam.view() @ np.r_[C, 1.0], [0, 0, -d, 1], atol=1e-9)


def test_up_is_model_y_at_zero_pitch():
    cam = OrbitCamera(yaw=37.0).fit(C, R)
    v = cam.view()
    up_in_view = v[:3, :3] @ np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(up_in_view, [0, 1, 0], atol=1e-12)


@given(st.floats(-720, 720), st.floats(-90, 90))
def test_view_is_rigid_and_right_handed(yaw, pitch):
    rot = OrbitCamera(yaw=yaw, pitch=pitch).fit(C, R).view()[:3, :3]
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)


@pytest.mark.parametrize("aspect", [1.0, 16 / 9, 0.5])
@pytest.mark.parametrize("fov", [20.0, 30.0, 60.0])
def test_perspective_bounding_sphere_fits_shorter_side_with_margin(aspect, fov):
    cam = OrbitCamera(yaw=25, pitch=-10, fov=fov).fit(C, R)
    ndc = to_ndc(cam, aspect, sphere_points())
    short = 1 if aspect >= 1 else 0
    # The sphere subtends asin(r / d) = asin(sin(fov/2) / 1.05) around the axis.
    half = math.radians(fov) / 2
    expected = math.tan(math.asin(math.sin(half) / FIT_MARGIN)) / math.tan(half)
    assert np.abs(ndc[:, short]).max() == pytest.approx(expected, rel=2e-3)
    assert np.abs(ndc[:, short]).max() < 1.0
    assert np.all(np.abs(ndc[:, 2]) < 1.0)  # within the clip planes


@pytest.mark.parametrize("aspect", [1.0, 2.0, 0.5])
def test_ortho_shorter_side_spans_2_105_r(aspect):
    cam = OrbitCamera(yaw=-40, pitch=30, ortho=True).fit(C, R)
    ndc = to_ndc(cam, aspect, sphere_points())
    short, long_ = (1, 0) if aspect >= 1 else (0, 1)
    assert np.abs(ndc[:, short]).max() == pytest.approx(1 / FIT_MARGIN, rel=2e-3)
    assert np.abs(ndc[:, long_]).max() == pytest.approx(1 / FIT_MARGIN / max(aspect, 1 / aspect), rel=2e-3)
    assert np.all(np.abs(ndc[:, 2]) < 1.0)


def test_zoom_and_pan():
    base = OrbitCamera().fit(C, R)
    near = OrbitCamera(distance_scale=0.5).fit(C, R)
    assert near.distance() == pytest.approx(base.distance() * 0.5)
    panned = OrbitCamera(pan=(0.5, 0.0)).fit(C, R)
    # The look-at point moved right by half a radius: the centre now appears left of the axis.
    c_view = panned.view() @ np.r_[C, 1.0]
    assert c_view[0] == pytest.approx(-0.5 * R)


def test_pole_is_continuous():
    a = OrbitCamera(yaw=30, pitch=90).fit(C, R).view()
    b = OrbitCamera(yaw=30, pitch=89.999).fit(C, R).view()
    np.testing.assert_allclose(a[:3, :3], b[:3, :3], atol=1e-4)


def test_bad_arguments():
    with pytest.raises(ValueError, match="fit"):
        OrbitCamera().view()
    with pytest.raises(ValueError, match="radius"):
        OrbitCamera().fit(C, 0.0)
    with pytest.raises(ValueError, match="centre"):
        OrbitCamera().fit([0, np.nan, 0], 1.0)
    with pytest.raises(ValueError, match="fov"):
        OrbitCamera(fov=180).fit(C, R).projection(1.0)
    with pytest.raises(ValueError, match="aspect"):
        OrbitCamera().fit(C, R).projection(0.0)
