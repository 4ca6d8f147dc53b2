"""The preview's vertex-cache face order (renderer.cache_friendly): same faces, same picture."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.render.camera import OrbitCamera
from litsphere.render.meshio.meshes import load_mesh
from litsphere.render.renderer import SceneRenderer, cache_friendly


def bunny(test_data):
    return load_mesh(test_data / "meshes" / "bunny00.off")


def test_cache_friendly_is_a_permutation_of_the_faces_sorted_by_lowest_vertex(test_data):
    idx = bunny(test_data).parts[0].indices
    out = cache_friendly(idx)
    assert out.dtype == np.uint32 and out.shape == idx.shape
    assert sorted(map(tuple, out.tolist())) == sorted(map(tuple, np.asarray(idx).tolist()))
    assert np.all(np.diff(out.min(axis=1).astype(np.int64)) >= 0)
    # each face keeps its own vertex order (winding, hence culling, is unchanged)
    lookup = {tuple(f) for f in np.asarray(idx).tolist()}
    assert all(tuple(f) in lookup for f in out.tolist())


@pytest.mark.gl
def test_reordered_faces_render_the_same_picture(gl_ctx, test_data):
    mesh = bunny(test_data)
    sphere = np.random.default_rng(3).random((64, 64, 3)).astype(np.float32)
    r = SceneRenderer(gl_ctx)
    r.set_meshes([mesh])
    r.set_sphere("s", sphere)
    r.assign(0, "*", "s")
    cam = OrbitCamera(yaw=25.0, pitch=10.0, fov=30.0)
    cam.fit(*r.bounds())
    r.render(cam, size=(160, 160), msaa=1)
    sorted_img = r.read().astype(np.int32)
    # the original order, uploaded as it is: swap the buffer for the unsorted faces
    ibo = r._buffers[0][0][2]
    assert not np.array_equal(cache_friendly(mesh.parts[0].indices), mesh.parts[0].indices)
    ibo.write(np.asarray(mesh.parts[0].indices, dtype=np.uint32).tobytes())
    r.render(cam, size=(160, 160), msaa=1)
    original_img = r.read().astype(np.int32)
    assert (sorted_img != 0).any()
    diff = np.abs(sorted_img - original_img).max(axis=-1)
    assert np.mean(diff > 2) < 1e-3  # at most a few coincident-face pixels differ
