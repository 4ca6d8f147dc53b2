"""`litsphere bake` and the core's import hygiene."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from litsphere.cli import main
from tests.test_core_project import GOOD


@pytest.fixture
def proj(tmp_path):
    Image.fromarray(np.full((16, 16, 4), [200, 100, 50, 255], np.uint8), "RGBA").save(
        tmp_path / "art.png"
    )
    f = tmp_path / "p.litsphere.json"
    f.write_text(json.dumps(GOOD))
    return f


def test_one_sphere_to_a_file(proj, tmp_path, capsys):
    out = tmp_path / "skin.png"
    assert main(["bake", str(proj), "--sphere", "skin", "-o", str(out)]) == 0
    im = Image.open(out)
    assert im.size == (32, 32) and im.mode == "RGB"
    assert "skin: 32x32" in capsys.readouterr().out


def test_default_output_names(proj, tmp_path):
    assert main(["bake", str(proj), "--quiet"]) == 0
    assert (tmp_path / "skin.png").exists() and (tmp_path / "other.png").exists()
    assert main(["bake", str(proj), "--sphere", "other", "--quiet"]) == 0
    assert (tmp_path / "p_other.png").exists()


def test_several_spheres_to_a_folder_16_bit_and_resolution(proj, tmp_path):
    out = tmp_path / "out"
    assert (
        main(
            [
                "bake",
                str(proj),
                "-o",
                str(out),
                "--bits",
                "16",
                "--resolution",
                "24",
                "--supersample",
                "2",
                "--quiet",
            ]
        )
        == 0
    )
    assert sorted(p.name for p in out.iterdir()) == ["other.png", "skin.png"]
    from litsphere.core.files.images import load_sphere_png

    assert load_sphere_png(out / "skin.png").shape == (24, 24, 3)
    with open(out / "skin.png", "rb") as fh:
        assert fh.read(25)[24] == 16  # IHDR bit depth


@pytest.mark.parametrize(
    "args, words",
    [
        (["bake", "missing.json"], "project file not found"),
        (["bake", "{proj}", "--sphere", "nope"], "no sphere named 'nope'"),
        (["bake", "{proj}", "-o", "{tmp}/x.png"], "need an output folder"),
        (["bake", "{proj}", "--sphere", "skin", "-o", "{tmp}/x.jpg"], "must be a .png"),
        (["bake", "{proj}", "--supersample", "0"], "--supersample"),
        (["bake", "{proj}", "--supersample", "16", "--resolution", "512"], "at most 4096"),
    ],
)
def test_bad_input_exits_2_with_one_line(proj, tmp_path, capsys, args, words):
    argv = [a.format(proj=proj, tmp=tmp_path) for a in args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and words in err and "\n" not in err and "Traceback" not in err


def test_empty_sphere(proj, tmp_path, capsys):
    d = json.loads(proj.read_text())
    d["spheres"]["other"]["spherical"] = []
    proj.write_text(json.dumps(d))
    assert main(["bake", str(proj), "--sphere", "other"]) == 2
    assert "sphere 'other' has no spherical triangles" in capsys.readouterr().err
    assert main(["bake", str(proj), "-o", str(tmp_path / "o")]) == 0  # the others still bake
    assert "'other' has no spherical triangles; not baked" in capsys.readouterr().err
    assert (tmp_path / "o" / "skin.png").exists()


def test_fill_none_writes_alpha(proj, tmp_path):
    d = json.loads(proj.read_text())
    d["spheres"]["skin"]["fill"] = "none"
    proj.write_text(json.dumps(d))
    assert (
        main(["bake", str(proj), "--sphere", "skin", "-o", str(tmp_path / "a.png"), "--quiet"]) == 0
    )
    a = np.asarray(Image.open(tmp_path / "a.png"))
    assert a.shape[2] == 4 and a[0, 0, 3] == 0 and a[..., 3].max() == 255


def test_degenerate_triangle_warns_on_stderr(proj, tmp_path, capsys):
    d = json.loads(proj.read_text())
    d["spheres"]["skin"]["spherical"].append(
        {"planar": "t0", "normals": [[1, 0, 0], [-1, 0, 0], [0, 1, 0]]}
    )
    proj.write_text(json.dumps(d))
    assert main(["bake", str(proj), "--sphere", "skin", "-o", str(tmp_path / "a.png")]) == 0
    assert "spherical triangle 1 skipped" in capsys.readouterr().err


def test_importing_the_core_loads_no_gl_or_ui():
    code = (
        "import sys, litsphere, litsphere.core, litsphere.core.projectfile.project, litsphere.core.baking.bake, "
        "litsphere.core.geometry.synthetic, litsphere.core.projectfile.swatches\n"
        "p = litsphere.Project\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('moderngl', 'glfw', 'imgui_bundle', 'glcontext', 'OpenGL')]\n"
        "print(repr(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_a_file_named_for_the_sphere_says_so_when_it_is_not_name_png(proj, tmp_path, capsys):
    """docs/files.md: a warning for each sphere whose file is not simply <name>.png -- also when
    one sphere is baked into a folder (it was silent there); none for the -o FILE typed."""
    data = json.loads(proj.read_text())
    skin = data["spheres"]["skin"]
    data["spheres"] = {"a/b": skin, "skin": skin, "Skin": skin}
    data["meshes"] = []
    proj.write_text(json.dumps(data))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["bake", str(proj), "--sphere", "a/b", "-o", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"warning: {proj}: sphere 'a/b' is written as 'a_b.png' (its name is not a "
                   "safe file name)"], err
    assert main(["bake", str(proj), "--sphere", "a/b", "-o", str(out / "mine.png"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["bake", str(proj), "--sphere", "skin", "-o", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sphere 'skin' is written as 'skin-" in err[0], err
    assert "another sphere's name gives the same file" in err[0]
    assert sorted(p.name for p in out.iterdir()) == sorted(["a_b.png", "mine.png", err[0].split("'")[3]])


def test_a_sphere_asked_twice_is_baked_once(proj, tmp_path, capsys):
    out = tmp_path / "one.png"
    assert main(["bake", str(proj), "--sphere", "skin", "--sphere", "skin", "-o", str(out)]) == 0
    assert capsys.readouterr().out.count("skin: 32x32") == 1 and out.is_file()


def test_a_name_with_a_newline_or_escape_prints_one_line_per_message(proj, tmp_path, capsys):
    """Every line bake prints about a sphere (split, note, summary) shows such a name as its
    repr: a newline or an ANSI escape in a project's name cannot split or forge output lines."""
    data = json.loads(proj.read_text())
    data["spheres"] = {"a\nb\x1b[2J": data["spheres"]["skin"]}
    data["meshes"] = []
    proj.write_text(json.dumps(data))
    assert main(["bake", str(proj), "-o", str(tmp_path / "o.png"), "--split",
                 "--resolution", "17"]) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines() + err.splitlines()
    assert len(out.splitlines()) == 2 and len(err.splitlines()) == 1, lines
    assert all("\x1b" not in line and "'a\\nb\\x1b[2J'" in line for line in lines), lines
