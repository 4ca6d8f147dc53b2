"""The menu bar and the keyboard shortcuts (shown next to each menu item)."""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from litsphere.editor.state import files
from litsphere.editor.state.state import Tool

K = imgui.Key
CTRL, SHIFT = K.mod_ctrl, K.mod_shift


def shortcuts(app) -> None:
    """Global shortcuts; skipped while a text field has the keyboard or a dialog is open.

    Esc closes the innermost thing only: an open menu or popup closes (ImGui does that) and
    nothing else happens; otherwise the tool being used is put down; otherwise the selection
    is dropped. A key tapped quicker than a frame is still seen: ImGui's input queue trickles
    (``runner._post_init``), so its press and its release land in two frames.
    """
    if app.dialog is not None or imgui.get_io().want_text_input:
        return
    popup = app.popup_was_open or any_popup_open()
    a = app.actions
    table = [
        (CTRL | K.z, a.undo), (CTRL | SHIFT | K.z, a.redo), (CTRL | K.y, a.redo),
        (CTRL | K.s, lambda: files.save(app)), (CTRL | SHIFT | K.s, lambda: files.save_as(app)),
        (CTRL | K.o, lambda: files.open_dialog(app)), (CTRL | K.n, lambda: files.new(app)),
        (CTRL | K.q, app.request_close), (K.t, a.toggle_add_tool), (K.c, a.toggle_circle_tool),
        (K.i, a.instance),
        (K.delete, a.delete),
    ]
    if not popup:
        table.append((K.escape, a.cancel))
    elif imgui.is_key_pressed(K.escape, False):  # it closes the menu, and is spent
        imgui.internal.close_popups_except_modals()
    for chord, action in table:
        if imgui.shortcut(chord, imgui.InputFlags_.route_global):
            app.guard(action)


def any_popup_open() -> bool:
    """Whether a menu, popup or modal is open now (at any level)."""
    flags = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
    return imgui.is_popup_open("", flags)


def show(app) -> None:
    """The menus (hello_imgui calls this inside the main menu bar)."""
    state, a = app.state, app.actions
    if imgui.begin_menu("File"):
        if imgui.menu_item("New", "Ctrl+N", False)[0]:
            files.new(app)
        if imgui.menu_item("Open...", "Ctrl+O", False)[0]:
            files.open_dialog(app)
        if imgui.begin_menu("Open recent", bool(app.recent)):
            for p in app.recent:
                if imgui.menu_item(str(p), "", False)[0]:
                    files.open_recent(app, p)
            imgui.end_menu()
        if imgui.menu_item("Save", "Ctrl+S", False)[0]:
            files.save(app)
        if imgui.menu_item("Save as...", "Ctrl+Shift+S", False)[0]:
            files.save_as(app)
        imgui.separator()
        if imgui.menu_item("Load image...", "", False)[0]:
            files.ask_path(app, "Load image", lambda p: files.load_image(app, p), files.IMAGE_EXT)
        if imgui.menu_item("Import MatCap...", "", False)[0]:
            files.ask_path(app, "Import MatCap", lambda p: files.import_matcap(app, p),
                           files.IMAGE_EXT)
        if imgui.begin_menu("Add swatch"):
            for label in files.SWATCHES:
                if imgui.menu_item(label, "", False)[0]:
                    files.add_swatch(app, label)
            imgui.end_menu()
        if imgui.menu_item("Load mesh...", "", False)[0]:
            files.ask_path(app, "Load mesh", lambda p: files.load_mesh(app, p), files.MESH_EXT)
        imgui.separator()
        if imgui.menu_item("Export lit sphere PNG...", "", False)[0]:
            files.ask_path(app, f"Export lit sphere {state.sphere_name!r} as PNG",
                           lambda p: files.export_sphere(app, p), (".png",), save=True,
                           default=files.proposed_path(app, state.sphere_name or "lit_sphere"))
        if imgui.menu_item("Export all lit spheres...", "", False)[0]:
            files.ask_path(app, "Export every lit sphere as <name>.png into the folder",
                           lambda p: files.export_all(app, p), (), save=True)
        if imgui.menu_item("Export render PNG...", "", False)[0]:
            files.ask_path(app, "Export the preview as PNG", lambda p: files.export_render(app, p),
                           (".png",), save=True, default=files.proposed_path(app, "render"))
        imgui.separator()
        if imgui.menu_item("Quit", "Ctrl+Q", False)[0]:
            app.request_close()
        imgui.end_menu()
    if imgui.begin_menu("Edit"):
        u, r = state.history.undo_label, state.history.redo_label
        if imgui.menu_item(f"Undo {u or ''}".strip(), "Ctrl+Z", False, u is not None)[0]:
            app.guard(a.undo)
        if imgui.menu_item(f"Redo {r or ''}".strip(), "Ctrl+Shift+Z / Ctrl+Y", False, r is not None)[0]:
            app.guard(a.redo)
        imgui.separator()
        if imgui.menu_item("Add triangle", "T", state.tool == Tool.ADD_TRIANGLE)[0]:
            app.guard(a.toggle_add_tool)
        if imgui.menu_item("Circle capture", "C", state.tool == Tool.CIRCLE)[0]:
            app.guard(a.toggle_circle_tool)
        if imgui.menu_item("Instance triangle", "I", False, state.planar is not None)[0]:
            app.guard(a.instance)
        if imgui.menu_item("Delete triangle", "Del", False,
                           state.planar is not None or state.spherical is not None)[0]:
            app.guard(a.delete)
        if imgui.menu_item("Deselect / cancel", "Esc", False)[0]:
            app.guard(a.cancel)
        imgui.end_menu()
    hello_imgui.show_view_menu(hello_imgui.get_runner_params())  # its own "View" menu
    if imgui.begin_menu("Help"):
        if imgui.menu_item("Walkthrough (paper, Figure 5)", "", app.show_help)[0]:
            app.show_help = not app.show_help
        imgui.end_menu()
