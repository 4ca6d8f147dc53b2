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

    def draw(self, gpu, dl, key, origin, size, lines, rgba: tuple[int, int, int, int]) -> None:
        """Draw ``lines`` (a callable returning polylines: arrays or lists (k, 2) of screen
        pixels) as 1-pixel lines of colour ``rgba`` over the canvas at ``origin`` (x, y) of
        ``size`` (w, h); rasterised again only when ``key`` (anything comparable) changes."""
        x0, y0 = int(round(origin[0])), int(round(origin[1]))
        w, h = max(int(size[0]), 1), max(int(size[1]), 1)
        full = (key, x0, y0, w, h, rgba)
        if full != self.key or self.tex is None:
            self.tex = gpu._texture(self.tex, raster(lines(), (x0, y0), (w, h), rgba), 4)
            self.key = full
            self.made += 1
        dl.add_image(imgui.ImTextureRef(self.tex.glo), imgui.ImVec2(x0, y0),
                     imgui.ImVec2(x0 + w, y0 + h))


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
