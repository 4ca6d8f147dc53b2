"""The Source art window: the image with zoom and pan, planar triangles, their handles, the add tool."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from litsphere.core.geometry.circle import Circle
from litsphere.editor.state import captures, geometry
from litsphere.editor.state.state import CircleGesture, Tool
from litsphere.editor.windows import draw, toolbar

TITLE = "Source art"
CANVAS = "art_canvas"


def gui(app) -> None:
    state = app.state
    _toolbar(app)
    image = app.images.get(state.image_name) if state.image_name else None
    avail = imgui.get_content_region_avail()
    size = imgui.ImVec2(max(avail.x, 50.0), max(avail.y, 50.0))
    pos = imgui.get_cursor_screen_pos()
    view = app.art_view
    view.canvas_pos, view.canvas_size = (pos.x, pos.y), (size.x, size.y)
    flags = (imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right
             | imgui.ButtonFlags_.mouse_button_middle)
    imgui.invisible_button(CANVAS, size, flags)
    hovered, active = imgui.is_item_hovered(), imgui.is_item_active()
    activated, deactivated = imgui.is_item_activated(), imgui.is_item_deactivated()
    dl = imgui.get_window_draw_list()
    dl.push_clip_rect(pos, imgui.ImVec2(pos.x + size.x, pos.y + size.y), True)
    if image is None:
        draw.label(dl, (pos.x + 12, pos.y + 12),
                   "No image: File > Load image... or drop one on the window")
        dl.pop_clip_rect()
        return
    w, h = image.size if hasattr(image, "size") else image.rgb.shape[1::-1]
    key = (state.image_name, int(w), int(h))
    if not view.adjusted:
        key = key + (round(size.x / 16), round(size.y / 16))
    if view.fitted_for != key:
        view.fit(w, h)
        view.fitted_for = key
    tex = app.gpu.image_texture(state.image_name, image)
    p0, p1 = view.to_screen((0, 0)), view.to_screen((w, h))
    if app.gpu.has_transparency(image):
        _checker(dl, p0, p1)
    dl.add_image(imgui.ImTextureRef(tex.glo), draw.vec(p0), draw.vec(p1))
    _draw_triangles(app, dl)
    _draw_pending(app, dl)
    _draw_circles(app, dl)
    dl.pop_clip_rect()
    mouse = np.array(imgui.get_mouse_pos())
    if hovered and imgui.get_io().mouse_wheel != 0.0:
        view.zoom_at(mouse, 1.15 ** imgui.get_io().mouse_wheel)
        view.adjusted = True
    if active and (imgui.is_mouse_down(1) or imgui.is_mouse_down(2)):
        d = imgui.get_io().mouse_delta
        view.pan(d.x, d.y)
        view.adjusted = True
        return
    if state.tool == Tool.CIRCLE:
        _circle_gesture(app, view.to_image(mouse), activated, active, deactivated)
        return
    if activated and imgui.is_mouse_down(0):
        _press(app, view.to_image(mouse))
    elif active and state.drag is not None and state.drag.kind.startswith("planar"):
        drag_to(app, view.to_image(mouse))
    if deactivated and state.drag is not None and state.drag.kind.startswith("planar"):
        state.end_drag()  # the whole drag: one undo step


HINT = (0.35, 0.78, 1.0, 1.0)  # the tool in hand's hint
IDLE = (0.55, 0.55, 0.6, 1.0)  # the hint with no tool


def _toolbar(app) -> None:
    """The image combo and the tool buttons, wrapping onto more lines in a narrow window, and
    the active tool's hint on a line of its own (wrapped, never clipped)."""
    state = app.state
    flow = toolbar.Flow()
    names = list(state.project.images)
    if names:
        cur = names.index(state.image_name) if state.image_name in names else 0
        flow.place(hello_em(7))
        imgui.set_next_item_width(hello_em(7))
        changed, cur = imgui.combo("##image", cur, names)
        if changed:
            state.image_name = names[cur]
            state.pending.clear()
    flow.place(toolbar.button_width(ADD_LABEL))
    _tool_button(app, ADD_LABEL, Tool.ADD_TRIANGLE, app.actions.toggle_add_tool,
                 "Click three points on the image to capture a triangle")
    flow.place(toolbar.button_width(CIRCLE_LABEL))
    _tool_button(app, CIRCLE_LABEL, Tool.CIRCLE, app.actions.toggle_circle_tool,
                 "Drag from the centre of a round, shaded region of the art to its rim: its "
                 "triangles map it onto the hemisphere.\nShift while dragging: an ellipse.")
    imgui.begin_disabled(state.planar is None)
    flow.place(toolbar.button_width(INSTANCE_LABEL))
    if imgui.button(INSTANCE_LABEL):
        app.actions.instance()
    flow.place(toolbar.button_width(DELETE_LABEL))
    if imgui.button(DELETE_LABEL):
        app.actions.delete()
    imgui.end_disabled()
    flow.place(toolbar.button_width(FIT_LABEL))
    if imgui.button(FIT_LABEL):
        app.art_view.fitted_for, app.art_view.adjusted = None, False
    zoom = f"{app.art_view.zoom * 100:.0f}%"
    flow.place(toolbar.text_width("0000%"))  # a fixed width: the wrap never follows the zoom
    imgui.text_disabled(zoom)
    toolbar.hint_line(*_hint(state))


def _hint(state) -> tuple[list[str], tuple]:
    """The hint line's variants (longest first) and colour: what the tool in hand wants next."""
    if state.tool == Tool.ADD_TRIANGLE:
        k = len(state.pending) + 1
        return [f"Click point {k} of 3 on the art (Esc cancels)", f"Point {k} of 3 (Esc)",
                f"{k}/3"], HINT
    if state.tool == Tool.CIRCLE:
        if state.gesture is not None:
            return ["r = {:.0f} x {:.0f} px".format(*state.gesture.radii())], HINT
        return ["Drag from the centre of a round region to its rim (Shift: ellipse, Esc cancels)",
                "Drag centre to rim (Shift: ellipse, Esc)", "Centre to rim"], HINT
    return ["T: add a triangle, C: capture a circle, drag a handle to move it",
            "T: triangle, C: circle", "T / C"], IDLE


#: The toolbar's buttons (the layout test finds them by these labels).
ADD_LABEL, CIRCLE_LABEL = "Add triangle (T)", "Circle (C)"
INSTANCE_LABEL, DELETE_LABEL, FIT_LABEL = "Instance (I)", "Delete (Del)", "Fit"
BUTTONS = (ADD_LABEL, CIRCLE_LABEL, INSTANCE_LABEL, DELETE_LABEL, FIT_LABEL)


def _tool_button(app, label: str, tool: Tool, toggle, tip: str) -> None:
    on = app.state.tool == tool
    if on:
        imgui.push_style_color(imgui.Col_.button, imgui.get_style_color_vec4(imgui.Col_.button_active))
    if imgui.button(label):
        toggle()
    if on:
        imgui.pop_style_color()
    if imgui.is_item_hovered():
        imgui.set_tooltip(tip)


def hello_em(n: float) -> float:
    return imgui.get_font_size() * n


def _checker(dl, p0, p1) -> None:
    """A light/dark backdrop so transparent art reads as transparent."""
    dl.add_rect_filled(draw.vec(p0), draw.vec(p1), draw.IM_COL32(92, 92, 96, 255))


def _triangles_here(app):
    sphere = app.state.sphere
    if sphere is None:
        return []
    return [p for p in sphere.planar if p.image == app.state.image_name]


def _draw_triangles(app, dl) -> None:
    view, state = app.art_view, app.state
    tris = _triangles_here(app)
    tris.sort(key=lambda t: t.id == state.selected_planar)  # the selection is drawn on top
    in_sets = tuple(captures.sets_of(state.sphere))  # their many triangles go unlabelled
    plain = len(tris) > draw.FULL_DETAIL_LIMIT
    static = [t for t in tris if t.id != state.selected_planar
              and (plain or t.id.startswith(in_sets))]
    if static:  # edges only, one image re-drawn when they or the view change (editor.outlines)
        pts = np.array([t.points for t in static], dtype=np.float64)  # (n, 3, 2)
        key = (pts.tobytes(), view.zoom, tuple(view.offset))

        def lines():
            screen = view.to_screen(pts.reshape(-1, 2)).reshape(-1, 3, 2)
            return [np.vstack([tri, tri[:1]]) for tri in screen]

        app.outline_layer("art").draw(app.gpu, dl, key, view.canvas_pos, view.canvas_size,
                                      lines, draw.CAPTURE_EDGE_RGBA)
    drawn = {t.id for t in static}
    for planar in tris:
        if planar.id in drawn:
            continue
        sel = planar.id == state.selected_planar
        pts = view.to_screen(planar.points)
        mids = view.to_screen(geometry.planar_midpoints(planar.points, planar.midpoints))
        sub = draw.SUBDIVISION_SELECTED if sel else draw.SUBDIVISION
        draw.polyline(dl, mids, sub, 1.0, closed=True)
        col = draw.SELECTED if sel else draw.EDGE
        draw.outlined_polyline(dl, pts, col, 2.5 if sel else 1.5, closed=True)
        if app.planar_problem(planar):
            draw.outlined_polyline(dl, pts, draw.WARNING, 2.0, closed=True)
        drag = state.drag if sel else None
        for i, p in enumerate(pts):
            on = drag is not None and drag.kind == "planar_vertex" and drag.index == i
            draw.vertex_handle(dl, p, draw.SELECTED if sel else draw.VERTEX, on)
        for i, m in enumerate(mids):
            on = drag is not None and drag.kind == "planar_mid" and drag.index == i
            draw.midpoint_handle(dl, m, draw.MIDPOINT, on)
        draw.label(dl, pts.mean(axis=0) - 6, planar.id, draw.SELECTED if sel else draw.TEXT)


def _draw_pending(app, dl) -> None:
    state = app.state
    if state.tool != Tool.ADD_TRIANGLE or not state.pending:
        return
    pts = app.art_view.to_screen(np.array(state.pending))
    mouse = np.array(imgui.get_mouse_pos())
    chain = np.vstack([pts, mouse[None]])
    draw.outlined_polyline(dl, chain, draw.PENDING, 1.5, closed=len(state.pending) == 2)
    for p in pts:
        draw.vertex_handle(dl, p, draw.PENDING)


def handle_positions(app, planar) -> tuple[np.ndarray, np.ndarray]:
    """Screen positions (3, 2) of the vertices and (3, 2) of the midpoints of ``planar``."""
    view = app.art_view
    return (view.to_screen(planar.points),
            view.to_screen(geometry.planar_midpoints(planar.points, planar.midpoints)))


def _press(app, p_img: np.ndarray) -> None:
    state = app.state
    if state.tool == Tool.ADD_TRIANGLE:
        state.pending.append((float(p_img[0]), float(p_img[1])))
        if len(state.pending) == 3:
            pts = np.array(state.pending)
            state.pending.clear()
            state.tool = Tool.SELECT
            app.actions.add_planar(pts)
        return
    mouse = app.art_view.to_screen(p_img)
    tris = _triangles_here(app)
    in_sets = tuple(captures.sets_of(state.sphere))
    order = sorted(tris, key=lambda t: t.id != state.selected_planar)  # selected first
    for planar in order:
        if planar.id != state.selected_planar and planar.id.startswith(in_sets):
            continue  # a capture's triangles show their handles once selected
        verts, mids = handle_positions(app, planar)
        i = geometry.nearest(verts, mouse, draw.GRAB_RADIUS)
        if i is not None:
            state.select_planar(planar.id)
            state.begin_drag("planar_vertex", i, np.asarray(planar.points[i]) - p_img)
            return
        i = geometry.nearest(mids, mouse, draw.GRAB_RADIUS)
        if i is not None:
            state.select_planar(planar.id)
            state.begin_drag("planar_mid", i)
            return
    for planar in reversed(tris):
        if geometry.in_planar_triangle(planar.points, p_img):
            state.select_planar(planar.id)
            state.begin_drag("planar_move", 0, (p_img.copy(), np.array(planar.points, copy=True)))
            return
    state.select_planar(None)


def drag_to(app, p_img: np.ndarray) -> None:
    """Move the dragged planar handle to image point ``p_img`` (2,); a no-op when it is there
    already (the editor applies each frame's mouse before baking, then the window again)."""
    state = app.state
    planar, drag = state.planar, state.drag
    if planar is None:
        state.drag = None
        return
    if drag.kind == "planar_vertex":
        state.move_planar_vertex(drag.index, p_img + drag.start, commit=False)
    elif drag.kind == "planar_mid":
        i, j = drag.index, (drag.index + 1) % 3
        t = geometry.segment_parameter(planar.points[i], planar.points[j], p_img)
        state.set_midpoint(i, t, commit=False)
    elif drag.kind == "planar_move":
        grab, original = drag.start
        state.move_planar(original + (p_img - grab), commit=False)


# ---------------------------------------------------------------------- the circle tool
def _circle_gesture(app, p_img: np.ndarray, activated: bool, active: bool,
                    deactivated: bool) -> None:
    """Press at the centre, drag to the rim, release: the circle is captured (one undo step)."""
    state = app.state
    shift = imgui.get_io().key_shift
    if activated and imgui.is_mouse_down(0):
        state.gesture = CircleGesture(p_img.copy(), p_img.copy(), shift)
    elif active and state.gesture is not None:
        state.gesture.end, state.gesture.ellipse = p_img.copy(), shift
    if deactivated and state.gesture is not None:
        gesture, state.gesture = state.gesture, None
        rx, ry = gesture.radii()
        state.tool = Tool.SELECT
        app.actions.capture_circle(gesture_circle(gesture.start, rx, ry))


def gesture_circle(centre, rx: float, ry: float):
    """The core Circle of a drag: centre (2,) image pixels, radii along x and y."""
    cx, cy = float(centre[0]), float(centre[1])
    return Circle(cx, cy, rx) if rx == ry else Circle(cx, cy, rx, ry=ry, angle=0.0)


def outline(circle: Circle, count: int = 96) -> np.ndarray:
    """(count, 2) image points on the rim of ``circle`` (the projection of normals z = 0)."""
    t = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return circle.project(np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1))


def _draw_circles(app, dl) -> None:
    """The circle being dragged out, and the circle of the selected capture set."""
    state, view = app.state, app.art_view
    g = state.gesture
    if g is not None:
        draw.outlined_polyline(dl, view.to_screen(outline(gesture_circle(g.start, *g.radii()))),
                               draw.PENDING, 2.0, closed=True)
        draw.vertex_handle(dl, view.to_screen(g.start), draw.PENDING)
    cs = captures.selected(state)
    if cs is not None and cs.image == state.image_name:
        draw.polyline(dl, view.to_screen(outline(cs.circle)), draw.SELECTED, 1.0, closed=True)
