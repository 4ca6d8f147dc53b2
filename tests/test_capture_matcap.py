"""MatCap import (core.matcap): an existing MatCap as a source with a circle capture fitted to
its disk; the round trip import -> bake at its own size -> compare, over every test MatCap."""

from __future__ import annotations

import statistics

import numpy as np
import pytest
from PIL import Image

from litsphere.bench.capture import matcap_round_trip
from litsphere.core.geometry.circle import Circle
from litsphere.core.geometry.matcap import import_matcap
from litsphere.core.projectfile.project import Project
from litsphere.errors import InputError


@pytest.fixture(scope="module")
def round_trips(test_data):
    return {p.stem: matcap_round_trip(p) for p in sorted((test_data / "matcaps").glob("*.png"))}


def test_round_trip_median_is_within_the_aim(round_trips):
    """Every test MatCap (the Blender/ZBrush/three.js layout) at the default density: median RMS
    at most 1.5 (8-bit) on the inner 95% of the disk; the smooth ones are all under 1.5."""
    assert len(round_trips) == 8
    rms = {k: v.rms for k, v in round_trips.items()}
    assert statistics.median(rms.values()) <= 1.5, rms
    for smooth in ("basic_1", "check_normal+y", "clay_studio", "jade", "skin"):
        assert rms[smooth] < 1.5, (smooth, rms[smooth])
    # The sharp ones (hard toon bands, mirror-like reflections) are the worst, but bounded.
    assert max(rms.values()) < 8.0
    assert max(rms, key=rms.get) in ("toon", "metal_shiny", "ceramic_lightbulb")


def test_sharp_matcaps_need_denser_rings(test_data):
    """Doubling rings and sectors cuts the error of a sharp MatCap by more than 2x: what
    toon and metal_shiny need is density (16 x 64: about 1.3 and 0.5)."""
    for name in ("toon", "metal_shiny"):
        coarse = matcap_round_trip(test_data / "matcaps" / f"{name}.png", 6, 24)
        fine = matcap_round_trip(test_data / "matcaps" / f"{name}.png", 12, 48)
        assert fine.rms < coarse.rms / 2, (name, coarse.rms, fine.rms)


def test_import_gives_an_editable_capture_the_project_can_hold(test_data, tmp_path):
    m = import_matcap(test_data / "matcaps" / "skin.png", key="skin_src", rings=3, sectors=8)
    assert m.circle == Circle(256.0, 256.0, 256.0)
    assert m.sphere.name == "skin" and m.sphere.resolution == 512
    assert len(m.sphere.planar) == len(m.sphere.spherical) == 8 * 5
    assert {p.image for p in m.sphere.planar} == {"skin_src"}
    project = Project(images={m.key: m.image}, spheres={m.sphere.name: m.sphere})
    path = project.save(tmp_path / "p.litsphere.json")
    again = Project.load(path)
    assert (
        again.resolve(again.images["skin_src"].path).resolve()
        == (test_data / "matcaps" / "skin.png").resolve()
    )
    rgb = again.bake("skin")
    assert rgb.shape == (512, 512, 3)
    # The centre texel is the MatCap's centre pixel.
    np.testing.assert_allclose(rgb[256, 256], m.source.rgb[256, 256], atol=2e-3)


def test_non_square_and_bad_matcaps(tmp_path):
    wide = tmp_path / "wide.png"
    Image.fromarray(np.full((64, 100, 3), 128, np.uint8)).save(wide)
    m = import_matcap(wide)
    assert m.circle == Circle(50.0, 32.0, 32.0) and m.sphere.resolution == 64
    tiny = tmp_path / "tiny.png"
    Image.fromarray(np.full((8, 8, 3), 128, np.uint8)).save(tiny)
    with pytest.raises(InputError, match="at least 16 pixels"):
        import_matcap(tiny)
    bad = tmp_path / "bad.png"
    bad.write_text("not an image")
    with pytest.raises(InputError, match="cannot read image"):
        import_matcap(bad)
    with pytest.raises(InputError, match="not found"):
        import_matcap(tmp_path / "missing.png")
