"""The editor's bake scheduler without a window: drag bakes in the worker thread, exact release."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.core.bake import BakeSettings, IncrementalBaker
from litsphere.core.project import Project
from litsphere.editor.baking import Baking
from litsphere.editor.imagecache import ImageCache
from litsphere.editor.state import Drag, EditorState

RES, LOD = 128, 64


@pytest.fixture()
def setup():
    project = Project.load(DEMO / "demo.litsphere.json")
    for sphere in project.spheres.values():
        sphere.resolution = RES
    state = EditorState(project)
    state.view.drag_resolution = LOD
    errors: list[str] = []
    images = ImageCache().get(project, errors.append)
    assert not errors
    return state, images


def fresh(sphere, images, resolution: int) -> np.ndarray:
    """The sphere baked from scratch at ``resolution`` (blur scaled as the editor does)."""
    s = BakeSettings.for_sphere(sphere)
    if resolution != sphere.resolution:
        s = BakeSettings(resolution=resolution, blur=sphere.blur * resolution / sphere.resolution,
                         fill=sphere.fill, supersample=s.supersample)
    return IncrementalBaker(images).bake(copy.deepcopy(sphere), s).rgb


def nudge(state, k: int) -> None:
    """One drag frame: move vertex 0 of the edited sphere's first spherical triangle."""
    n = state.sphere.spherical[0].normals
    n[0] = n[0] + np.array([0.02, -0.01 * k, 0.0])
    n[0] /= np.linalg.norm(n[0])
    state.changed()


def test_drag_bakes_in_the_worker_one_update_behind_and_release_is_exact(setup):
    state, images = setup
    b = Baking()
    assert set(b.update(state, images)) == set(state.project.spheres)  # all baked, on this thread
    name = state.sphere_name
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    assert b.update(state, images) == []  # handed to the worker, not waited for
    b.wait()
    wanted = copy.deepcopy(state.sphere)
    assert b.update(state, images) == [name]  # the next frame shows it
    assert b.rgb(name).shape == (LOD, LOD, 3) and not b.full(name)
    np.testing.assert_array_equal(b.rgb(name), fresh(wanted, images, LOD))
    # many edits while one bake runs: the newest one is baked next, none is lost
    for k in range(2, 6):
        nudge(state, k)
        b.update(state, images)
    for _ in range(3):
        b.wait()
        b.update(state, images)
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, LOD))
    # release with a bake still running: the full-resolution bake lands in that very update
    nudge(state, 6)
    b.update(state, images)
    state.drag = None
    state.commit("Move spherical vertex")
    assert name in b.update(state, images)
    assert b.full(name) and b.rgb(name).shape == (RES, RES, 3)
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))
    b.wait()  # the drag's stale bake, if any, is dropped: the full result stays
    assert b.update(state, images) == [] and b.full(name)


def test_synchronous_mode_bakes_every_drag_frame_on_the_calling_thread(setup):
    state, images = setup
    b = Baking(asynchronous=False)
    b.update(state, images)
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    assert b.update(state, images) == [state.sphere_name]
    np.testing.assert_array_equal(b.rgb(state.sphere_name), fresh(state.sphere, images, LOD))


def test_full_resolution_drag_in_the_worker_ends_exact(setup):
    state, images = setup
    state.view.drag_resolution = 0
    b = Baking()
    b.update(state, images)
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    b.update(state, images)
    state.drag = None
    state.commit("Move spherical vertex")
    for _ in range(3):  # the bake of the final state is the one running: it is taken in
        b.wait()
        b.update(state, images)
    assert b.full(state.sphere_name)
    np.testing.assert_array_equal(b.rgb(state.sphere_name), fresh(state.sphere, images, RES))
