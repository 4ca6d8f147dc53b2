"""`litsphere render`: meshes and projects to PNG / GIF / APNG; bad input exits 2 with one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from render_helpers import uniform_matcap

from litsphere.cli import main
from litsphere.core.files.colour import linear_to_srgb8 as encode_srgb8
from litsphere.core.files.images import save_png

pytestmark = pytest.mark.gl

OBJ = """v -2 -0.5 0\nv -1 -0.5 0\nv -1 0.5 0\nv -2 0.5 0
v 1 -0.5 0\nv 2 -0.5 0\nv 2 0.5 0\nv 1 0.5 0
g left
f 1 2 3 4
g right
usemtl shiny
f 5 6 7 8
"""


# 80x40 ortho: the height spans 2 * 1.05 * r, r = |(2, 0.5)|, so the quads' centres
# (x = -1.5 and 1.5) fall on pixel columns 26 and 54.
LEFT, RIGHT = (20, 26), (20, 54)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "two.obj").write_text(OBJ)
    save_png(tmp_path / "red.png", uniform_matcap((0.8, 0.1, 0.1), 32))
    save_png(tmp_path / "blue.png", uniform_matcap((0.1, 0.1, 0.8), 32))
    return tmp_path


def run(*args) -> int:
    return main(["render", *map(str, args)])


def test_mesh_with_sphere(files, test_data):
    out = files / "cow.png"
    rc = run(test_data / "meshes" / "cow.off", "--sphere", test_data / "matcaps" / "jade.png",
             "-o", out, "--size", "96x64", "--background", "#102030", "--yaw", "45")
    assert rc == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (64, 96, 3)
    assert tuple(img[0, 0]) == (0x10, 0x20, 0x30)
    assert (np.abs(img.astype(int) - (0x10, 0x20, 0x30)).sum(axis=2) > 30).mean() > 0.1


def test_parts_from_the_command_line(files):
    out = files / "parts.png"
    rc = run(files / "two.obj", "--sphere", files / "red.png", "--part", f"right={files / 'blue.png'}",
             "-o", out, "--size", "80x40", "--ortho", "--msaa", "1")
    assert rc == 0
    img = np.asarray(Image.open(out)).astype(int)
    red, blue = encode_srgb8(np.array([0.8, 0.1, 0.1])), encode_srgb8(np.array([0.1, 0.1, 0.8]))
    assert np.abs(img[LEFT] - red).max() <= 1 and np.abs(img[RIGHT] - blue).max() <= 1


def test_part_named_by_material(files):
    out = files / "mat.png"
    assert run(files / "two.obj", "--part", f"shiny={files / 'blue.png'}", "--part",
               f"left={files / 'red.png'}", "-o", out, "--size", "80x40", "--ortho") == 0


def test_project(files, capsys):
    from litsphere.core.files.images import save_png as save

    save(files / "art.png", np.full((40, 40, 3), 0.5, np.float32))
    project = {
        "litsphere": 1,
        "images": {"art": "art.png"},
        "spheres": {"grey": {"resolution": 32, "blur": 0.0, "fill": "pull-push",
                             "planar": [{"id": "t", "image": "art",
                                         "points": [[2, 2], [38, 2], [20, 38]],
                                         "midpoints": [0.5, 0.5, 0.5]}],
                             "spherical": [{"planar": "t", "normals": [[0, 0, 1], [1, 0, 0.2], [0, 1, 0.2]]}]}},
        "meshes": [{"path": "two.obj", "parts": {"*": "grey", "torso": "grey"}}],
    }
    (files / "p.json").write_text(json.dumps(project))
    out = files / "project.png"
    assert run(files / "p.json", "-o", out, "--size", "80x40", "--ortho", "--msaa", "1") == 0
    assert "warning: two.obj: no part named 'torso' (parts: left, right, shiny)" in capsys.readouterr().err
    img = np.asarray(Image.open(out)).astype(int)
    grey = encode_srgb8(np.array([0.5, 0.5, 0.5]))
    assert np.abs(img[LEFT] - grey).max() <= 2 and np.abs(img[RIGHT] - grey).max() <= 2
    # --part overrides the project's assignment for that part only
    assert run(files / "p.json", "-o", out, "--size", "80x40", "--ortho", "--msaa", "1",
               "--part", f"left={files / 'blue.png'}") == 0
    img = np.asarray(Image.open(out)).astype(int)
    blue = encode_srgb8(np.array([0.1, 0.1, 0.8]))
    assert np.abs(img[LEFT] - blue).max() <= 1 and np.abs(img[RIGHT] - grey).max() <= 2


@pytest.mark.parametrize("suffix", [".gif", ".png"])
def test_turntable(files, capsys, suffix):
    out = files / f"turn{suffix}"
    assert run(files / "two.obj", "--sphere", files / "red.png", "-o", out, "--size", "48x32",
               "--turntable", "6") == 0
    with Image.open(out) as im:
        assert im.n_frames == 6 and im.size == (48, 32)
        first = np.asarray(im.convert("RGB"))
        im.seek(2)  # a quarter turn later the two quads are seen edge-on: a different picture
        assert not np.array_equal(first, np.asarray(im.convert("RGB")))
    assert "turntable" not in capsys.readouterr().err  # no bar off a terminal
    assert main(["--progress", "render", str(files / "two.obj"), "--sphere",
                 str(files / "red.png"), "-o", str(out), "--size", "48x32",
                 "--turntable", "6"]) == 0
    err = capsys.readouterr().err
    assert "turntable" in err and "7/7" in err and "writing" in err  # 6 frames, then the file


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.obj", "--sphere", "red.png"], "no such file"),
        (["two.obj", "--sphere", "nope.png"], "nope.png"),
        (["two.obj"], "needs --sphere"),
        (["two.obj", "--sphere", "red.png", "--size", "12"], "--size"),
        (["two.obj", "--sphere", "red.png", "--size", "0x10"], "--size"),
        (["two.obj", "--sphere", "red.png", "--background", "300,0,0"], "--background"),
        (["two.obj", "--sphere", "red.png", "--background", "#12345"], "--background"),
        (["two.obj", "--part", "leftred.png"], "NAME=PNG"),
        (["two.obj", "--part", "torso=red.png"], "no such part"),
        (["two.obj", "--sphere", "red.png", "--fov", "0"], "--fov"),
        (["two.obj", "--sphere", "bad.png"], "bad.png"),
        (["bad.obj", "--sphere", "red.png"], "bad.obj"),
        (["empty.json"], "empty.json"),
    ],
)
def test_bad_input_exits_2_with_one_line(files, capsys, args, message, monkeypatch):
    (files / "bad.png").write_bytes(b"not a png")
    (files / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n")
    (files / "empty.json").write_text("{}")
    monkeypatch.chdir(files)
    rc = main(["render", *args, "-o", "out.png"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], err
    assert "Traceback" not in "\n".join(err)


def test_warnings_are_one_line_each(files, capsys):
    (files / "degen.obj").write_text(OBJ + "v 5 5 5\nf 1 1 2\n")
    assert run(files / "degen.obj", "--sphere", files / "red.png", "-o", files / "d.png",
               "--size", "16x16") == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"warning: {files / 'degen.obj'}: skipped 1 zero-area faces"]


def test_bad_output(files, capsys):
    assert run(files / "two.obj", "--sphere", files / "red.png", "-o", files / "no" / "x.png") == 2
    assert run(files / "two.obj", "--sphere", files / "red.png", "-o", files / "x.jpg") == 2
    assert run(files / "two.obj", "--sphere", files / "red.png", "-o", files / "x.gif") == 2
    errs = capsys.readouterr().err.strip().splitlines()
    assert len(errs) == 3 and all(e.startswith("error: ") for e in errs)
