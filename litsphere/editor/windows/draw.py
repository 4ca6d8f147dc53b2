"""Small drawing helpers shared by the canvases: colours, handles, polylines (ImGui draw lists)."""

from __future__ import annotations

import numpy as np
from imgui_bundle import IM_COL32, imgui

EDGE = IM_COL32(235, 235, 235, 220)
EDGE_SHADOW = IM_COL32(0, 0, 0, 150)
SELECTED = IM_COL32(255, 200, 40, 255)
SUBDIVISION = IM_COL32(255, 255, 255, 90)
CAPTURE_EDGE_RGBA = (255, 255, 255, 110)  # the unselected triangles of a circle capture
CAPTURE_EDGE = IM_COL32(*CAPTURE_EDGE_RGBA)
#: Beyond this many triangles on a canvas, unselected ones are drawn as thin edges, without
#: handles or labels, as a capture's are (16,000 triangles: open + 10 frames 43 s fully drawn, 12 s so).
FULL_DETAIL_LIMIT = 300
SUBDIVISION_SELECTED = IM_COL32(255, 210, 90, 150)
VERTEX = IM_COL32(255, 255, 255, 255)
MIDPOINT = IM_COL32(255, 140, 40, 255)
WARNING = IM_COL32(255, 70, 60, 255)
PENDING = IM_COL32(90, 200, 255, 255)
RIM = IM_COL32(200, 200, 200, 160)
TEXT = IM_COL32(255, 255, 255, 255)

HANDLE_RADIUS = 6.0  # pixels; the grab radius is a little larger
GRAB_RADIUS = 10.0


def vec(p) -> imgui.ImVec2:
    return imgui.ImVec2(float(p[0]), float(p[1]))


def polyline(dl, points, col: int, thickness: float = 1.5, closed: bool = False) -> None:
    """points : (k, 2) screen pixels (an array, or a list of [x, y] pairs as it is)."""
    pts = points if isinstance(points, list) else np.asarray(points, dtype=np.float64).tolist()
    if len(pts) >= 2:
        dl.add_polyline(pts, col, thickness, imgui.ImDrawFlags_.closed.value if closed else 0)


def outlined_polyline(dl, points, col: int, thickness: float, closed: bool = False) -> None:
    polyline(dl, points, EDGE_SHADOW, thickness + 2.0, closed)
    polyline(dl, points, col, thickness, closed)


def vertex_handle(dl, p, col: int = VERTEX, active: bool = False) -> None:
    r = HANDLE_RADIUS + (2.0 if active else 0.0)
    dl.add_circle_filled(vec(p), r + 1.5, EDGE_SHADOW)
    dl.add_circle_filled(vec(p), r, col)


def midpoint_handle(dl, p, col: int = MIDPOINT, active: bool = False) -> None:
    r = HANDLE_RADIUS - 0.5 + (2.0 if active else 0.0)
    x, y = float(p[0]), float(p[1])
    quad = [imgui.ImVec2(x, y - r), imgui.ImVec2(x + r, y), imgui.ImVec2(x, y + r),
            imgui.ImVec2(x - r, y)]
    dl.add_quad_filled(*[imgui.ImVec2(q.x + (1 if q.x > x else -1 if q.x < x else 0),
                                      q.y + (1 if q.y > y else -1 if q.y < y else 0)) for q in quad],
                       EDGE_SHADOW)
    dl.add_quad_filled(*quad, col)


def label(dl, p, text: str, col: int = TEXT) -> None:
    dl.add_text(imgui.ImVec2(float(p[0]) + 1, float(p[1]) + 1), EDGE_SHADOW, text)
    dl.add_text(vec(p), col, text)
