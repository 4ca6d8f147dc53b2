"""Mesh loading: parts (OBJ groups and materials, glTF nodes), normals, recentring, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from litsphere.errors import DegenerateWarning, InputError
from litsphere.render.meshio.meshes import build_mesh, face_normals, load_mesh, smooth_normals

TWO_PART_OBJ = """# two quads, two groups, two materials
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
g body
usemtl cloth
f 1 2 3 4
g head
usemtl skin
f 1 5 6
usemtl cloth
f 6 2 1
"""


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_obj_parts_by_group_and_material(tmp_path):
    mesh = load_mesh(write(tmp_path, "fig.obj", TWO_PART_OBJ))
    got = sorted((p.name, p.material, p.face_count) for p in mesh.parts)
    # the quad is fan-triangulated; "head" has one face of each material
    assert got == [("body", "cloth", 2), ("head", "cloth", 1), ("head", "skin", 1)]


def test_obj_without_groups_is_split_by_material(tmp_path):
    text = "\n".join(line for line in TWO_PART_OBJ.splitlines() if not line.startswith("g "))
    mesh = load_mesh(write(tmp_path, "m.obj", text))
    assert sorted((p.name, p.face_count) for p in mesh.parts) == [("cloth", 3), ("skin", 1)]


def test_obj_without_groups_or_materials_is_one_part_named_after_the_file(tmp_path):
    mesh = load_mesh(write(tmp_path, "plain.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))
    assert mesh.part_names() == ["plain"]


def test_obj_negative_and_slashed_indices(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf -3/1/1 -2/1/1 -1//1\n"
    mesh = load_mesh(write(tmp_path, "neg.obj", text))
    np.testing.assert_allclose(mesh.parts[0].normals, [[0, 0, 1]] * 3, atol=1e-7)


def test_gltf_parts_by_node_with_materials(tmp_path):
    import trimesh
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    scene = trimesh.Scene()
    box = trimesh.creation.box()
    box.visual = TextureVisuals(material=PBRMaterial(name="wood"))
    ball = trimesh.creation.icosphere(subdivisions=2)
    ball.visual = TextureVisuals(material=PBRMaterial(name="skin"))
    scene.add_geometry(box, node_name="body", geom_name="g_body")
    moved = np.eye(4)
    moved[:3, 3] = [3, 0, 0]
    scene.add_geometry(ball, node_name="head", geom_name="g_head", transform=moved)
    path = tmp_path / "fig.glb"
    path.write_bytes(scene.export(file_type="glb"))
    mesh = load_mesh(path)
    assert sorted((p.name, p.material) for p in mesh.parts) == [("body", "wood"), ("head", "skin")]
    # the node transform is applied: bounds x in [-0.5, 4]
    np.testing.assert_allclose(mesh.centre, [1.75, 0, 0], atol=1e-6)


def test_shared_off_meshes_load(test_data):
    mesh = load_mesh(test_data / "meshes" / "cow.off")
    assert mesh.face_count == 5804 and mesh.part_names() == ["cow"]
    n = mesh.parts[0].normals
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_smooth_normals_of_a_sphere_are_radial(dtype):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=4)
    v = np.asarray(s.vertices, dtype=dtype)
    n = smooth_normals(v.astype(np.float64), np.asarray(s.faces))
    angle = np.degrees(np.arccos(np.clip((n * s.vertices).sum(1) / np.linalg.norm(s.vertices, axis=1), -1, 1)))
    assert angle.max() < 0.5


def test_smooth_normals_are_area_weighted():
    # Vertex 0 is shared by a big face in the xy plane and a small one in the xz plane.
    v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [1, 0, 0], [0, 0, -1]], float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    n = smooth_normals(v, f)
    fn = face_normals(v, f)
    expected = fn.sum(0) / np.linalg.norm(fn.sum(0))
    np.testing.assert_allclose(n[0], expected)


def test_unused_vertex_gets_no_nan():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], float)
    n = smooth_normals(v, np.array([[0, 1, 2]]))
    assert np.all(np.isfinite(n)) and np.allclose(n[3], [0, 0, 1])


def test_flat_mesh_unshares_vertices(tmp_path):
    mesh = load_mesh(write(tmp_path, "fig.obj", TWO_PART_OBJ), flat=True)
    assert mesh.flat
    for part in mesh.parts:
        assert part.positions.shape == (3 * part.face_count, 3)
        p = part.positions[part.indices].astype(np.float64)
        fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        fn /= np.linalg.norm(fn, axis=1, keepdims=True)
        np.testing.assert_allclose(part.normals[part.indices[:, 0]], fn, atol=1e-6)


def test_large_offset_is_recentred_before_float32():
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=3, radius=0.01)
    offset = np.array([1e6, -2e6, 5e5])
    mesh = build_mesh([("s", np.asarray(s.vertices) + offset, np.asarray(s.faces), None)])
    np.testing.assert_allclose(mesh.centre, offset, atol=1e-6)
    # float32 of the raw coordinates would be off by ~0.06 (a quarter of the ulp at 1e6);
    # recentred first, positions keep ~1e-9 precision.
    np.testing.assert_allclose(mesh.parts[0].positions, s.vertices, atol=1e-8)
    assert np.abs(np.linalg.norm(mesh.parts[0].normals, axis=1) - 1).max() < 1e-6


# -- bad input ------------------------------------------------------------------------------------
def test_zero_area_faces_are_dropped_with_a_warning():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 1, 3], [1, 1, 2]])  # collinear, repeated index
    with pytest.warns(DegenerateWarning, match="2 zero-area"):
        mesh = build_mesh([("p", v, f, None)], "x.off")
    assert mesh.face_count == 1
    assert np.all(np.isfinite(mesh.parts[0].normals))


def test_only_zero_area_faces_is_an_error():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        with pytest.raises(InputError, match="zero area"):
            build_mesh([("p", v, np.array([[0, 1, 2]]), None)], "flat.off")


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("empty.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
        ("nan.off", "OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "NaN or infinite"),
        ("inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("junk.off", "this is not a mesh\n", "cannot read"),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "line 4"),
        ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "does not exist"),
        ("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3"),
        ("point.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n", "no extent"),
        ("novert.obj", "# nothing\n", "no vertices"),
        ("mesh.xyz", "1 2 3\n", "unknown mesh format"),
    ],
)
def test_bad_meshes_raise_input_error_naming_the_file(tmp_path, name, text, message):
    path = write(tmp_path, name, text)
    with pytest.raises(InputError, match=message) as info:
        load_mesh(path)
    assert info.value.path == path
    assert name in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such mesh file"):
        load_mesh(tmp_path / "gone.obj")


def test_off_polygons_are_triangulated(tmp_path):
    text = "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n4 0 1 2 3\n3 0 1 4\n"
    mesh = load_mesh(write(tmp_path, "quad.off", text))
    assert mesh.face_count == 3


def test_closed_parts_are_detected_and_wound_outwards():
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=2)
    v, f = np.asarray(s.vertices), np.asarray(s.faces)
    assert build_mesh([("s", v, f, None)]).parts[0].closed
    inside_out = build_mesh([("s", v, f[:, ::-1], None)]).parts[0]
    assert inside_out.closed
    p = inside_out.positions.astype(np.float64)
    assert (np.einsum("ij,ij->i", inside_out.normals, p) > 0).all()  # normals point out again
    assert not build_mesh([("s", v, f[1:], None)]).parts[0].closed  # a hole
    mixed = f.copy()
    mixed[0] = mixed[0, ::-1]  # one face wound the other way
    assert not build_mesh([("s", v, mixed, None)]).parts[0].closed
    assert build_mesh([("s", v, f, None)], flat=True).parts[0].closed


@pytest.mark.parametrize("suffix", [".ply", ".stl", ".off"])
def test_ply_stl_off_round_trip_with_smooth_closed_parts(tmp_path, suffix):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=3)
    path = tmp_path / f"ball{suffix}"
    s.export(path)
    mesh = load_mesh(path)
    (part,) = mesh.parts
    assert part.name == "ball" and part.face_count == len(s.faces)
    assert part.closed  # STL's unshared vertices were merged
    p = part.positions.astype(np.float64)
    cos = np.einsum("ij,ij->i", part.normals, p / np.linalg.norm(p, axis=1, keepdims=True))
    assert cos.min() > 0.999  # smooth (radial), not facet normals


@settings(max_examples=60, deadline=None)
@given(
    st.integers(3, 12).flatmap(
        lambda n: st.tuples(
            st.lists(st.tuples(*[st.floats(-1e3, 1e3, allow_nan=False, width=32)] * 3),
                     min_size=n, max_size=n),
            st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), min_size=1, max_size=20),
        )
    ),
    st.booleans(),
)
def test_any_triangle_soup_gives_finite_unit_normals_or_a_clear_error(soup, flat):
    """Degenerate geometry: a mesh or an InputError, never NaN (style.md rule 5)."""
    verts, faces = soup
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        try:
            mesh = build_mesh([("p", np.array(verts, float), np.array(faces), None)], flat=flat)
        except InputError as exc:
            assert "zero area" in str(exc) or "no extent" in str(exc)
            return
    for part in mesh.parts:
        assert np.all(np.isfinite(part.positions)) and np.all(np.isfinite(part.normals))
        np.testing.assert_allclose(np.linalg.norm(part.normals, axis=1), 1.0, atol=1e-5)
        assert part.indices.max() < len(part.positions)


def test_obj_bulk_and_line_parsing_agree(tmp_path):
    """Interleaved v/f with relative indices, inline comments, polygons among triangles."""
    text = """v 0 0 0
v 1 0 0
v 0 1 0
f -3 -2 -1   # relative to the three vertices so far
v 1 1 0
v 2 1 0
f 2 4 3
f 2/7/1 5/7/1 4/7/1
f 1 2 4 3
"""
    (part,) = load_mesh(write(tmp_path, "mix.obj", text)).parts
    p = part.positions.astype(np.float64) + load_mesh(tmp_path / "mix.obj").centre
    tris = {tuple(sorted(map(tuple, np.round(p[t], 6).tolist()))) for t in part.indices}
    expected = {
        ((0, 0, 0), (0, 1, 0), (1, 0, 0)),
        ((0, 1, 0), (1, 0, 0), (1, 1, 0)),
        ((1, 0, 0), (1, 1, 0), (2, 1, 0)),
        ((0, 0, 0), (1, 0, 0), (1, 1, 0)),  # the quad, fan-triangulated
        ((0, 0, 0), (0, 1, 0), (1, 1, 0)),
    }
    assert tris == {tuple(tuple(float(c) for c in v) for v in t) for t in expected}
    assert part.face_count == 5
