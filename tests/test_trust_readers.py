"""Bad and awkward images and meshes through `bake`, `render`, `render --sphere` and the API.

Each case has its expected outcome: exit 2 and one line ``error: <file>: <what is wrong>``, or
success (with a ``warning:`` line where the input is degenerate). Never ``internal error``, never
a traceback, never a raw Python or numpy warning line.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image
from png_helpers import blank_png, header_only_png, png16_bytes

from litsphere.cli import main
from litsphere.core.images import SourceImage, load_image
from litsphere.errors import DegenerateWarning, InputError
from litsphere.render.meshes import load_mesh

RNG = np.random.default_rng(9)
ART = Path(__file__).resolve().parent / "data" / "art" / "apple.png"


# -- images ------------------------------------------------------------------------------------
def _pil_bytes(im: Image.Image, fmt: str, **kw) -> bytes:
    buf = io.BytesIO()
    im.save(buf, format=fmt, **kw)
    return buf.getvalue()


def _rgb(size: int = 32) -> Image.Image:
    a = RNG.integers(0, 256, size=(size, size, 3), dtype=np.uint8)
    return Image.fromarray(a, "RGB")


def _paeth16() -> bytes:
    s = RNG.integers(0, 65536, size=(32, 32, 3), dtype=np.uint16)
    return png16_bytes(s, list(RNG.integers(0, 5, 32)))


def _truncated16() -> bytes:
    return png16_bytes(RNG.integers(0, 65536, size=(32, 32, 4), dtype=np.uint16))[:300]


def _grey16() -> bytes:
    return _pil_bytes(Image.fromarray(RNG.integers(0, 65536, size=(32, 32), dtype=np.uint16)), "PNG")


# name -> (file name, bytes or None (missing) or "dir", expected: ("error", words) | ("ok", warning))
IMAGES = {
    "missing": ("missing.png", None, ("error", ["not found"])),
    "folder": ("folder.png", "dir", ("error", ["is a folder"])),
    "empty": ("empty.png", b"", ("error", ["cannot read image"])),
    "text": ("text.png", b"hello, not an image\n", ("error", ["cannot read image"])),
    "random": ("random.png", RNG.bytes(4000), ("error", ["cannot read image"])),
    "truncated": ("truncated.png", ART.read_bytes()[: ART.stat().st_size // 2],
                  ("error", ["cannot read image", "truncated"])),
    "header only": ("header.png", ART.read_bytes()[:60], ("error", ["cannot read image"])),
    "huge header": ("huge.png", header_only_png(60000, 60000),
                    ("error", ["larger than litsphere reads"])),
    "zero width": ("zero.png", header_only_png(0, 32), ("error", ["cannot read image", "empty"])),
    "16-bit truncated": ("t16.png", _truncated16(), ("error", ["truncated"])),
    "rgb": ("rgb.png", _pil_bytes(_rgb(), "PNG"), ("ok", None)),
    "grey": ("grey.png", _pil_bytes(_rgb().convert("L"), "PNG"), ("ok", None)),
    "grey+alpha": ("la.png", _pil_bytes(_rgb().convert("LA"), "PNG"), ("ok", None)),
    "palette": ("pal.png", _pil_bytes(_rgb().quantize(16), "PNG"), ("ok", None)),
    "palette+transparency": ("palt.gif", _pil_bytes(_rgb().quantize(16), "GIF", transparency=3),
                             ("ok", None)),
    "1-bit": ("bits.png", _pil_bytes(_rgb().convert("1"), "PNG"), ("ok", None)),
    "CMYK": ("cmyk.jpg", _pil_bytes(_rgb().convert("CMYK"), "JPEG"), ("ok", None)),
    "16-bit RGB Paeth": ("p16.png", _paeth16(), ("ok", None)),
    "16-bit grey": ("g16.png", _grey16(), ("ok", None)),
    "16-bit grey TIFF": ("g16.tif", _pil_bytes(Image.open(io.BytesIO(_grey16())), "TIFF"),
                         ("ok", None)),
    "float TIFF": ("f.tif", _pil_bytes(Image.fromarray(RNG.random((32, 32), np.float32), "F"),
                                       "TIFF"), ("ok", None)),
    "1x1": ("one.png", _pil_bytes(Image.new("RGB", (1, 1), (200, 30, 30)), "PNG"),
            ("ok", "1x1 pixel")),
}


@pytest.fixture(scope="module")
def bomb(tmp_path_factory) -> Path:
    """A complete 20000² PNG (400 megapixels, 48 KB): Pillow's DecompressionBombError size."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.png"
    path.write_bytes(blank_png(20000, 20000))
    return path


def _write_image(folder: Path, case: str) -> Path:
    name, data, _ = IMAGES[case]
    path = folder / name
    if data == "dir":
        path.mkdir()
    elif data is not None:
        path.write_bytes(data)
    return path


def _project(folder: Path, image: Path) -> Path:
    proj = {
        "litsphere": 1,
        "images": {"art": str(image)},
        "spheres": {"s": {"resolution": 32, "planar": [
            {"id": "p", "image": "art", "points": [[0.2, 0.9], [0.9, 0.9], [0.5, 0.1]],
             "midpoints": [0.5, 0.5, 0.5]}],
            "spherical": [{"planar": "p",
                           "normals": [[-0.8, -0.3, 0.52], [0.8, -0.3, 0.52], [0.0, 0.8, 0.6]]}]}},
        "meshes": [],
    }
    path = folder / "p.litsphere.json"
    path.write_text(json.dumps(proj))
    return path


def assert_one_error(rc: int, err: str, names: str, words: list[str]) -> None:
    """Exit 2 and one line ``error: ...`` naming ``names`` and one of ``words``."""
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "internal error" not in err and "Traceback" not in err, err
    assert names in lines[0], err
    assert any(w in lines[0] for w in words), err


def cli(*args) -> subprocess.CompletedProcess:
    """The real command in a child process (what a user sees, warnings included)."""
    return subprocess.run([sys.executable, "-m", "litsphere.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("case", list(IMAGES))
def test_image_through_the_api(tmp_path, case):
    path = _write_image(tmp_path, case)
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
    path = _write_image(tmp_path, case)
    rc = main(["bake", str(_project(tmp_path, path)), "-o", str(tmp_path / "o.png")])
    assert_one_error(rc, capsys.readouterr().err, path.name, IMAGES[case][2][1])
    assert not (tmp_path / "o.png").exists()


def test_bomb_is_refused_everywhere(tmp_path, capsys, bomb):
    with pytest.raises(InputError, match="20000x20000 .* larger than litsphere reads"):
        load_image(bomb)
    rc = main(["bake", str(_project(tmp_path, bomb)), "-o", str(tmp_path / "o.png")])
    assert_one_error(rc, capsys.readouterr().err, "bomb.png", ["limit is 200 megapixels"])


@pytest.mark.parametrize("case", ["rgb", "palette", "16-bit RGB Paeth", "CMYK"])
def test_good_images_bake(tmp_path, capsys, case):
    path = _write_image(tmp_path, case)
    assert main(["bake", str(_project(tmp_path, path)), "-o", str(tmp_path / "o.png")]) == 0
    out = np.asarray(Image.open(tmp_path / "o.png"))
    assert out.shape == (32, 32, 3) and out.std() > 0
    assert capsys.readouterr().err == ""


def test_one_pixel_source_bakes_with_one_warning_line(tmp_path):
    path = _write_image(tmp_path, "1x1")
    proc = cli("bake", _project(tmp_path, path), "-o", tmp_path / "o.png")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "1x1" in lines[0], lines
    out = np.asarray(Image.open(tmp_path / "o.png")).reshape(-1, 3)
    assert np.abs(out.astype(int) - (200, 30, 30)).max() <= 1  # that one colour everywhere


def test_sixteen_bit_reader_is_exact_for_every_filter(tmp_path):
    from litsphere.core.png16 import read_png16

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
    from litsphere.core.colour import srgb8_to_linear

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
from litsphere.core.images import load_image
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


# -- meshes --------------------------------------------------------------------------------------
def _box() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=2)


def _export(mesh: trimesh.Trimesh, file_type: str, **kw) -> bytes:
    data = mesh.export(file_type=file_type, **kw)
    return data.encode() if isinstance(data, str) else data


def _scaled_off(scale: float) -> bytes:
    m = _box()
    v = m.vertices * scale
    lines = ["OFF", f"{len(v)} {len(m.faces)} 0"]
    lines += [f"{x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += [f"3 {a} {b} {c}" for a, b, c in m.faces.tolist()]
    return ("\n".join(lines) + "\n").encode()


GOOD = {
    "stl": _export(_box(), "stl"),
    "ascii.stl": _export(_box(), "stl_ascii"),
    "ply": _export(_box(), "ply"),
    "ascii.ply": _export(_box(), "ply", encoding="ascii"),
    "glb": _export(_box(), "glb"),
    "off": _scaled_off(1.0),
    "obj": _export(_box(), "obj"),
}

MESHES = {
    "missing obj": ("missing.obj", None, ("error", ["no such mesh file"])),
    "folder named x.obj": ("x.obj", "dir", ("error", ["is a folder"])),
    "empty obj": ("e.obj", b"", ("error", ["no vertices"])),
    "obj vertices only": ("v.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", ("error", ["no faces"])),
    "obj bad face": ("f.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ("error", ["line 4"])),
    "obj face out of range": ("r.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
                              ("error", ["does not exist"])),
    "obj NaN vertex": ("n.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ("error", ["NaN"])),
    "obj coincident": ("c.obj", b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", ("error", ["coincide"])),
    "obj random bytes": ("rb.obj", RNG.bytes(3000), ("error", ["no vertices", "line"])),
    "empty stl": ("e.stl", b"", ("error", ["cannot read STL"])),
    "random stl": ("rb.stl", RNG.bytes(3000), ("error", ["cannot read STL"])),
    "binary stl half": ("h.stl", GOOD["stl"][: len(GOOD["stl"]) // 2],
                        ("error", ["truncated or corrupt"])),
    "ascii stl half": ("ha.stl", GOOD["ascii.stl"][: len(GOOD["ascii.stl"]) // 2],
                       ("error", ["truncated or corrupt"])),
    "empty off": ("e.off", b"", ("error", ["cannot read OFF"])),
    "off half": ("h.off", GOOD["off"][: len(GOOD["off"]) // 2], ("error", ["truncated"])),
    "off 1e308": ("big.off", _scaled_off(1e308), ("error", ["too large"])),
    "off 1e38": ("b38.off", _scaled_off(1e38), ("error", ["too large"])),
    "off 1e-40": ("t40.off", _scaled_off(1e-40), ("error", ["too small"])),
    "off huge counts": ("hc.off", b"OFF\n999999999 999999999 0\n0 0 0\n", ("error", ["truncated"])),
    "empty ply": ("e.ply", b"", ("error", ["cannot read PLY"])),
    "random ply": ("rb.ply", RNG.bytes(3000), ("error", ["cannot read PLY"])),
    "binary ply half": ("h.ply", GOOD["ply"][: len(GOOD["ply"]) // 2], ("error", ["PLY"])),
    "ascii ply half": ("ha.ply", GOOD["ascii.ply"][: len(GOOD["ascii.ply"]) * 3 // 4],
                       ("error", ["truncated"])),
    "ply huge counts": ("hc.ply", b"ply\nformat ascii 1.0\nelement vertex 999999999\n"
                        b"property float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
                        ("error", ["truncated"])),
    "random glb": ("rb.glb", RNG.bytes(3000), ("error", ["cannot read GLB"])),
    "glb half": ("h.glb", GOOD["glb"][: len(GOOD["glb"]) // 2], ("error", ["cannot read GLB"])),
    "unknown suffix": ("m.xyz", b"1 2 3\n", ("error", ["unknown mesh format"])),
    "off 1e-20 renders": ("t20.off", _scaled_off(1e-20), ("ok", None)),
    "off 1e20 renders": ("b20.off", _scaled_off(1e20), ("ok", None)),
    **{f"good {k}": (f"good.{k}", v, ("ok", None)) for k, v in GOOD.items()},
}


def _write_mesh(folder: Path, case: str) -> Path:
    name, data, _ = MESHES[case]
    path = folder / name
    if data == "dir":
        path.mkdir()
    elif data is not None:
        path.write_bytes(data)
    return path


@pytest.mark.parametrize("case", list(MESHES))
def test_mesh_through_the_api(tmp_path, case):
    path = _write_mesh(tmp_path, case)
    kind, what = MESHES[case][2]
    if kind == "error":
        with pytest.raises(InputError) as info:
            load_mesh(path)
        assert info.value.path == path and any(w in str(info.value) for w in what), info.value
        assert "ModuleNotFoundError" not in str(info.value)
        return
    mesh = load_mesh(path)
    assert mesh.face_count == len(_box().faces)
    for part in mesh.parts:
        assert np.isfinite(part.positions).all()
        assert np.allclose(np.linalg.norm(part.normals, axis=1), 1, atol=1e-5)
        # recentred and intact: the icosphere's radius relative to the mesh radius is 1
        assert np.allclose(np.linalg.norm(part.positions.astype(np.float64), axis=1) / mesh.radius,
                           1.0, atol=1e-4)


@pytest.mark.gl
@pytest.mark.parametrize("case", [c for c in MESHES if MESHES[c][2][0] == "error"])
def test_bad_mesh_render(tmp_path, capsys, case, test_data):
    path = _write_mesh(tmp_path, case)
    rc = main(["render", str(path), "--sphere", str(test_data / "matcaps" / "jade.png"),
               "-o", str(tmp_path / "o.png"), "--size", "32x32"])
    words = MESHES[case][2][1] + (["no such file", "is a folder"] if "obj" in case else [])
    assert_one_error(rc, capsys.readouterr().err, path.name, words)
    assert not (tmp_path / "o.png").exists()


@pytest.mark.gl
@pytest.mark.parametrize("case", ["off 1e-20 renders", "off 1e20 renders", "good stl", "good glb"])
def test_meshes_at_any_drawable_scale_render_the_same(tmp_path, case, test_data):
    """A unit icosphere drawn 1e-20 or 1e20 large fills the same pixels as at scale 1."""
    ref = tmp_path / "ref.off"
    ref.write_bytes(_scaled_off(1.0))
    path = _write_mesh(tmp_path, case)
    jade = test_data / "matcaps" / "jade.png"
    for src, out in ((ref, "a.png"), (path, "b.png")):
        assert main(["render", str(src), "--sphere", str(jade), "-o", str(tmp_path / out),
                     "--size", "48x48", "--ortho"]) == 0
    a = np.asarray(Image.open(tmp_path / "a.png")).astype(int)
    b = np.asarray(Image.open(tmp_path / "b.png")).astype(int)
    bg = np.array([48, 48, 54])
    covered = np.abs(a - bg).sum(-1) > 10
    assert 0.3 < covered.mean() < 0.9
    assert (covered == (np.abs(b - bg).sum(-1) > 10)).mean() > 0.99
    assert np.abs(a - b).mean() < 2.0


@pytest.mark.gl
def test_degenerate_mesh_renders_with_one_warning_line(tmp_path, test_data):
    obj = GOOD["obj"] + b"\nv 5 5 5\nf 1 1 2\n"
    (tmp_path / "d.obj").write_bytes(obj)
    proc = cli("render", tmp_path / "d.obj", "--sphere", test_data / "matcaps" / "jade.png",
               "-o", tmp_path / "o.png", "--size", "16x16")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "zero-area" in lines[0]


# -- render --sphere with bad images, render flags -------------------------------------------------
@pytest.mark.gl
@pytest.mark.parametrize("case", [c for c in IMAGES if IMAGES[c][2][0] == "error"])
def test_bad_sphere_image_render(tmp_path, capsys, case, test_data):
    path = _write_image(tmp_path, case)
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
def _project_with_mesh(folder: Path, image: Path) -> Path:
    path = _project(folder, image)
    data = json.loads(path.read_text())
    data["meshes"] = [{"path": "m.off", "parts": {"*": "s"}}]
    (folder / "m.off").write_bytes(_scaled_off(1.0))
    path.write_text(json.dumps(data))
    return path


@pytest.mark.gl
@pytest.mark.parametrize("case", ["huge header", "truncated", "random", "folder"])
def test_bad_image_in_a_rendered_project(tmp_path, capsys, case):
    image = _write_image(tmp_path, case)
    rc = main(["render", str(_project_with_mesh(tmp_path, image)), "-o", str(tmp_path / "o.png"),
               "--size", "32x32"])
    assert_one_error(rc, capsys.readouterr().err, image.name, IMAGES[case][2][1])


@pytest.mark.gl
def test_rendered_project_with_good_art(tmp_path, capsys):
    image = _write_image(tmp_path, "palette")
    assert main(["render", str(_project_with_mesh(tmp_path, image)), "-o", str(tmp_path / "o.png"),
                 "--size", "32x32"]) == 0
    assert np.asarray(Image.open(tmp_path / "o.png")).std() > 0


def test_editor_image_cache_reports_a_bomb_and_keeps_the_rest(tmp_path, bomb):
    from litsphere.core.project import Project
    from litsphere.editor.imagecache import ImageCache

    good = _write_image(tmp_path, "rgb")
    data = json.loads(_project(tmp_path, good).read_text())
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
