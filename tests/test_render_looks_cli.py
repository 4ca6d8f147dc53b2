"""`litsphere bake --exr` and `litsphere render`'s looks (issue 23): EXR MatCaps, --colour,
--part-colour and --light, through the command line; bad values exit 2 with one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from render_helpers import uniform_matcap
from test_render_cli import LEFT, OBJ, RIGHT

from litsphere.cli import main
from litsphere.core.files.colour import linear_to_srgb8, srgb_to_linear
from litsphere.core.files.exr import load_matcap_exr, save_matcap_exr
from litsphere.core.files.images import save_png
from litsphere.core.shading.specular import DiffuseSpecular

pytestmark = pytest.mark.gl
DIFF = (0.5, 0.4, 0.3)
SPEC = 0.1


@pytest.fixture
def files(tmp_path):
    (tmp_path / "two.obj").write_text(OBJ)
    d = uniform_matcap(DIFF, 32)
    s = np.full_like(d, SPEC)
    save_matcap_exr(tmp_path / "two.exr", DiffuseSpecular(d, s))
    save_png(tmp_path / "grey.png", uniform_matcap((0.5, 0.5, 0.5), 32))
    return tmp_path


def render(files, *args) -> np.ndarray:
    out = files / "out.png"
    assert main(["render", str(files / "two.obj"), "-o", str(out), "--size", "80x40", "--ortho",
                 "--msaa", "1", *map(str, args)]) == 0
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def test_an_exr_sphere_renders_as_diffuse_plus_specular(files):
    img = render(files, "--sphere", files / "two.exr")
    want = linear_to_srgb8(np.array(DIFF) + SPEC)
    assert np.abs(img[LEFT] - want).max() <= 1 and np.abs(img[RIGHT] - want).max() <= 1


def test_colour_and_part_colour_tint_the_diffuse_in_linear_light(files):
    img = render(files, "--sphere", files / "two.exr", "--colour", "#ff8000",
                 "--part-colour", "right=0,0,255")
    orange = srgb_to_linear(np.array([1.0, 128 / 255, 0.0]))
    assert np.abs(img[LEFT] - linear_to_srgb8(np.array(DIFF) * orange + SPEC)).max() <= 1
    blue = np.array([0.0, 0.0, 1.0])
    assert np.abs(img[RIGHT] - linear_to_srgb8(np.array(DIFF) * blue + SPEC)).max() <= 1
    # --part NAME=X.exr with a tint of that part
    img = render(files, "--sphere", files / "grey.png", "--part", f"left={files / 'two.exr'}",
                 "--part-colour", "left=255,255,255")
    assert np.abs(img[LEFT] - linear_to_srgb8(np.array(DIFF) + SPEC)).max() <= 1


def test_light_zero_is_the_lit_sphere_as_captured(files):
    plain = render(files, "--sphere", files / "two.exr")
    turned = render(files, "--sphere", files / "two.exr", "--light", "0,0")
    assert np.abs(plain - turned).max() <= 1
    # a quad faces the viewer: its normal (0, 0, 1) reads the lit sphere's centre; this sphere
    # is lit from the right (+x), its centre in shade: turned left (yaw < 0) the light comes
    # to the front; turned further right, the centre stays in shade
    r = 64
    c = (np.arange(r) + 0.5) / r * 2 - 1
    x = np.meshgrid(c, -c)[0]
    lit = np.clip(0.1 + 0.6 * np.clip(x, 0, None), 0, 1)[..., None].repeat(3, 2)
    save_png(files / "side.png", lit.astype(np.float32))
    a = render(files, "--sphere", files / "side.png")
    b = render(files, "--sphere", files / "side.png", "--light=-60,0")
    c = render(files, "--sphere", files / "side.png", "--light", "60,0")
    assert b[LEFT].mean() > a[LEFT].mean() + 30 and abs(c[LEFT].mean() - a[LEFT].mean()) <= 4


def test_bake_exr_writes_blenders_two_pass_matcap(tmp_path, capsys, monkeypatch):
    from litsphere.core.files import blender
    from tests.test_core_project import GOOD

    Image.fromarray(np.full((16, 16, 4), [200, 100, 50, 255], np.uint8), "RGBA").save(
        tmp_path / "art.png")
    proj = tmp_path / "p.litsphere.json"
    proj.write_text(json.dumps(GOOD))
    out = tmp_path / "skin.png"
    assert main(["bake", str(proj), "--sphere", "skin", "-o", str(out), "--exr"]) == 0
    assert "diffuse + specular -> " in capsys.readouterr().out
    d, s = load_matcap_exr(tmp_path / "skin.exr")
    png = np.asarray(Image.open(out).convert("RGB")).astype(float)
    both = linear_to_srgb8(np.clip(d + s, 0, 1)).astype(float)
    assert np.abs(both - png).max() <= 1.0  # diffuse + specular is the PNG
    assert s.min() >= 0.0
    # --blender installs the EXR beside the PNG
    xdg = tmp_path / "xdg"
    (xdg / "blender" / "4.5").mkdir(parents=True)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(xdg))
    monkeypatch.setattr(blender.platform, "system", lambda: "Linux")
    assert main(["bake", str(proj), "--sphere", "skin", "-o", str(out), "--exr", "--blender"]) == 0
    folder = xdg / "blender" / "4.5" / "datafiles" / "studiolights" / "matcap"
    assert sorted(p.name for p in folder.iterdir()) == ["skin.exr", "skin.png"]
    assert np.allclose(load_matcap_exr(folder / "skin.exr")[0], d)


@pytest.mark.parametrize("args, words", [
    (["--colour", "red"], "--colour must be R,G,B"),
    (["--colour", "1,2,300"], "--colour must be R,G,B"),
    (["--part-colour", "left"], "--part-colour must be NAME="),
    (["--part-colour", "nose=1,2,3"], "--part-colour nose: no such part"),
    (["--part-colour", "left=#12"], "--part-colour must be R,G,B"),
    (["--light", "30"], "--light must be YAW,PITCH"),
    (["--light", "nan,0"], "--light must be YAW,PITCH"),
    (["--light", "500,0"], "--light must be YAW,PITCH"),
])
def test_bad_looks_exit_2_with_one_line(files, capsys, args, words):
    code = main(["render", str(files / "two.obj"), "--sphere", str(files / "grey.png"),
                 "-o", str(files / "o.png"), "--size", "8x8", *args])
    err = capsys.readouterr().err
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


def test_a_damaged_exr_sphere_exits_2_naming_it(files, capsys):
    bad = files / "bad.exr"
    bad.write_bytes(b"\x76\x2f\x31\x01" + b"\0" * 40)
    code = main(["render", str(files / "two.obj"), "--sphere", str(bad), "-o",
                 str(files / "o.png"), "--size", "8x8"])
    err = capsys.readouterr().err
    assert code == 2 and "bad.exr" in err and len(err.strip().splitlines()) == 1, err
