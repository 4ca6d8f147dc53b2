"""The bake: spherical triangles -> a lit-sphere image (conventions §3), from scratch.

Per spherical triangle (a *layer*, ``core.raster``): only the texels inside its projected
bounds; per texel (or each of k x k sub-samples) the inside test against the three edge planes,
the piece by sign tests against the great circles through the arc midpoints, the gnomonic map to
the planar point (one homography per piece, see ``mapping.piece_homographies``), a bilinear
sample of the source in linear light, premultiplied by its alpha. Layers composite 'over' in
list order; then the pull-push fill, then the disk-respecting blur, then the soft seams.

``bake_sphere`` is that flow once; ``core.incremental.IncrementalBaker`` is the editor's
repeated bake, made of the same steps with caches, and gives the same bits.
"""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from litsphere.core.baking.blur import BlurCache, disk_blur_planes, disk_region, gaussian_planes
from litsphere.core.baking.current_backend import current
from litsphere.core.baking.fill import PullPushCache, deliver, nearest_fill_planes, pull_push_planes
from litsphere.core.baking.raster import Layer, composite_compiled, rasterize_many
from litsphere.core.baking.raster_sample import Sampler
from litsphere.core.baking.raster_setup import prepare
from litsphere.core.baking.seams import apply as soften_seams
from litsphere.core.baking.seams import seam_width
from litsphere.core.files.colour import linear_to_srgb, srgb_to_linear
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry import capture
from litsphere.core.geometry.degenerate import planar_warnings
from litsphere.core.projectfile import limits
from litsphere.core.projectfile.model import Sphere
from litsphere.core.projectfile.options import BAKE_FILLS, COLOURS, FILTERS
from litsphere.core.projectfile.schema import check_resolution
from litsphere.errors import DegenerateWarning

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
        check_resolution(self.resolution)  # the file's range (core.schema), 16..8192
        if not np.isfinite(self.blur) or self.blur < 0:
            raise ValueError(f"blur must be a finite sigma >= 0, got {self.blur!r}")
        if self.fill not in BAKE_FILLS:
            raise ValueError(f"fill must be one of {BAKE_FILLS}, got {self.fill!r}")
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


def composite(
    layers: Sequence[Layer | None], resolution: int, supersample: int = 1, *, backend=None
) -> np.ndarray:
    """Layers 'over' in list order (a later one covers an earlier one) -> (R, R, 4) premultiplied.

    With supersample k > 1 the layers are on the k-times finer sub-sample grid (as
    ``raster.rasterize_many`` makes them): they composite per sub-sample, then each texel
    averages its k x k sub-samples, so two triangles that share an edge inside a texel add up
    to full coverage.
    (The result is a view of a channel-first array; pass it on as it is.)
    """
    total = composite_grid(layers, resolution * supersample, backend=backend)
    if supersample > 1:
        total = box_average(total, supersample)
    return total.transpose(1, 2, 0)


def composite_grid(layers: Sequence[Layer | None], n: int, *, backend=None) -> np.ndarray:
    """'over' of the layers on an n x n grid -> (4, n, n) float32."""
    total = np.zeros((4, n, n), dtype=np.float32)
    current(backend).over_all([
        (total[:, layer.slices[0], layer.slices[1]], layer.rgba.transpose(2, 0, 1))
        for layer in layers
        if layer is not None
    ])
    return total


def over_all(pairs: Sequence[tuple[np.ndarray, np.ndarray]], *, backend=None) -> None:
    """dst = src 'over' dst, in place, for each (dst, src) pair in order; both (4, h, w)
    premultiplied (dst may be a view). On the ``backend`` (None: the CPU one chosen now)."""
    current(backend).over_all(pairs)


def over(dst: np.ndarray, src: np.ndarray, *, backend=None) -> None:
    """:func:`over_all` of one pair."""
    current(backend).over_all([(dst, src)])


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
    backend=None,
) -> tuple[np.ndarray, np.ndarray]:
    """Premultiplied (R, R, 4) -> (rgb (R, R, 3) float32 after fill and blur, coverage (R, R)).

    cache, dirty : see ``fill.pull_push_planes`` (the incremental baker's drag frames).
    blur_cache : the BlurCache of the previous call: the blur is redone only around the texels
        whose filled colour changed (``blur.disk_blur_planes``); bit for bit the same result.
    backend : the ``core.backend`` whose CPU part fills and blurs (None: the CPU one chosen now).
    """
    backend = current(backend).cpu
    planes = np.asarray(total, dtype=np.float32).transpose(2, 0, 1)  # channel-first view
    coverage = np.clip(planes[3], 0.0, 1.0)
    # The disk blur reads only the disk: with a blur, holes outside it may be left unfilled.
    where = disk_region(coverage.shape[0]) if settings.blur > 0.0 else None
    # The step that makes the last planes writes them channel-last (and clamped unless an sRGB
    # decode comes after) into ``rgb`` when it can: no separate transpose and clamp passes.
    rgb = np.empty(coverage.shape + (3,), dtype=np.float32)
    clip = settings.colour != "srgb"
    last = settings.blur <= 0.0
    if settings.fill == "pull-push":
        filled = pull_push_planes(planes[:3], coverage, cache=cache, dirty=dirty, where=where,
                                  out=rgb if last else None, clip=clip and last, backend=backend)
    elif settings.fill == "nearest":
        filled = nearest_fill_planes(planes[:3], coverage, where=where)
    else:
        filled = planes[:3]
    if settings.blur > 0.0:
        if settings.fill == "none":
            filled = gaussian_planes(filled, settings.blur, cache=blur_cache, backend=backend)
        else:
            filled = disk_blur_planes(filled, settings.blur, cache=blur_cache, out=rgb, clip=clip,
                                      backend=backend)
    if filled is not rgb:
        deliver(filled, rgb, clip)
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


def colour_view(image: SourceImage, colour: str) -> SourceImage:
    """The image a bake samples under the ``colour`` knob: ``image`` itself ("linear") or its
    kept sRGB-encoded view ("srgb", :func:`srgb_view`)."""
    return srgb_view(image) if colour == "srgb" else image


class Usable(NamedTuple):
    """A spherical triangle that can be baked: its index in the sphere's list, it, its planar."""

    index: int
    spherical: capture.SphericalTriangle
    planar: capture.PlanarTriangle


def usable_triangles(
    sphere: Sphere, images: Mapping, problem=capture.spherical_problem
) -> tuple[list[Usable], list[str], list[int]]:
    """Which spherical triangles of ``sphere`` can be baked: the rules every bake shares.

    A triangle is skipped, with a ``DegenerateWarning`` naming the sphere and its index, when its
    planar triangle does not exist, its image is not in ``images``, or ``problem(normals)`` (by
    default ``capture.spherical_problem``) gives a reason. Returns (the usable triangles in list
    order, messages, skipped indices); an empty sphere gives one message.
    """
    name = getattr(sphere, "name", "") or "?"
    msgs: list[str] = []
    skipped: list[int] = []
    usable: list[Usable] = []
    if not sphere.spherical:
        msgs.append(f"sphere {name!r} has no spherical triangles: the lit sphere is all hole")
    by_id: dict[str, capture.PlanarTriangle] = {}
    for p in sphere.planar:
        by_id.setdefault(p.id, p)
    batch = None  # the default check runs on all triangles at once
    if problem is capture.spherical_problem:
        batch = capture.spherical_problems([tri.normals for tri in sphere.spherical])
    for index, tri in enumerate(sphere.spherical):
        planar = by_id.get(tri.planar)
        if planar is None:
            reason = f"refers to planar triangle {tri.planar!r}, which does not exist"
        elif planar.image not in images:
            reason = f"its planar triangle {planar.id!r} uses image {planar.image!r}, which is not loaded"
        else:
            reason = problem(tri.normals) if batch is None else batch[index]
        if reason is None:
            usable.append(Usable(index, tri, planar))
            continue
        msg = f"sphere {name!r}: spherical triangle {index} skipped: {reason}"
        warnings.warn(msg, DegenerateWarning, stacklevel=3)
        msgs.append(msg)
        skipped.append(index)
    for msg in planar_warnings(name, (planar for _, _, planar in usable), images):
        warnings.warn(msg, DegenerateWarning, stacklevel=3)  # baked all the same
        msgs.append(msg)
    return usable, msgs, skipped


class LayerInput(NamedTuple):
    """What one layer is baked from: normals (3, 3) of the spherical triangle, its planar
    triangle, and the source it samples (``source_for``)."""

    normals: np.ndarray
    planar: capture.PlanarTriangle
    source: SourceImage


def _prepare_items(items: Sequence[LayerInput]):
    return prepare(
        np.stack([np.asarray(item.normals, np.float64) for item in items]),
        np.stack([item.planar.points for item in items]),
        np.stack([item.planar.midpoints for item in items]),
    )


def bake_composite(
    items: Sequence[LayerInput], settings: BakeSettings, sampler: Sampler | None = None,
    *, backend=None,
) -> np.ndarray:
    """``composite(bake_layers(items, settings, sampler), ...)`` -> (R, R, 4) premultiplied, on
    the ``backend`` (None: the CPU one chosen now; the kernels composite straight into the
    grid, without the layers a one-shot bake does not keep)."""
    return current(backend, sampler).composite(items, settings, sampler)


def composite_straight(lib, items: Sequence[LayerInput], settings: BakeSettings) -> np.ndarray:
    """:func:`bake_composite` on the compiled kernels (``raster.composite_compiled``)."""
    r, k = settings.resolution, settings.supersample
    if not items:  # nothing to raster: the empty composite, as bake_composite's
        return np.zeros((4, r, r), dtype=np.float32).transpose(1, 2, 0)
    total = composite_compiled(
        lib, _prepare_items(items), [(i, item.source) for i, item in enumerate(items)], r, k,
        settings.filter,
    )
    if k > 1:
        total = box_average(total, k)
    return total.transpose(1, 2, 0)


def bake_layers(
    items: Sequence[LayerInput], settings: BakeSettings, sampler: Sampler | None = None,
    *, backend=None,
) -> list[Layer | None]:
    """One layer per item, in order (None: it covers no texel); on the sub-sample grid when
    settings.supersample > 1. sampler: see ``raster.rasterize_many``."""
    if not items:
        return []
    prep = _prepare_items(items)
    return rasterize_many(
        prep,
        [(i, item.source) for i, item in enumerate(items)],
        settings.resolution,
        settings.supersample,
        settings.filter,
        sampler,
        backend=backend,
    )


def source_for(images: Mapping[str, SourceImage], key: str, settings: BakeSettings) -> SourceImage:
    """The source a bake samples for image ``key``: the image, or its sRGB view for the "srgb"
    colour knob."""
    return colour_view(images[key], settings.colour)


def with_seams(sphere: Sphere, rgb: np.ndarray, skipped: Sequence[int]) -> np.ndarray:
    """The soft seams of issue 13 (``core.seams``) on a finished (R, R, 3) bake; unchanged when
    the sphere has no seam_width."""
    if seam_width(sphere) <= 0.0:
        return rgb
    skip = set(skipped)
    return soften_seams(sphere, rgb, [i for i in range(len(sphere.spherical)) if i not in skip])


def check_bake_arguments(sphere: Any, images: Any, settings: Any) -> None:
    """TypeError naming the argument of :func:`bake_sphere` that is not what it takes (a sphere
    replaced by a string, settings given as a string, images as a list)."""
    if not isinstance(sphere, Sphere):
        raise TypeError(f"sphere must be a litsphere Sphere, got {type(sphere).__name__}")
    for key in ("planar", "spherical"):
        if not isinstance(getattr(sphere, key), list | tuple):
            raise TypeError(f"sphere.{key} must be a list, got {type(getattr(sphere, key)).__name__}")
    if not isinstance(images, Mapping):
        raise TypeError(f"images must be a mapping of image name -> SourceImage, got "
                        f"{type(images).__name__}")
    if settings is not None and not isinstance(settings, BakeSettings):
        raise TypeError(f"settings must be a BakeSettings or None, got {type(settings).__name__}")


def bake_sphere(
    sphere: Sphere,
    images: Mapping[str, SourceImage],
    settings: BakeSettings | None = None,
    *,
    sampler: Sampler | None = None,
    backend=None,
) -> BakeResult:
    """Bake a sphere from scratch (``core.incremental.IncrementalBaker`` for the editor's
    repeated bakes: the same steps with caches, the same bits).

    settings : None uses the sphere's resolution, blur and fill with default knobs.
    sampler : a source filter in place of settings.filter (``raster_sample.Sampler``; the
        bench's footprint filter), on the numpy raster.
    backend : the ``core.backend`` that bakes (None: the CPU one chosen now,
        ``core.backend.cpu``; ``core.bake_policy.choose`` gives the one a user's bake runs on).
    """
    check_bake_arguments(sphere, images, settings)
    st = settings or BakeSettings.for_sphere(sphere)
    backend = current(backend, sampler)
    limits.check_bake_memory(st)  # InputError before allocating what the machine lacks
    usable, msgs, skipped = usable_triangles(sphere, images)
    items = [
        LayerInput(u.spherical.normals, u.planar, source_for(images, u.planar.image, st))
        for u in usable
    ]
    rgb, coverage = finish(backend.composite(items, st, sampler), st, backend=backend)
    return BakeResult(with_seams(sphere, rgb, skipped), coverage, msgs, skipped)
