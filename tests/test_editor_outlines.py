"""A dense circle capture's outlines are rasterised once and shown as one image while nothing
changes (editor.outlines; issue 21, item 4): the idle frame's work no longer grows with the
triangle count."""

from __future__ import annotations

import numpy as np
import pytest
from editor_helpers import copy_demo, frames, run_editor

from litsphere.core.geometry.circle import Circle
from litsphere.core.projectfile.project import Project
from litsphere.editor.state import captures
from litsphere.editor.windows.outlines import raster


def test_raster_draws_antialiased_lines_where_they_are():
    img = raster([[[10.0, 5.0], [30.0, 5.0]], np.array([[40.0, 2.0], [40.0, 18.0]])],
                 (0, 0), (50, 20), (255, 255, 255, 110))
    assert img.shape == (20, 50, 4) and img.dtype == np.uint8
    alpha = img[..., 3]
    assert alpha[5, 12:29].min() >= 100 and alpha[5, 12:29].max() <= 110  # on the line
    assert alpha[8:, :35].max() == 0 and alpha[:3, :35].max() == 0  # nothing off it
    assert alpha[4:17, 40].min() >= 100  # the vertical one
    assert (img[..., :3] == 255).all()


def test_raster_is_relative_to_the_canvas_origin():
    a = raster([[[110.0, 205.0], [130.0, 205.0]]], (100, 200), (40, 10), (255, 0, 0, 255))
    b = raster([[[10.0, 5.0], [30.0, 5.0]]], (0, 0), (40, 10), (255, 0, 0, 255))
    assert np.array_equal(a, b)


@pytest.mark.gui
def test_idle_frames_with_a_dense_capture_selected_do_not_redraw_its_outlines(display, tmp_path,
                                                                              monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))
    out = {}

    def body(ctx, app):
        st = app.state
        st.image_name = "apple"
        captures.capture(st, Circle(248.0, 298.0, 160.0), rings=13, sectors=16)  # 400
        frames(ctx, 6)
        st.select_planar(st.sphere.planar[-5].id)
        frames(ctx, 3)
        layers = {c: app.outline_layer(c) for c in ("hemisphere", "art")}
        before = {c: layer.made for c, layer in layers.items()}
        frames(ctx, 20)
        out["idle"] = {c: layer.made - before[c] for c, layer in layers.items()}
        st.select_planar(st.sphere.planar[-40].id)  # another selection: drawn again, once
        frames(ctx, 5)
        out["reselect"] = {c: layer.made - before[c] for c, layer in layers.items()}
        out["triangles"] = len(st.sphere.spherical)

    run_editor(Project.load(copy_demo(tmp_path, resolution=64)), body, size=(1366, 768))
    assert out["triangles"] >= 400
    assert out["idle"] == {"hemisphere": 0, "art": 0}
    assert out["reselect"] == {"hemisphere": 1, "art": 1}


def test_the_outline_texture_covers_the_lines_bounds_only():
    """Software GL blends every pixel of the image each frame: the layer is as big as what it
    shows (a pixel of margin), clipped to the canvas; nothing drawn, no image."""
    from litsphere.editor.windows.outlines import bounds

    canvas = (100, 50, 400, 300)
    lines = [np.array([[150.2, 80.0], [180.0, 90.7]]), np.array([[160.0, 120.4], [170.0, 60.0]])]
    assert bounds(lines, canvas) == (149, 59, 33, 64)
    assert bounds([np.array([[0.0, 0.0], [1000.0, 1000.0]])], canvas) == canvas  # clipped
    assert bounds([np.array([[10.0, 10.0], [20.0, 20.0]])], canvas) is None  # outside it
    assert bounds([np.array([[150.0, 80.0]]), np.array([[np.nan, 1.0], [2.0, 3.0]])],
                  canvas) is None  # a single point, a line with a NaN: nothing drawn
