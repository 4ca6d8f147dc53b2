"""Lighting and detail of the edited sphere in the Inspector, and texture that sticks (issue 13).

- Three thumbnails: the sphere, its lighting layer and its detail (x4 about grey), split
  (:mod:`litsphere.core.shading.detail`) at ``THUMB`` texels once the sphere's exact bake is shown (not
  on drag frames), on a background thread (:class:`Thumbs`).
- Per part wearing the edited sphere, a "Stick detail" checkbox: the part's detail is glued
  to its surface at the preview's current view (the project key ``stick_detail``,
  :mod:`litsphere.core.projectfile.stick`); "Glue at current view" re-glues the checked parts.
- :func:`sync` hands the project's sticky parts to the preview renderer every frame.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from imgui_bundle import imgui

from litsphere.core.files.colour import linear_to_srgb8_fast
from litsphere.core.projectfile.stick import StickView, read_stick
from litsphere.core.shading.detail import split_sphere
from litsphere.editor.gpu import per_loaded_part

#: Texels on a side of the split shown in the thumbnails (the split of a 128² sphere: ~50 ms).
THUMB = 128
#: Detail shown as 0.5 + GAIN · detail.
GAIN = 4.0


def thumbnails(rgb: np.ndarray) -> list[np.ndarray]:
    """(sphere, lighting, detail) as (THUMB, THUMB, 3) uint8 sRGB, from rgb (R, R, 3) linear."""
    r = rgb.shape[0]
    step = max(1, r // THUMB)
    small = rgb[: step * (r // step), : step * (r // step), :3]
    small = small.reshape(r // step, step, r // step, step, 3).mean(axis=(1, 3))
    s = split_sphere(small.astype(np.float32))
    return [linear_to_srgb8_fast(small.astype(np.float32)), linear_to_srgb8_fast(s.lighting),
            linear_to_srgb8_fast(np.clip(0.5 + GAIN * s.detail, 0.0, 1.0).astype(np.float32))]


class Thumbs:
    """The three thumbnail textures of the edited sphere, made again after each upload of an
    exact bake. The split runs on a background thread (13 ms at 128² alone, 45-50 ms on the GUI
    thread in the frame after a drag, while the exact bake ran beside it); the textures show the
    last split until the new one is in, the frame it is."""

    def __init__(self):
        self.key: tuple | None = None  # what the textures show
        self.textures: list = []
        self._pending: tuple[tuple, Future] | None = None  # (key, split) being made
        self._pool: ThreadPoolExecutor | None = None

    @property
    def busy(self) -> bool:
        """Whether a split is being made (its textures come in a later update)."""
        return self._pending is not None

    def update(self, ctx, name: str, rgb: np.ndarray, bake, start: bool = True) -> None:
        """Take in a split that is made; then, with ``start``, make the split of ``rgb`` (the
        bake of sphere ``name`` whose key is ``bake``: ``editor.baking.BakeKey``, made from
        ``core.bake_key``) unless it is shown or coming."""
        key = (name, bake, rgb.shape)
        if self._pending is not None:
            made, job = self._pending
            if not job.done():
                return
            self._pending = None
            try:
                self._show(ctx, job.result())
            except ValueError:  # a sphere that cannot be split (thumbnails checks): none shown
                pass
            self.key = made
        if start and key != self.key and self._pending is None:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(1, thread_name_prefix="litsphere-thumbs")
            self._pending = (key, self._pool.submit(thumbnails, rgb))

    def _show(self, ctx, images: list[np.ndarray]) -> None:
        if len(self.textures) != 3 or self.textures[0].size != images[0].shape[1::-1]:
            for t in self.textures:
                t.release()
            self.textures = [ctx.texture(im.shape[1::-1], 3, np.ascontiguousarray(im).tobytes())
                             for im in images]
        else:
            for t, im in zip(self.textures, images, strict=True):
                t.write(np.ascontiguousarray(im).tobytes())


def gui(app) -> None:
    """The Inspector's "Lighting and detail" section for the edited sphere."""
    state = app.state
    imgui.separator_text("Lighting and detail")
    rgb = app.baking.rgb(state.sphere_name) if app.gpu is not None else None
    thumbs = app.__dict__.setdefault("_detail_thumbs", Thumbs())
    exact = state.drag is None and app.baking.full(state.sphere_name)  # not a drag's preview
    if rgb is not None:
        thumbs.update(app.gpu.ctx, state.sphere_name, rgb, app.baking.keys.get(state.sphere_name),
                      start=exact or not thumbs.textures)
    if thumbs.textures:
        side = imgui.get_font_size() * 5
        for k, (tex, label) in enumerate(zip(thumbs.textures, ("sphere", "lighting", "detail"),
                                             strict=True)):
            if k:
                imgui.same_line()
            imgui.image(imgui.ImTextureRef(tex.glo), imgui.ImVec2(side, side))
            if imgui.is_item_hovered():
                imgui.set_tooltip(f"{label} (lighting + detail = sphere; detail shown x{GAIN:g} "
                                  "about grey)" if k else "the baked sphere")
    _stick_controls(app)


def _stick_controls(app) -> None:
    state = app.state
    v = state.view
    parts = [(mi, part) for mi, ref in enumerate(state.project.meshes)
             for part, sphere in ref.parts.items() if sphere == state.sphere_name]
    if not parts:
        imgui.text_disabled("No part wears this sphere")
        return
    for mi, part in parts:
        ref = state.project.meshes[mi]
        stuck = read_stick(ref.extra).get(part)
        label = f"Stick detail: {part}" + (f" (mesh {mi + 1})" if len(state.project.meshes) > 1
                                           else "")
        changed, on = imgui.checkbox(f"{label}##stick{mi}", stuck is not None)
        if imgui.is_item_hovered():
            imgui.set_tooltip("The detail stays on the surface as at the view where it was glued;"
                              " the lighting follows the camera." +
                              (f"\nGlued at yaw {stuck.yaw:.1f}, pitch {stuck.pitch:.1f}"
                               if stuck else ""))
        if changed:
            state.stick_detail(mi, part, StickView(v.yaw, v.pitch) if on else None)
    if any(read_stick(state.project.meshes[mi].extra).get(p) for mi, p in parts):
        if imgui.button("Glue at current view"):
            state.glue_detail(parts, StickView(v.yaw, v.pitch))


def sync(app, loaded_index: list[int | None]) -> tuple:
    """Give the renderer the project's sticky parts; returns them as a hashable key (for the
    preview's cache). ``loaded_index``: each project mesh's index in the renderer or None."""
    r = app.gpu.renderer
    wanted = per_loaded_part(app.state.project.meshes, loaded_index, read_stick)
    have = app.stuck
    for key in have.keys() - wanted.keys():
        r.stick_detail(key[0], key[1], None)
    for key, view in wanted.items():
        if have.get(key) != view:
            r.stick_detail(key[0], key[1], view.rotation())
    app.stuck = wanted
    return tuple(sorted((k, (v.yaw, v.pitch)) for k, v in wanted.items()))
