"""EXR MatCaps (core/files/exr.py): Blender's two-pass layout written and read back, single-layer
files, and bad files refused with a message naming them."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

from litsphere.core.files.exr import (
    exr_bytes,
    install_matcap_exr,
    load_exr_passes,
    load_exr_sphere,
    load_matcap_exr,
    save_matcap_exr,
)
from litsphere.core.shading.specular import DiffuseSpecular
from litsphere.errors import InputError
from litsphere.tolerances import TOL


def passes(r=32, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0, 1, (r, r, 3)).astype(np.float32)
    s = rng.uniform(0, 0.5, (r, r, 1)).repeat(3, 2).astype(np.float32)
    return DiffuseSpecular(d, s)


def test_two_passes_round_trip_in_half_float_with_blenders_channel_names(tmp_path):
    p = passes()
    path = save_matcap_exr(tmp_path / "m.exr", p)
    with OpenEXR.File(str(path), header_only=True) as f:
        names = sorted(c.name for c in f.header()["channels"])
    assert names == sorted(f"{layer}.{c}" for layer in ("diffuse", "specular") for c in "RGB")
    with OpenEXR.File(str(path), separate_channels=True) as f:
        assert {v.pixels.dtype for v in f.channels().values()} == {np.dtype(np.float16)}
    d, s = load_matcap_exr(path)
    assert np.allclose(d, p.diffuse, rtol=TOL.exr_half, atol=1e-4)
    assert np.allclose(s, p.specular, rtol=TOL.exr_half, atol=1e-4)
    # row 0 is the top, as in a PNG: a marked top-left texel stays there
    q = passes()
    q.diffuse[0, 0] = (1.0, 0.0, 0.0)
    d, _ = load_matcap_exr(save_matcap_exr(tmp_path / "mark.exr", q))
    assert np.allclose(d[0, 0], (1, 0, 0), atol=1e-3)
    assert np.allclose(load_exr_sphere(path), np.clip(p.diffuse + p.specular, 0, 1), atol=2e-3)


def write_raw(path, channels):
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))
    return path


def test_single_layer_exr_is_all_diffuse(tmp_path):
    a = np.linspace(0, 1, 16 * 16).reshape(16, 16).astype(np.float32)
    path = write_raw(tmp_path / "one.exr", {"R": a, "G": a * 0.5, "B": a * 0.25, "A": a})
    assert list(load_exr_passes(path)) == [""]
    d, s = load_matcap_exr(path)
    assert s is None and np.allclose(d[..., 1], a * 0.5)


def test_negative_pixels_are_clipped_and_hdr_kept_in_the_passes(tmp_path):
    a = np.full((8, 8), -0.5, np.float32)
    b = np.full((8, 8), 3.0, np.float32)
    path = write_raw(tmp_path / "hdr.exr", {"diffuse.R": a, "diffuse.G": b, "diffuse.B": b,
                                             "specular.R": b, "specular.G": b, "specular.B": b})
    d, s = load_matcap_exr(path)
    assert d[..., 0].min() == 0.0 and d[..., 1].max() == 3.0
    assert load_exr_sphere(path).max() == 1.0


@pytest.mark.parametrize("kind", ["missing", "folder", "garbage", "truncated", "nonsquare",
                                  "nan", "nocolour"])
def test_bad_files_are_refused_naming_them(tmp_path, kind):
    path = tmp_path / f"{kind}.exr"
    a = np.ones((8, 8), np.float32)
    if kind == "folder":
        path.mkdir()
    elif kind == "garbage":
        path.write_bytes(b"not an exr at all" * 10)
    elif kind == "truncated":
        data = exr_bytes({"diffuse": passes(64).diffuse, "specular": passes(64).specular})
        path.write_bytes(data[: len(data) // 2])
    elif kind == "nonsquare":
        write_raw(path, {"R": np.ones((8, 16), np.float32), "G": np.ones((8, 16), np.float32),
                         "B": np.ones((8, 16), np.float32)})
    elif kind == "nan":
        bad = a.copy()
        bad[3, 3] = np.nan
        write_raw(path, {"R": bad, "G": a, "B": a})
    elif kind == "nocolour":
        write_raw(path, {"Z": a})
    with pytest.raises(InputError) as info:
        load_matcap_exr(path)
    assert str(path.name) in str(info.value)


def test_passes_must_match(tmp_path):
    with pytest.raises(ValueError, match="specular"):
        exr_bytes({"diffuse": np.zeros((8, 8, 3)), "specular": np.zeros((4, 4, 3))})
    with pytest.raises(ValueError, match="NaN"):
        exr_bytes({"diffuse": np.full((4, 4, 3), np.nan)})


def test_install_into_blenders_matcap_folder(tmp_path):
    home = tmp_path / "home"
    (home / ".config" / "blender" / "4.5").mkdir(parents=True)
    config, path = install_matcap_exr(passes(), "../evil/name", system="Linux", home=home,
                                      env={})
    assert path.parent == config.matcap_folder and path.suffix == ".exr"
    assert path.parent.is_relative_to(home)
    assert load_matcap_exr(path)[1] is not None


def test_an_exr_is_a_source_image_and_imports_as_a_matcap(tmp_path):
    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.files.images import load_image
    from litsphere.core.geometry.matcap import import_matcap

    p = passes(64)
    path = save_matcap_exr(tmp_path / "m.exr", p)
    src = load_image(path, "m")
    assert src.size == (64, 64) and src.opaque
    assert np.allclose(src.rgb, np.clip(p.diffuse + p.specular, 0, 1), atol=2e-3)
    imp = import_matcap(path)
    assert imp.sphere.resolution == 64 and imp.image.path == path.resolve()
    baked = bake_sphere(imp.sphere, {imp.key: imp.source}).rgb
    assert baked.shape == (64, 64, 3) and np.isfinite(baked).all()
