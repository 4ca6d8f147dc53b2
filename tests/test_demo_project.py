"""The bundled demo (examples/demo, made by tools/make_demo_project.py) bakes with no warning:
every circle capture lies inside its image's painted, opaque pixels (issue 21, item 6)."""

from __future__ import annotations

import warnings
from pathlib import Path

from litsphere.core.projectfile.project import Project

DEMO = Path(__file__).resolve().parents[1] / "examples" / "demo" / "demo.litsphere.json"


def test_the_demo_bakes_without_a_warning():
    project = Project.load(DEMO)
    for sphere in project.spheres.values():
        sphere.resolution = 64  # the checks are of the triangles, not of the texels
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        for name in project.spheres:
            project.bake(name)
    assert [str(w.message) for w in seen] == []
