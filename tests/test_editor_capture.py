"""Circle capture, MatCap import and the default preview shape, driven like a person through the
ImGui Test Engine under Xvfb (issue 10, editor side)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from editor_helpers import answer_path, drag, frames, menu, run_editor, vec
from imgui_bundle import imgui

from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.files.images import load_image
from litsphere.core.projectfile.project import ImageRef, Project
from litsphere.editor.state import captures, files
from litsphere.editor.windows import inspector, source_art

pytestmark = pytest.mark.gui


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.setenv("LITSPHERE_FILE_DIALOG", "builtin")


def _project_with(image: Path, resolution: int = 256) -> Project:
    """An empty project (no mesh) with one image, its sphere at ``resolution``."""
    project = files.empty_project()
    project.images["art"] = ImageRef(path=Path(image).resolve())
    project.spheres["sphere"].resolution = resolution
    return project


def _disk(r: int, inner: float = 1.0) -> np.ndarray:
    c = (np.arange(r) + 0.5) / r * 2 - 1
    return c[None, :] ** 2 + c[:, None] ** 2 < inner ** 2


def _key(letter: str, ctrl: bool = False, shift: bool = False):
    chord = getattr(imgui.Key, letter)
    if ctrl:
        chord = chord | imgui.Key.mod_ctrl
    return chord | imgui.Key.mod_shift if shift else chord


def test_circle_tool_drag_makes_a_fan_and_rings_one_undo_step_adjustable(display, tmp_path, test_data):
    apple = test_data / "art" / "apple.png"
    centre_px, radius_px = np.array([258.0, 290.0]), 190.0
    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        snap0 = st.project.to_dict()
        ctx.key_press(_key("c"))  # the circle tool
        frames(ctx, 1)
        out["tool"] = st.tool.value
        a = app.art_view.to_screen(centre_px)
        b = app.art_view.to_screen(centre_px + np.array([radius_px, 0.0]))
        drag(ctx, a, b)
        frames(ctx, 3)
        sphere = st.sphere
        out["counts"] = (len(sphere.planar), len(sphere.spherical))
        out["pixel"] = 1.0 / app.art_view.zoom
        out["undo_steps"] = len(st.history.undo_stack)
        out["label"] = st.history.undo_label
        cs = captures.selected(st)
        out["circle"] = (cs.circle.cx, cs.circle.cy, cs.circle.r, cs.circle.radius_y, cs.rings, cs.sectors)
        out["tool_after"] = st.tool.value
        cov = st.coverage[st.sphere_name]
        out["coverage"] = float(np.mean(cov[_disk(cov.shape[0], 0.98)] > 0.5))
        rgb = np.array(app.baking.rgb(st.sphere_name), copy=True)
        out["centre_texel"] = rgb[rgb.shape[0] // 2, rgb.shape[1] // 2]
        snap1 = st.project.to_dict()
        # every triangle is an ordinary one: drag a vertex of the selected one
        planar = st.planar
        before = np.array(planar.points)
        verts, _ = source_art.handle_positions(app, planar)
        drag(ctx, verts[1], verts[1] + np.array([0.0, 25.0]))
        frames(ctx, 2)
        out["moved"] = float(np.abs(np.array(planar.points) - before).max())
        ctx.key_press(_key("z", ctrl=True))
        frames(ctx, 2)
        out["undo_move"] = st.project.to_dict() == snap1
        # rings and sectors in the Inspector, while a triangle of the capture is selected
        ctx.set_ref(inspector.TITLE)
        ctx.item_input_value("**/Rings", 2)
        frames(ctx, 3)
        out["rings2"] = (len(st.sphere.planar), st.history.undo_label, captures.selected(st).rings)
        ctx.item_input_value("**/Sectors", 8)
        frames(ctx, 3)
        out["sectors8"] = (len(st.sphere.spherical), st.history.undo_label)
        ctx.key_press(_key("z", ctrl=True))
        frames(ctx, 2)
        out["undo_sectors"] = len(st.sphere.planar)
        ctx.key_press(_key("z", ctrl=True))
        frames(ctx, 2)
        out["undo_rings"] = st.project.to_dict() == snap1
        ctx.key_press(_key("z", ctrl=True))  # the capture itself: one step
        frames(ctx, 2)
        out["undo_capture"] = st.project.to_dict() == snap0
        # Shift while dragging: an ellipse
        ctx.key_press(_key("c"))
        frames(ctx, 1)
        ctx.mouse_move_to_pos(vec(a))
        ctx.key_down(imgui.Key.mod_shift)
        ctx.mouse_down(0)
        frames(ctx, 1)
        for k in range(1, 5):
            ctx.mouse_move_to_pos(vec(a + np.array([120.0, 60.0]) * k / 4))
            frames(ctx, 1)
        ctx.mouse_up(0)
        ctx.key_up(imgui.Key.mod_shift)
        frames(ctx, 3)
        c = captures.selected(st).circle
        out["ellipse"] = (c.r, c.radius_y, 1.0 / app.art_view.zoom)

    run_editor(_project_with(apple), body)
    assert out["tool"] == "circle" and out["tool_after"] == "select"
    assert out["counts"] == (24 * (2 * 6 - 1),) * 2  # the default 6 rings x 24 sectors
    assert out["undo_steps"] == 1 and out["label"] == "Circle capture"
    cx, cy, r, ry, rings, sectors = out["circle"]
    px = out["pixel"]
    assert np.allclose([cx, cy], centre_px, atol=2 * px) and abs(r - radius_px) < 2 * px and ry == r
    assert (rings, sectors) == (6, 24)
    assert out["coverage"] > 0.99, out["coverage"]  # the capture covers the whole hemisphere
    # the sphere's pole is the art at the circle's centre
    art = load_image(apple)
    want = art.rgb[int(centre_px[1]), int(centre_px[0])]
    assert np.abs(out["centre_texel"] - want).max() < 0.05, (out["centre_texel"], want)
    assert out["moved"] > 10 * px and out["undo_move"]
    assert out["rings2"] == (24 * 3, "Set rings", 2)
    assert out["sectors8"] == (8 * 3, "Set sectors")
    assert out["undo_sectors"] == 24 * 3 and out["undo_rings"] and out["undo_capture"]
    rx, ry, px = out["ellipse"]
    assert abs(rx - 120 * px) < 2 * px and abs(ry - 60 * px) < 2 * px


def test_capture_sets_survive_save_and_reopen(display, tmp_path, test_data):
    """The set is in the file (the sphere's optional "captures" key), so its density can still
    be changed after the project is saved and opened again."""
    saved = tmp_path / "cap.litsphere.json"
    out = {}

    def body(ctx, app):
        frames(ctx, 2)
        st = app.state
        st.image_name = "art"
        captures.capture(st, source_art.gesture_circle((258.0, 290.0), 190.0, 150.0), 3, 12)
        files.save(app, saved)
        menu(ctx, "File/Open...")
        answer_path(ctx, saved)
        frames(ctx, 2)
        st.select_planar(st.sphere.planar[0].id)
        frames(ctx, 2)
        ctx.set_ref(inspector.TITLE)
        ctx.item_input_value("**/Sectors", 6)
        frames(ctx, 2)
        cs = captures.selected(st)
        out["after"] = (len(st.sphere.planar), cs.rings, cs.sectors, cs.circle.radius_y)

    run_editor(_project_with(test_data / "art" / "apple.png"), body)
    assert out["after"] == (6 * 5, 3, 6, 150.0)


def _matcap_rms(app, name: str, path: Path) -> float:
    """RMS (8-bit sRGB) of the baked sphere against the MatCap on the inner 95% of the disk."""
    from PIL import Image

    want = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    got = np.round(linear_to_srgb(np.clip(app.baking.exact_rgb(app.state, app.images, name), 0, 1))
                   * 255.0)
    inside = _disk(want.shape[0], 0.95)
    return float(np.sqrt(np.mean((got[inside] - want[inside]) ** 2)))


def test_import_matcap_from_the_menu_and_by_a_drop_on_the_hemisphere(display, tmp_path, test_data):
    jade, toon = test_data / "matcaps" / "jade.png", test_data / "matcaps" / "toon.png"
    out = {}

    def drop_at(app, paths, where):
        """On the GUI thread: put the cursor at ``where`` and call GLFW's drop callback."""
        import glfw

        glfw.set_cursor_pos(app.window, float(where[0]), float(where[1]))
        app._glfw_callbacks[0](app.window, [str(p) for p in paths])

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        snap0 = st.project.to_dict()
        menu(ctx, "File/Import MatCap...")
        answer_path(ctx, jade)
        frames(ctx, 3)
        sphere = st.sphere
        cs = captures.selected(st)
        out["menu"] = (st.sphere_name, sphere.resolution, len(sphere.planar), st.image_name,
                       (cs.circle.cx, cs.circle.cy, cs.circle.r), st.history.undo_label,
                       len(st.history.undo_stack))
        out["rms"] = _matcap_rms(app, st.sphere_name, jade)
        ctx.key_press(_key("z", ctrl=True))
        frames(ctx, 2)
        out["undo"] = st.project.to_dict() == snap0
        # a drop on the Hemisphere window imports; a drop on Source art only adds the image
        x, y, w, h = app.hemisphere_rect
        app.on_frame = lambda a: drop_at(a, [toon], (x + w / 2, y + h / 2))
        frames(ctx, 1)
        app.on_frame = None
        frames(ctx, 3)
        out["drop"] = (st.sphere_name, len(st.sphere.planar), st.image_name)
        n_spheres = len(st.project.spheres)
        art = app.art_view.canvas_pos
        app.on_frame = lambda a: drop_at(a, [jade], (art[0] + 30, art[1] + 30))
        frames(ctx, 1)
        app.on_frame = None
        frames(ctx, 3)
        out["drop_art"] = (len(st.project.spheres) - n_spheres, st.image_name)

    run_editor(_project_with(test_data / "art" / "apple.png"), body)
    name, res, n, image, circle, label, steps = out["menu"]
    assert (name, res, n, image) == ("jade", 512, 264, "jade")
    assert circle == (256.0, 256.0, 256.0)
    assert label == "Import MatCap jade" and steps == 1
    assert out["rms"] < 4.0, out["rms"]  # the import bakes back to the MatCap
    assert out["undo"]
    assert out["drop"] == ("toon", 264, "toon")
    assert out["drop_art"] == (0, "jade")


def test_preview_shows_the_edited_sphere_on_a_default_shape_without_a_mesh(display, tmp_path, test_data):
    out = {}
    shots = {k: tmp_path / f"{k}.png" for k in ("sphere", "bunny", "mesh")}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.image_name = "art"
        captures.capture(st, source_art.gesture_circle((258.0, 290.0), 190.0, 190.0))
        frames(ctx, 3)
        out["sphere_faces"] = [m.face_count for m in app.gpu.renderer.meshes]
        rgb = np.array(app.baking.rgb(st.sphere_name), copy=True)
        out["centre_texel"] = rgb[rgb.shape[0] // 2, rgb.shape[0] // 2]
        menu(ctx, "File/Export render PNG...")
        answer_path(ctx, shots["sphere"])
        ctx.set_ref("Preview")
        ctx.combo_click("##shape/bunny")
        frames(ctx, 3)
        out["bunny_faces"] = [m.face_count for m in app.gpu.renderer.meshes]
        menu(ctx, "File/Export render PNG...")
        answer_path(ctx, shots["bunny"])
        files.load_mesh(app, test_data / "meshes" / "cow.off")  # a mesh replaces the shape
        frames(ctx, 3)
        out["mesh_faces"] = [m.face_count for m in app.gpu.renderer.meshes]
        out["errors"] = [m.text for m in st.messages if m.level == "error"]

    run_editor(_project_with(test_data / "art" / "apple.png"), body)
    from PIL import Image

    assert out["errors"] == []
    assert out["sphere_faces"] == [20 * 4 ** 4]  # the icosphere
    assert out["bunny_faces"] == [75408]
    assert out["mesh_faces"] == [5804]
    sphere = np.asarray(Image.open(shots["sphere"]).convert("RGB"), dtype=np.float64)
    bunny = np.asarray(Image.open(shots["bunny"]).convert("RGB"), dtype=np.float64)
    bg = sphere[2, 2]
    drawn = np.abs(sphere - bg).max(axis=2) > 8
    ys, xs = np.nonzero(drawn)
    # a round object in the middle, as wide as it is tall, shaded with the edited sphere
    assert abs((xs.max() - xs.min()) - (ys.max() - ys.min())) < 0.03 * sphere.shape[0]
    assert 0.4 < drawn.mean() < 0.7
    centre = sphere[sphere.shape[0] // 2, sphere.shape[1] // 2]
    want = np.round(linear_to_srgb(out["centre_texel"]) * 255.0)
    assert np.abs(centre - want).max() < 40, (centre, want)  # near the pole, seen at yaw 25
    assert np.abs(bunny - sphere).max(axis=2).mean() > 10  # another shape
