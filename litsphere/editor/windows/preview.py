"""The Preview window: the scene shaded live with one lit sphere per part; orbit, zoom, pan, pick."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from litsphere.core.projectfile.options import LOOKUPS
from litsphere.editor.windows import draw, toolbar
from litsphere.editor.windows.shapes import SHAPES
from litsphere.render.camera import OrbitCamera

TITLE = "Preview"
CANVAS = "preview_canvas"


def camera(app):
    """The OrbitCamera of the preview, fitted to the loaded meshes (conventions §2)."""
    v = app.state.view
    cam = OrbitCamera(yaw=v.yaw, pitch=v.pitch, fov=30.0, ortho=v.ortho,
                      distance_scale=v.distance_scale, pan=v.pan)
    centre, radius = scene_bounds(app)
    cam.fit(centre, radius)
    return cam


def scene_bounds(app) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius of the loaded meshes (conventions §2), cached per mesh list."""
    r = app.gpu.renderer if app.gpu else None
    if r is None or not r.meshes:
        return np.zeros(3), 1.0
    key = tuple(id(m) for m in r.meshes)
    cached = getattr(app, "_bounds", None)
    if cached is None or cached[0] != key:
        app._bounds = cached = (key, r.bounds())
    return cached[1]


def busy_text(loading: list[tuple[str, float]]) -> str:
    """What the preview says while meshes load: names, seconds, a spinner that turns."""
    spin = "|/-\\"[int(max(t for _, t in loading) * 4) % 4]
    return "\n".join(f"{spin} Loading {name}... {t:.0f} s" for name, t in loading)


def light_control(app) -> None:
    """The light that moves (issue 23): a checkbox, and yaw and pitch (degrees, relative to the
    camera) while it is on; the renderer turns both passes of every lit sphere on the GPU."""
    changed, on = imgui.checkbox("Light", app.light is not None)
    if imgui.is_item_hovered():
        imgui.set_tooltip("Turn the lighting relative to the camera (the lit spheres as captured "
                          "when off)")
    if changed:
        app.light = (0.0, 0.0) if on else None
    if app.light is None:
        return
    imgui.same_line()
    imgui.set_next_item_width(imgui.get_font_size() * 9)
    moved, angles = imgui.drag_float2("##light", list(app.light), 0.5, -180.0, 180.0, "%.0f°")
    if moved:
        app.light = tuple(float(min(max(a, -180.0), 180.0)) for a in angles)


def gui(app) -> None:
    state = app.state
    v = state.view
    no_mesh = not app.state.project.meshes
    flow = toolbar.Flow()
    em = imgui.get_font_size()
    if no_mesh:  # the edited sphere on a default shape
        flow.place(em * 5)
        imgui.set_next_item_width(em * 5)
        k = SHAPES.index(v.default_shape) if v.default_shape in SHAPES else 0
        changed, k = imgui.combo("##shape", k, list(SHAPES))
        if changed:
            v.default_shape = SHAPES[k]
        if imgui.is_item_hovered():
            imgui.set_tooltip("No mesh loaded: the shape that wears the edited lit sphere")
    flow.place(toolbar.checkbox_width("Orthographic"))
    _, v.ortho = imgui.checkbox("Orthographic", v.ortho)
    flow.place(em * 8 + imgui.get_style().item_inner_spacing.x + toolbar.text_width("Lookup"))
    imgui.set_next_item_width(em * 8)
    changed, k = imgui.combo("Lookup", LOOKUPS.index(v.lookup) if v.lookup in LOOKUPS else 0, list(LOOKUPS))
    if changed:
        v.lookup = LOOKUPS[k]
    flow.place(toolbar.button_width("Reset view"))
    if imgui.button("Reset view"):
        v.yaw, v.pitch, v.distance_scale, v.pan = 25.0, 10.0, 1.0, (0.0, 0.0)
    imgui.same_line()
    light_control(app)
    avail = imgui.get_content_region_avail()
    w, h = int(max(avail.x, 32)), int(max(avail.y, 32))
    pos = imgui.get_cursor_screen_pos()
    app.preview_rect = (pos.x, pos.y, w, h)
    tex = app.render_preview(w, h, cached=True)
    if tex is not None:
        imgui.image(imgui.ImTextureRef(tex.glo), imgui.ImVec2(w, h), imgui.ImVec2(0, 1),
                    imgui.ImVec2(1, 0))
        imgui.set_cursor_screen_pos(pos)
    flags = (imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right
             | imgui.ButtonFlags_.mouse_button_middle)
    imgui.invisible_button(CANVAS, imgui.ImVec2(w, h), flags)
    if no_mesh:
        line = imgui.get_text_line_height_with_spacing()  # at the bottom, below the shape
        draw.label(imgui.get_window_draw_list(), (pos.x + 12, pos.y + h - 2 * line - 8),
                   f"No mesh: the edited sphere on a {v.default_shape}.\n"
                   "File > Load mesh... or drop an OBJ, PLY, STL, OFF or glTF file")
    loading = app.loading()
    if loading:
        draw.label(imgui.get_window_draw_list(), (pos.x + 12, pos.y + 12), busy_text(loading))
    io = imgui.get_io()
    if imgui.is_item_hovered() and not imgui.is_item_active() and io.mouse_delta.x == 0 == io.mouse_delta.y:
        imgui.set_item_tooltip("drag: orbit | right-drag: pan | wheel: zoom\n"
                               "click a part: it wears the edited lit sphere\n"
                               "Alt+click a part: edit the lit sphere it wears")
    if imgui.is_item_hovered() and io.mouse_wheel != 0.0:
        v.distance_scale = float(np.clip(v.distance_scale * 0.9 ** io.mouse_wheel, 0.05, 20.0))
    app.orbiting = imgui.is_item_active() and io.mouse_drag_max_distance_sqr[0] >= 9.0
    if imgui.is_item_active():
        d = io.mouse_delta
        if imgui.is_mouse_down(0):
            v.yaw -= d.x * 0.4
            v.pitch = float(np.clip(v.pitch + d.y * 0.4, -89.0, 89.0))
        elif imgui.is_mouse_down(1) or imgui.is_mouse_down(2):
            scale = 2.0 * v.distance_scale / max(h, 1)
            v.pan = (v.pan[0] - d.x * scale, v.pan[1] + d.y * scale)
    if imgui.is_item_deactivated() and imgui.is_mouse_released(0):
        drag = io.mouse_drag_max_distance_sqr[0]
        if drag < 9.0:
            m = imgui.get_mouse_pos()
            app.pick_part(m.x - pos.x, m.y - pos.y, pick_sphere=io.key_alt)
