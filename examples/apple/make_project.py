"""Regenerate apple.litsphere.json: 12 triangles capturing the painted apple as a lit sphere.

Chosen by looking at the art (apple.png, 533 x 533): the body between the black outline, the
stem line at the top and the bottom edge is close to a sphere of radius 160 px centred at
(245, 300); its soft highlight at (140, 245) sits up and to the left, the light streak at the
lower right reads as a rim light. Two rings by four sectors of spherical triangles cover the
whole front hemisphere; their planar triangles are the orthographic projections of their
normals onto that sphere in the picture, with the midpoints slid to where the arc midpoints
project (as a user does with the midpoint sliders, Figure 4 of the paper).

Run:  .venv/bin/python examples/apple/make_project.py && .venv/bin/litsphere bake examples/apple/apple.litsphere.json -o examples/apple/apple_sphere.png
"""

from __future__ import annotations

from pathlib import Path

from litsphere.core import synthetic
from litsphere.core.project import ImageRef, Project, Sphere

HERE = Path(__file__).resolve().parent
CENTRE, RADIUS = (245.0, 300.0), 160.0


def build() -> Project:
    tris = synthetic.rings_sectors(2, 4)
    planar, spherical = synthetic.exact_capture(tris, RADIUS, CENTRE, image="apple", midpoints="projected")
    for p in planar:
        p.points = p.points.round(1)
        p.midpoints = p.midpoints.round(3)
    for t in spherical:
        t.normals = t.normals.round(5)
    skin = Sphere(512, 1.0, "pull-push", planar, spherical, name="skin")
    return Project({"apple": ImageRef(path=Path("apple.png"))}, {"skin": skin}, path=HERE / "apple.litsphere.json")


if __name__ == "__main__":
    print(build().save())
