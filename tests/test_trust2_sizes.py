"""Issue 22 class 2 (small files, huge work) and 9 (images as viewers show them): reading cost
follows what the header or content asks for, with a bound; EXIF orientation is applied."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageOps
from png_helpers import SIGNATURE, chunk, png16_bytes
from trust2_helpers import REPO, assert_one_error, exif_bytes, thin_png16

from litsphere.cli import main
from litsphere.core.files import png16
from litsphere.core.files.images import load_image
from litsphere.core.geometry.circle import find_circle
from litsphere.core.geometry.circle_fit import NoCircle
from litsphere.errors import InputError
from litsphere.render.meshio.meshes import load_mesh

RNG = np.random.default_rng(22)


def _read16(path: Path) -> np.ndarray:
    return png16.read_png16(path, lambda w, h: None)


# -- 16-bit PNG unfiltering: every shape, every filter, exact --------------------------------------
@pytest.mark.parametrize("ch", [1, 2, 3, 4])
@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (7, 1), (1, 300), (300, 1), (2, 300), (300, 2),
                                   (33, 17)])
def test_png16_round_trip_any_shape(tmp_path, shape, ch):
    h, w = shape
    s = RNG.integers(0, 65536, size=(h, w, ch), dtype=np.uint16)
    p = tmp_path / "x.png"
    p.write_bytes(png16_bytes(s, list(RNG.integers(0, 5, h))))
    assert np.array_equal(_read16(p), s)


@pytest.mark.parametrize("kinds", [[0] * 40, [1] * 40, [2] * 40, [2, 1] * 20, [1] + [2] * 39,
                                   [2] * 20 + [0] + [2] * 19, [4] + [2] * 39])
def test_png16_row_filters_exact(tmp_path, kinds):
    s = RNG.integers(0, 65536, size=(40, 9, 3), dtype=np.uint16)
    p = tmp_path / "x.png"
    p.write_bytes(png16_bytes(s, kinds))
    assert np.array_equal(_read16(p), s)


@pytest.mark.parametrize("w,h,kind", [(1, 3_000_000, 4), (3_000_000, 1, 4), (1, 3_000_000, 2),
                                      (3_000_000, 1, 1), (1, 3_000_000, 0), (1, 1_000_000, 1)])
def test_png16_one_pixel_thin_decodes_exactly(tmp_path, w, h, kind):
    data, s = thin_png16(w, h, kind, seed=None)
    assert len(data) < 200_000  # a small file asking for a long, thin image
    p = tmp_path / "thin.png"
    p.write_bytes(data)
    assert np.array_equal(_read16(p), s)


@pytest.mark.parametrize("w,h,kind", [(1, 10_000, 3), (10_000, 1, 3), (1, 300, 4)])
def test_png16_thin_average_within_the_bound(tmp_path, w, h, kind):
    data, s = thin_png16(w, h, kind, ch=1)
    p = tmp_path / "thin.png"
    p.write_bytes(data)
    assert np.array_equal(_read16(p), s)


@pytest.mark.parametrize("w,h", [(1, 50_000), (50_000, 1), (1, 3_000_000)])
def test_png16_thin_average_beyond_the_bound_is_refused(tmp_path, capsys, w, h):
    data, _ = thin_png16(w, h, 3, ch=1, seed=None)
    p = tmp_path / "thin.png"
    p.write_bytes(data)
    with pytest.raises(InputError, match="too long and thin"):
        load_image(p)
    rc = main(["capture", str(p), "-o", str(tmp_path / "p.json")])
    assert_one_error(rc, capsys.readouterr().err, "thin.png", "too long and thin")


# -- the circle finder on long, thin images --------------------------------------------------------
THIN = [(1, 100_000), (100_000, 1), (3, 5000), (5000, 3), (7, 7), (1, 1), (2, 40)]


def _thin(tmp_path: Path, h: int, w: int, bits: int) -> Path:
    p = tmp_path / f"thin{bits}.png"
    if bits == 8:
        Image.fromarray(RNG.integers(0, 256, size=(h, w, 3), dtype=np.uint8)).save(p)
    else:
        Image.fromarray(RNG.integers(0, 65536, size=(h, w), dtype=np.uint16)).save(p)
    return p


@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize("h,w", THIN)
def test_capture_finds_no_circle_in_a_line(tmp_path, capsys, h, w, bits):
    p = _thin(tmp_path, h, w, bits)
    rc = main(["capture", str(p), "-o", str(tmp_path / "p.json")])
    assert_one_error(rc, capsys.readouterr().err, p.name, "too thin")


@pytest.mark.parametrize("alpha", [False, True])
@pytest.mark.parametrize("h,w", [(1, 100_000), (100_000, 1)])
def test_find_circle_thin_is_no_circle(tmp_path, h, w, alpha):
    a = np.full((h, w, 4 if alpha else 3), 200, np.uint8)
    if alpha:
        a[..., 3] = 0
        a[: max(1, h // 2), : max(1, w // 2), 3] = 255
    p = tmp_path / "t.png"
    Image.fromarray(a).save(p)
    with pytest.raises(NoCircle, match="too thin"):
        find_circle(load_image(p))


@pytest.mark.parametrize("h,w", [(20, 20_000), (20_000, 20), (8, 4000)])
def test_find_circle_in_a_strip_is_bounded(tmp_path, h, w):
    """A strip as thin as a circle may be: a circle inside it, or NoCircle; never a crash."""
    yy, xx = np.mgrid[:h, :w]
    r = min(h, w) * 0.4
    a = np.where(((xx - w / 2) ** 2 + (yy - h / 2) ** 2 < r * r)[..., None], 220, 20).astype(np.uint8)
    p = tmp_path / "strip.png"
    Image.fromarray(np.repeat(a, 3, axis=2)).save(p)
    try:
        c = find_circle(load_image(p))
    except NoCircle:
        return
    assert 0 < c.r <= 1.5 * min(h, w) and np.isfinite([c.cx, c.cy]).all()


@pytest.mark.parametrize("h,w", [(1, 100_000), (100_000, 1), (2, 3)])
def test_capture_matcap_of_a_line_warns_and_captures(tmp_path, capsys, h, w):
    p = _thin(tmp_path, h, w, 8)
    rc = main(["capture", str(p), "-o", str(tmp_path / "p.json"), "--matcap"])
    out = capsys.readouterr().out
    assert rc == 0 and f"this is {w}x{h}" in out and (tmp_path / "p.json").is_file()


# -- mesh files: the size of the file bounds nothing; a bound does ---------------------------------
SPARSE = [".obj", ".stl", ".off", ".ply", ".glb", ".gltf"]


@pytest.mark.parametrize("gb", [20, 1.5])
@pytest.mark.parametrize("suffix", SPARSE)
def test_sparse_mesh_is_refused_by_its_size(tmp_path, suffix, gb):
    p = tmp_path / f"big{suffix}"
    with open(p, "wb") as fh:
        fh.truncate(int(gb * 2**30))  # no data written: a sparse file
    with pytest.raises(InputError, match=r"GB; a mesh file may be at most") as info:
        load_mesh(p)
    assert info.value.path == p


def _gltf(folder: Path, length: int, file_size: int, declared: int | None = None) -> Path:
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    buf = folder / "buf.bin"
    buf.write_bytes(pos[:length])
    with open(buf, "r+b") as fh:
        fh.truncate(file_size)
    n = 36 if declared is None else declared
    doc = {"asset": {"version": "2.0"}, "buffers": [{"uri": "buf.bin", "byteLength": n}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": [0, 0, 0], "max": [1, 1, 0]}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
    path = folder / "m.gltf"
    path.write_text(json.dumps(doc))
    return path


def test_gltf_buffer_in_a_huge_file_reads_its_length_only(tmp_path):
    """A 36-byte buffer at the start of a 1.5 GB (sparse) file: read in a child whose peak
    memory shows the file was not read whole."""
    path = _gltf(tmp_path, 36, int(1.5 * 2**30))
    # VmHWM, the child's peak since its exec (its ru_maxrss starts at the forking pytest's size)
    code = ("import re, sys; from litsphere.render.meshio.meshes import load_mesh; "
            "m = load_mesh(sys.argv[1]); "
            "hwm = re.search(r'VmHWM:\\s+(\\d+) kB', open('/proc/self/status').read()); "
            "print(len(m.parts), m.parts[0].positions.shape[0], int(hwm.group(1)) // 1024)")
    r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                       cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    parts, verts, peak_mb = map(int, r.stdout.split())
    assert (parts, verts) == (1, 3) and peak_mb < 700, r.stdout


@pytest.mark.parametrize("declared", [2 * 2**30, -1, 10, 0, 2**70, "36"])
def test_gltf_declared_buffer_length_reads_no_more_than_the_file(tmp_path, declared):
    path = _gltf(tmp_path, 36, 36, declared)
    try:
        mesh = load_mesh(path)
    except InputError as exc:  # a buffer too short for its view: trimesh's words, one line
        assert exc.path == path and "GLTF" in str(exc)
        return
    assert mesh.parts[0].positions.shape == (3, 3)


def test_gltf_buffer_file_too_large_for_what_it_declares(tmp_path):
    path = _gltf(tmp_path, 36, 2 * 2**30, 2 * 2**30)
    with pytest.raises(InputError, match="buf.bin.*at most") as info:
        load_mesh(path)
    assert info.value.path == path


# -- EXIF orientation (class 9) --------------------------------------------------------------------
FORMATS = {"JPEG": {"quality": 95}, "PNG": {}, "TIFF": {}, "WEBP": {"lossless": True}}


def _asym(h=12, w=20) -> np.ndarray:
    a = np.zeros((h, w, 3), np.uint8)
    a[..., 0] = np.linspace(0, 255, w)[None, :]
    a[..., 1] = np.linspace(0, 255, h)[:, None]
    a[:3, :5, 2] = 255  # a mark in one corner
    return a


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("orientation", range(1, 9))
def test_load_image_applies_exif_orientation(tmp_path, fmt, orientation):
    p = tmp_path / f"x.{fmt.lower()}"
    Image.fromarray(_asym()).save(p, format=fmt, exif=exif_bytes(orientation), **FORMATS[fmt])
    with Image.open(p) as im:
        want = np.asarray(ImageOps.exif_transpose(im).convert("RGB"))
    img = load_image(p)
    assert img.size == (want.shape[1], want.shape[0])
    assert np.array_equal(img.codes[..., :3], want)


@pytest.mark.parametrize("orientation", range(1, 9))
def test_load_image_16bit_png_exif_orientation(tmp_path, orientation):
    s = RNG.integers(0, 65536, size=(6, 10, 3), dtype=np.uint16)
    raw = png16_bytes(s)
    exif = chunk(b"eXIf", exif_bytes(orientation)[6:])
    p = tmp_path / "x16.png"
    p.write_bytes(raw[:33] + exif + raw[33:])
    with Image.open(p) as im:
        want_shape = ImageOps.exif_transpose(im).size
    img = load_image(p)
    assert img.size == want_shape and img.codes.dtype == np.uint16
    turn = {1: s, 2: s[:, ::-1], 3: s[::-1, ::-1], 4: s[::-1], 5: s.swapaxes(0, 1),
            6: np.rot90(s, -1), 7: s[::-1, ::-1].swapaxes(0, 1), 8: np.rot90(s, 1)}[orientation]
    assert np.array_equal(img.codes, turn)


@pytest.mark.parametrize("value", [0, 9, 65535, 1])
def test_load_image_odd_orientation_means_none(tmp_path, value):
    p = tmp_path / "x.png"
    Image.fromarray(_asym()).save(p, exif=exif_bytes(value))
    assert np.array_equal(load_image(p).codes, _asym())


def test_damaged_exif_block_is_ignored(tmp_path):
    raw = (tmp_path / "a.png")
    Image.fromarray(_asym()).save(raw)
    data = raw.read_bytes()
    p = tmp_path / "x.png"
    p.write_bytes(data[:33] + chunk(b"eXIf", b"MM\x00*garbage") + data[33:])
    assert np.array_equal(load_image(p).codes, _asym())


@pytest.mark.parametrize("orientation", [6, 8, 3])
def test_capture_finds_the_circle_where_a_viewer_shows_it(tmp_path, capsys, orientation):
    """A disk on the left of the shown image; the stored pixels turned so that it is elsewhere."""
    h, w = 120, 200
    yy, xx = np.mgrid[:h, :w]
    shown = np.where(((xx - 60) ** 2 + (yy - 60) ** 2 < 40**2)[..., None], 230, 15).astype(np.uint8)
    shown = np.repeat(shown, 3, axis=2)
    undo = {6: lambda a: np.rot90(a, 1), 8: lambda a: np.rot90(a, -1), 3: lambda a: a[::-1, ::-1]}
    stored = np.ascontiguousarray(undo[orientation](shown))
    p = tmp_path / "photo.jpg"
    Image.fromarray(stored).save(p, quality=95, exif=exif_bytes(orientation))
    assert main(["capture", str(p), "-o", str(tmp_path / "p.json")]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("circle:")][0]
    cx, cy, r = map(float, line.split()[2].split(","))
    assert abs(cx - 60) < 2 and abs(cy - 60) < 2 and abs(r - 40) < 2, line


def test_thin_png16_fixture_is_what_pillow_reads(tmp_path):
    """The fixture writer against an independent decoder (Pillow reads 16-bit grey exactly)."""
    data, s = thin_png16(1, 500, 4, ch=1)
    p = tmp_path / "g.png"
    p.write_bytes(data)
    with Image.open(p) as im:
        assert np.array_equal(np.asarray(im).astype(np.uint16).reshape(s.shape), s)
    assert data[:8] == SIGNATURE and zlib.decompress(data[41:-12])[0] == 4  # every row Paeth
