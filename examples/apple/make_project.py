"""Regenerate apple.litsphere.json: 18 triangles capturing the painted apple as a lit sphere.

Chosen by looking at the art (apple.png, 533 x 533): the body between the black outline, the
stem line at the top and the bottom edge is close to a sphere of radius 168 px centred at
(245, 298); its soft highlight at (140, 245) sits up and to the left, the light streak at the
lower right reads as a rim light. Two rings by six sectors of spherical triangles cover the
whole front hemisphere; their planar triangles are the orthographic projections of their
normals onto that sphere in the picture, with the midpoints slid to where the arc midpoints
project (as a user does with the midpoint sliders, Figure 4 of the paper).

Run:  .venv/bin/python examples/apple/make_project.py && .venv/bin/litsphere bake examples/apple/apple.litsphere.json -o examples/apple/apple_sphere.png
      .venv/bin/python examples/apple/make_project.py --figure   # apple_capture.png (needs the bake)
"""

from __future__ import annotations

from pathlib import Path

from litsphere.core.geometry import synthetic
from litsphere.core.projectfile.model import ImageRef, Sphere
from litsphere.core.projectfile.project import Project

HERE = Path(__file__).resolve().parent
CENTRE, RADIUS = (245.0, 298.0), 168.0


def build() -> Project:
    tris = synthetic.rings_sectors(2, 6)
    planar, spherical = synthetic.exact_capture(
        tris, RADIUS, CENTRE, image="apple", midpoints="projected"
    )
    for p in planar:
        p.points = p.points.round(1)
        p.midpoints = p.midpoints.round(3)
    for t in spherical:
        t.normals = t.normals.round(5)
    skin = Sphere(512, 1.0, "pull-push", planar, spherical, name="skin")
    return Project(
        {"apple": ImageRef(path=Path("apple.png"))},
        {"skin": skin},
        path=HERE / "apple.litsphere.json",
    )


def figure(project: Project, out: Path) -> None:
    """The art with its planar triangles beside the baked lit sphere with its spherical ones."""
    import numpy as np
    from PIL import Image, ImageDraw

    art = Image.open(HERE / "apple.png").convert("RGBA")
    bg = Image.new("RGBA", art.size, (255, 255, 255, 255))
    art = Image.alpha_composite(bg, art).convert("RGB")
    sphere = Image.open(HERE / "apple_sphere.png").convert("RGB").resize(art.size, Image.LANCZOS)
    da, ds = ImageDraw.Draw(art), ImageDraw.Draw(sphere)
    size = art.size[0]
    skin = project.spheres["skin"]
    for tri in skin.spherical:
        p = skin.planar_by_id(tri.planar)
        da.line([tuple(v) for v in p.points] + [tuple(p.points[0])], fill=(20, 90, 255), width=2)
        s = tri.normals / np.linalg.norm(tri.normals, axis=1, keepdims=True)
        for a, b in ((0, 1), (1, 2), (2, 0)):
            t = np.linspace(0, 1, 24)[:, None]
            arc = s[a] * (1 - t) + s[b] * t
            arc /= np.linalg.norm(arc, axis=1, keepdims=True)
            xy = [((x + 1) / 2 * size, (1 - y) / 2 * size) for x, y, _ in arc]
            ds.line(xy, fill=(20, 90, 255), width=2)
    both = Image.new("RGB", (2 * size + 20, size), (255, 255, 255))
    both.paste(art, (0, 0))
    both.paste(sphere, (size + 20, 0))
    both.resize((both.width // 2, both.height // 2), Image.LANCZOS).save(out)


if __name__ == "__main__":
    import sys

    project = build()
    if "--figure" in sys.argv:
        figure(project, HERE / "apple_capture.png")
        print(HERE / "apple_capture.png")
    else:
        print(project.save())
