"""The Hemisphere window: the baked lit sphere, its spherical triangles as great arcs, drag them."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from litsphere.editor.state import captures, geometry
from litsphere.editor.windows import draw

TITLE = "Hemisphere"
CANVAS = "sphere_canvas"


def gui(app) -> None:
    state = app.state
    wp, ws = imgui.get_window_pos(), imgui.get_window_size()
    app.hemisphere_rect = (wp.x, wp.y, ws.x, ws.y)  # where a dropped image becomes a MatCap
    _toolbar(app)
    avail = imgui.get_content_region_avail()
    size = imgui.ImVec2(max(avail.x, 50.0), max(avail.y, 50.0))
    pos = imgui.get_cursor_screen_pos()
    view = app.disk_view
    view.canvas_pos, view.canvas_size = (pos.x, pos.y), (size.x, size.y)
    imgui.invisible_button(CANVAS, size)
    active, activated = imgui.is_item_active(), imgui.is_item_activated()
    deactivated = imgui.is_item_deactivated()
    dl = imgui.get_window_draw_list()
    dl.push_clip_rect(pos, imgui.ImVec2(pos.x + size.x, pos.y + size.y), True)
    x0, y0 = view.image_pos
    tex = app.gpu.sphere_tex.get(state.sphere_name)
    if tex is not None:  # only the disk stands for normals: draw the map inside it only
        dl.add_image_rounded(imgui.ImTextureRef(tex.glo), imgui.ImVec2(x0, y0),
                             imgui.ImVec2(x0 + view.side, y0 + view.side), imgui.ImVec2(0, 0),
                             imgui.ImVec2(1, 1), draw.IM_COL32(255, 255, 255, 255), view.radius)
    dl.add_circle(draw.vec(view.centre), view.radius, draw.RIM, 128, 1.5)
    _draw_triangles(app, dl)
    dl.pop_clip_rect()
    mouse = np.array(imgui.get_mouse_pos())
    if activated:
        _press(app, mouse)
    elif active and state.drag is not None and state.drag.kind.startswith("spherical"):
        drag_to(app, mouse)
    if deactivated and state.drag is not None and state.drag.kind.startswith("spherical"):
        state.end_drag()  # the whole drag: one undo step
    if imgui.is_item_hovered():
        n = view.screen_to_normal(mouse)
        app.hover_normal = n


def _toolbar(app) -> None:
    state = app.state
    sphere = state.sphere
    imgui.text(f"{state.sphere_name}" if sphere is not None else "(no lit sphere)")
    imgui.same_line()
    n = len(sphere.spherical) if sphere is not None else 0
    imgui.text_disabled(f"{n} spherical triangle{'s' if n != 1 else ''}")
    problem = app.spherical_problem(state.spherical) if state.spherical is not None else None
    if problem:
        imgui.same_line()
        imgui.text_colored(imgui.ImVec4(1.0, 0.35, 0.3, 1.0), f"degenerate: {problem}")
    if sphere is not None and state.sphere_name in app.baking.results and not app.baking.full(state.sphere_name):
        imgui.same_line()
        shown = app.baking.rgb(state.sphere_name)
        imgui.text_disabled(f"(draft, {shown.shape[0]} px)")
    hover = app.hover_normal
    if hover is not None:
        imgui.same_line()
        imgui.text_disabled(f"n = ({hover[0]:+.2f}, {hover[1]:+.2f}, {hover[2]:.2f})")
    app.hover_normal = None


def vertex_positions(app, spherical) -> np.ndarray:
    """Screen positions (3, 2) of the vertices of ``spherical``."""
    return app.disk_view.normal_to_screen(spherical.normals)


def _arcs(view, normals, count: int = 20) -> list[np.ndarray]:
    """The three edges of a spherical triangle as screen polylines, each (count, 2)."""
    n = np.asarray(normals, dtype=np.float64)
    return [view.normal_to_screen(geometry.great_arc(n[i], n[(i + 1) % 3], count))
            for i in range(3)]


_ARC_CACHE: dict[tuple, tuple[list, list, np.ndarray, np.ndarray]] = {}


def _outline(view, normals: np.ndarray) -> tuple[list, list, np.ndarray, np.ndarray]:
    """(subdivision arcs, edge arcs, vertex pixels (3, 2), centre pixel (2,)) of a triangle,
    the arcs as lists of [x, y] pairs; cached per normals and canvas (a frame redraws the
    same triangles: only the dragged one changes)."""
    key = (normals.tobytes(), view.canvas_pos, view.canvas_size)
    hit = _ARC_CACHE.get(key)
    if hit is None:
        if len(_ARC_CACHE) > 4096:  # a circle capture alone is hundreds
            _ARC_CACHE.clear()
        q = np.array([normals[0] + normals[1], normals[1] + normals[2], normals[2] + normals[0]])
        hit = _ARC_CACHE[key] = ([a.tolist() for a in _arcs(view, q, 12)],
                                 [a.tolist() for a in _arcs(view, normals)],
                                 view.normal_to_screen(normals),
                                 view.normal_to_screen(normals.sum(axis=0)))
    return hit


def _draw_triangles(app, dl) -> None:
    state, view = app.state, app.disk_view
    sphere = state.sphere
    if sphere is None:
        return
    order = [k for k in range(len(sphere.spherical)) if k != state.selected_spherical]
    if state.selected_spherical is not None and state.selected_spherical < len(sphere.spherical):
        order.append(state.selected_spherical)  # the selection is drawn on top
    in_sets = tuple(captures.sets_of(sphere))  # their many triangles go unlabelled
    plain = len(order) > draw.FULL_DETAIL_LIMIT
    static, detailed = [], []
    for k in order:
        sph = sphere.spherical[k]
        sel = k == state.selected_spherical
        bad = app.spherical_problem(sph)
        normals = np.asarray(sph.normals, dtype=np.float64)
        if not (sel or bad) and (plain or sph.planar.startswith(in_sets)):  # edges only
            static.append(normals)
        else:
            detailed.append((sph, sel, bad, normals))
    if static:  # one image, re-drawn only when they or the view change (editor.outlines)
        key = b"".join(n.tobytes() for n in static)
        app.outline_layer("hemisphere").draw(
            app.gpu, dl, key, view.canvas_pos, view.canvas_size,
            lambda: [arc for n in static for arc in _outline(view, n)[1]], draw.CAPTURE_EDGE_RGBA)
    for sph, sel, bad, normals in detailed:
        sub, edges, pts, centre = _outline(view, normals)
        for arc in sub:  # the uniform 4-1 subdivision, faint
            draw.polyline(dl, arc, draw.SUBDIVISION_SELECTED if sel else draw.SUBDIVISION, 1.0)
        col = draw.WARNING if bad else (draw.SELECTED if sel else draw.EDGE)
        for arc in edges:
            draw.outlined_polyline(dl, arc, col, 2.5 if sel else 1.5)
        drag = state.drag if sel else None
        for i, p in enumerate(pts):
            on = drag is not None and drag.kind == "spherical_vertex" and drag.index == i
            draw.vertex_handle(dl, p, col if (sel or bad) else draw.VERTEX, on)
        draw.label(dl, centre - 6, f"{sph.planar}", draw.SELECTED if sel else draw.TEXT)
        if bad and sel:
            draw.label(dl, centre + np.array([-6.0, 10.0]), bad, draw.WARNING)


def _press(app, mouse: np.ndarray) -> None:
    state, view = app.state, app.disk_view
    sphere = state.sphere
    if sphere is None:
        return
    order = list(range(len(sphere.spherical)))
    if state.selected_spherical is not None and state.selected_spherical in order:
        order.remove(state.selected_spherical)
        order.insert(0, state.selected_spherical)
    in_sets = tuple(captures.sets_of(sphere))
    for k in order:
        if k != state.selected_spherical and sphere.spherical[k].planar.startswith(in_sets):
            continue  # a capture's triangles show their handles once selected
        i = geometry.nearest(vertex_positions(app, sphere.spherical[k]), mouse, draw.GRAB_RADIUS)
        if i is not None:
            state.select_spherical(k)
            state.begin_drag("spherical_vertex", i)
            return
    n = view.screen_to_normal(mouse)
    for k in reversed(range(len(sphere.spherical))):  # the last drawn is on top
        if geometry.in_spherical_triangle(sphere.spherical[k].normals, n):
            state.select_spherical(k)
            original = np.array(sphere.spherical[k].normals, dtype=np.float64, copy=True)
            state.begin_drag("spherical_move", 0, (n, original))
            return
    state.select_spherical(None)


def drag_to(app, mouse: np.ndarray) -> None:
    """Move the dragged spherical handle to the mouse at screen point ``mouse`` (2,); a no-op
    when it is there already (the editor applies each frame's mouse before baking, then the
    window applies it again)."""
    state = app.state
    sph, drag = state.spherical, state.drag
    if sph is None:
        state.drag = None
        return
    n = app.disk_view.screen_to_normal(mouse)
    if drag.kind == "spherical_vertex":
        state.move_spherical_vertex(drag.index, n, commit=False)
    else:
        grab, original = drag.start
        state.move_spherical(clamp_hemisphere(original @ rotation(grab, n).T), commit=False)


def rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The (3, 3) rotation taking unit a to unit b about their common perpendicular."""
    v = np.cross(a, b)
    c = float(np.clip(a @ b, -1.0, 1.0))
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3)
    k = v / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * (kx @ kx)


def clamp_hemisphere(n: np.ndarray) -> np.ndarray:
    """n : (..., 3) -> unit normals with z >= 0 (back-facing ones pushed onto the rim)."""
    n = np.array(n, dtype=np.float64, copy=True)
    n[..., 2] = np.maximum(n[..., 2], 0.0)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(length > 1e-12, n / np.maximum(length, 1e-300), np.array([0.0, 0.0, 1.0]))
