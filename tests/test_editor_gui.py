"""The editor driven like a person, through the ImGui Test Engine under Xvfb (item 8 of issue 4)."""

from __future__ import annotations

import numpy as np
import pytest
from editor_helpers import (
    answer_path,
    click_at,
    click_dialog,
    copy_demo,
    drag,
    frames,
    menu,
    run_editor,
    vec,
)
from imgui_bundle import imgui

from litsphere.core.files.images import load_sphere_png
from litsphere.core.projectfile.project import Project

pytestmark = pytest.mark.gui


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.setenv("LITSPHERE_FILE_DIALOG", "builtin")


def _rgb(app):
    return np.array(app.baking.rgb(app.state.sphere_name), copy=True)


def test_add_triangle_drag_vertex_and_midpoint_instance_undo_redo(display, tmp_path):
    from litsphere.editor.windows import hemisphere, source_art

    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        n_planar, n_sph = len(st.sphere.planar), len(st.sphere.spherical)
        # add a planar triangle with the tool and three clicks on the art
        ctx.set_ref(source_art.TITLE)
        ctx.item_click("**/Add triangle (T)")
        img_pts = np.array([[60.0, 40.0], [190.0, 60.0], [120.0, 150.0]])
        for p in app.art_view.to_screen(img_pts):
            click_at(ctx, p)
        frames(ctx, 3)
        out["added"] = (len(st.sphere.planar) - n_planar, len(st.sphere.spherical) - n_sph)
        planar = st.planar
        out["points"] = np.array(planar.points)
        out["pixel"] = 1.0 / app.art_view.zoom
        out["undo_after_add"] = len(st.history.undo_stack)
        # drag a vertex: the lit sphere changes, and the drag is one undo step
        rgb0, snap0 = _rgb(app), st.project.to_dict()
        verts, mids = source_art.handle_positions(app, planar)
        drag(ctx, verts[2], verts[2] + np.array([35.0, 20.0]))
        frames(ctx, 3)
        out["vertex_moved"] = np.array(planar.points[2]) - out["points"][2]
        out["vertex_change"] = float(np.abs(_rgb(app) - rgb0).max())
        out["undo_after_vertex"] = len(st.history.undo_stack)
        # slide a midpoint along its edge
        rgb1, snap1 = _rgb(app), st.project.to_dict()
        verts, mids = source_art.handle_positions(app, planar)
        target = verts[0] + 0.85 * (verts[1] - verts[0])
        drag(ctx, mids[0], target)
        frames(ctx, 3)
        out["t01"] = float(planar.midpoints[0])
        out["mid_change"] = float(np.abs(_rgb(app) - rgb1).max())
        snap2 = st.project.to_dict()
        # drag a spherical vertex far outside the disk: it stays on the hemisphere (rim)
        sph = st.spherical
        p = hemisphere.vertex_positions(app, sph)[1]
        c, r = app.disk_view.centre, app.disk_view.radius
        d = (p - c) / max(np.linalg.norm(p - c), 1e-9)
        drag(ctx, p, c + d * r * 1.15)  # outside the disk
        out["rim"] = np.array(sph.normals[1])
        snap3 = st.project.to_dict()
        # instance the planar triangle
        ctx.set_ref(source_art.TITLE)
        ctx.item_click("**/Instance (I)")
        frames(ctx, 2)
        out["instance"] = (st.sphere.spherical[-1].planar, planar.id, len(st.sphere.spherical))
        # undo through the menu and the keyboard: exact previous states; redo: the next
        menu(ctx, "Edit/Undo Instance triangle")
        out["undo1"] = st.project.to_dict() == snap3
        ctx.key_press(ctx_key("z"))
        frames(ctx, 2)
        out["undo2"] = st.project.to_dict() == snap2
        ctx.key_press(ctx_key("z"))
        frames(ctx, 2)
        out["undo3"] = st.project.to_dict() == snap1
        ctx.key_press(ctx_key("z"))
        frames(ctx, 2)
        out["undo4"] = st.project.to_dict() == snap0
        ctx.key_press(ctx_key("y"))
        frames(ctx, 2)
        out["redo1"] = st.project.to_dict() == snap1
        ctx.key_press(ctx_key("z", shift=True))
        frames(ctx, 2)
        out["redo2"] = st.project.to_dict() == snap2

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert out["added"] == (1, 1)
    assert out["undo_after_add"] == 1
    assert np.allclose(out["points"], [[60, 40], [190, 60], [120, 150]], atol=2 * out["pixel"])
    assert np.allclose(out["vertex_moved"], np.array([35.0, 20.0]) * out["pixel"], atol=2 * out["pixel"])
    assert out["vertex_change"] > 0.02 and out["mid_change"] > 0.02
    assert out["undo_after_vertex"] == 2  # the whole drag is one step
    assert 0.75 < out["t01"] < 0.95
    assert np.isclose(np.linalg.norm(out["rim"]), 1.0) and abs(out["rim"][2]) < 1e-9
    assert out["instance"][0] == out["instance"][1]
    for key in ("undo1", "undo2", "undo3", "undo4", "redo1", "redo2"):
        assert out[key], key


def test_every_drag_frame_shows_the_sphere_and_preview_of_that_frames_mouse(display, tmp_path):
    """Item 2: the frame that moves a handle shows the re-baked sphere (at the drag resolution)
    and a preview rendered from it; the release brings the exact bake in a few frames later."""
    from litsphere.editor.baking import sphere_key
    from litsphere.editor.windows import hemisphere

    seen = []  # per frame, once its GUI is built: what the frame is about to show

    def frame_end(app):
        st, name = app.state, app.state.sphere_name
        if st.drag is None or name not in app.baking.keys:
            return
        mouse = np.array(imgui.get_mouse_pos())
        seen.append((
            app.baking.keys[name][0] == sphere_key(st.sphere),  # the shown bake is of this state
            np.allclose(st.sphere.spherical[0].normals[1], app.disk_view.screen_to_normal(mouse)),
            app.baking.rgb(name).shape[0],
            app.preview_uploads == app.gpu.uploads,  # the preview shows that very upload
            tuple(st.sphere.spherical[0].normals[1]),
        ))

    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_sphere("skin")
        st.view.drag_resolution = 128
        frames(ctx, 2)
        name = st.sphere_name
        p = hemisphere.vertex_positions(app, st.sphere.spherical[0])[1]
        ctx.mouse_move_to_pos(vec(p))
        ctx.mouse_down(0)
        frames(ctx, 1)
        app.on_frame_end = frame_end
        for k in range(1, 6):
            ctx.mouse_move_to_pos(vec(p + np.array([6.0, 3.0]) * k))
            frames(ctx, 1)
        app.on_frame_end = None
        ctx.mouse_up(0)
        frames(ctx, 1)
        out["released_busy_or_full"] = app.baking.busy or app.baking.full(name)
        for _ in range(100):
            if not app.baking.busy:
                break
            frames(ctx, 1)
        frames(ctx, 2)
        out["final"] = (app.baking.full(name), app.baking.keys[name][0] == sphere_key(st.sphere),
                        app.baking.rgb(name).shape[0], st.sphere.resolution,
                        app.preview_uploads == app.gpu.uploads)

    run_editor(Project.load(copy_demo(tmp_path, resolution=512)), body)
    assert len({f[4] for f in seen}) >= 5  # the handle moved in at least five frames
    for shown_now, at_mouse, res, preview_now, _ in seen:
        assert shown_now and at_mouse and res == 128 and preview_now
    assert out["released_busy_or_full"]
    full, same, res, want, preview_now = out["final"]
    assert full and same and res == want == 512 and preview_now


def test_holding_a_slider_bakes_like_a_drag_and_is_one_undo_step(display, tmp_path):
    from litsphere.editor.windows import inspector

    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_sphere("skin")
        st.select_planar(st.sphere.planar[0].id)
        st.view.drag_resolution = 128
        frames(ctx, 3)
        undo0 = len(st.history.undo_stack)
        t0 = float(st.planar.midpoints[0])
        ctx.set_ref(inspector.TITLE)
        ctx.mouse_move("**/midpoint t01")
        ctx.mouse_down(0)
        frames(ctx, 1)
        start = np.array(imgui.get_mouse_pos())
        for k in range(1, 5):
            ctx.mouse_move_to_pos(vec(start + np.array([12.0 * k, 0.0])))
            frames(ctx, 1)
        out["held"] = (st.drag is not None and st.drag.kind == "slider",
                       app.baking.rgb("skin").shape[0], float(st.planar.midpoints[0]) - t0)
        ctx.mouse_up(0)
        for _ in range(100):
            frames(ctx, 1)
            if not app.baking.busy:
                break
        frames(ctx, 2)
        out["after"] = (st.drag is None, app.baking.full("skin"), app.baking.rgb("skin").shape[0],
                        len(st.history.undo_stack) - undo0)

    run_editor(Project.load(copy_demo(tmp_path, resolution=512)), body)
    held, res, moved = out["held"]
    assert held and res == 128 and moved > 0.02
    assert out["after"] == (True, True, 512, 1)


def ctx_key(letter: str, shift: bool = False):
    from imgui_bundle import imgui

    chord = imgui.Key.mod_ctrl | getattr(imgui.Key, letter)
    return chord | imgui.Key.mod_shift if shift else chord


def test_save_as_reopen_and_export_pngs(display, tmp_path):
    out = {}
    saved = tmp_path / "saved" / "mine.litsphere.json"
    saved.parent.mkdir()
    sphere_png, render_png = tmp_path / "skin.png", tmp_path / "render.png"

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_planar(st.sphere.planar[0].id)
        ctx.set_ref("Source art")
        ctx.item_click("**/Instance (I)")  # an unsaved edit
        frames(ctx, 2)
        out["dirty_before"] = st.dirty
        menu(ctx, "File/Save as...")
        answer_path(ctx, saved)
        out["dirty_after"] = st.dirty
        out["live"] = st.project.to_dict()
        menu(ctx, "File/Open...")
        answer_path(ctx, saved)
        frames(ctx, 3)
        out["reopened"] = st.project.to_dict()
        out["path"] = st.path
        menu(ctx, "File/Export lit sphere PNG...")
        answer_path(ctx, sphere_png)
        out["baked"] = _rgb(app)
        menu(ctx, "File/Export render PNG...")
        answer_path(ctx, render_png)
        out["recent"] = list(app.recent)

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert out["dirty_before"] and not out["dirty_after"]
    assert Project.load(saved).to_dict() == out["live"] == out["reopened"]
    assert out["path"] == saved and saved.resolve() in out["recent"]
    exported = load_sphere_png(sphere_png)
    assert exported.shape == out["baked"].shape
    assert np.abs(exported - out["baked"]).max() < 0.01  # linear, after an 8-bit sRGB round trip
    from PIL import Image

    render = np.asarray(Image.open(render_png).convert("RGB"))
    assert render.shape == (900, 1200, 3) and render.std() > 10


def test_corrupt_files_show_an_error_and_the_editor_goes_on(display, tmp_path):
    bad_png = tmp_path / "broken.png"
    bad_png.write_bytes(b"\x89PNG\r\n\x1a\n this is not an image")
    bad_obj = tmp_path / "broken.obj"
    bad_obj.write_text("v 1 2\nf 1 2 9\n")
    bad_project = tmp_path / "broken.litsphere.json"
    bad_project.write_text('{"litsphere": 1, "spheres": {"s": {"resolution": 3}}}')
    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        before = st.project.to_dict()
        menu(ctx, "File/Load image...")
        answer_path(ctx, bad_png)
        out["image_msg"] = st.last_message
        out["dialog"] = type(app.dialog).__name__
        click_dialog(ctx, "Error", "OK")
        app.drops.append([str(bad_obj)])  # as if dropped on the window
        frames(ctx, 3)
        out["mesh_msg"] = st.last_message
        click_dialog(ctx, "Error", "OK")
        menu(ctx, "File/Open...")
        answer_path(ctx, bad_project)
        out["project_msg"] = st.last_message
        click_dialog(ctx, "Error", "OK")
        out["intact"] = st.project.to_dict() == before
        # a degenerate spherical triangle: its two rim vertices and the third dragged past the
        # rim (it stays on the rim) lie on one great circle
        from litsphere.editor.windows import hemisphere

        st.select_sphere("skin")  # one planar triangle instanced onto four quadrants
        st.select_spherical(0)
        frames(ctx, 2)
        sph = st.spherical
        rim = [i for i in range(3) if abs(sph.normals[i][2]) < 1e-9]
        inner = next(i for i in range(3) if i not in rim)
        p = hemisphere.vertex_positions(app, sph)
        c, r = app.disk_view.centre, app.disk_view.radius
        side = p[rim[0]] + p[rim[1]] - 2 * c  # beyond the rim, between the two rim vertices
        drag(ctx, p[inner], c + side / np.linalg.norm(side) * r * 1.1, steps=3)
        frames(ctx, 2)
        out["problem"] = app.spherical_problem(st.spherical)
        out["warnings"] = list(st.warnings.get(st.sphere_name, []))
        n = app.frame_count
        frames(ctx, 5)
        out["running"] = app.frame_count - n

    run_editor(Project.load(copy_demo(tmp_path)), body)
    for key, name in (("image_msg", "broken.png"), ("mesh_msg", "broken.obj"),
                      ("project_msg", "broken.litsphere.json")):
        assert out[key].level == "error" and name in out[key].text, out[key]
    assert out["dialog"] == "ErrorDialog"
    assert out["intact"] and out["running"] >= 5
    assert out["problem"] and "great circle" in out["problem"], out["problem"]
    assert any("skipped" in w for w in out["warnings"]), out["warnings"]


def test_unsaved_changes_prompt_on_quit_can_be_cancelled(display, tmp_path):
    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_planar(st.sphere.planar[0].id)
        st.instance()
        frames(ctx, 1)
        menu(ctx, "File/Quit")
        out["dialog"] = getattr(app.dialog, "text", "")
        click_dialog(ctx, "Please confirm", "Cancel")
        n = app.frame_count
        frames(ctx, 3)
        out["running"] = app.frame_count > n and not st.exit_now
        # the window's close button goes through GLFW's close callback: same question
        on_close = app._glfw_callbacks[1]
        on_close(app.window)
        frames(ctx, 3)
        out["close_dialog"] = getattr(app.dialog, "text", "")
        click_dialog(ctx, "Please confirm", "Cancel")
        frames(ctx, 3)
        out["still_running"] = app.frame_count > n + 3 and not st.exit_now

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert "unsaved changes" in out["dialog"] and out["running"]
    assert "unsaved changes" in out["close_dialog"] and out["still_running"]


def test_autosave_and_recovery_after_a_crash(display, tmp_path, monkeypatch):
    from litsphere.editor.state import files, userdirs

    monkeypatch.setattr(files, "AUTOSAVE_SECONDS", 0.0)
    project_file = copy_demo(tmp_path)
    out = {}

    def crash_session(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_planar(st.sphere.planar[0].id)
        st.instance()
        frames(ctx, 3)
        out["edited"] = st.project.to_dict()

    run_editor(Project.load(project_file), crash_session, autosave=True)
    assert userdirs.read_recovery() is not None  # left behind, as after a crash

    def next_session(ctx, app):
        frames(ctx, 2)
        out["offer"] = getattr(app.dialog, "text", "")
        click_dialog(ctx, "Please confirm", "Recover")
        frames(ctx, 2)
        out["recovered"] = app.state.project.to_dict()
        out["dirty"] = app.state.dirty

    run_editor(Project.load(project_file), next_session, recover=True)
    assert "Recover" in out["offer"] or "recover" in out["offer"].lower()
    assert out["recovered"] == out["edited"] and out["dirty"]


def test_screenshot_cli_writes_the_window(display, tmp_path):
    from litsphere.cli import main

    shot = tmp_path / "editor.png"
    assert main(["edit", "--screenshot", str(shot), "--frames", "3", "--size", "800x600"]) == 0
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (600, 800, 3) and img.std() > 10


def test_no_display_says_what_to_do(monkeypatch, capsys):
    from litsphere.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["edit"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "xvfb-run" in err[0]


def test_click_a_part_in_preview_drop_an_image_and_rename_a_sphere(display, tmp_path):
    from editor_helpers import DEMO

    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        st.select_sphere("cherry")
        frames(ctx, 2)
        ctx.set_ref("Preview")
        ctx.item_click("**/preview_canvas")  # the middle of the still life: the bunny
        frames(ctx, 2)
        out["parts"] = dict(st.project.meshes[1].parts)
        out["pick_undo"] = st.history.undo_label
        n_images = len(st.project.images)
        app.drops.append([str(DEMO / "art" / "apple.png")])
        frames(ctx, 3)
        out["images"] = (len(st.project.images) - n_images, st.image_name, st.image_name in app.images)
        ctx.set_ref("Spheres and parts")
        ctx.item_input_value("**/##rename", "glossy")
        frames(ctx, 2)
        out["spheres"] = list(st.project.spheres)
        out["parts_after"] = {**st.project.meshes[0].parts, **st.project.meshes[1].parts}
        st.select_sphere("skin")
        frames(ctx, 2)
        from imgui_bundle import imgui

        ctx.set_ref("Preview")
        ctx.key_down(imgui.Key.mod_alt)  # Alt+click: edit the sphere the bunny wears
        ctx.item_click("**/preview_canvas")
        ctx.key_up(imgui.Key.mod_alt)
        frames(ctx, 2)
        out["editing"] = st.sphere_name

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert out["parts"]["bunny00"] == "cherry", out["parts"]
    assert out["pick_undo"].startswith("Give bunny00")
    assert out["images"] == (1, "apple_2", True)
    assert "glossy" in out["spheres"] and "cherry" not in out["spheres"]
    assert out["parts_after"]["cherries"] == "glossy" and out["parts_after"]["bunny00"] == "glossy"
    assert out["editing"] == "glossy"


def test_inspector_fields_swatches_and_export_all(display, tmp_path):
    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        menu(ctx, "File/Add swatch/Gradient (light to dark)")
        out["swatch"] = (st.image_name, st.image_name in app.images)
        st.image_name = "gradient"  # its colours show in the Inspector
        frames(ctx, 2)
        out["swatch_ui"] = app.images["gradient"].rgb.shape
        st.select_spherical(0)
        frames(ctx, 2)
        ctx.set_ref("Inspector")
        ctx.item_input_value("**/Resolution", 128)
        frames(ctx, 3)
        out["res"] = (st.sphere.resolution, app.baking.rgb(st.sphere_name).shape)
        ctx.item_input_value("**/midpoint t01", 0.3)
        frames(ctx, 2)
        out["t01"] = float(st.planar.midpoints[0])
        out["undo"] = st.history.undo_label
        menu(ctx, "File/Export all lit spheres...")
        answer_path(ctx, tmp_path / "all")
        out["names"] = sorted(st.project.spheres)
        out["errors"] = [m.text for m in st.messages if m.level == "error"]

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert out["errors"] == []
    assert out["swatch"] == ("gradient", True)
    assert out["res"] == (128, (128, 128, 3))
    assert out["t01"] == 0.3 and out["undo"] == "Slide midpoint"
    assert sorted(p.stem for p in (tmp_path / "all").glob("*.png")) == out["names"]


def test_figure5_walkthrough_from_an_empty_project(display, tmp_path):
    """The paper's Figure 5 from scratch: image, two planar triangles instanced into four
    spherical ones covering the hemisphere, a midpoint slid, blur, a mesh, saved."""
    from editor_helpers import DEMO

    from litsphere.editor.state import files
    from litsphere.editor.windows import hemisphere, source_art

    out = {}
    saved = tmp_path / "fig5.litsphere.json"

    def place(ctx, app, k, targets):
        """Drag the vertices of spherical triangle k onto the disk points targets (3, 2)."""
        for i, xy in enumerate(targets):
            p = hemisphere.vertex_positions(app, app.state.sphere.spherical[k])[i]
            goal = app.disk_view.centre + app.disk_view.radius * np.array([xy[0], -xy[1]])
            drag(ctx, p, goal, steps=2)

    def body(ctx, app):
        frames(ctx, 2)
        st = app.state
        menu(ctx, "File/Load image...")
        answer_path(ctx, DEMO / "art" / "apple.png")
        menu(ctx, "File/Load mesh...")
        answer_path(ctx, DEMO / "figure.obj")
        quads = {"left": [(0, 0), (-0.7, 0.7), (-0.7, -0.7)], "top": [(0, 0), (0.7, 0.7), (-0.7, 0.7)],
                 "right": [(0, 0), (0.7, -0.7), (0.7, 0.7)], "bottom": [(0, 0), (-0.7, -0.7), (0.7, -0.7)]}
        for tri, (first, second) in (([(140, 245), (215, 150), (200, 380)], ("left", "top")),
                                     ([(300, 250), (415, 170), (385, 420)], ("right", "bottom"))):
            ctx.key_press(imgui_key("t"))  # (a, d) add a planar triangle by three clicks
            for p in app.art_view.to_screen(np.array(tri, float)):
                click_at(ctx, p)
            frames(ctx, 2)
            place(ctx, app, len(st.sphere.spherical) - 1, quads[first])  # (b, e)
            ctx.key_press(imgui_key("i"))  # (c, f) instance it and place the copy
            frames(ctx, 2)
            place(ctx, app, len(st.sphere.spherical) - 1, quads[second])
        frames(ctx, 3)
        cov = st.coverage[st.sphere_name]
        out["coverage"] = float(np.mean(cov[_disk(cov.shape[0])] > 0.5))  # (g)
        verts, mids = source_art.handle_positions(app, st.sphere.planar[0])  # (h) slide a midpoint
        drag(ctx, mids[0], verts[0] + 0.3 * (verts[1] - verts[0]))
        out["t01"] = float(st.sphere.planar[0].midpoints[0])
        ctx.set_ref("Inspector")
        ctx.item_input_value("**/Blur (sigma, texels)", 2.0)
        frames(ctx, 2)
        out["counts"] = (len(st.sphere.planar), len(st.sphere.spherical), st.sphere.blur)
        out["instances"] = [s.planar for s in st.sphere.spherical]
        files.save(app, saved)
        out["steps"] = len(st.history.undo_stack)

    empty = files.empty_project()
    empty.spheres["sphere"].resolution = 256  # a quarter of the bake cost of 512²
    run_editor(empty, body)
    assert out["counts"] == (2, 4, 2.0)
    assert out["instances"] == ["t0", "t0", "t1", "t1"]
    assert out["coverage"] > 0.97, out["coverage"]  # the four triangles cover the hemisphere
    assert 0.2 < out["t01"] < 0.4
    back = Project.load(saved)
    assert len(back.spheres["sphere"].spherical) == 4 and back.meshes[0].path.name == "figure.obj"


def imgui_key(letter: str):
    from imgui_bundle import imgui

    return getattr(imgui.Key, letter)


def _disk(r: int) -> np.ndarray:
    c = (np.arange(r) + 0.5) / r * 2 - 1
    return c[None, :] ** 2 + c[:, None] ** 2 < 0.95


def test_tint_a_part_and_turn_the_light_in_the_preview(display, tmp_path):
    """Issue 23: a part's tint checkbox colours it in the preview (one undo step), and the
    Preview's Light checkbox turns the lighting there."""
    out = {}
    shown = {}

    def frame_end(app):  # on the GUI thread: what the preview last drew
        plan, tex = app.gpu.renderer.last_plan, app._preview_tex
        if plan is not None and tex is not None:
            shown["plan"] = plan
            shown["pixels"] = np.frombuffer(tex.read(), np.uint8).copy()

    def body(ctx, app):
        app.on_frame_end = frame_end
        frames(ctx, 4)
        st = app.state
        before = shown["pixels"]
        assert not any(v.tint or v.light for v in shown["plan"].variants)
        ctx.set_ref("Spheres and parts")
        ctx.item_click("**/part apple/##tint")
        frames(ctx, 4)
        out["colour"] = dict(st.project.meshes[0].extra.get("colour", {}))
        out["undo"] = st.history.undo_label
        out["tinted_draws"] = sum(d.variant.tint for d in shown["plan"].draws)
        tinted = shown["pixels"]
        ctx.set_ref("Preview")
        ctx.item_click("**/Light")
        frames(ctx, 3)
        out["light"] = app.light
        app.light = (60.0, 0.0)
        frames(ctx, 4)
        out["light_draws"] = all(d.variant.light for d in shown["plan"].draws if d.sphere)
        lit = shown["pixels"]
        app.on_frame_end = None
        out["tint_changed"] = int((before != tinted).sum()) if before.shape == tinted.shape else -1
        out["light_changed"] = int((tinted != lit).sum()) if lit.shape == tinted.shape else -1

    run_editor(Project.load(copy_demo(tmp_path)), body)
    assert out["colour"] == {"apple": [200, 200, 200]}, out
    assert out["undo"] == "Colour apple" and out["tinted_draws"] >= 1
    assert out["light"] == (0.0, 0.0) and out["light_draws"]
    assert out["tint_changed"] > 100 and out["light_changed"] > 1000, out
