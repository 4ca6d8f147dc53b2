"""Renders of the shared meshes against small golden images (thresholds, diff on failure).

Approve new references with ``LITSPHERE_APPROVE_GOLDEN=1 .venv/bin/python -m pytest
tests/test_render_golden.py`` (then look at tests/golden/*.png before committing them).
"""

from __future__ import annotations

import pytest
from render_helpers import compare_golden

from litsphere.core.files.images import load_sphere_png
from litsphere.render.camera import OrbitCamera
from litsphere.render.meshio.meshes import load_mesh
from litsphere.render.renderer import SceneRenderer

pytestmark = pytest.mark.gl

CASES = [
    # mesh, matcap, yaw, pitch, lookup, flat, ortho
    ("bunny00", "clay_studio", 0, 0, "plain", False, False),
    ("cow", "jade", 60, 15, "perspective", False, False),
    ("head", "skin", -30, 0, "plain", True, False),
    ("mannequin-devil", "metal_shiny", 20, -80, "perspective", False, False),  # z-up mesh
    ("nefertiti", "toon", 0, 0, "plain", False, True),
]


@pytest.mark.parametrize(("mesh", "matcap", "yaw", "pitch", "lookup", "flat", "ortho"), CASES,
                         ids=[c[0] for c in CASES])
def test_shared_mesh_matches_golden(gl_ctx, test_data, mesh, matcap, yaw, pitch, lookup, flat, ortho):
    r = SceneRenderer(gl_ctx)
    try:
        r.set_meshes([load_mesh(test_data / "meshes" / f"{mesh}.off", flat=flat)])
        r.set_sphere("m", load_sphere_png(test_data / "matcaps" / f"{matcap}.png"))
        r.assign(None, "*", "m")
        cam = OrbitCamera(yaw=yaw, pitch=pitch, ortho=ortho)
        r.render(cam, (128, 128), lookup=lookup, msaa=4, background=(0.2, 0.2, 0.22))
        compare_golden(f"render_{mesh}", r.read())
    finally:
        r.release()


def test_a_changed_render_fails_and_writes_a_diff(tmp_path, monkeypatch):
    import numpy as np
    import render_helpers
    from PIL import Image

    monkeypatch.setattr(render_helpers, "GOLDEN", tmp_path / "golden")
    monkeypatch.setattr(render_helpers, "FAILED", tmp_path / "failed")
    monkeypatch.delenv(render_helpers.APPROVE_ENV, raising=False)
    (tmp_path / "golden").mkdir()
    ref = np.zeros((32, 32, 3), np.uint8)
    Image.fromarray(ref).save(tmp_path / "golden" / "x.png")
    compare_golden("x", ref)  # identical: passes
    changed = ref.copy()
    changed[:8, :8] = 200  # 6% of the pixels
    with pytest.raises(pytest.fail.Exception, match="differ by"):
        compare_golden("x", changed)
    assert {p.name for p in (tmp_path / "failed").iterdir()} == {"x_actual.png", "x_expected.png", "x_diff.png"}
