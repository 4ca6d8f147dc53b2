"""The many thin outlines of a canvas drawn once into a texture, then shown as one image a frame.

A circle capture puts hundreds of triangles on the Hemisphere and in Source art; drawn as ImGui
polylines every frame they cost an idle frame tens of ms (Python calls, tessellation, software
GL). Their unselected outlines are all the same faint colour and change only when the triangles
or the view do, so :class:`OutlineLayer` rasterises them with Pillow (at twice the size, then
reduced: antialiased) when its key changes, uploads them, and draws one image otherwise: the
idle frame's cost no longer grows with the triangle count (issue 21, item 4).
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui
from PIL import Image, ImageDraw

SCALE = 2  # supersampling of the raster (then reduced by a box filter: antialiased edges)


class OutlineLayer:
    """One canvas's static outlines as a texture, re-made only when ``key`` changes."""

    def __init__(self):
        self.key = None
        self.tex = None
        self.made = 0  # how many times the layer was rasterised (tests, the bench)
        self.box: tuple[int, int, int, int] | None = None  # where the texture is drawn

    def draw(self, gpu, dl, key, origin, size, lines, rgba: tuple[int, int, int, int]) -> None:
        """Draw ``lines`` (a callable returning polylines: arrays or lists (k, 2) of screen
        pixels) as 1-pixel lines of colour ``rgba`` over the canvas at ``origin`` (x, y) of
        ``size`` (w, h); rasterised again only when ``key`` (anything comparable) changes. The
        texture covers the lines' bounds within the canvas only: software GL blends every pixel
        of the image each frame (a full 1280x800 editor's two canvases: ~2 ms on llvmpipe)."""
        x0, y0 = int(round(origin[0])), int(round(origin[1]))
        w, h = max(int(size[0]), 1), max(int(size[1]), 1)
        full = (key, x0, y0, w, h, rgba)
        if full != self.key or self.tex is None:
            polylines = [np.asarray(line, dtype=np.float64).reshape(-1, 2) for line in lines()]
            self.box = bounds(polylines, (x0, y0, w, h))
            if self.box is not None:
                bx, by, bw, bh = self.box
                self.tex = gpu._texture(self.tex, raster(polylines, (bx, by), (bw, bh), rgba), 4)
            self.key = full
            self.made += 1
        if self.box is not None and self.tex is not None:
            bx, by, bw, bh = self.box
            dl.add_image(imgui.ImTextureRef(self.tex.glo), imgui.ImVec2(bx, by),
                         imgui.ImVec2(bx + bw, by + bh))


def bounds(polylines: list[np.ndarray], canvas: tuple[int, int, int, int]):
    """(x, y, w, h) of the integer pixels the polylines (k, 2) touch, a pixel of margin, within
    ``canvas`` (x, y, w, h); None when nothing is drawn there."""
    pts = [p for p in polylines if len(p) >= 2 and np.isfinite(p).all()]
    if not pts:
        return None
    allp = np.concatenate(pts)
    cx, cy, cw, ch = canvas
    lo = np.maximum(np.floor(allp.min(axis=0)).astype(np.int64) - 1, (cx, cy))
    hi = np.minimum(np.ceil(allp.max(axis=0)).astype(np.int64) + 2, (cx + cw, cy + ch))
    if (hi <= lo).any():
        return None
    return int(lo[0]), int(lo[1]), int(hi[0] - lo[0]), int(hi[1] - lo[1])


def raster(polylines, origin, size, rgba) -> np.ndarray:
    """(h, w, 4) uint8: ``polylines`` (screen pixels) drawn antialiased, ``rgba`` at full cover
    (premultiplied by nothing: ImGui blends the texture with its alpha)."""
    w, h = size
    img = Image.new("L", (w * SCALE, h * SCALE), 0)
    draw = ImageDraw.Draw(img)
    ox, oy = origin
    for line in polylines:
        pts = (np.asarray(line, dtype=np.float64) - (ox, oy)) * SCALE + (SCALE - 1) / 2.0
        if len(pts) >= 2:
            draw.line([tuple(p) for p in pts.tolist()], fill=255, width=SCALE)
    cover = np.asarray(img.reduce(SCALE), dtype=np.uint16)  # box filter: 0..255
    out = np.empty((h, w, 4), dtype=np.uint8)
    out[..., :3] = rgba[:3]
    out[..., 3] = (cover * rgba[3] // 255).astype(np.uint8)
    return out
