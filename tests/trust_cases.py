"""The cases of the reader battery (tests/test_trust_readers*.py): bad and good image and mesh
files, each with its expected outcome, and the checks of what the user sees."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image
from png_helpers import header_only_png, png16_bytes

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


def icosphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=2)


def export(mesh: trimesh.Trimesh, file_type: str, **kw) -> bytes:
    data = mesh.export(file_type=file_type, **kw)
    return data.encode() if isinstance(data, str) else data


def scaled_off(scale: float) -> bytes:
    m = icosphere()
    v = m.vertices * scale
    lines = ["OFF", f"{len(v)} {len(m.faces)} 0"]
    lines += [f"{x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += [f"3 {a} {b} {c}" for a, b, c in m.faces.tolist()]
    return ("\n".join(lines) + "\n").encode()


GOOD = {
    "stl": export(icosphere(), "stl"),
    "ascii.stl": export(icosphere(), "stl_ascii"),
    "ply": export(icosphere(), "ply"),
    "ascii.ply": export(icosphere(), "ply", encoding="ascii"),
    "glb": export(icosphere(), "glb"),
    "off": scaled_off(1.0),
    "obj": export(icosphere(), "obj"),
}

MESHES = {
    "missing obj": ("missing.obj", None, ("error", ["no such mesh file"])),
    "folder named x.obj": ("x.obj", "dir", ("error", ["is a folder"])),
    "empty obj": ("e.obj", b"", ("error", ["no vertices"])),
    "obj vertices only": ("v.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", ("error", ["no faces"])),
    "obj bad face": ("f.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ("error", ["line 4"])),
    "obj face out of range": ("r.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
                              ("error", ["does not exist"])),
    "obj face index beyond int64": ("big.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + b"9" * 30
                                    + b"\n", ("error", ["does not exist"])),
    "obj face index below -int64": ("neg.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -" + b"9" * 30
                                    + b"\n", ("error", ["does not exist"])),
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
    "off face index beyond int64": ("bi.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 " + b"9" * 30
                                    + b"\n", ("error", ["refers to vertex 999"])),
    "off 1e308": ("big.off", scaled_off(1e308), ("error", ["too large"])),
    "off 1e38": ("b38.off", scaled_off(1e38), ("error", ["too large"])),
    "off 1e-40": ("t40.off", scaled_off(1e-40), ("error", ["too small"])),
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
    "off 1e-20 renders": ("t20.off", scaled_off(1e-20), ("ok", None)),
    "off 1e20 renders": ("b20.off", scaled_off(1e20), ("ok", None)),
    **{f"good {k}": (f"good.{k}", v, ("ok", None)) for k, v in GOOD.items()},
}


def _write(folder: Path, spec: tuple) -> Path:
    """Make the file of a case: bytes, a folder ("dir") or nothing (None: missing)."""
    name, data, _ = spec
    path = folder / name
    if data == "dir":
        path.mkdir()
    elif data is not None:
        path.write_bytes(data)
    return path


def write_mesh(folder: Path, case: str) -> Path:
    return _write(folder, MESHES[case])


def write_image(folder: Path, case: str) -> Path:
    return _write(folder, IMAGES[case])


def project_file(folder: Path, image: Path) -> Path:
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


def project_with_mesh(folder: Path, image: Path) -> Path:
    path = project_file(folder, image)
    data = json.loads(path.read_text())
    data["meshes"] = [{"path": "m.off", "parts": {"*": "s"}}]
    (folder / "m.off").write_bytes(scaled_off(1.0))
    path.write_text(json.dumps(data))
    return path
