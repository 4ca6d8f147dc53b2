"""The editor's repeated bake: ``bake.bake_sphere``'s steps with caches, the same bits.

One layer per spherical triangle, kept by its content; a call re-bakes only the triangles whose
content changed, updates the composite only where they lie, re-fills (``fill.PullPushCache``) and
re-blurs (``blur.BlurCache``) only what changed. docs/core.md, "Re-baking while dragging".
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from litsphere.core.baking.bake import (
    BakeResult,
    BakeSettings,
    LayerInput,
    bake_layers,
    box_average,
    composite_grid,
    finish,
    over_all,
    source_for,
    usable_triangles,
    with_seams,
)
from litsphere.core.baking.blur import BlurCache
from litsphere.core.baking.current_backend import current
from litsphere.core.baking.fill import PullPushCache
from litsphere.core.baking.raster import Layer
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry import capture
from litsphere.core.projectfile import limits
from litsphere.core.projectfile.bake_key import fields_key, layer_keys
from litsphere.core.projectfile.model import Sphere

Rect = tuple[slice, slice]  # rows, columns
NOTHING: Rect = (slice(0, 0), slice(0, 0))


#: Share of the grid a change may cover for the blur to be redone only around it (above it the
#: whole blur is cheaper than finding and patching what changed). Measured at 512² on the 2-core
#: box, the two ways alternating drag after drag (docs/core.md, "The compiled kernels", item 8):
#: a change of 2-4 % of the grid bakes in 0.80-0.91x the time with the re-blur, the demo skin's
#: spherical triangle (~30 %) in 1.10-1.16x; the blur alone breaks even near a quarter.
REBLUR_AREA = 0.25


class LayerKey(NamedTuple):
    """What a layer's texels depend on: the layer cache's key (``bake_key.layer_keys``: the
    schema's bake fields of the triangle pair, arrays as their bytes), then the bake's knobs."""

    triangle: tuple
    source: int  # id() of the SourceImage sampled (its sRGB view for the "srgb" knob)
    resolution: int
    supersample: int
    filter: str
    colour: str


class Composite(NamedTuple):
    """The last call's composite: on an ``grid``² sub-sample grid (R k), of ``layers`` (keyed by
    ``keys``, in list order), ``total`` (4, grid, grid) premultiplied."""

    grid: int
    keys: list[LayerKey]
    layers: list[Layer | None]
    total: np.ndarray


class Split(NamedTuple):
    """Composites of the layers below and above layer ``index`` ((4, n, n) each), cached while
    the same layer is dragged: ``others`` are the keys of the layers they hold."""

    index: int
    others: tuple[LayerKey, ...]
    below: np.ndarray
    above: np.ndarray


class ResultInputs(NamedTuple):
    """Everything a BakeResult depends on: equal inputs give the same result."""

    keys: list[LayerKey]
    settings: BakeSettings
    messages: list[str]
    sphere: tuple  # bake_key.fields_key: the sphere's own bake fields (seam_width, ...)


class LastResult(NamedTuple):
    inputs: ResultInputs
    result: BakeResult


class IncrementalBaker:
    """Bakes spheres again and again, re-baking only the triangles whose content changed.

    One layer per spherical triangle, keyed by its LayerKey; every call recomposites in list
    order, refills and reblurs. When only one triangle changed since the last call (an editor
    drag), the composite is updated only inside that triangle's old and new bounds, from cached
    composites of the layers below and above it. When nothing changed at all, the previous
    BakeResult itself is returned (treat its arrays as read-only). ``images`` maps image names to
    SourceImage; assign ``.images`` to change them. ``backend``: the CPU ``core.backend`` every
    call bakes on (None: the one chosen at each call, so kernels that arrive later are used).

    The blur is redone only around the texels whose filled colour changed (``blur.BlurCache``),
    and every result equals ``bake.bake_sphere`` bit for bit. Each call returns new arrays: a
    result handed to another thread is never written to by a later call.
    """

    def __init__(self, images: Mapping[str, SourceImage], *, reblur: bool = True, backend=None):
        self.images = images
        self.backend = backend
        #: False: re-blur the whole image every call (what the bench compares the re-blur with).
        self.reblur = reblur
        self._layers: dict[LayerKey, Layer | None] = {}
        self._last: Composite | None = None
        self._split: Split | None = None
        self._problems: dict[bytes, str | None] = {}
        self._result: LastResult | None = None
        self._fill_cache = PullPushCache()
        self._blur_cache = BlurCache()
        self._texel_avg: np.ndarray | None = None  # (4, R, R) means of the sub-sample composite
        self.last_rebaked = 0  #: how many layers the last call had to bake
        #: The rectangle (rows, cols) the last call re-blurred; None: all of it (or no blur).
        self.last_reblurred: Rect | None = None

    def clear(self) -> None:
        self._layers.clear()
        self._problems.clear()
        self._last = self._split = self._result = self._texel_avg = None
        self._fill_cache = PullPushCache()
        self._blur_cache = BlurCache()

    def bake(self, sphere: Sphere, settings: BakeSettings | None = None) -> BakeResult:
        st = settings or BakeSettings.for_sphere(sphere)
        backend = current(self.backend)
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
        keys: list[LayerKey] = []
        todo: dict[LayerKey, LayerInput] = {}  # the layers to rasterize
        triangles = layer_keys([u.spherical for u in usable], [u.planar for u in usable])
        for u, triangle in zip(usable, triangles, strict=True):
            tri, planar = u.spherical, u.planar
            image = source_for(self.images, planar.image, st)
            key = LayerKey(
                triangle,
                id(image),
                r,
                st.supersample,
                st.filter,
                st.colour,
            )
            keys.append(key)
            if key not in self._layers:
                todo.setdefault(key, LayerInput(tri.normals, planar, image))
        if todo:
            made = bake_layers(list(todo.values()), st, backend=backend)
            self._layers.update(zip(todo, made, strict=True))
        layers = [self._layers[k] for k in keys]
        self._layers = {k: self._layers[k] for k in keys}
        self._problems = problems
        self.last_rebaked = len(todo)
        inputs = ResultInputs(keys, st, msgs, fields_key(sphere))
        if self._result is not None and self._result.inputs == inputs and self._last is not None:
            self.last_reblurred = NOTHING
            return self._result.result  # nothing changed since the last call: the same result
        previous = self._result.inputs.settings if self._result is not None else None
        k = st.supersample
        total, dirty = self._composite(r * k, keys, layers, backend)
        if k > 1:
            total, dirty = self._texels(total, k, dirty)
        if previous != st:
            dirty = None  # other settings: the cached first pull level is stale
        # When much of the grid changed (the demo's instanced triangle moves all four of its
        # layers, one of its spherical triangles a third of the grid), comparing and patching the
        # blur's cache costs more than the from-scratch blur,
        # whose outward extension has its own fast path: skip the cache for this call (once it
        # holds a blur). It stays what it was (its input and output still match), so a later call
        # re-blurs, against it, everything that changed since: the same bits either way.
        most = dirty is None or (  # dirty is on the texel grid here (R², after _texels)
            (dirty[0].stop - dirty[0].start) * (dirty[1].stop - dirty[1].start) > REBLUR_AREA * r * r
        )
        reblur = self.reblur and not (most and self._blur_cache.source is not None)
        rgb, coverage = finish(
            total.transpose(1, 2, 0),
            st,
            cache=self._fill_cache,
            dirty=dirty,
            blur_cache=self._blur_cache if reblur else None,
            backend=backend,
        )
        self.last_reblurred = self._blur_cache.last_box if st.blur > 0.0 and reblur else None
        result = BakeResult(with_seams(sphere, rgb, skipped), coverage, msgs, skipped)
        self._result = LastResult(inputs, result)
        return result

    def _texels(self, grid: np.ndarray, k: int, dirty: Rect | None) -> tuple[np.ndarray, Rect | None]:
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
        self, n: int, keys: list[LayerKey], layers: list[Layer | None], backend
    ) -> tuple[np.ndarray, Rect | None]:
        """(4, n, n) premultiplied composite on the sub-sample grid (n = R k), updated in place
        when one layer changed, and the rows and columns that changed (None: possibly all)."""
        last = self._last
        changed = None
        if last is not None and last.grid == n and len(last.keys) == len(keys):
            diff = [i for i, (a, b) in enumerate(zip(last.keys, keys, strict=True)) if a != b]
            if len(diff) == 1:
                changed = diff[0]
            elif not diff:
                return last.total, NOTHING
        dirty = None
        if changed is None:
            total = composite_grid(layers, n, backend=backend)
            self._split = None
        else:
            i = changed
            others = tuple(keys[:i] + keys[i + 1 :])
            split = self._split
            if split is None or split.index != i or split.others != others:
                split = self._split = Split(
                    i, others, composite_grid(layers[:i], n, backend=backend),
                    composite_grid(layers[i + 1 :], n, backend=backend),
                )
            total = last.total
            rects = [lay.slices for lay in (last.layers[i], layers[i]) if lay is not None]
            if rects:
                rows = slice(min(a.start for a, _ in rects), max(a.stop for a, _ in rects))
                cols = slice(min(b.start for _, b in rects), max(b.stop for _, b in rects))
                # below, then the layer 'over' it, then above 'over' that, straight into total
                region = total[:, rows, cols]
                np.copyto(region, split.below[:, rows, cols])
                pairs = []
                lay = layers[i]
                if lay is not None:
                    sub = region[
                        :,
                        lay.j0 - rows.start : lay.j0 - rows.start + lay.rgba.shape[0],
                        lay.i0 - cols.start : lay.i0 - cols.start + lay.rgba.shape[1],
                    ]
                    pairs.append((sub, lay.rgba.transpose(2, 0, 1)))
                pairs.append((region, split.above[:, rows, cols]))
                over_all(pairs, backend=backend)
                dirty = (rows, cols)
            else:
                dirty = NOTHING
        self._last = Composite(n, keys, layers, total)
        return total, dirty
