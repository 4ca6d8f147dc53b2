"""Image files: linear-light loading, 8/16-bit sRGB PNG out, atomic writes, bad files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from litsphere.core.baking.sampling import sample
from litsphere.core.files.images import load_image, load_sphere_png, save_png
from litsphere.errors import InputError
from tests.core_helpers import ramp_image


@pytest.mark.parametrize("bits, tol", [(8, 0.6 / 255), (16, 2e-4)])
def test_png_roundtrip(tmp_path, bits, tol):
    rng = np.random.default_rng(0)
    rgb = rng.random((20, 20, 3)).astype(np.float32)
    path = tmp_path / "x.png"
    save_png(path, rgb, bits=bits)
    back = load_sphere_png(path)
    from litsphere.core.files.colour import linear_to_srgb

    assert np.abs(linear_to_srgb(back) - linear_to_srgb(rgb)).max() < tol
    assert [p.name for p in tmp_path.iterdir()] == ["x.png"]  # no temp file left behind
    if bits == 16:
        assert Image.open(path).mode in ("RGB;16", "I;16", "RGB", "RGBA")  # a real PNG


def test_png_with_alpha_and_16bit_alpha(tmp_path):
    rgb = np.full((4, 4, 3), 0.5, np.float32)
    alpha = np.linspace(0, 1, 16, dtype=np.float32).reshape(4, 4)
    for bits in (8, 16):
        save_png(tmp_path / "a.png", rgb, bits=bits, alpha=alpha)
        img = load_image(tmp_path / "a.png")
        assert np.abs(img.alpha - alpha).max() < 1 / 255 + 1e-6


def test_load_rgba_art(test_data):
    img = load_image(test_data / "art" / "apple.png")
    assert img.size == (533, 533)
    assert img.alpha.min() == 0.0 and img.alpha.max() == 1.0
    assert img.rgb.dtype == np.float32 and 0 <= img.rgb.min() and img.rgb.max() <= 1


def test_grey_and_palette_images(tmp_path):
    Image.fromarray(np.full((3, 3), 128, np.uint8), "L").save(tmp_path / "g.png")
    Image.fromarray(np.zeros((3, 3), np.uint8), "P").save(tmp_path / "p.png")
    g = load_image(tmp_path / "g.png")
    assert g.rgb.shape == (3, 3, 3) and g.rgb[0, 0, 0] == pytest.approx(0.2158605, abs=1e-4)
    assert load_image(tmp_path / "p.png").rgb.shape == (3, 3, 3)


def test_bad_image_files(tmp_path):
    with pytest.raises(InputError, match="not found") as e:
        load_image(tmp_path / "missing.png")
    assert "missing.png" in str(e.value)
    (tmp_path / "bad.png").write_bytes(b"\x89PNG garbage")
    with pytest.raises(InputError, match="cannot read image"):
        load_image(tmp_path / "bad.png")
    with pytest.raises(InputError, match="folder"):
        load_image(tmp_path)
    Image.new("RGB", (4, 3)).save(tmp_path / "wide.png")
    with pytest.raises(InputError, match="square"):
        load_sphere_png(tmp_path / "wide.png")
    with pytest.raises(InputError, match="folder does not exist"):
        save_png(tmp_path / "nope" / "x.png", np.zeros((2, 2, 3)))


def test_bilinear_sampling_known_answers():
    img = ramp_image(8)  # r = (x + 0.5) / 8 at pixel x
    pts = np.array(
        [[0.5, 0.5], [4.0, 4.0], [0.0, 0.0], [8.0, 8.0], [-0.1, 3.0], [3.0, 8.1], [np.nan, 1.0]]
    )
    out = sample(img, pts)
    assert np.allclose(out[0, :2], [1 / 16, 1 / 16])
    assert np.allclose(out[1, :2], [0.5, 0.5])  # between pixels 3 and 4
    assert np.allclose(out[2, :2], [1 / 16, 1 / 16])  # edge clamps to the edge pixel
    assert np.allclose(out[3, :2], [15 / 16, 15 / 16])
    assert np.all(out[4:] == 0)  # out of the image: nothing (alpha 0)
    near = sample(img, pts[:2], "nearest")
    assert np.allclose(near[1, :2], [9 / 16, 9 / 16])


def test_atomic_write_gives_the_permissions_of_a_plain_open(tmp_path):
    """Not the owner-only 0600 of the temporary file: saved projects and PNGs are shareable."""
    import os

    from litsphere.core.files.images import atomic_write_bytes

    plain = tmp_path / "plain.bin"
    plain.write_bytes(b"x")
    target = tmp_path / "atomic.bin"
    atomic_write_bytes(target, b"hello")
    assert target.read_bytes() == b"hello"
    assert os.stat(target).st_mode & 0o777 == os.stat(plain).st_mode & 0o777
    assert not list(tmp_path.glob(".atomic.bin.*"))  # no temporary file left behind
