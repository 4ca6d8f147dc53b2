"""Regenerate the bundled demo's multi-part figure, examples/demo/figure.obj (+ figure.mtl).

A stylised doll (as in the paper's Figures 5-7) built from smooth primitives, written as OBJ with
one group *and* one material per part, so that it loads with parts named skin, eyes, hair,
clothes and trousers whether the reader splits by group or by material.

    python tools/make_demo_figure.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

OUT = Path(__file__).resolve().parents[1] / "examples" / "demo"

COLOURS = {  # viewport colours only (Kd); litsphere shades each part with its lit sphere
    "skin": (0.93, 0.72, 0.60),
    "eyes": (0.25, 0.15, 0.08),
    "hair": (0.45, 0.08, 0.08),
    "clothes": (0.20, 0.55, 0.15),
    "trousers": (0.55, 0.10, 0.10),
}


def _ellipsoid(centre, radii, subdivisions=3) -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    mesh.apply_scale(radii)
    mesh.apply_translation(centre)
    return mesh


def _limb(start, end, radius, sections=24) -> trimesh.Trimesh:
    """A capsule from `start` to `end` (3,) with the given radius."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    axis = end - start
    length = float(np.linalg.norm(axis))
    mesh = trimesh.creation.capsule(height=length, radius=radius, count=[sections, sections])
    # trimesh's capsule is centred on the origin, along z
    align = trimesh.geometry.align_vectors([0, 0, 1], axis / length)
    mesh.apply_transform(align)
    mesh.apply_translation((start + end) / 2)
    return mesh


def _hair() -> trimesh.Trimesh:
    """A cap over the top and back of the head: a slightly larger ellipsoid cut by a tilted plane."""
    centre = np.array([0.0, 1.575, -0.012])
    shell = _ellipsoid(centre, (0.235, 0.272, 0.245), subdivisions=4)
    normal = np.array([0.0, 1.0, -0.76]) / np.hypot(1.0, 0.76)
    height = (shell.vertices - (centre + [0.0, 0.033, 0.0])) @ normal  # signed, per vertex
    shell.update_faces((height[shell.faces] > 0).any(axis=1))
    # Faces that straddle the plane: snap their vertices below it onto it, for a clean hairline.
    below = height < 0
    shell.vertices[below] -= height[below, None] * normal
    shell.remove_unreferenced_vertices()
    return shell


def build_parts() -> dict[str, trimesh.Trimesh]:
    head = _ellipsoid((0.0, 1.55, 0.0), (0.21, 0.255, 0.225), subdivisions=4)
    neck = _limb((0.0, 1.22, 0.0), (0.0, 1.36, 0.0), 0.075)
    hands = [_ellipsoid((s * 0.43, 0.66, 0.02), (0.065, 0.085, 0.06)) for s in (-1, 1)]
    eyes = [_ellipsoid((s * 0.078, 1.585, 0.196), (0.036, 0.04, 0.03)) for s in (-1, 1)]
    torso = _ellipsoid((0.0, 0.98, 0.0), (0.27, 0.36, 0.17), subdivisions=4)
    arms = [_limb((s * 0.26, 1.22, 0.0), (s * 0.42, 0.76, 0.02), 0.07) for s in (-1, 1)]
    legs = [_limb((s * 0.12, 0.72, 0.0), (s * 0.14, 0.06, 0.03), 0.085) for s in (-1, 1)]
    return {
        "skin": trimesh.util.concatenate([head, neck, *hands]),
        "eyes": trimesh.util.concatenate(eyes),
        "hair": _hair(),
        "clothes": trimesh.util.concatenate([torso, *arms]),
        "trousers": trimesh.util.concatenate(legs),
    }


def write_obj(parts: dict[str, trimesh.Trimesh], path: Path, colours=None,
              title: str = "litsphere demo figure") -> None:
    """Write ``parts`` as one OBJ group and material each, with a .mtl of their ``colours``."""
    colours = COLOURS if colours is None else colours
    lines = [f"# {title}: one group and one material per part",
             f"mtllib {path.with_suffix('.mtl').name}"]
    offset = 1
    for name, mesh in parts.items():
        lines.append(f"o {name}")
        lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in mesh.vertices]
        lines += [f"g {name}", f"usemtl {name}"]
        lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in mesh.faces]
        offset += len(mesh.vertices)
    path.write_text("\n".join(lines) + "\n")
    mtl = []
    for name in parts:
        r, g, b = colours[name]
        mtl += [f"newmtl {name}", f"Kd {r:.3f} {g:.3f} {b:.3f}", ""]
    path.with_suffix(".mtl").write_text("\n".join(mtl))


if __name__ == "__main__":
    parts = build_parts()
    write_obj(parts, OUT / "figure.obj")
    total = sum(len(m.faces) for m in parts.values())
    print(f"wrote {OUT / 'figure.obj'}: {len(parts)} parts, {total} faces")
