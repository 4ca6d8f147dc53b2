"""OrbitCamera: orbit, fit-to-bounds, perspective/orthographic matrices (conventions §2), pure numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: The bounding sphere fits the shorter side of the image with this much to spare (§2).
FIT_MARGIN = 1.05


def _check_aspect(aspect: float) -> float:
    aspect = float(aspect)
    if not math.isfinite(aspect) or aspect <= 0:
        raise ValueError(f"aspect must be a positive number, got {aspect!r}")
    return aspect


@dataclass
class OrbitCamera:
    """A camera on a sphere around the scene centre, looking at it with the model's +y up.

    Parameters
    ----------
    yaw, pitch : float
        Degrees. The eye sits at ``c + d (sin yaw cos pitch, sin pitch, cos yaw cos pitch)``:
        yaw = pitch = 0 on the model's +z side, yaw = 90 on +x, pitch = 90 above.
    fov : float
        Perspective field of view in degrees across the shorter side of the image.
    ortho : bool
        Orthographic projection; the shorter side spans ``2 * 1.05 * r``.
    distance_scale : float
        Multiplies the fitted distance (perspective) or the spanned size (orthographic): zoom.
    pan : (2,) float
        Shifts the look-at point along the view's right and up axes, in units of the radius.

    Notes
    -----
    Call :meth:`fit` with the scene's centre and radius before :meth:`view`. With perspective,
    the fitted distance is ``d = 1.05 r / sin(fov / 2)`` so that the bounding sphere just fits.
    """

    yaw: float = 0.0
    pitch: float = 0.0
    fov: float = 30.0
    ortho: bool = False
    distance_scale: float = 1.0
    pan: tuple[float, float] = (0.0, 0.0)
    centre: np.ndarray | None = field(default=None, repr=False)
    radius: float = 1.0

    def fit(self, centre, radius: float) -> OrbitCamera:
        """Frame a bounding sphere: ``centre (3,) float64``, ``radius > 0``. Returns self."""
        c = np.asarray(centre, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"centre must be 3 finite numbers, got {centre!r}")
        r = float(radius)
        if not math.isfinite(r) or r <= 0:
            raise ValueError(f"radius must be a positive number, got {radius!r}")
        self.centre, self.radius = c, r
        return self

    # -- frame -------------------------------------------------------------------------------
    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Model-space unit vectors (right, up, back) of the camera, each ``(3,) float64``.

        ``back`` points from the centre to the eye. ``right = (cos yaw, 0, -sin yaw)`` and
        ``up = back x right``: the same as a look-at with +y up while |pitch| < 90, and its
        continuous limit at the poles.
        """
        self._check_finite()
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        back = np.array([math.sin(y) * math.cos(p), math.sin(p), math.cos(y) * math.cos(p)])
        right = np.array([math.cos(y), 0.0, -math.sin(y)])
        up = np.cross(back, right)
        return right, up, back

    def _check_finite(self) -> None:
        """Refuse NaN or infinite settings, which would give a NaN matrix and a black frame."""
        for name in ("yaw", "pitch", "fov", "distance_scale"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"camera {name} must be a finite number, got {value!r}")
        if not all(math.isfinite(v) for v in self.pan):
            raise ValueError(f"camera pan must be two finite numbers, got {self.pan!r}")

    def distance(self) -> float:
        """Distance from the look-at point to the eye (for ortho: a distance that clears the scene)."""
        if self.ortho:
            return 3.0 * self.radius * max(self.distance_scale, 1.0)
        half = math.radians(self._checked_fov()) / 2.0
        return FIT_MARGIN * self.radius / math.sin(half) * self.distance_scale

    def target(self) -> np.ndarray:
        """The look-at point ``(3,) float64``: the centre shifted by the pan."""
        right, up, _ = self.basis()
        c = self._centre()
        return c + self.radius * (self.pan[0] * right + self.pan[1] * up)

    def eye(self) -> np.ndarray:
        """Eye position ``(3,) float64`` in model space."""
        return self.target() + self.distance() * self.basis()[2]

    def view(self) -> np.ndarray:
        """World-to-view matrix ``(4, 4) float64`` (view space: x right, y up, camera at origin
        looking down -z)."""
        right, up, back = self.basis()
        rot = np.stack([right, up, back])
        m = np.eye(4)
        m[:3, :3] = rot
        m[:3, 3] = -rot @ self.eye()
        return m

    # -- projection ---------------------------------------------------------------------------
    def near_far(self) -> tuple[float, float]:
        """Clip distances that enclose the bounding sphere (with room for zoom and pan)."""
        d, r = self.distance(), self.radius
        reach = r * (1.5 + math.hypot(*self.pan))
        near = max(d - reach, d * 1e-3, 1e-6 * r)
        return near, d + reach

    def half_extents(self, aspect: float) -> tuple[float, float]:
        """(half width, half height) of the orthographic view volume, in model units."""
        aspect = _check_aspect(aspect)
        half_short = FIT_MARGIN * self.radius * self.distance_scale
        return (half_short * aspect, half_short) if aspect >= 1 else (half_short, half_short / aspect)

    def tan_half_fovs(self, aspect: float) -> tuple[float, float]:
        """(tan of half the horizontal fov, tan of half the vertical fov) for a perspective view."""
        aspect = _check_aspect(aspect)
        t = math.tan(math.radians(self._checked_fov()) / 2.0)
        return (t * aspect, t) if aspect >= 1 else (t, t / aspect)

    def projection(self, aspect: float) -> np.ndarray:
        """View-to-clip matrix ``(4, 4) float64`` (OpenGL, depth in [-1, 1]); aspect = W / H."""
        near, far = self.near_far()
        m = np.zeros((4, 4))
        if self.ortho:
            hw, hh = self.half_extents(aspect)
            m[0, 0], m[1, 1] = 1.0 / hw, 1.0 / hh
            m[2, 2] = -2.0 / (far - near)
            m[2, 3] = -(far + near) / (far - near)
            m[3, 3] = 1.0
        else:
            tx, ty = self.tan_half_fovs(aspect)
            m[0, 0], m[1, 1] = 1.0 / tx, 1.0 / ty
            m[2, 2] = -(far + near) / (far - near)
            m[2, 3] = -2.0 * far * near / (far - near)
            m[3, 2] = -1.0
        return m

    # -- helpers -------------------------------------------------------------------------------
    def _centre(self) -> np.ndarray:
        if self.centre is None:
            raise ValueError("OrbitCamera.fit(centre, radius) must be called before use")
        return self.centre

    def _checked_fov(self) -> float:
        if not (0.0 < self.fov < 180.0):
            raise ValueError(f"fov must be in (0, 180) degrees, got {self.fov!r}")
        return self.fov
