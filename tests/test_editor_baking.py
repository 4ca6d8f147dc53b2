"""The editor's bake scheduler without a window: same-frame drag bakes, exact release in a worker."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.core.baking.bake import BakeSettings
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.projectfile.project import Project
from litsphere.editor.baking import Baking
from litsphere.editor.state.imagecache import ImageCache
from litsphere.editor.state.state import Drag, EditorState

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


def mid_drag(setup, asynchronous: bool = True):
    """(state, images, Baking, edited sphere name), all baked, one drag frame of spherical
    vertex 0 done."""
    state, images = setup
    b = Baking(asynchronous=asynchronous)
    b.update(state, images)
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    b.update(state, images)
    return state, images, b, state.sphere_name


def release(state) -> None:
    state.drag = None
    state.commit("Move spherical vertex")


def test_each_drag_update_shows_that_frames_edit_and_the_release_bake_runs_in_the_worker(setup):
    state, images = setup
    b = Baking()
    assert set(b.update(state, images)) == set(state.project.spheres)  # all baked, on this thread
    name = state.sphere_name
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    for k in range(1, 5):  # every drag frame: the very edit of that frame, at the drag resolution
        nudge(state, k)
        assert b.update(state, images) == [name] and not b.busy
        assert b.rgb(name).shape == (LOD, LOD, 3) and not b.full(name)
        np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, LOD))
    assert b.update(state, images) == []  # nothing new: nothing baked
    # release: the exact bake goes to the worker; the drag's image stays until it is in
    release(state)
    assert b.update(state, images) == [] and b.busy and not b.full(name)
    b.wait()
    assert b.update(state, images) == [name] and not b.busy
    assert b.full(name) and b.rgb(name).shape == (RES, RES, 3)
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))
    assert b.update(state, images) == []


def test_a_new_drag_supersedes_the_exact_bake_still_running(setup):
    state, images, b, name = mid_drag(setup)
    release(state)
    b.update(state, images)
    assert b.busy
    state.drag = Drag("spherical_vertex", 0)  # grabbed again before the exact bake is in
    nudge(state, 2)
    assert b.update(state, images) == [name]
    b.wait()
    b.update(state, images)  # the outdated exact bake is dropped: the drag's image stays
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, LOD))
    release(state)
    for _ in range(3):
        b.update(state, images)
        b.wait()
    b.update(state, images)
    assert b.full(name)
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))


def test_an_edit_after_release_waits_for_the_worker_and_bakes_exactly(setup):
    state, images, b, name = mid_drag(setup)
    release(state)
    b.update(state, images)
    nudge(state, 2)  # e.g. a typed value while the exact bake runs: same baker, so it waits
    assert name in b.update(state, images)
    assert not b.busy and b.full(name)
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))


def test_synchronous_mode_bakes_the_release_on_the_calling_thread(setup):
    state, images = setup
    b = Baking(asynchronous=False)
    b.update(state, images)
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    assert b.update(state, images) == [state.sphere_name]
    np.testing.assert_array_equal(b.rgb(state.sphere_name), fresh(state.sphere, images, LOD))
    release(state)
    assert b.update(state, images) == [state.sphere_name] and b.full(state.sphere_name)
    np.testing.assert_array_equal(b.rgb(state.sphere_name), fresh(state.sphere, images, RES))


def test_full_resolution_drag_needs_no_bake_on_release(setup):
    state, images = setup
    state.view.drag_resolution = 0
    b = Baking()
    b.update(state, images)
    state.select_spherical(0)
    state.drag = Drag("spherical_vertex", 0)
    nudge(state, 1)
    assert b.update(state, images) == [state.sphere_name] and b.full(state.sphere_name)
    release(state)
    assert b.update(state, images) == [] and not b.busy
    np.testing.assert_array_equal(b.rgb(state.sphere_name), fresh(state.sphere, images, RES))


def test_a_drag_frame_looks_only_at_its_own_sphere_and_the_next_frame_at_all(setup, monkeypatch):
    """A drag edits only the edited sphere: its frames compute no other sphere's key; a change
    to another sphere meanwhile (not a drag's doing) is baked the first frame after the drag."""
    import litsphere.editor.baking as baking

    state, images, b, name = mid_drag(setup)
    other = next(n for n in state.project.spheres if n != name)
    seen: list[int] = []
    real = baking.sphere_key
    monkeypatch.setattr(baking, "sphere_key", lambda s: (seen.append(id(s)), real(s))[1])
    state.project.spheres[other].blur += 1.0  # behind the drag's back
    for k in (2, 3):
        nudge(state, k)
        assert b.update(state, images) == [name]
    assert set(seen) == {id(state.sphere)}
    release(state)
    assert other in b.update(state, images)
    b.wait()
    b.update(state, images)
    np.testing.assert_array_equal(b.rgb(other), fresh(state.project.spheres[other], images, RES))
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))


def test_auto_drag_resolution_follows_the_frame_budget(setup, monkeypatch):
    """Auto mode with made-up bake times: the first drag guesses from the exact bake, the next
    ones from what the last drags cost at each level; two slow bakes drop a level."""
    from litsphere.editor import baking as baking_module

    state, images = setup
    state.view.drag_resolution = -1
    monkeypatch.setattr(Baking, "MIN_DRAG_RESOLUTION", 64)
    cost = {RES: 40.0, RES // 2: 10.0}  # ms by bake resolution; the budget is 0.75 * 33 = 24.75
    real = baking_module._bake

    def timed(baker, sphere, settings):
        result, exc, _ = real(baker, sphere, settings)
        return result, exc, cost[settings.resolution]

    monkeypatch.setattr(baking_module, "_bake", timed)
    b = Baking()
    b.other_ms = 0.0
    b.update(state, images)
    name = state.sphere_name
    assert b.levels(state.sphere) == [RES, RES // 2]  # MIN_DRAG_RESOLUTION = 64

    def drag_frames(n: int, k0: int) -> list[int]:
        state.drag = Drag("spherical_vertex", 0)
        shown = []
        for k in range(n):
            nudge(state, k0 + k)
            b.update(state, images)
            shown.append(b.rgb(name).shape[0])
        state.drag = None
        state.commit("Move spherical vertex")
        b.update(state, images)
        b.wait()
        b.update(state, images)
        assert b.full(name)
        return shown

    state.select_spherical(0)
    assert drag_frames(3, 1) == [RES // 2] * 3  # 40 ms at full resolution would not fit
    cost.update({RES: 12.0, RES // 2: 3.0})
    assert drag_frames(3, 4) == [RES // 2] * 3  # the last drag's 10 ms leave no room for 3x
    assert drag_frames(3, 7) == [RES] * 3  # 3 x 3 ms fits: one level finer, the full one
    cost[RES] = 40.0
    assert drag_frames(4, 10) == [RES, RES, RES // 2, RES // 2]  # two slow bakes: one down
    assert b.level_ms[name] == {RES: 40.0, RES // 2: 3.0}
    assert drag_frames(2, 14) == [RES // 2] * 2  # 40 ms remembered at full resolution
    b.other_ms = 40.0  # a slow machine: the budget is the 2 ms floor, nothing fits
    assert drag_frames(2, 16) == [RES // 2] * 2  # the coarsest level, however slow
    np.testing.assert_array_equal(b.rgb(name), fresh(state.sphere, images, RES))


def test_the_budget_comes_from_measured_drag_frames_robustly():
    b = Baking()
    for ms in (900.0, 400.0, 12.0, 11.0, 13.0):  # start-up frames, then idle ones
        b.note_frame(ms, 0.0, dragging=False)
    assert b.other_ms == 13.0 + b.DRAG_EXTRA_MS  # the median, not thrown off by the slow ones
    for ms in (30.0, 31.0, 29.0, 30.0):  # drag frames with a 12 ms bake each
        b.note_frame(ms, 12.0, dragging=True)
    assert b.other_ms == 13.0 + b.DRAG_EXTRA_MS  # fewer than 5 drag frames: still the estimate
    b.note_frame(30.0, 12.0, dragging=True)
    assert b.other_ms == 18.0 and b.budget_ms == 0.75 * 33.0 - 18.0


def test_an_export_right_after_a_drag_gets_the_exact_sphere(setup):
    state, images, b, name = mid_drag(setup)
    assert not b.full(name)
    assert b.exact_rgb(state, images, name).shape == (RES, RES, 3)  # even mid-drag: exact
    assert b.update(state, images) == [name]  # taken in by the export: shown next update
    nudge(state, 2)
    b.update(state, images)
    release(state)
    b.update(state, images)  # the exact bake is in the worker now
    assert b.busy
    rgb = b.exact_rgb(state, images, name)
    np.testing.assert_array_equal(rgb, fresh(state.sphere, images, RES))
    assert b.full(name) and not b.busy
    assert b.update(state, images) == [name]  # taken in by the export: the next update shows it
    assert b.update(state, images) == []
    assert b.exact_rgb(state, images, "no such sphere") is None


def test_a_first_bake_is_a_draft_then_each_sphere_at_its_own_size_in_the_worker(setup):
    """Opening a project: the first update bakes every sphere as a FIRST_RESOLUTION draft (the
    demo shows at once); their own resolutions then come from the worker, one at a time, and
    equal fresh bakes (issue 21, item 5)."""
    state, images = setup
    own = 2 * Baking.FIRST_RESOLUTION
    for sphere in state.project.spheres.values():
        sphere.resolution = own
    b = Baking(asynchronous=True)
    changed = b.update(state, images)
    assert set(changed) == set(state.project.spheres)
    for name, sphere in state.project.spheres.items():
        assert b.rgb(name).shape[0] == Baking.FIRST_RESOLUTION
        assert np.array_equal(b.rgb(name), fresh(sphere, images, Baking.FIRST_RESOLUTION)), name
    assert sorted(b.drafts()) == sorted(state.project.spheres)
    for _ in range(4 * len(state.project.spheres)):
        b.wait()
        b.update(state, images)
        if not b.drafts() and not b.busy:
            break
    assert not b.drafts()
    for name, sphere in state.project.spheres.items():
        assert np.array_equal(b.rgb(name), fresh(sphere, images, own)), name
