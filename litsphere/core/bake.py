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
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from litsphere.core import capture, compiled, kernels, limits
from litsphere.core.blur import BlurCache, disk_blur_planes, disk_region, gaussian_planes
from litsphere.core.colour import linear_to_srgb, srgb_to_linear
from litsphere.core.degenerate import planar_warnings
from litsphere.core.fill import PullPushCache, nearest_fill_planes, pull_push_planes, to_hwc
from litsphere.core.images import SourceImage
from litsphere.core.model import Sphere
from litsphere.core.options import BAKE_FILLS, COLOURS, FILTERS
from litsphere.core.raster import (  # re-exported: other layers import them from here
    Layer,
    bake_layer,
    prepare,
    prepare_normals,
    projected_bounds,
    rasterize,
    rasterize_many,
)
from litsphere.core.seams import apply as soften_seams
from litsphere.core.seams import seam_width
from litsphere.errors import DegenerateWarning

__all__ = [
    "BakeResult",
    "BakeSettings",
    "IncrementalBaker",
    "Layer",
    "bake_layer",
    "bake_sphere",
    "composite",
    "finish",
    "prepare",
    "prepare_normals",
    "projected_bounds",
    "rasterize",
]

FILLS = BAKE_FILLS
#: Supersampled bakes composite on a (R k)² grid of sub-samples (16 bytes each, plus the cached
#: layers): R·k is limited to this (256 MiB per grid).
MAX_SUBSAMPLE_GRID = 4096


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
        if (
            isinstance(self.resolution, bool)
            or not isinstance(self.resolution, (int, np.integer))
            or not 1 <= self.resolution <= 8192
        ):
            raise ValueError(f"resolution must be an integer in 1..8192, got {self.resolution!r}")
        if not np.isfinite(self.blur) or self.blur < 0:
            raise ValueError(f"blur must be a finite sigma >= 0, got {self.blur!r}")
        if self.fill not in FILLS:
            raise ValueError(f"fill must be one of {FILLS}, got {self.fill!r}")
        if (
            isinstance(self.supersample, bool)
            or not isinstance(self.supersample, (int, np.integer))
            or not 1 <= self.supersample <= 16
        ):
            raise ValueError(f"supersample must be an integer in 1..16, got {self.supersample!r}")
        if self.supersample > 1 and self.resolution * self.supersample > MAX_SUBSAMPLE_GRID:
            raise ValueError(
                f"supersample {self.supersample} at resolution {self.resolution} needs a "
                f"{self.resolution * self.supersample}² sub-sample grid; resolution × supersample "
                f"must be at most {MAX_SUBSAMPLE_GRID}"
            )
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


def composite(layers: Sequence[Layer | None], resolution: int, supersample: int = 1) -> np.ndarray:
    """Layers 'over' in list order (a later one covers an earlier one) -> (R, R, 4) premultiplied.

    With supersample k > 1 the layers are on the k-times finer sub-sample grid (as ``rasterize``
    makes them): they composite per sub-sample, then each texel averages its k x k sub-samples,
    so two triangles that share an edge inside a texel add up to full coverage.
    (The result is a view of a channel-first array; pass it on as it is.)
    """
    total = _composite_grid(layers, resolution * supersample)
    if supersample > 1:
        total = box_average(total, supersample)
    return total.transpose(1, 2, 0)


def _composite_grid(layers: Sequence[Layer | None], n: int) -> np.ndarray:
    """'over' of the layers on an n x n grid -> (4, n, n) float32."""
    total = np.zeros((4, n, n), dtype=np.float32)
    pairs = [
        (total[:, layer.slices[0], layer.slices[1]], layer.rgba.transpose(2, 0, 1))
        for layer in layers
        if layer is not None
    ]
    lib = kernels.get()
    if lib is not None:  # one call for all layers, the same bits
        compiled.over(lib, pairs)
        return total
    for dst, src in pairs:
        _over(dst, src)
    return total


def _over(dst: np.ndarray, src: np.ndarray) -> None:
    """dst = src 'over' dst, in place; both (4, h, w) premultiplied (dst may be a view)."""
    lib = kernels.get()
    if lib is not None and dst.dtype == src.dtype == np.float32:
        compiled.over(lib, [(dst, src)])
        return
    dst *= 1.0 - src[3]
    dst += src


def box_average(grid: np.ndarray, k: int) -> np.ndarray:
    """(C, n k, m k) sub-samples -> (C, n, m) texel means, float32."""
    c, h, w = grid.shape
    return grid.reshape(c, h // k, k, w // k, k).mean(axis=(2, 4), dtype=np.float32)


def finish(
    total: np.ndarray,
    settings: BakeSettings,
    *,
    cache: PullPushCache | None = None,
    dirty: tuple[slice, slice] | None = None,
    blur_cache: BlurCache | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Premultiplied (R, R, 4) -> (rgb (R, R, 3) float32 after fill and blur, coverage (R, R)).

    cache, dirty : see ``fill.pull_push_planes`` (the incremental baker's drag frames).
    blur_cache : the BlurCache of the previous call: the blur is redone only around the texels
        whose filled colour changed (``blur.disk_blur_planes``); bit for bit the same result.
    """
    planes = np.asarray(total, dtype=np.float32).transpose(2, 0, 1)  # channel-first view
    coverage = np.clip(planes[3], 0.0, 1.0)
    # The disk blur reads only the disk: with a blur, holes outside it may be left unfilled.
    where = disk_region(coverage.shape[0]) if settings.blur > 0.0 else None
    if settings.fill == "pull-push":
        filled = pull_push_planes(planes[:3], coverage, cache=cache, dirty=dirty, where=where)
    elif settings.fill == "nearest":
        filled = nearest_fill_planes(planes[:3], coverage, where=where)
    else:
        filled = planes[:3]
    if settings.blur > 0.0:
        if settings.fill == "none":
            filled = gaussian_planes(filled, settings.blur, cache=blur_cache)
        else:
            filled = disk_blur_planes(filled, settings.blur, cache=blur_cache)
    rgb = to_hwc(filled)
    if settings.colour == "srgb":
        rgb = srgb_to_linear(rgb)
    np.clip(rgb, 0.0, 1.0, out=rgb)
    return rgb, coverage


#: The sRGB-encoded copy of each source image the "srgb" colour knob has sampled, kept as long
#: as the image lives: every baker shares it, so a one-shot ``bake_sphere`` does not re-encode
#: the art on each call (the bench's naive-sRGB rows timed that: 1.2-2.3 s for a 2048² painting).
_SRGB_VIEWS: weakref.WeakKeyDictionary[SourceImage, SourceImage] = weakref.WeakKeyDictionary()


def srgb_view(image: SourceImage) -> SourceImage:
    view = _SRGB_VIEWS.get(image)
    if view is None:
        view = SourceImage(linear_to_srgb(image.rgb), image.alpha, image.path, image.name)
        _SRGB_VIEWS[image] = view
    return view


def usable_triangles(
    sphere: Sphere, images: Mapping, problem=capture.spherical_problem
) -> tuple[
    list[tuple[int, capture.SphericalTriangle, capture.PlanarTriangle]], list[str], list[int]
]:
    """Which spherical triangles of ``sphere`` can be baked: the rules every bake shares.

    A triangle is skipped, with a ``DegenerateWarning`` naming the sphere and its index, when its
    planar triangle does not exist, its image is not in ``images``, or ``problem(normals)`` (by
    default ``capture.spherical_problem``) gives a reason. Returns (usable ``(index, spherical,
    planar)`` in list order, messages, skipped indices); an empty sphere gives one message.
    """
    name = getattr(sphere, "name", "") or "?"
    msgs: list[str] = []
    skipped: list[int] = []
    usable = []
    if not sphere.spherical:
        msgs.append(f"sphere {name!r} has no spherical triangles: the lit sphere is all hole")
    by_id: dict[str, capture.PlanarTriangle] = {}
    for p in sphere.planar:
        by_id.setdefault(p.id, p)
    for index, tri in enumerate(sphere.spherical):
        planar = by_id.get(tri.planar)
        if planar is None:
            reason = f"refers to planar triangle {tri.planar!r}, which does not exist"
        elif planar.image not in images:
            reason = f"its planar triangle {planar.id!r} uses image {planar.image!r}, which is not loaded"
        else:
            reason = problem(tri.normals)
        if reason is None:
            usable.append((index, tri, planar))
            continue
        msg = f"sphere {name!r}: spherical triangle {index} skipped: {reason}"
        warnings.warn(msg, DegenerateWarning, stacklevel=3)
        msgs.append(msg)
        skipped.append(index)
    for msg in planar_warnings(name, (planar for _, _, planar in usable), images):
        warnings.warn(msg, DegenerateWarning, stacklevel=3)  # baked all the same
        msgs.append(msg)
    return usable, msgs, skipped


class IncrementalBaker:
    """Bakes spheres again and again, re-baking only the triangles whose content changed.

    One layer per spherical triangle, keyed by (normals, planar points and midpoints, image,
    resolution, supersample, filter, colour); every call recomposites in list order, refills and
    reblurs. When only one triangle changed since the last call (an editor drag), the composite
    is updated only inside that triangle's old and new bounds, from cached composites of the
    layers below and above it. When nothing changed at all, the previous BakeResult itself is
    returned (treat its arrays as read-only). ``images`` maps image names to SourceImage; assign
    ``.images`` to change them.

    The blur is redone only around the texels whose filled colour changed (``blur.BlurCache``),
    and every result equals a bake from scratch bit for bit. Each call returns new arrays: a
    result handed to another thread is never written to by a later call.
    """

    def __init__(self, images: Mapping[str, SourceImage], *, reblur: bool = True):
        self.images = images
        #: False: re-blur the whole image every call (what the bench compares the re-blur with).
        self.reblur = reblur
        self._layers: dict[tuple, Layer | None] = {}
        self._last: tuple | None = None  # (resolution, keys, layers, total (4, R, R))
        self._split: tuple | None = None  # (index, other keys, below, above)
        self._problems: dict[bytes, str | None] = {}
        self._result: tuple | None = None  # ((keys, settings, msgs), BakeResult) of the last call
        self._fill_cache = PullPushCache()
        self._blur_cache = BlurCache()
        self._texel_avg: np.ndarray | None = None  # (4, R, R) means of the sub-sample composite
        self.last_rebaked = 0  #: how many layers the last call had to bake
        #: The rectangle (rows, cols) the last call re-blurred; None: all of it (or no blur).
        self.last_reblurred: tuple[slice, slice] | None = None

    def clear(self) -> None:
        self._layers.clear()
        self._problems.clear()
        self._last = self._split = self._result = self._texel_avg = None
        self._fill_cache = PullPushCache()
        self._blur_cache = BlurCache()

    def bake(self, sphere: Sphere, settings: BakeSettings | None = None) -> BakeResult:
        st = settings or BakeSettings.for_sphere(sphere)
        limits.check_bake_memory(st)  # InputError before allocating what the machine lacks
        r = st.resolution
        problems: dict[bytes, str | None] = {}

        def problem(normals) -> str | None:  # cached: the editor re-checks every frame
            arr = np.asarray(normals)
            nkey = arr.tobytes() + arr.dtype.char.encode()
            if nkey not in problems:
                hit = self._problems.get(nkey, ...)
                problems[nkey] = capture.spherical_problem(normals) if hit is ... else hit
            return problems[nkey]

        usable, msgs, skipped = usable_triangles(sphere, self.images, problem)
        entries = []  # (key, normals, planar, image)
        for _, tri, planar in usable:
            image = self.images[planar.image]
            if st.colour == "srgb":
                image = srgb_view(image)
            key = (
                tri.normals.tobytes(),
                planar.points.tobytes(),
                planar.midpoints.tobytes(),
                planar.image,
                id(image),
                r,
                st.supersample,
                st.filter,
                st.colour,
            )
            entries.append((key, tri.normals, planar, image))
        todo = {e[0]: e for e in entries if e[0] not in self._layers}
        if todo:
            items = list(todo.values())
            prep = prepare(
                np.stack([np.asarray(e[1], np.float64) for e in items]),
                np.stack([e[2].points for e in items]),
                np.stack([e[2].midpoints for e in items]),
            )
            made = rasterize_many(
                prep, [(i, e[3]) for i, e in enumerate(items)], r, st.supersample, st.filter
            )
            for (key, _, _, _), layer in zip(items, made, strict=True):
                self._layers[key] = layer
        keys = [e[0] for e in entries]
        layers = [self._layers[k] for k in keys]
        self._layers = {k: self._layers[k] for k in keys}
        self._problems = problems
        self.last_rebaked = len(todo)
        width = seam_width(sphere)  # issue 13: soft seams, 0 = off
        if (
            self._result is not None
            and self._result[0] == (keys, st, msgs, width)
            and self._last is not None
        ):
            self.last_reblurred = (slice(0, 0), slice(0, 0))
            return self._result[1]  # nothing changed since the last call: the same result
        previous = self._result[0][1] if self._result is not None else None
        k = st.supersample
        total, dirty = self._composite(r * k, keys, layers)
        if k > 1:
            total, dirty = self._texels(total, k, dirty)
        if previous != st:
            dirty = None  # other settings: the cached first pull level is stale
        rgb, coverage = finish(
            total.transpose(1, 2, 0),
            st,
            cache=self._fill_cache,
            dirty=dirty,
            blur_cache=self._blur_cache if self.reblur else None,
        )
        self.last_reblurred = self._blur_cache.last_box if st.blur > 0.0 and self.reblur else None
        if width > 0.0:
            rgb = soften_seams(sphere, rgb, [i for i in range(len(sphere.spherical))
                                             if i not in skipped])
        result = BakeResult(rgb, coverage, msgs, skipped)
        self._result = ((keys, st, msgs, width), result)
        return result

    def _texels(self, grid: np.ndarray, k: int, dirty: tuple[slice, slice] | None):
        """Texel means of the sub-sample composite, updated only inside ``dirty`` when it can be."""
        r = grid.shape[1] // k
        avg = self._texel_avg
        if dirty is None or avg is None or avg.shape[1] != r:
            self._texel_avg = box_average(grid, k)
            return self._texel_avg, None
        rows, cols = dirty
        if rows.stop <= rows.start or cols.stop <= cols.start:
            return avg, dirty
        t_rows = slice(rows.start // k, -(-rows.stop // k))
        t_cols = slice(cols.start // k, -(-cols.stop // k))
        sub = grid[:, t_rows.start * k : t_rows.stop * k, t_cols.start * k : t_cols.stop * k]
        avg[:, t_rows, t_cols] = box_average(sub, k)
        return avg, (t_rows, t_cols)

    def _composite(
        self, r: int, keys: list, layers: list
    ) -> tuple[np.ndarray, tuple[slice, slice] | None]:
        """(4, n, n) premultiplied composite on the sub-sample grid (n = R k), updated in place
        when one layer changed, and the rows and columns that changed (None: possibly all)."""
        last = self._last
        changed = None
        if last is not None and last[0] == r and len(last[1]) == len(keys):
            diff = [i for i, (a, b) in enumerate(zip(last[1], keys, strict=True)) if a != b]
            if len(diff) == 1:
                changed = diff[0]
            elif not diff:
                return last[3], (slice(0, 0), slice(0, 0))
        dirty = None
        if changed is None:
            total = _composite_grid(layers, r)
            self._split = None
        else:
            i = changed
            others = tuple(keys[:i] + keys[i + 1 :])
            if self._split is None or self._split[0] != i or self._split[1] != others:
                below = _composite_grid(layers[:i], r)
                above = _composite_grid(layers[i + 1 :], r)
                self._split = (i, others, below, above)
            _, _, below, above = self._split
            total = last[3]
            rects = [lay.slices for lay in (last[2][i], layers[i]) if lay is not None]
            if rects:
                rows = slice(min(a.start for a, _ in rects), max(a.stop for a, _ in rects))
                cols = slice(min(b.start for _, b in rects), max(b.stop for _, b in rects))
                region = below[:, rows, cols].copy()
                lay = layers[i]
                if lay is not None:
                    sub = region[
                        :,
                        lay.j0 - rows.start : lay.j0 - rows.start + lay.rgba.shape[0],
                        lay.i0 - cols.start : lay.i0 - cols.start + lay.rgba.shape[1],
                    ]
                    _over(sub, lay.rgba.transpose(2, 0, 1))
                _over(region, above[:, rows, cols])
                total[:, rows, cols] = region
                dirty = (rows, cols)
            else:
                dirty = (slice(0, 0), slice(0, 0))
        self._last = (r, keys, layers, total)
        return total, dirty


def bake_sphere(
    sphere: Sphere, images: Mapping[str, SourceImage], settings: BakeSettings | None = None
) -> BakeResult:
    """Bake a sphere from scratch (see IncrementalBaker for the editor's repeated bakes).

    settings : None uses the sphere's resolution, blur and fill with default knobs.
    """
    return IncrementalBaker(images).bake(sphere, settings)
