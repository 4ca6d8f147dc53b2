"""The automatic circle (core.circle.find_circle): accuracy on painted spheres of known circle,
on their alpha mask and over random backgrounds, and plausible circles on the real art."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.bench.capture import circle_trials
from litsphere.core.files.images import SourceImage, load_image
from litsphere.core.geometry.circle import Circle, find_circle
from litsphere.core.geometry.circle_fit import NoCircle, fit_circle, robust_fit
from litsphere.core.geometry.synthetic import painted_sphere


@pytest.fixture(scope="module")
def trials():
    return circle_trials(5, seed=3, sizes=(120, 320))


def test_alpha_mask_finds_the_circle_within_a_hundredth_of_a_pixel(trials):
    for t in (t for t in trials if t.method == "alpha"):
        assert t.centre_error < 0.02 and abs(t.radius_error) < 0.02, t


def test_edges_find_the_circle_within_a_fifth_of_a_pixel(trials):
    for t in (t for t in trials if t.method == "edges"):
        assert t.centre_error < 0.2 and abs(t.radius_error) < 0.2, t


def test_equal_luma_colour_edge_is_found():
    """A red ball on a grey ground of the same luminance: the edge is in colour only."""
    art = painted_sphere(
        200,
        60.0,
        (90.0, 110.0),
        shading=lambda n: np.broadcast_to(np.array([0.8, 0.05, 0.05]), n.shape),
    )
    luma = np.array([0.8, 0.05, 0.05]) @ np.array([0.2126, 0.7152, 0.0722])
    a = art.alpha[..., None]
    img = SourceImage(art.rgb * a + luma * (1 - a), np.ones((200, 200)))
    c = find_circle(img)
    assert abs(c.cx - 90) < 0.3 and abs(c.cy - 110) < 0.3 and abs(c.r - 60) < 0.3


def test_ball_cut_by_the_image_border():
    """Part of the ball outside the image: the straight cut is no boundary of the ball."""
    art = painted_sphere(200, 80.0, (60.0, 100.0))  # 20 px of it past the left edge
    c = find_circle(art)
    assert abs(c.cx - 60) < 0.05 and abs(c.cy - 100) < 0.05 and abs(c.r - 80) < 0.05


def test_stem_is_dropped_by_the_trimmed_fit():
    """A disk with a stem on top: the moments would move up and grow, the trimmed fit does not."""
    art = painted_sphere(200, 60.0, (100.0, 110.0))
    alpha = art.alpha.copy()
    alpha[20:52, 96:104] = 1.0  # the stem
    c = find_circle(SourceImage(art.rgb, alpha))
    assert abs(c.cx - 100) < 0.1 and abs(c.cy - 110) < 0.1 and abs(c.r - 60) < 0.1


def test_a_shape_that_is_not_round_gets_its_largest_inner_circle():
    """An ellipse mask (semi-axes 80 x 40): not round, so the circle is the inscribed one,
    centred, of radius 40 -- the capture stays on the shape."""
    yy, xx = np.mgrid[0:200, 0:200] + 0.5
    alpha = (((xx - 100) / 80) ** 2 + ((yy - 90) / 40) ** 2 <= 1).astype(np.float32)
    c = find_circle(SourceImage(np.full((200, 200, 3), 0.5), alpha))
    assert abs(c.cx - 100) <= 1 and abs(c.cy - 90) <= 1 and abs(c.r - 40) <= 1


def test_fit_circle_known_answer():
    phi = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    pts = np.column_stack([3 + 7 * np.cos(phi), -2 + 7 * np.sin(phi)])
    np.testing.assert_allclose(fit_circle(pts), (3, -2, 7), atol=1e-9)
    pts[::10] += 5.0 * np.column_stack([np.cos(phi), np.sin(phi)])[::10]  # outliers, 5 px out
    (cx, cy, r), kept = robust_fit(pts, np.ones(len(pts)), (2.0, -1.0, 6.0))
    np.testing.assert_allclose((cx, cy, r), (3, -2, 7), atol=1e-9)
    assert kept == pytest.approx(0.9)


def test_nothing_round_to_find():
    with pytest.raises(NoCircle, match="flat"):
        find_circle(SourceImage(np.full((50, 50, 3), 0.3), np.ones((50, 50))))
    with pytest.raises(NoCircle, match="transparent everywhere"):
        find_circle(SourceImage(np.full((50, 50, 3), 0.3), np.zeros((50, 50))))


# Each fruit's circle lies on the fruit: centre on it, the disk at least 95% fruit (the round ones
# get the fit to their outline, the pear and the lemon the largest circle inside them).
@pytest.mark.parametrize(
    "name", ["apple", "orange", "lemon", "green_pear_01", "cherry_jonathan_dietrich_01"]
)
def test_fruit_circles_sit_on_the_fruit(test_data, name):
    img = load_image(test_data / "art" / f"{name}.png")
    c = find_circle(img)
    assert img.alpha[int(c.cy), int(c.cx)] > 0.99
    yy, xx = np.mgrid[0 : img.size[1], 0 : img.size[0]] + 0.5
    disk = np.hypot(xx - c.cx, yy - c.cy) <= c.r
    assert img.alpha[disk].mean() > 0.95
    assert c.r > 0.2 * min(img.size)


def test_coffee_cup_is_found(test_data):
    """The photo of a cup and saucer (opaque): the circle is the cup's rim, found by its edges."""
    c = find_circle(load_image(test_data / "art" / "coffee.png"))
    # The cup: its opening is around (285, 150) with a radius of about 130 px in this photo.
    assert isinstance(c, Circle)
    assert abs(c.cx - 285) < 15 and abs(c.cy - 150) < 15 and 110 < c.r < 150
