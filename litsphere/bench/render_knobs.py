"""The bench's render-side knobs: lookup plain/perspective, MSAA, mipmaps -- on a sphere and a mesh.

Each render is compared with a reference render of the same scene and lookup at ``render_ss``
times the size with 8x MSAA, box-averaged in linear light: what the knob loses to aliasing and
filtering. Errors in 8-bit sRGB units over the object's pixels, and over its silhouette band.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from litsphere.bench.metrics import image_error, interleaved_ms
from litsphere.bench.report import Row
from litsphere.core.files.colour import linear_to_srgb, srgb8_to_linear
from litsphere.render.camera import OrbitCamera
from litsphere.render.meshio.meshes import build_mesh
from litsphere.render.renderer import SceneRenderer

#: Background of the bench renders: a colour no lit sphere here produces, to find the object.
BACKGROUND = (1.0, 0.0, 1.0)


def sphere_mesh(subdivisions: int = 5):
    """A unit icosphere as a litsphere Mesh (about 20k faces at 5 subdivisions)."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    return build_mesh([("sphere", np.asarray(ico.vertices), np.asarray(ico.faces), None)])


def _mipmaps(renderer, name: str, on: bool) -> None:
    import moderngl

    textures = getattr(renderer, "_spheres", None)  # SceneRenderer has no public mipmap switch
    if textures is None or name not in textures:
        raise RuntimeError("bench: cannot reach SceneRenderer's sphere textures to switch mipmaps")
    tex = textures[name]
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR if on else moderngl.LINEAR, moderngl.LINEAR)


#: (label, default?, lookup, MSAA samples, mipmaps): the default and one knob changed at a time.
VARIANTS = [
    ("plain, MSAA 4, mips", True, "plain", 4, True),
    ("MSAA 0", False, "plain", 1, True),
    ("MSAA 8", False, "plain", 8, True),
    ("no mipmaps", False, "plain", 4, False),
    ("perspective, MSAA 4, mips", False, "perspective", 4, True),
]
#: A small, distant object: the map is minified several times, where mipmaps matter.
SMALL_VARIANTS = [("mips", True, "plain", 4, True), ("no mipmaps", False, "plain", 4, False)]


def render_rows(ctx, rgb_map: np.ndarray, meshes: list[tuple[str, object]], size: int, ss: int,
                repeats: int) -> Iterator[Row]:
    """Rows for each mesh at ``size``² (VARIANTS), and the first mesh at a quarter of the size
    (SMALL_VARIANTS: mipmaps on and off where the map is minified)."""
    for label, mesh in meshes:
        yield from _scene_rows(ctx, rgb_map, mesh, f"render: {label}", size, ss, VARIANTS, repeats)
    if meshes:
        small = max(16, size // 4)
        label, mesh = meshes[0]
        yield from _scene_rows(ctx, rgb_map, mesh, f"render: {label} at {small}²", small, ss,
                               SMALL_VARIANTS, repeats)


def _reference(renderer, cam, size: int, ss: int, lookup: str):
    """(reference image (size, size, 3) in 0..255 sRGB, object mask, silhouette band) from a
    render at ss times the size with the most MSAA, averaged in linear light."""
    from scipy import ndimage

    _mipmaps(renderer, "bench", True)
    renderer.render(cam, (size * ss, size * ss), lookup=lookup, msaa=8, background=BACKGROUND)
    big = renderer.read()
    obj = np.any(big != 255.0 * np.array(BACKGROUND), axis=-1)
    lin = srgb8_to_linear(big).reshape(size, ss, size, ss, 3).mean(axis=(1, 3), dtype=np.float64)
    cover = obj.reshape(size, ss, size, ss).mean(axis=(1, 3))
    mask = cover > 0
    edge = (cover > 0) & (cover < 1)
    rim = ndimage.binary_dilation(edge, iterations=2) & mask
    return 255.0 * linear_to_srgb(lin).astype(np.float64), mask, rim


def _scene_rows(ctx, rgb_map, mesh, group: str, size: int, ss: int, variants, repeats: int) -> Iterator[Row]:
    renderer = SceneRenderer(ctx)
    try:
        renderer.set_meshes([mesh])
        renderer.set_sphere("bench", rgb_map)
        renderer.assign(None, "*", "bench")
        cam = OrbitCamera(yaw=20.0, pitch=10.0).fit(*renderer.bounds())
        refs = {lk: _reference(renderer, cam, size, ss, lk) for lk in {v[2] for v in variants}}
        fns, labels = [], []
        for name, default, lookup, msaa, mips in variants:
            if msaa > ctx.max_samples:
                name += f" (driver max {ctx.max_samples})"

            def frame(lookup=lookup, msaa=msaa, mips=mips):
                _mipmaps(renderer, "bench", mips)
                renderer.render(cam, (size, size), lookup=lookup, msaa=msaa, background=BACKGROUND)
                return renderer.read()

            fns.append(frame)
            labels.append((name, default, lookup))
        for (name, default, lookup), (ms, img) in zip(labels, interleaved_ms(fns, repeats, warmup=1), strict=True):
            ref, mask, rim = refs[lookup]
            err = image_error(img, ref, mask, rim)
            yield Row(group, name, default, err.rms, err.max, err.rim_rms, err.rim_max, ms,
                      f"{size}² render vs {ss}×-supersampled", note=f"{int(mask.sum())} object px")
    finally:
        renderer.release()
