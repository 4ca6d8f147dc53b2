"""Pure-numpy geometry of the editor's canvases: view transforms, hit tests, arcs, auto-placement.

Screen points are ImGui screen coordinates in pixels (x right, y down). Image points follow
conventions §2 (pixels, origin at the top-left, y down). Disk points are the sphere map's
x (right), y (up) in [-1, 1]; a normal is (x, y, sqrt(1 - x² - y²)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from litsphere.core.geometry.spheremap import texel_axes


@dataclass
class ImageView:
    """Zoom and pan of a source image inside a canvas.

    screen = canvas_pos + offset + zoom * image_point.
    """

    canvas_pos: tuple[float, float] = (0.0, 0.0)
    canvas_size: tuple[float, float] = (1.0, 1.0)
    offset: tuple[float, float] = (0.0, 0.0)
    zoom: float = 1.0
    fitted_for: tuple | None = None
    adjusted: bool = False  # the user zoomed or panned: stop refitting when the canvas resizes

    def to_screen(self, p) -> np.ndarray:
        """p : (..., 2) image pixels -> (..., 2) screen pixels."""
        p = np.asarray(p, dtype=np.float64)
        return np.asarray(self.canvas_pos) + np.asarray(self.offset) + self.zoom * p

    def to_image(self, s) -> np.ndarray:
        """s : (..., 2) screen pixels -> (..., 2) image pixels."""
        s = np.asarray(s, dtype=np.float64)
        return (s - np.asarray(self.canvas_pos) - np.asarray(self.offset)) / self.zoom

    def fit(self, width: int, height: int, margin: float = 0.04) -> None:
        """Zoom so that a width x height image fills the canvas, centred."""
        cw, ch = self.canvas_size
        self.zoom = max(1e-3, min(cw / width, ch / height) * (1.0 - 2.0 * margin))
        self.offset = ((cw - self.zoom * width) / 2.0, (ch - self.zoom * height) / 2.0)

    def zoom_at(self, screen_point, factor: float) -> None:
        """Zoom by ``factor`` keeping the image point under ``screen_point`` fixed."""
        anchor = self.to_image(screen_point)
        self.zoom = float(np.clip(self.zoom * factor, 1e-2, 64.0))
        rel = np.asarray(screen_point) - np.asarray(self.canvas_pos)
        self.offset = tuple(rel - self.zoom * anchor)

    def pan(self, dx: float, dy: float) -> None:
        self.offset = (self.offset[0] + dx, self.offset[1] + dy)


@dataclass
class DiskView:
    """The hemisphere drawn as a disk centred in a square canvas."""

    canvas_pos: tuple[float, float] = (0.0, 0.0)
    canvas_size: tuple[float, float] = (1.0, 1.0)
    margin: float = 8.0

    @property
    def side(self) -> float:
        return max(1.0, min(self.canvas_size))

    @property
    def image_pos(self) -> tuple[float, float]:
        """Top-left screen corner of the square sphere-map image."""
        cw, ch = self.canvas_size
        s = self.side
        return (self.canvas_pos[0] + (cw - s) / 2.0, self.canvas_pos[1] + (ch - s) / 2.0)

    @property
    def centre(self) -> np.ndarray:
        x, y = self.image_pos
        return np.array([x + self.side / 2.0, y + self.side / 2.0])

    @property
    def radius(self) -> float:
        return self.side / 2.0

    def normal_to_screen(self, n) -> np.ndarray:
        """n : (..., 3) normals -> (..., 2) screen pixels (orthographic view along -z)."""
        n = np.asarray(n, dtype=np.float64)
        xy = n[..., :2] / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
        return self.centre + self.radius * xy * np.array([1.0, -1.0])

    def screen_to_normal(self, s) -> np.ndarray:
        """s : (..., 2) screen pixels -> (..., 3) unit normals, clamped onto the front hemisphere."""
        s = np.asarray(s, dtype=np.float64)
        xy = (s - self.centre) / self.radius * np.array([1.0, -1.0])
        return disk_to_normal(xy)


def disk_to_normal(xy) -> np.ndarray:
    """xy : (..., 2) disk points -> (..., 3) unit normals; points outside the disk go to the rim."""
    xy = np.asarray(xy, dtype=np.float64)
    r = np.linalg.norm(xy, axis=-1, keepdims=True)
    xy = np.where(r > 1.0, xy / np.maximum(r, 1e-300), xy)
    z = np.sqrt(np.clip(1.0 - np.sum(xy * xy, axis=-1, keepdims=True), 0.0, 1.0))
    return np.concatenate([xy, z], axis=-1)


def front_unit(n) -> np.ndarray | None:
    """n : (3,) any direction -> the unit normal (3,) float64 with z clamped to >= 0, or None
    when it is zero or not finite. Scaled by its largest component first, so that a typed
    1e308 stays a direction."""
    v = np.array(n, dtype=np.float64).reshape(3)
    v[2] = max(v[2], 0.0)
    big = float(np.max(np.abs(v)))
    if not (np.isfinite(big) and big > 1e-9):
        return None
    v = v / big
    return v / np.linalg.norm(v)


def great_arc(a, b, count: int = 24) -> np.ndarray:
    """Points along the shorter great arc from unit a : (3,) to b : (3,) -> (count, 3)."""
    a = np.asarray(a, dtype=np.float64) / np.linalg.norm(a)
    b = np.asarray(b, dtype=np.float64) / np.linalg.norm(b)
    t = np.linspace(0.0, 1.0, count)[:, None]
    p = (1.0 - t) * a + t * b  # normalized chords: exact great arc (not constant speed)
    norm = np.linalg.norm(p, axis=-1, keepdims=True)
    return np.where(norm > 1e-9, p / np.maximum(norm, 1e-300), a)


def nearest(points, target, radius: float) -> int | None:
    """Index of the point of points : (k, 2) nearest to target : (2,) within radius, else None."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return None
    d = np.linalg.norm(points - np.asarray(target, dtype=np.float64), axis=-1)
    i = int(np.argmin(d))
    return i if d[i] <= radius else None


def segment_parameter(a, b, p) -> float:
    """Parameter t in [0, 1] of the point of segment a-b nearest to p (all (2,) arrays)."""
    a, b, p = (np.asarray(v, dtype=np.float64) for v in (a, b, p))
    d = b - a
    dd = float(d @ d)
    if dd <= 1e-18:
        return 0.5
    return float(np.clip((p - a) @ d / dd, 0.0, 1.0))


def in_planar_triangle(tri, p) -> bool:
    """Whether p : (2,) lies in the triangle tri : (3, 2) (either winding, edges included)."""
    tri = np.asarray(tri, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    signs = []
    for i in range(3):
        a, b = tri[i], tri[(i + 1) % 3]
        signs.append((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
    signs = np.array(signs)
    return bool(np.all(signs >= 0) or np.all(signs <= 0))


def in_spherical_triangle(tri, n) -> bool:
    """Whether unit n : (3,) lies in the spherical triangle tri : (3, 3) (either winding)."""
    tri = np.asarray(tri, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    s = np.array([n @ np.cross(tri[1], tri[2]), n @ np.cross(tri[2], tri[0]),
                  n @ np.cross(tri[0], tri[1])])
    return bool(np.all(s >= 0) or np.all(s <= 0))


def planar_midpoints(points, t) -> np.ndarray:
    """Edge midpoints M01, M12, M20 (conventions §3): points (3, 2), t (3,) -> (3, 2)."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    return np.array([p[0] + t[0] * (p[1] - p[0]), p[1] + t[1] * (p[2] - p[1]),
                     p[2] + t[2] * (p[0] - p[2])])


def free_spot(coverage: np.ndarray | None) -> tuple[np.ndarray, float]:
    """Centre (2,) disk xy and radius of the widest region of the disk not yet covered.

    coverage : (R, R) float in [0, 1] (a bake's coverage before the fill), or None (all free).
    """
    if coverage is None or coverage.size == 0:
        return np.zeros(2), 0.5

    r = coverage.shape[0]
    x, y = texel_axes(r)
    x, y = x[None, :], y[:, None]
    inside = x * x + y * y < 0.97
    free = inside & (coverage < 0.5)
    if not free.any():
        return np.zeros(2), 0.35
    dist = ndimage.distance_transform_edt(free)
    j, i = np.unravel_index(int(np.argmax(dist)), dist.shape)
    radius = float(np.clip(dist[j, i] * 2.0 / r, 0.12, 0.5))
    return np.array([x[0, i], y[j, 0]]), radius


def place_like(points, centre, radius: float) -> np.ndarray:
    """Spherical vertices (3, 3) shaped like the planar triangle points : (3, 2) (image y down),
    centred on disk point centre : (2,), with its farthest vertex at ``radius`` in the disk."""
    p = np.asarray(points, dtype=np.float64)
    d = (p - p.mean(axis=0)) * np.array([1.0, -1.0])
    scale = float(np.max(np.linalg.norm(d, axis=-1)))
    if scale <= 1e-12:  # collinear-at-a-point: an equilateral default
        ang = np.radians([90.0, 210.0, 330.0])
        d, scale = np.stack([np.cos(ang), np.sin(ang)], axis=-1), 1.0
    xy = np.asarray(centre, dtype=np.float64) + d / scale * radius
    # keep the triangle in the disk: shrink towards the centre if a vertex leaves it
    over = float(np.max(np.linalg.norm(xy, axis=-1)))
    if over > 0.98:
        xy = xy * (0.98 / over)
    return disk_to_normal(xy)
