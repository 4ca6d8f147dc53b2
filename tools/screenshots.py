"""Regenerate the README's editor screenshots: docs/images/editor_*.png.

Each picture is `litsphere edit PROJECT --screenshot PNG --frames N` (conventions §5), run under
Xvfb when there is no display. The Figure 5 pictures use small projects written here, with the
bundled demo's apple art and figure mesh.

    .venv/bin/python tools/screenshots.py [--sizes]

``--sizes``: only the demo at each window size of SIZES (docs/editor.md, "Any screen").
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "examples" / "demo"
OUT = REPO / "docs" / "images"
C, R = 0.70710678, [0.0, 0.0, 1.0]

# Two planar triangles on the apple: its lit left side and its darker right side (Figure 5 a, d).
LIT = {"id": "lit", "image": "apple", "points": [[140, 245], [215, 150], [200, 380]],
       "midpoints": [0.5, 0.5, 0.5]}
DARK = {"id": "dark", "image": "apple", "points": [[300, 250], [415, 170], [385, 420]],
        "midpoints": [0.5, 0.5, 0.5]}


def project(spherical: list[dict], planar: list[dict], blur: float = 0.0) -> dict:
    """A one-sphere project on the apple, worn by every part of the demo figure."""
    return {"litsphere": 1, "images": {"apple": str(DEMO / "art" / "apple.png")},
            "spheres": {"apple": {"resolution": 512, "blur": blur, "fill": "pull-push",
                                  "planar": planar, "spherical": spherical}},
            "meshes": [{"path": str(DEMO / "figure.obj"), "parts": {"*": "apple"}}]}


def sph(planar: str, a, b) -> dict:
    return {"planar": planar, "normals": [R, a, b]}


UL, UR, LL, LR = [-C, C, 0.0], [C, C, 0.0], [-C, -C, 0.0], [C, -C, 0.0]
def auto_placed() -> dict:
    """Figure 5 (a) as the editor makes it: add the planar triangle, the spherical one follows."""
    from litsphere.core.projectfile.project import Project
    from litsphere.editor.state.state import EditorState

    state = EditorState(Project.from_dict(project([], []), DEMO))
    state.image_name = "apple"
    state.add_planar(LIT["points"])
    data = state.project.to_dict()
    fresh = project([], [])  # absolute paths again: the file is written elsewhere
    data["images"], data["meshes"] = fresh["images"], fresh["meshes"]
    data["spheres"]["apple"]["planar"][0]["id"] = "lit"
    data["spheres"]["apple"]["spherical"][0]["planar"] = "lit"
    return data


def absolute(data: dict) -> dict:
    """A project dict written relative to "/" with absolute image paths (the file goes elsewhere)."""
    data["images"] = {k: ("/" + v if isinstance(v, str) else v) for k, v in data["images"].items()}
    return data


def circle_captured() -> dict:
    """A circle capture of the apple (the C tool), no mesh: the preview shows the default sphere."""
    from litsphere.core.geometry.circle import Circle
    from litsphere.core.projectfile.project import Project
    from litsphere.editor.state import captures
    from litsphere.editor.state.state import EditorState

    data = project([], [])
    data["meshes"] = []
    state = EditorState(Project.from_dict(data, DEMO))
    state.image_name = "apple"
    captures.capture(state, Circle(248.0, 298.0, 160.0))
    return absolute(state.project.to_dict(base_dir="/"))


def matcap_imported() -> dict:
    """File > Import MatCap... of a MatCap of the test data, no mesh (the default sphere)."""
    from litsphere.core.geometry.matcap import import_matcap
    from litsphere.editor.state import captures, files
    from litsphere.editor.state.state import EditorState

    state = EditorState(files.empty_project())
    del state.project.spheres["sphere"]
    captures.add_matcap(state, import_matcap(REPO / "tests" / "data" / "matcaps" / "jade.png",
                                             key="jade"))
    state.project.spheres[state.sphere_name].resolution = 256
    return absolute(state.project.to_dict(base_dir="/"))


SHOTS = {
    # (a) one planar triangle, its spherical triangle placed automatically
    "editor_fig5_a": (auto_placed(), 0),
    # (c) instanced once: two spherical triangles from the same planar one
    "editor_fig5_c": (project([sph("lit", UL, LL), sph("lit", UR, UL)], [LIT]), 1),
    # (g)/(h) two planar triangles, four spherical ones cover the hemisphere; blur evens seams
    "editor_fig5_h": (project([sph("lit", UL, LL), sph("lit", UR, UL), sph("dark", LR, UR),
                               sph("dark", LL, LR)], [LIT, DARK], blur=3.0), 2),
}


#: The window sizes docs/editor.md shows the demo at (issue 21: every control reachable).
SIZES = ("1024x700", "1366x768", "1440x900", "1920x1080")


def main() -> int:
    only_sizes = "--sizes" in sys.argv[1:]  # only the demo at every size in SIZES
    OUT.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "litsphere.cli"]
    if not os.environ.get("DISPLAY"):
        if not shutil.which("xvfb-run"):
            print("error: no display and no xvfb-run", file=sys.stderr)
            return 2
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 2000x1200x24"] + cmd
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [("editor_demo", str(DEMO / "demo.litsphere.json"), ["--sphere", "apple", "--select", "0"])]
        shots = {**SHOTS, "editor_circle": (circle_captured(), 0), "editor_matcap": (matcap_imported(), 40)}
        for name, (data, select) in shots.items():
            path = Path(tmp) / f"{name}.litsphere.json"
            path.write_text(json.dumps(data))
            jobs.append((name, str(path), ["--select", str(select)]))
        jobs.append(("editor_walkthrough", str(DEMO / "demo.litsphere.json"), ["--walkthrough"]))
        sized = [(f"editor_size_{size}", str(DEMO / "demo.litsphere.json"),
                  ["--size", size, "--sphere", "apple", "--select", "0"]) for size in SIZES]
        jobs = sized if only_sizes else jobs + sized
        for name, proj, extra in jobs:
            png = OUT / f"{name}.png"
            run = cmd + ["edit", proj, "--screenshot", str(png), "--frames", "40"] + extra
            res = subprocess.run(run, capture_output=True, text=True)
            if res.returncode != 0:
                print(res.stdout, res.stderr, file=sys.stderr)
                return res.returncode
            print(f"wrote {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
