"""Regenerate the bundled demo project, examples/demo/demo.litsphere.json.

Five lit spheres captured from the shared art, one per part of the demo figure
(tools/make_demo_figure.py): skin from the astronaut's cheek (a 256² crop of astronaut.png),
one planar triangle instanced onto four spherical quadrants as in the paper's Figure 5; the
rest as fans of planar triangles over a roughly spherical patch of each artwork, the eyes
from a generated radial swatch.

    python tools/make_demo_project.py
"""

from __future__ import annotations

import json
import math
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "examples" / "demo" / "demo.litsphere.json"


def _fan(prefix: str, image: str, centre, radii, sectors: int, start_deg: float = 90.0):
    """Planar fan over an ellipse in the art, mapped onto the hemisphere pole -> rim."""
    cx, cy = centre
    rx, ry = radii
    planar, spherical = [], []
    for k in range(sectors):
        a0 = math.radians(start_deg + 360.0 * k / sectors)
        a1 = math.radians(start_deg + 360.0 * (k + 1) / sectors)
        tid = f"{prefix}{k}"
        planar.append({
            "id": tid,
            "image": image,
            "points": [[cx, cy],
                       [round(cx + rx * math.cos(a0), 2), round(cy - ry * math.sin(a0), 2)],
                       [round(cx + rx * math.cos(a1), 2), round(cy - ry * math.sin(a1), 2)]],
            "midpoints": [0.5, 0.5, 0.5],
        })
        spherical.append({"planar": tid, "normals": [
            [0.0, 0.0, 1.0],
            [round(math.cos(a0), 6), round(math.sin(a0), 6), 0.0],
            [round(math.cos(a1), 6), round(math.sin(a1), 6), 0.0]]})
    return planar, spherical


def _sphere(planar, spherical, blur=1.0):
    return {"resolution": 512, "blur": blur, "fill": "pull-push",
            "planar": planar, "spherical": spherical}


def build() -> dict:
    # Skin, as in Figure 5: one planar triangle on a cheek, instanced onto the four quadrants of
    # the hemisphere. Neighbouring instances are mirrored so that each shared arc maps to the
    # same planar edge, which keeps the lit sphere continuous across it.
    skin_planar = [
        {"id": "cheek", "image": "face",
         "points": [[101.0, 121.0], [83.0, 103.0], [86.0, 142.0]], "midpoints": [0.5, 0.5, 0.5]},
    ]
    q = 0.70710678
    skin_spherical = [
        {"planar": "cheek", "normals": [[0, 0, 1], [-q, q, 0], [-q, -q, 0]]},
        {"planar": "cheek", "normals": [[0, 0, 1], [q, -q, 0], [-q, -q, 0]]},
        {"planar": "cheek", "normals": [[0, 0, 1], [q, -q, 0], [q, q, 0]]},
        {"planar": "cheek", "normals": [[0, 0, 1], [-q, q, 0], [q, q, 0]]},
    ]
    spheres = {
        "skin": _sphere(skin_planar, skin_spherical, blur=2.0),
        "clothes": _sphere(*_fan("pear", "pear", (172.0, 212.0), (92.0, 92.0), 6)),
        "hair": _sphere(*_fan("cherry", "cherry", (152.0, 418.0), (115.0, 100.0), 6)),
        # A generated palette, as in the paper's Figures 11-12: a radial swatch, bright to dark.
        "eyes": _sphere(*_fan("iris", "iris_palette", (128.0, 128.0), (120.0, 120.0), 6)),
        "trousers": _sphere(*_fan("apple", "apple", (247.0, 295.0), (160.0, 160.0), 6)),
    }
    return {
        "litsphere": 1,
        "images": {
            "face": "art/astronaut_face.png",
            "pear": "art/green_pear_01.png",
            "cherry": "art/cherry_jonathan_dietrich_01.png",
            "iris_palette": {"swatch": "radial", "colors": [[0.62, 0.42, 0.26], [0.10, 0.05, 0.03]],
                             "size": [256, 256]},
            "apple": "art/apple.png",
        },
        "spheres": spheres,
        "meshes": [{"path": "figure.obj", "parts": {
            "skin": "skin", "eyes": "eyes", "hair": "hair", "clothes": "clothes",
            "trousers": "trousers", "*": "skin"}}],
    }


if __name__ == "__main__":
    OUT.write_text(json.dumps(build(), indent=2) + "\n")
    print(f"wrote {OUT}")
