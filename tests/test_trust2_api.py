"""Issue 22 class 10: misuse of the public functions is a TypeError or ValueError naming the
argument (or the project's InputError), never AttributeError, IndexError or MemoryError."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from trust2_helpers import tiny_project

from litsphere import Project
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.images import load_image, load_sphere_png, save_pixels, save_png
from litsphere.core.geometry.spheremap import disk_mask, texel_centres, texel_normals
from litsphere.render.meshio.meshes import load_mesh


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    return tiny_project(tmp_path_factory.mktemp("api"), ("a",))


BAD_RGB = [
    (np.zeros((4, 4)), ValueError), (np.zeros((4, 4, 3, 1)), ValueError),
    (np.zeros((4, 4, 2)), ValueError), (np.zeros((4, 4, 4)), ValueError),
    ([[1, 2, 3]], ValueError), ("x", TypeError), (np.zeros((0, 4, 3)), ValueError),
    (np.zeros((4, 0, 3)), ValueError), (np.zeros((4, 4, 3), complex), TypeError),
    (np.zeros((4, 4, 3), object), TypeError), (None, TypeError), (5.0, ValueError),
    ([[[1, 2, 3]], [[1, 2]]], TypeError),
]


@pytest.mark.parametrize("rgb,exc", BAD_RGB)
def test_save_png_refuses_what_is_no_image(tmp_path, rgb, exc):
    with pytest.raises(exc, match="rgb_linear"):
        save_png(tmp_path / "x.png", rgb)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("alpha", [np.zeros((3, 3)), np.zeros((4, 4, 1)), "a", np.zeros((4,))])
def test_save_png_refuses_a_wrong_alpha(tmp_path, alpha):
    with pytest.raises((TypeError, ValueError), match="alpha"):
        save_png(tmp_path / "x.png", np.zeros((4, 4, 3)), alpha=alpha)


@pytest.mark.parametrize("path", [None, 3, 3.5, b"x.png", ["x.png"]])
def test_save_png_refuses_a_path_that_is_none(path):
    with pytest.raises(TypeError, match="path"):
        save_png(path, np.zeros((4, 4, 3)))


@pytest.mark.filterwarnings("ignore:.*1x1 pixel")
@pytest.mark.parametrize("rgb", [np.full((4, 4, 3), np.nan), np.ones((2, 3, 3), np.int64),
                                 np.zeros((1, 1, 3), np.float16), [[[0.5, 0.5, 0.5]]],
                                 np.ones((3, 2, 3), bool)])
def test_save_png_takes_odd_but_usable_arrays(tmp_path, rgb):
    save_png(tmp_path / "x.png", rgb)
    back = load_image(tmp_path / "x.png")
    assert back.size == (np.asarray(rgb).shape[1], np.asarray(rgb).shape[0])


@pytest.mark.parametrize("pixels,exc", [
    (np.zeros((4, 4)), TypeError), (np.zeros((4, 4, 3)), TypeError),
    (np.zeros((4, 4), np.uint8), ValueError), (np.zeros((4, 4, 2), np.uint8), ValueError),
    (np.zeros((0, 4, 3), np.uint8), ValueError), ("x", TypeError),
])
def test_save_pixels_refuses_what_is_no_render(tmp_path, pixels, exc):
    with pytest.raises(exc, match="pixels"):
        save_pixels(tmp_path / "x.png", pixels)


BAD_RESOLUTION = [(10**6, ValueError), (0, ValueError), (-1, ValueError), (1.5, TypeError),
                  ("64", TypeError), (None, TypeError), (True, TypeError), (2**70, ValueError),
                  (np.float64(4), TypeError)]


@pytest.mark.parametrize("fn", [texel_normals, disk_mask, texel_centres])
@pytest.mark.parametrize("value,exc", BAD_RESOLUTION)
def test_grid_functions_check_the_resolution(fn, value, exc):
    with pytest.raises(exc, match="resolution"):
        fn(value)


@pytest.mark.parametrize("fn", [texel_normals, disk_mask, texel_centres])
def test_grid_functions_take_numpy_integers(fn):
    out = fn(np.int64(8))
    first = out[0] if isinstance(out, tuple) else out
    assert first.shape[:2] == (8, 8)


@pytest.mark.parametrize("settings", ["x", 5, {}, [], BakeSettings])
def test_bake_sphere_settings_of_the_wrong_kind(project, settings):
    p = Project.load(project)
    with pytest.raises(TypeError, match="settings"):
        bake_sphere(p.spheres["a"], p.source_images(), settings)


@pytest.mark.parametrize("sphere", ["a", None, 5, {}, []])
def test_bake_sphere_of_what_is_no_sphere(project, sphere):
    p = Project.load(project)
    with pytest.raises(TypeError, match="sphere"):
        bake_sphere(sphere, p.source_images(), BakeSettings())


@pytest.mark.parametrize("images", [[1], None, "x", 5])
def test_bake_sphere_images_of_the_wrong_kind(project, images):
    p = Project.load(project)
    with pytest.raises(TypeError, match="images"):
        bake_sphere(p.spheres["a"], images, BakeSettings())


@pytest.mark.parametrize("replace", ["str", "none", "int", "planar none", "spherical str",
                                     "planar dict"])
def test_project_bake_of_a_sphere_replaced(project, replace):
    p = Project.load(project)
    s = p.spheres["a"]
    if replace == "str":
        p.spheres["a"] = "x"
    elif replace == "none":
        p.spheres["a"] = None
    elif replace == "int":
        p.spheres["a"] = 5
    elif replace == "planar none":
        s.planar = None
    elif replace == "spherical str":
        s.spherical = "x"
    else:
        s.planar = {}
    with pytest.raises(TypeError, match="sphere"):
        p.bake("a")


@pytest.mark.parametrize("fn", [load_image, load_mesh, load_sphere_png])
@pytest.mark.parametrize("path", [None, 3, 3.5, ["a.png"]])
def test_readers_name_a_path_of_the_wrong_kind(fn, path):
    with pytest.raises(TypeError, match="path|expected str"):
        fn(path)


APPLE = Path(__file__).resolve().parents[1] / "examples" / "apple" / "apple.litsphere.json"


@pytest.mark.parametrize("path", [3, None, b"apple.litsphere.json", 2.5, ["a.json"]])
def test_project_load_and_save_name_a_path_that_is_no_path(tmp_path, path):
    """Project.load(3) / save(b'x') / from_dict(base_dir=3): a TypeError naming the argument,
    not Python's 'expected str, bytes or os.PathLike object' from deep inside."""
    with pytest.raises(TypeError, match=r"^path must be a file path .* got "):
        Project.load(path)
    project = Project.load(APPLE)
    if path is not None:  # save(None) saves to the project's own path
        with pytest.raises(TypeError, match=r"^path must be a file path"):
            project.save(path)
        with pytest.raises(TypeError, match=r"^base_dir must be a file path"):
            Project.from_dict(project.to_dict(), base_dir=path)
        with pytest.raises(TypeError, match=r"^source must be a file path"):
            Project.from_dict(project.to_dict(), source=path)
