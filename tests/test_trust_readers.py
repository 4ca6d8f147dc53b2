"""Bad and awkward images through `bake`, `render --sphere`, rendered projects, the editor's image
cache and the API; render flag misuse; how warnings reach the user; peak memory of a big source.

Each case has its expected outcome: exit 2 and one line ``error: <file>: <what is wrong>``, or
success (with a ``warning:`` line where the input is degenerate). Never ``internal error``, never
a traceback, never a raw Python or numpy warning line. Meshes: test_trust_readers_meshes.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from png_helpers import blank_png, png16_bytes
from trust_cases import (
    IMAGES,
    RNG,
    assert_one_error,
    cli,
    project_file,
    project_with_mesh,
    write_image,
)

from litsphere.cli import main
from litsphere.core.files.images import SourceImage, load_image
from litsphere.errors import DegenerateWarning, InputError
from litsphere.render.meshio.meshes import load_mesh


@pytest.fixture(scope="module")
def bomb(tmp_path_factory) -> Path:
    """A complete 20000² PNG (400 megapixels, 48 KB): Pillow's DecompressionBombError size."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.png"
    path.write_bytes(blank_png(20000, 20000))
    return path


@pytest.mark.parametrize("case", list(IMAGES))
def test_image_through_the_api(tmp_path, case):
    path = write_image(tmp_path, case)
    kind, what = IMAGES[case][2]
    if kind == "error":
        with pytest.raises(InputError) as info:
            load_image(path)
        assert info.value.path == path and any(w in str(info.value) for w in what)
        return
    with pytest.warns(DegenerateWarning) if what else _no_warning():
        img = load_image(path)
    planes = img.premultiplied_planes()
    w, h = img.size
    assert planes.shape == (4, w * h) and planes.dtype == np.float32
    assert np.isfinite(planes).all() and planes.min() >= 0 and planes.max() <= 1
    assert (planes[:3] <= planes[3] + 1e-6).all()  # premultiplied: colour <= alpha


class _no_warning:
    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("error", DegenerateWarning)

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


@pytest.mark.parametrize("case", [c for c in IMAGES if IMAGES[c][2][0] == "error"])
def test_bad_image_in_a_project_bake(tmp_path, capsys, case):
    path = write_image(tmp_path, case)
    rc = main(["bake", str(project_file(tmp_path, path)), "-o", str(tmp_path / "o.png")])
    assert_one_error(rc, capsys.readouterr().err, path.name, IMAGES[case][2][1])
    assert not (tmp_path / "o.png").exists()


def test_bomb_is_refused_everywhere(tmp_path, capsys, bomb):
    with pytest.raises(InputError, match="20000x20000 .* larger than litsphere reads"):
        load_image(bomb)
    rc = main(["bake", str(project_file(tmp_path, bomb)), "-o", str(tmp_path / "o.png")])
    assert_one_error(rc, capsys.readouterr().err, "bomb.png", ["limit is 200 megapixels"])


@pytest.mark.parametrize("case", ["rgb", "palette", "16-bit RGB Paeth", "CMYK"])
def test_good_images_bake(tmp_path, capsys, case):
    path = write_image(tmp_path, case)
    assert main(["bake", str(project_file(tmp_path, path)), "-o", str(tmp_path / "o.png")]) == 0
    out = np.asarray(Image.open(tmp_path / "o.png"))
    assert out.shape == (32, 32, 3) and out.std() > 0
    assert capsys.readouterr().err == ""


def test_one_pixel_source_bakes_with_one_warning_line(tmp_path):
    path = write_image(tmp_path, "1x1")
    proc = cli("bake", project_file(tmp_path, path), "-o", tmp_path / "o.png")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "1x1" in lines[0], lines
    out = np.asarray(Image.open(tmp_path / "o.png")).reshape(-1, 3)
    assert np.abs(out.astype(int) - (200, 30, 30)).max() <= 1  # that one colour everywhere


def test_sixteen_bit_reader_is_exact_for_every_filter(tmp_path):
    from litsphere.core.files.png16 import read_png16

    for ch in (1, 2, 3, 4):
        s = RNG.integers(0, 65536, size=(19, 23, ch), dtype=np.uint16)
        for kinds in ([0] * 19, [1] * 19, [2] * 19, [3] * 19, [4] * 19, RNG.integers(0, 5, 19)):
            (tmp_path / "x.png").write_bytes(png16_bytes(s, list(kinds)))
            assert np.array_equal(read_png16(tmp_path / "x.png", lambda w, h: None), s)
    # and agrees with Pillow where Pillow keeps 16 bits (grey)
    (tmp_path / "g.png").write_bytes(png16_bytes(s[..., :1], list(RNG.integers(0, 5, 19))))
    assert np.array_equal(np.asarray(Image.open(tmp_path / "g.png")), s[..., 0])


def test_source_image_from_codes_matches_the_float_image():
    """Kept as 8-bit codes, sampled the same as the float image it stands for."""
    from litsphere.core.files.colour import srgb8_to_linear

    codes = RNG.integers(0, 256, size=(7, 5, 4), dtype=np.uint8)
    lean = SourceImage.from_codes(codes)
    full = SourceImage(srgb8_to_linear(codes[..., :3]), codes[..., 3] / np.float32(255))
    assert np.array_equal(lean.premultiplied_planes(), full.premultiplied_planes())
    assert np.array_equal(lean.rgb, full.rgb) and np.array_equal(lean.alpha, full.alpha)
    assert lean.opaque is False and SourceImage.from_codes(codes[..., :3]).opaque is True
    assert np.array_equal(lean.srgb8_rgba(), codes)


# -- memory --------------------------------------------------------------------------------------
# VmHWM (the peak of this process since its exec); ru_maxrss of a child would start at the size
# of the pytest process it was forked from.
MEASURE = """
import re, sys
from litsphere.core.files.images import load_image
img = load_image(sys.argv[1])
img.premultiplied_planes()
status = open("/proc/self/status").read()
print(int(re.search(r"VmHWM:\\s+(\\d+) kB", status).group(1)) * 1024)
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")
def test_peak_memory_of_a_big_source_is_near_its_planes(tmp_path):
    """A 3000² RGB source: the 16 B/px planes, its 3 B/px codes and Pillow's copy while reading;
    the old code took ~100 B/px. Bound: 40 B/px plus the interpreter's own ~150 MB."""
    side = 3000
    a = np.empty((side, side, 3), np.uint8)
    a[..., 0] = np.arange(side, dtype=np.uint8)[None, :]
    a[..., 1] = np.arange(side, dtype=np.uint8)[:, None]
    a[..., 2] = 7
    Image.fromarray(a, "RGB").save(tmp_path / "big.png", compress_level=1)
    base = subprocess.run([sys.executable, "-c", MEASURE.replace("img = load_image(sys.argv[1])\n"
                          "img.premultiplied_planes()", "import numpy, PIL.Image"), ""],
                          capture_output=True, text=True, check=True)
    done = subprocess.run([sys.executable, "-c", MEASURE, str(tmp_path / "big.png")],
                          capture_output=True, text=True, check=True)
    grew = int(done.stdout) - int(base.stdout)
    assert grew < 40 * side * side, f"{grew / side**2:.1f} bytes per source pixel"
    assert grew > 16 * side * side  # it did build the planes (the measure measures)


# -- render --sphere with bad images, render flags -------------------------------------------------
@pytest.mark.gl
@pytest.mark.parametrize("case", [c for c in IMAGES if IMAGES[c][2][0] == "error"])
def test_bad_sphere_image_render(tmp_path, capsys, case, test_data):
    path = write_image(tmp_path, case)
    rc = main(["render", str(test_data / "meshes" / "nefertiti.off"), "--sphere", str(path),
               "-o", str(tmp_path / "o.png"), "--size", "32x32"])
    words = IMAGES[case][2][1] + ["may be at most 8192x8192"]
    assert_one_error(rc, capsys.readouterr().err, path.name, words)


@pytest.mark.gl
def test_bomb_as_a_sphere(tmp_path, capsys, bomb, test_data):
    rc = main(["render", str(test_data / "meshes" / "nefertiti.off"), "--sphere", str(bomb),
               "-o", str(tmp_path / "o.png")])
    assert_one_error(rc, capsys.readouterr().err, "bomb.png", ["at most 8192x8192"])


FLAGS = [
    (["--yaw", "nan"], "--yaw"),
    (["--yaw", "inf"], "--yaw"),
    (["--yaw=-inf"], "--yaw"),
    (["--yaw", "1e300"], "--yaw"),
    (["--pitch", "nan"], "--pitch"),
    (["--pitch", "inf"], "--pitch"),
    (["--fov", "nan"], "--fov"),
    (["--fov", "inf"], "--fov"),
    (["--fov", "180"], "--fov"),
    (["--size", "0x0"], "--size"),
    (["--size", "100000x100000"], "--size"),
    (["--size", "99999999999999999999x2"], "--size"),
    (["--msaa", "0"], "--msaa"),
    (["--msaa", "4096"], "--msaa"),
    (["--turntable", "0", "-o", "t.gif"], "--turntable"),
    (["--turntable", "-3", "-o", "t.gif"], "--turntable"),
    (["--turntable", "1000000", "-o", "t.gif"], "--turntable"),
    (["--turntable", "2000", "--size", "4000x4000", "-o", "t.gif"], "--turntable"),
    (["--turntable", "4", "--frame-ms", "-40", "-o", "t.gif"], "--frame-ms"),
    (["--turntable", "4", "--frame-ms", "0", "-o", "t.gif"], "--frame-ms"),
    (["--turntable", "4", "--frame-ms", "99999999999", "-o", "t.gif"], "--frame-ms"),
]


@pytest.mark.parametrize(("flags", "named"), FLAGS)
def test_render_flag_misuse_names_the_flag(tmp_path, capsys, flags, named, test_data, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = [] if "-o" in flags else ["-o", "o.png"]
    rc = main(["render", str(test_data / "meshes" / "nefertiti.off"), "--sphere",
               str(test_data / "matcaps" / "jade.png"), *out, *flags])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: ") and named in lines[0], err
    assert "internal error" not in err
    assert not list(tmp_path.iterdir())


@pytest.mark.gl
def test_render_input_that_is_a_folder_or_a_device(tmp_path, capsys, test_data):
    (tmp_path / "scene.json").mkdir()
    for src, words in ((tmp_path / "scene.json", "is a folder"),
                       (Path(os.devnull), "not a regular file")):
        rc = main(["render", str(src), "--sphere", str(test_data / "matcaps" / "jade.png"),
                   "-o", str(tmp_path / "o.png")])
        assert_one_error(rc, capsys.readouterr().err, src.name, [words])


def test_a_device_is_not_an_image(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        load_image(os.devnull)
    with pytest.raises(InputError, match="not a regular file"):
        load_mesh(os.devnull)


# -- projects rendered, the editor's image cache ---------------------------------------------------
@pytest.mark.gl
@pytest.mark.parametrize("case", ["huge header", "truncated", "random", "folder"])
def test_bad_image_in_a_rendered_project(tmp_path, capsys, case):
    image = write_image(tmp_path, case)
    rc = main(["render", str(project_with_mesh(tmp_path, image)), "-o", str(tmp_path / "o.png"),
               "--size", "32x32"])
    assert_one_error(rc, capsys.readouterr().err, image.name, IMAGES[case][2][1])


@pytest.mark.gl
def test_rendered_project_with_good_art(tmp_path, capsys):
    image = write_image(tmp_path, "palette")
    assert main(["render", str(project_with_mesh(tmp_path, image)), "-o", str(tmp_path / "o.png"),
                 "--size", "32x32"]) == 0
    assert np.asarray(Image.open(tmp_path / "o.png")).std() > 0


def test_editor_image_cache_reports_a_bomb_and_keeps_the_rest(tmp_path, bomb):
    from litsphere.core.projectfile.project import Project
    from litsphere.editor.state.imagecache import ImageCache

    good = write_image(tmp_path, "rgb")
    data = json.loads(project_file(tmp_path, good).read_text())
    data["images"]["bomb"] = str(bomb)
    project = Project.from_dict(data, tmp_path)
    errors: list[str] = []
    images = ImageCache().get(project, errors.append)
    assert set(images) == {"art"} and images["art"].size == (32, 32)
    assert len(errors) == 1 and "bomb.png" in errors[0] and "larger than litsphere reads" in errors[0]


ROUTED = """
import warnings, numpy as np
from litsphere.cli import route_warnings
from litsphere.errors import DegenerateWarning
route_warnings(debug={debug})
warnings.warn("mesh.obj: skipped 3\\n zero-area faces", DegenerateWarning)
np.array([1e38], np.float32) * np.float32(1e38)  # overflow
np.array([0.0]) / 0.0  # invalid value
"""


@pytest.mark.parametrize("debug", [False, True])
def test_warnings_reach_the_user_as_one_line_each(debug):
    proc = subprocess.run([sys.executable, "-c", ROUTED.format(debug=debug)],
                          capture_output=True, text=True, check=True)
    lines = proc.stderr.strip().splitlines()
    assert all(line.startswith("warning: ") for line in lines), lines
    assert lines[0].startswith("warning: mesh.obj: skipped 3 zero-area faces")
    assert len(lines) == (3 if debug else 1), lines  # numpy's float noise only with --debug
