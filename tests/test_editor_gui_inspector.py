"""Every control of the Inspector, moved like a person moves it (ImGui Test Engine under Xvfb):
each one that sets what a bake reads changes the Hemisphere's pixels (issue 19, item 2; the soft
seams slider did not: the editor's hand-listed bake key missed ``seam_width``); each one that
cannot change them says why, and is checked to leave them as they were."""

from __future__ import annotations

import numpy as np
import pytest
from editor_helpers import copy_demo, frames, run_editor

from litsphere.core.projectfile import bake_key, schema
from litsphere.core.projectfile.project import Project
from litsphere.editor.windows import inspector

pytestmark = pytest.mark.gui

SPHERE = "stems"  # a circle capture on a swatch: every section of the Inspector shows
#: Controls that set a bake knob of the editor's view, not a field of the file: the editor's
#: BakeKey holds them beside the sphere's key (``BakeKey.knobs``).
KNOBS = {"Supersampling"}


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.setenv("LITSPHERE_FILE_DIALOG", "builtin")


def _shown(ctx, app) -> np.ndarray:
    """The Hemisphere's image once the bakes are in (a released slider bakes in a worker)."""
    frames(ctx, 2)
    for _ in range(300):
        if not app.baking.busy and app.state.drag is None:
            break
        frames(ctx, 1)
    frames(ctx, 3)
    return np.array(app.baking.rgb(app.state.sphere_name), copy=True)


def _differs(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape != b.shape or float(np.abs(a - b).max()) > 1e-4


def _moves(app):
    """(control, how to move it, whether it can change the Hemisphere's pixels, why not)."""
    st = app.state
    p = st.planar.points
    s = st.spherical.normals
    other_image = next(n for n in st.project.images if n != st.planar.image)

    def typed(ref: str, value):
        return lambda c: c.item_input_value(ref, value)

    return [
        ("Blur (sigma, texels)", typed("**/Blur (sigma, texels)", 2.0), ""),
        ("Soft seams (degrees)", typed("**/Soft seams (degrees)", 12.0), ""),
        ("Fill", lambda c: c.combo_click("Fill/none"), ""),
        ("Supersampling", lambda c: c.combo_click("Supersampling/2 x 2"), ""),
        ("Preview lookup", lambda c: c.combo_click("Preview lookup/perspective"),
         "it picks how the Preview window looks the map up; the map is the same"),
        ("Bake while dragging", lambda c: c.combo_click("Bake while dragging/128 px, then full"),
         "it sets the resolution of bakes during a drag only; at rest the bake is exact"),
        ("colour 1", typed("**/colour 1/##X", 250), ""),
        *[(f"P{i} (px)", typed(f"**/P{i} (px)/$$0/", float(p[i][0]) + 25.0), "")
          for i in range(3)],
        *[(f"midpoint {n}", typed(f"**/midpoint {n}", 0.15), "") for n in ("t01", "t12", "t20")],
        # component x of S_i moved towards the centre's side: still front-facing
        *[(f"S{i}", typed(f"**/S{i}/$$0/", float(s[i][0]) * 0.5 + 0.05), "") for i in range(3)],
        ("Image", lambda c: c.combo_click(f"Image/{other_image}"), ""),
        ("Sectors", lambda c: c.item_input_value("**/Sectors", 7), ""),
        ("Rings", lambda c: c.item_input_value("**/Rings", 3), ""),
        ("Resolution", lambda c: c.item_input_value("**/Resolution", 128), ""),
    ]


def test_every_inspector_control_changes_the_hemisphere_or_says_why_not(display, tmp_path):
    out: list[tuple[str, bool, str, str | None]] = []
    errors: list[str] = []

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_sphere(SPHERE)
        st.select_spherical(0)
        st.image_name = st.planar.image  # the swatch's colours show in the Inspector
        before = _shown(ctx, app)
        ctx.set_ref(inspector.TITLE)
        for name, move, why_not in _moves(app):
            key = bake_key.sphere_key(st.sphere, app.images)
            move(ctx)
            after = _shown(ctx, app)
            out.append((name, _differs(before, after), why_not,
                        None if bake_key.sphere_key(st.sphere, app.images) != key or why_not or name in KNOBS
                        else "key"))
            before = after
        errors.extend(m.text for m in st.messages if m.level == "error")

    run_editor(Project.load(copy_demo(tmp_path, resolution=64)), body, size=(1280, 1000))
    assert errors == []
    assert len(out) == 20
    for name, changed, why_not, key_problem in out:
        if why_not:
            assert not changed, f"{name!r} changed the Hemisphere, though {why_not}"
        else:
            assert changed, f"moving {name!r} left the Hemisphere's pixels as they were"
            assert key_problem is None, f"moving {name!r} did not change the bake key"


def test_the_detail_panel_controls_cannot_change_the_hemisphere():
    """The Inspector's "Lighting and detail" checkboxes and "Glue at current view" edit the
    mesh's stick_detail, which the schema marks as read by no bake (only by the renderer)."""
    assert not schema.field("mesh", "stick_detail").bake
    assert all(f.level != "mesh" for fields in bake_key.BAKE_FIELDS.values() for f in fields)
