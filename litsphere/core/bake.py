"""The bake: spherical triangles -> a lit-sphere image (conventions §3), full and incremental.

Per spherical triangle (a *layer*): only the texels inside its projected bounds; per texel (or
each of k x k sub-samples) the inside test against the three edge planes, the piece by sign tests
against the great circles through the arc midpoints, the gnomonic map to the planar point (one
homography per piece, see ``capture.piece_homographies``), a bilinear sample of the source in
linear light, premultiplied by its alpha. Layers composite 'over' in list order; then the
pull-push fill, then the disk-respecting blur.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from litsphere.core import capture
from litsphere.core.blur import disk_blur
from litsphere.core.colour import linear_to_srgb, srgb_to_linear
from litsphere.core.fill import nearest_fill, pull_push
from litsphere.core.images import SourceImage
from litsphere.core.sampling import FILTERS, sample_planes
from litsphere.errors import DegenerateWarning
from litsphere.tolerances import TOL

if TYPE_CHECKING:
    from litsphere.core.project import Sphere

FILLS = ("pull-push", "none", "nearest")
COLOURS = ("linear", "srgb")


@dataclass(frozen=True)
class BakeSettings:
    """How to bake. ``Sphere`` carries the first three; the rest are knobs (bench, editor).

    resolution : texels on a side (16..8192).
    blur : Gaussian sigma in texels, 0 = off.
    fill : "pull-push", "none" or "nearest".
    supersample : k, for k x k sub-samples per texel (anti-aliased edges, fractional coverage).
    filter : source sampling, "bilinear" or "nearest".
    colour : space in which sampling, compositing, fill and blur happen: "linear" (right) or
        "srgb" (the common mistake, for the bench to measure).
    """

    resolution: int = 512
    blur: float = 0.0
    fill: str = "pull-push"
    supersample: int = 1
    filter: str = "bilinear"
    colour: str = "linear"

    def __post_init__(self) -> None:
        if isinstance(self.resolution, bool) or not isinstance(self.resolution, (int, np.integer)) or not 1 <= self.resolution <= 8192:
            raise ValueError(f"resolution must be an integer in 1..8192, got {self.resolution!r}")
        if not np.isfinite(self.blur) or self.blur < 0:
            raise ValueError(f"blur must be a finite sigma >= 0, got {self.blur!r}")
        if self.fill not in FILLS:
            raise ValueError(f"fill must be one of {FILLS}, got {self.fill!r}")
        if isinstance(self.supersample, bool) or not isinstance(self.supersample, (int, np.integer)) or not 1 <= self.supersample <= 16:
            raise ValueError(f"supersample must be an integer in 1..16, got {self.supersample!r}")
        if self.filter not in FILTERS:
            raise ValueError(f"filter must be one of {FILTERS}, got {self.filter!r}")
        if self.colour not in COLOURS:
            raise ValueError(f"colour must be one of {COLOURS}, got {self.colour!r}")

    @classmethod
    def for_sphere(cls, sphere: Sphere, **knobs) -> BakeSettings:
        """The sphere's resolution, blur and fill, plus any knobs (supersample=..., filter=...)."""
        return cls(resolution=sphere.resolution, blur=sphere.blur, fill=sphere.fill, **knobs)


@dataclass
class BakeResult:
    """rgb : (R, R, 3) float32 linear in [0, 1] (after fill and blur).
    coverage : (R, R) float32 in [0, 1], before the fill (0 = hole).
    warnings : one line per skipped triangle or other problem.
    skipped : indices of the spherical triangles that were skipped.
    """

    rgb: np.ndarray
    coverage: np.ndarray
    warnings: list[str] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)


@dataclass
class Layer:
    """One spherical triangle's contribution: premultiplied rgba over rows j0:j1, columns i0:i1."""

    j0: int
    i0: int
    rgba: np.ndarray  # (h, w, 4) float32

    @property
    def slices(self) -> tuple[slice, slice]:
        return slice(self.j0, self.j0 + self.rgba.shape[0]), slice(self.i0, self.i0 + self.rgba.shape[1])


def _arc_extent(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[xmin, xmax, ymin, ymax] of the great-circle arc a -> b (unit vectors), bulges included."""
    pts = [a, b]
    cosang = float(np.dot(a, b))
    u = b - cosang * a
    nu = np.linalg.norm(u)
    if nu > 1e-12:
        u = u / nu
        theta = np.arctan2(nu, cosang)
        for c in (0, 1):
            phi = np.arctan2(u[c], a[c])
            for t in (phi, phi + np.pi, phi - np.pi):
                if 0.0 < t < theta:
                    pts.append(a * np.cos(t) + u * np.sin(t))
    p = np.array(pts)
    return np.array([p[:, 0].min(), p[:, 0].max(), p[:, 1].min(), p[:, 1].max()])


def projected_bounds(normals: np.ndarray) -> np.ndarray:
    """Bounds [xmin, xmax, ymin, ymax] of a spherical triangle's projection onto the disk.

    normals : (3, 3) unit. Not just the vertices' box: an arc can bulge outwards.
    """
    s = normals
    e = np.stack([_arc_extent(s[0], s[1]), _arc_extent(s[1], s[2]), _arc_extent(s[2], s[0])])
    return np.array([e[:, 0].min(), e[:, 1].max(), e[:, 2].min(), e[:, 3].max()])


def prepare_normals(normals: np.ndarray) -> np.ndarray:
    """Normalize (3, 3) normals and clamp slightly back-facing z (within TOL) to 0."""
    s = capture.normalize_normals(np.asarray(normals, dtype=np.float64).reshape(3, 3))
    if np.any(s[:, 2] < 0.0):
        s[:, 2] = np.maximum(s[:, 2], 0.0)
        s = capture.normalize_normals(s)
    return s


def bake_layer(
    normals: np.ndarray,
    planar: capture.PlanarTriangle,
    image: SourceImage,
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
) -> Layer | None:
    """Bake one spherical triangle into a layer; None when it covers no texel.

    normals : (3, 3) -- checked by ``capture.spherical_problem`` beforehand.
    """
    r, k = int(resolution), int(supersample)
    s = prepare_normals(normals)
    xmin, xmax, ymin, ymax = projected_bounds(s)
    i0 = max(int(np.floor((xmin + 1.0) * 0.5 * r)) - 1, 0)
    i1 = min(int(np.floor((xmax + 1.0) * 0.5 * r)) + 2, r)
    j0 = max(int(np.floor((1.0 - ymax) * 0.5 * r)) - 1, 0)
    j1 = min(int(np.floor((1.0 - ymin) * 0.5 * r)) + 2, r)
    if i1 <= i0 or j1 <= j0:
        return None
    h, w = j1 - j0, i1 - i0
    # Sub-sample positions: x along columns, y along rows, broadcast (no (H, W, 3) array).
    sub = (np.arange(k) + 0.5) / k
    x = 2.0 * ((np.arange(i0, i1)[:, None] + sub[None, :]).ravel() / r) - 1.0  # (W,) = (w k,)
    y = 1.0 - 2.0 * ((np.arange(j0, j1)[:, None] + sub[None, :]).ravel() / r)  # (H,) = (h k,)
    r2 = (y * y)[:, None] + (x * x)[None, :]
    inside = r2 <= 1.0
    nz = np.sqrt(np.maximum(1.0 - r2, 0.0))
    planes = capture.classify_planes(s)  # (3, 6)
    tests = np.concatenate([planes[:, :3] / np.linalg.norm(planes[:, :3], axis=0), s.sum(axis=0)[:, None]], axis=1)
    for c in range(4):
        d = (tests[0, c] * x)[None, :] + (tests[1, c] * y)[:, None]
        d += tests[2, c] * nz
        inside &= d >= (-TOL.inside_slack if c < 3 else np.finfo(float).tiny)
    flat = np.flatnonzero(inside)
    if len(flat) == 0:
        return None
    jj, ii = np.divmod(flat, len(x))
    px, py, pz = x[ii], y[jj], nz.ravel()[flat]
    g = planes[:, 3:]
    piece = np.full(len(flat), 3, dtype=np.intp)
    for c in (2, 1, 0):
        piece[g[0, c] * px + g[1, c] * py + g[2, c] * pz > 0.0] = c
    hom = capture.piece_homographies(
        capture.spherical_pieces(s), capture.planar_pieces(planar.points, planar.midpoints)
    )  # (4, 3, 3): n @ hom[p] = (hx, hy, hw)
    hx, hy, hw = (
        hom[:, 0, j].take(piece) * px + hom[:, 1, j].take(piece) * py + hom[:, 2, j].take(piece) * pz
        for j in range(3)
    )
    good = hw > 0.0
    hw = np.where(good, hw, 1.0)
    sx = np.where(good, hx / hw, np.nan)
    sy = hy / hw
    rgba = sample_planes(image, sx, sy, filter)  # (4, N)
    acc = np.zeros((4, len(y) * len(x)), dtype=np.float32)
    acc[:, flat] = rgba
    acc = acc.reshape(4, len(y), len(x))
    if k > 1:
        acc = acc.reshape(4, h, k, w, k).mean(axis=(2, 4), dtype=np.float32)
    np.clip(acc, 0.0, 1.0, out=acc)
    return Layer(j0, i0, acc.transpose(1, 2, 0))


def composite(layers: Sequence[Layer | None], resolution: int) -> np.ndarray:
    """Layers 'over' in list order (a later one covers an earlier one) -> (R, R, 4) premultiplied.

    (The result is a view of a channel-first array; pass it on as it is.)
    """
    total = np.zeros((4, resolution, resolution), dtype=np.float32)
    for layer in layers:
        if layer is None:
            continue
        rows, cols = layer.slices
        region = total[:, rows, cols]
        src = layer.rgba.transpose(2, 0, 1)
        region *= 1.0 - src[3]
        region += src
    return total.transpose(1, 2, 0)


def finish(total: np.ndarray, settings: BakeSettings) -> tuple[np.ndarray, np.ndarray]:
    """Premultiplied (R, R, 4) -> (rgb (R, R, 3) float32 after fill and blur, coverage (R, R))."""
    coverage = np.clip(total[..., 3], 0.0, 1.0)
    premult = total[..., :3]
    if settings.fill == "pull-push":
        rgb = pull_push(premult, coverage)
    elif settings.fill == "nearest":
        rgb = nearest_fill(premult, coverage)
    else:
        rgb = premult.copy()
    if settings.blur > 0.0:
        if settings.fill == "none":
            from scipy import ndimage

            rgb = np.stack([ndimage.gaussian_filter(rgb[..., c], settings.blur, mode="constant") for c in range(3)], axis=2)
        else:
            rgb = disk_blur(rgb, settings.blur)
    if settings.colour == "srgb":
        rgb = srgb_to_linear(rgb)
    return np.clip(rgb, 0.0, 1.0).astype(np.float32, copy=False), coverage.astype(np.float32, copy=False)


def _srgb_view(image: SourceImage, cache: dict) -> SourceImage:
    key = id(image)
    hit = cache.get(key)
    if hit is None or hit[0] is not image:
        hit = (image, SourceImage(linear_to_srgb(image.rgb), image.alpha, image.path, image.name))
        cache[key] = hit
    return hit[1]


class IncrementalBaker:
    """Bakes spheres again and again, re-baking only the triangles whose content changed.

    One layer per spherical triangle, keyed by (normals, planar points and midpoints, image,
    resolution, supersample, filter, colour); every call recomposites in list order, refills and
    reblurs. ``images`` maps image names to SourceImage; assign ``.images`` to change them.
    """

    def __init__(self, images: Mapping[str, SourceImage]):
        self.images = images
        self._layers: dict[tuple, Layer | None] = {}
        self._srgb: dict = {}
        self.last_rebaked = 0  #: how many layers the last call had to bake

    def clear(self) -> None:
        self._layers.clear()

    def bake(self, sphere: Sphere, settings: BakeSettings | None = None) -> BakeResult:
        st = settings or BakeSettings.for_sphere(sphere)
        name = getattr(sphere, "name", "") or "?"
        r = st.resolution
        msgs: list[str] = []
        skipped: list[int] = []
        used: dict[tuple, Layer | None] = {}
        layers: list[Layer | None] = []
        rebaked = 0
        if not sphere.spherical:
            msgs.append(f"sphere {name!r} has no spherical triangles: the lit sphere is all hole")
        for index, tri in enumerate(sphere.spherical):
            planar = sphere.planar_by_id(tri.planar)
            reason = None
            if planar is None:
                reason = f"refers to planar triangle {tri.planar!r}, which does not exist"
            elif planar.image not in self.images:
                reason = f"its planar triangle {planar.id!r} uses image {planar.image!r}, which is not loaded"
            else:
                reason = capture.spherical_problem(tri.normals)
            if reason is not None:
                msg = f"sphere {name!r}: spherical triangle {index} skipped: {reason}"
                warnings.warn(msg, DegenerateWarning, stacklevel=2)
                msgs.append(msg)
                skipped.append(index)
                continue
            image = self.images[planar.image]
            if st.colour == "srgb":
                image = _srgb_view(image, self._srgb)
            key = (
                tri.normals.tobytes(), planar.points.tobytes(), planar.midpoints.tobytes(),
                planar.image, id(image), r, st.supersample, st.filter, st.colour,
            )
            if key in used:
                layer = used[key]
            elif key in self._layers:
                layer = self._layers[key]
            else:
                layer = bake_layer(tri.normals, planar, image, r, st.supersample, st.filter)
                rebaked += 1
            used[key] = layer
            layers.append(layer)
        self._layers = used
        self.last_rebaked = rebaked
        rgb, coverage = finish(composite(layers, r), st)
        return BakeResult(rgb, coverage, msgs, skipped)


def bake_sphere(
    sphere: Sphere, images: Mapping[str, SourceImage], settings: BakeSettings | None = None
) -> BakeResult:
    """Bake a sphere from scratch (see IncrementalBaker for the editor's repeated bakes).

    settings : None uses the sphere's resolution, blur and fill with default knobs.
    """
    return IncrementalBaker(images).bake(sphere, settings)


def with_settings(settings: BakeSettings, **changes) -> BakeSettings:
    """A copy of settings with some fields changed (validated again)."""
    return replace(settings, **changes)
