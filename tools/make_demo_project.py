"""Regenerate the bundled demo project, examples/demo/demo.litsphere.json.

A still life after the paper's Cézanne (Figures 9-10): the Stanford bunny as a glazed figurine
among fruit, a cup of coffee and a wooden tray (tools/make_demo_still_life.py), every element
wearing a lit sphere captured from a real painting or photo (examples/demo/art, LICENSES.md):

- circle captures (the editor's C tool, `litsphere.core.geometry.circle`) of the painted apple, orange,
  pear, cherry and lemon (an ellipse), each circle set just inside the painting's black outline;
- circle captures of photos: the coffee's crema (an ellipse), the red glaze of the saucer and
  the wood of the table (coffee.jpg), the glossy black visor of a space helmet for the bunny;
- refined with triangles: the glaze gets the sharp glint of the cup's handle as one more planar
  triangle, on the upper left of its hemisphere;
- skin, as in the paper's Figure 5, from one planar triangle on a cheek instanced onto the four
  quadrants of the hemisphere (worn by the peach);
- the stems from a generated palette (a radial swatch, the paper's Figures 11-12).

The captures are made with the editor's own verbs, so the demo's sets keep their rings and
sectors adjustable in the Inspector.

    python tools/make_demo_project.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from litsphere.core.geometry.circle import Circle
from litsphere.core.projectfile.project import Project
from litsphere.editor.state import captures
from litsphere.editor.state.state import EditorState

DEMO = Path(__file__).resolve().parents[1] / "examples" / "demo"
OUT = DEMO / "demo.litsphere.json"

IMAGES = {
    "apple": "art/apple.png", "orange": "art/orange.png", "pear": "art/green_pear_01.png",
    "cherry": "art/cherry_jonathan_dietrich_01.png", "lemon": "art/lemon.png",
    "coffee": "art/coffee.jpg", "helmet": "art/astronaut_helmet.png",
    "face": "art/astronaut_face.png",
    "stem_palette": {"swatch": "radial", "colors": [[0.55, 0.42, 0.2], [0.12, 0.08, 0.03]],
                     "size": [256, 256]},
}

#: sphere -> (image, circle in its pixels, rings, sectors, blur)
CAPTURES = {
    "apple": ("apple", Circle(248.0, 298.0, 160.0), 4, 16, 1.5),
    "orange": ("orange", Circle(262.0, 300.0, 170.0), 4, 16, 1.5),
    "pear": ("pear", Circle(168.0, 211.0, 86.0), 4, 16, 1.5),
    "cherry": ("cherry", Circle(158.0, 402.0, 122.0), 4, 16, 1.5),
    "lemon": ("lemon", Circle(252.0, 262.0, 205.0, ry=150.0), 4, 16, 1.5),
    "coffee": ("coffee", Circle(291.0, 150.0, 82.0, ry=46.0), 4, 16, 2.0),
    "glaze": ("coffee", Circle(140.0, 250.0, 56.0), 4, 16, 2.0),
    "wood": ("coffee", Circle(532.0, 300.0, 62.0), 4, 16, 2.0),
    "visor": ("helmet", Circle(132.0, 176.0, 78.0), 4, 16, 2.0),
}

PARTS = {"apple": "apple", "orange": "orange", "pear": "pear", "cherries": "cherry",
         "lemon": "lemon", "coffee": "coffee", "cup": "glaze", "tray": "wood", "peach": "skin",
         "stems": "stems", "*": "wood"}


def _skin() -> dict:
    """Skin as in Figure 5: one planar triangle on a cheek, instanced onto the four quadrants of
    the hemisphere; neighbouring instances are mirrored, so each shared arc maps to the same
    planar edge and the lit sphere stays continuous across it."""
    q = 0.70710678
    return {"resolution": 512, "blur": 2.0, "fill": "pull-push",
            "planar": [{"id": "cheek", "image": "face",
                        "points": [[101.0, 121.0], [83.0, 103.0], [86.0, 142.0]],
                        "midpoints": [0.5, 0.5, 0.5]}],
            "spherical": [{"planar": "cheek", "normals": n} for n in (
                [[0, 0, 1], [-q, q, 0], [-q, -q, 0]], [[0, 0, 1], [q, -q, 0], [-q, -q, 0]],
                [[0, 0, 1], [q, -q, 0], [q, q, 0]], [[0, 0, 1], [-q, q, 0], [q, q, 0]])]}


def _glint(state) -> None:
    """Refine the saucer's glaze with a triangle: the sharp glint on the cup's handle, on the
    upper left of the hemisphere, over the capture (later triangles cover earlier ones)."""
    state.select_sphere("glaze")
    state.image_name = "coffee"
    state.add_planar([[218.0, 250.0], [238.0, 252.0], [226.0, 264.0]])
    normals = np.array([[-0.55, 0.45, 0.70], [-0.25, 0.55, 0.80], [-0.40, 0.25, 0.88]])
    state.sphere.spherical[-1].normals[:] = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    state.commit("Place the glint")


def build() -> dict:
    data = {"litsphere": 1, "images": IMAGES,
            "spheres": {"skin": _skin()},
            "meshes": []}
    state = EditorState(Project.from_dict(data, DEMO))
    for name, (image, circle, rings, sectors, blur) in CAPTURES.items():
        state.add_sphere(name)
        state.image_name = image
        captures.capture(state, circle, rings, sectors)
        state.sphere.blur = blur
    _glint(state)
    state.add_sphere("stems")
    state.image_name = "stem_palette"
    captures.capture(state, Circle(128.0, 128.0, 120.0), 2, 8)
    out = state.project.to_dict()
    out["meshes"] = [{"path": "still_life.obj", "parts": PARTS},
                     {"path": "bunny00.off", "parts": {"*": "visor"}}]
    order = ["apple", "orange", "pear", "lemon", "cherry", "coffee", "glaze", "wood", "visor",
             "skin", "stems"]
    out["spheres"] = {k: _rounded(out["spheres"][k]) for k in order}
    return out


def _rounded(sphere: dict) -> dict:
    """Fewer digits in the file: points to 1/1000 px, normals and midpoints to 1e-7 (equal
    values stay equal, so the triangles of a capture still share their edges exactly)."""
    for p in sphere["planar"]:
        p["points"] = [[round(v, 3) for v in pt] for pt in p["points"]]
        p["midpoints"] = [round(v, 7) for v in p["midpoints"]]
    for t in sphere["spherical"]:
        t["normals"] = [[round(v, 7) + 0.0 for v in n] for n in t["normals"]]
    return sphere


if __name__ == "__main__":
    from litsphere.core.projectfile.project import dumps

    OUT.write_text(dumps(build()) + "\n")
    print(f"wrote {OUT}")
    json.loads(OUT.read_text())
