"""The bench's render-side knobs: lookup plain/perspective, MSAA, mipmaps -- on a sphere and a mesh.

Each render is compared with a reference render of the same scene and lookup at ``render_ss``
times the size with 8x MSAA, box-averaged in linear light: what the knob loses to aliasing and
filtering. Errors in 8-bit sRGB units over the object's pixels, and over its silhouette band.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from litsphere.bench.metrics import image_error, interleaved_ms
from litsphere.bench.report import Row

#: Background of the bench renders: a colour no lit sphere here produces, to find the object.
BACKGROUND = (1.0, 0.0, 1.0)


def _srgb_to_lin(v: np.ndarray) -> np.ndarray:
    v = v / 255.0
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _lin_to_srgb255(v: np.ndarray) -> np.ndarray:
    v = np.clip(v, 0.0, 1.0)
    return 255.0 * np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def sphere_mesh(subdivisions: int = 5):
    """A unit icosphere as a litsphere Mesh (about 20k faces at 5 subdivisions)."""
    import trimesh

    from litsphere.render.meshes import build_mesh

    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    return build_mesh([("sphere", np.asarray(ico.vertices), np.asarray(ico.faces), None)])


def _mipmaps(renderer, name: str, on: bool) -> None:
    import moderngl

    textures = getattr(renderer, "_spheres", None)  # SceneRenderer has no public mipmap switch
    if textures is None or name not in textures:
        raise RuntimeError("bench: cannot reach SceneRenderer's sphere textures to switch mipmaps")
    tex = textures[name]
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR if on else moderngl.LINEAR, moderngl.LINEAR)


def render_rows(ctx, rgb_map: np.ndarray, meshes: list[tuple[str, object]], size: int, ss: int,
                repeats: int) -> Iterator[Row]:
    """Rows for each mesh: the default (plain, MSAA 4, mipmaps) and one knob changed at a time."""
    from litsphere.render.camera import OrbitCamera
    from litsphere.render.renderer import SceneRenderer

    variants = [
        ("plain, MSAA 4, mips", True, "plain", 4, True),
        ("MSAA 0", False, "plain", 1, True),
        ("MSAA 8", False, "plain", 8, True),
        ("no mipmaps", False, "plain", 4, False),
        ("perspective, MSAA 4, mips", False, "perspective", 4, True),
    ]
    from scipy import ndimage

    for label, mesh in meshes:
        renderer = SceneRenderer(ctx)
        renderer.set_meshes([mesh])
        renderer.set_sphere("bench", rgb_map)
        renderer.assign(None, "*", "bench")
        cam = OrbitCamera(yaw=20.0, pitch=10.0).fit(*renderer.bounds())
        refs: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        for lookup in ("plain", "perspective"):
            _mipmaps(renderer, "bench", True)
            renderer.render(cam, (size * ss, size * ss), lookup=lookup, msaa=8, background=BACKGROUND)
            big = renderer.read().astype(np.float64)
            obj = np.any(big != 255.0 * np.array(BACKGROUND), axis=-1)
            lin = _srgb_to_lin(big).reshape(size, ss, size, ss, 3).mean(axis=(1, 3))
            cover = obj.reshape(size, ss, size, ss).mean(axis=(1, 3))
            mask = cover > 0
            edge = (cover > 0) & (cover < 1)
            rim = ndimage.binary_dilation(edge, iterations=2) & mask
            refs[lookup] = (_lin_to_srgb255(lin), mask, rim)
        fns, labels = [], []
        for name, default, lookup, msaa, mips in variants:
            if msaa > ctx.max_samples:
                name += f" (driver max {ctx.max_samples})"

            def frame(lookup=lookup, msaa=msaa, mips=mips, renderer=renderer, cam=cam):
                _mipmaps(renderer, "bench", mips)
                renderer.render(cam, (size, size), lookup=lookup, msaa=msaa, background=BACKGROUND)
                return renderer.read()

            fns.append(frame)
            labels.append((name, default, lookup))
        for (name, default, lookup), (ms, img) in zip(labels, interleaved_ms(fns, repeats, warmup=1), strict=True):
            ref, mask, rim = refs[lookup]
            err = image_error(img, ref, mask, rim)
            yield Row(f"render: {label}", name, default, err.rms, err.max, err.rim_rms, err.rim_max, ms,
                      f"{size}² render vs {ss}×-supersampled", note=f"{int(mask.sum())} object px")
        _mipmaps(renderer, "bench", True)
        renderer.release()


def bench_meshes(shared_data: Path | None) -> list[tuple[str, object]]:
    """The sphere, and the bunny when the shared data is there."""
    out: list[tuple[str, object]] = [("sphere", sphere_mesh())]
    if shared_data is not None and (shared_data / "meshes" / "bunny00.off").is_file():
        from litsphere.render.meshes import load_mesh

        out.append(("bunny", load_mesh(shared_data / "meshes" / "bunny00.off")))
    return out
