"""Fuzzing the image and mesh readers: random bytes and mutations of real files.

The property: a reader either succeeds (with finite, in-range data) or raises InputError naming
the file; no other exception, and every example finishes within the deadline (no hang). Images
are read with a small pixel bound so that a mutated header cannot make an example slow.
"""

from __future__ import annotations

import io
import tempfile
import warnings
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image
from png_helpers import png16_bytes

from litsphere.core.files.images import load_image
from litsphere.errors import InputError
from litsphere.render.meshio.meshes import load_mesh

DATA = Path(__file__).resolve().parent / "data"
FUZZ = settings(max_examples=60, deadline=timedelta(seconds=20),
                suppress_health_check=[HealthCheck.too_slow])
RNG = np.random.default_rng(3)


def _pil(im: Image.Image, fmt: str, **kw) -> bytes:
    buf = io.BytesIO()
    im.save(buf, format=fmt, **kw)
    return buf.getvalue()


def _image_seeds() -> dict[str, bytes]:
    art = Image.open(DATA / "art" / "lemon.png")
    art.load()
    small = art.convert("RGBA").resize((24, 20))
    return {
        ".png": _pil(small, "PNG"),
        ".jpg": _pil(small.convert("RGB"), "JPEG"),
        ".gif": _pil(small.convert("RGB").quantize(32), "GIF"),
        ".bmp": _pil(small.convert("RGB"), "BMP"),
        ".tif": _pil(small, "TIFF"),
        ".webp": _pil(small, "WEBP"),
        "16.png": png16_bytes(RNG.integers(0, 65536, (9, 11, 4), dtype=np.uint16),
                              list(RNG.integers(0, 5, 9))),
    }


def _mesh_seeds() -> dict[str, bytes]:
    m = trimesh.creation.icosphere(subdivisions=1)
    out = {}
    for suffix, kind, kw in ((".stl", "stl", {}), (".ascii.stl", "stl_ascii", {}),
                             (".ply", "ply", {}), (".ascii.ply", "ply", {"encoding": "ascii"}),
                             (".glb", "glb", {}), (".obj", "obj", {})):
        data = m.export(file_type=kind, **kw)
        out[suffix] = data.encode() if isinstance(data, str) else data
    out[".off"] = (DATA / "meshes" / "nefertiti.off").read_bytes()[:6000]
    # nefertiti cut short is a truncated file: seed the mutations with a whole small OFF as well
    lines = ["OFF", f"{len(m.vertices)} {len(m.faces)} 0"]
    lines += [" ".join(map(repr, v)) for v in m.vertices.tolist()]
    lines += ["3 " + " ".join(map(str, f)) for f in m.faces.tolist()]
    out[".small.off"] = "\n".join(lines).encode()
    return out


IMAGE_SEEDS = _image_seeds()
MESH_SEEDS = _mesh_seeds()


@st.composite
def mutated(draw, seeds: dict[str, bytes]) -> tuple[str, bytes]:
    """(suffix, bytes): a seed file with flipped bytes, a big number written over four bytes,
    a cut, a duplicated or deleted run."""
    key = draw(st.sampled_from(sorted(seeds)))
    data = bytearray(seeds[key])
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            break
        op = draw(st.sampled_from(["flip", "big", "cut", "dup", "delete"]))
        at = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "big":
            data[at : at + 4] = draw(st.sampled_from(
                [b"\xff\xff\xff\xff", b"\x7f\xff\xff\xff", b"\x00\x00\x00\x00", b"9999", b"-1e9",
                 b"nan ", b"1e99"]))
        elif op == "cut":
            del data[at:]
        elif op == "dup":
            data[at:at] = data[at : at + draw(st.integers(1, 64))]
        else:
            del data[at : at + draw(st.integers(1, 64))]
    suffix = key if key.startswith(".") else "." + key.split(".", 1)[1]
    return "." + suffix.rsplit(".", 1)[1], bytes(data)


def _read_image(suffix: str, data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzz{suffix}"
        path.write_bytes(data)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Pillow's and ours: warnings are allowed
                img = load_image(path, max_pixels=1 << 18)
        except InputError as exc:
            assert exc.path == path
            return
        planes = img.premultiplied_planes()
        assert planes.shape == (4, img.size[0] * img.size[1])
        assert np.isfinite(planes).all() and planes.min() >= 0.0 and planes.max() <= 1.0


def _read_mesh(suffix: str, data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzz{suffix}"
        path.write_bytes(data)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                mesh = load_mesh(path)
        except InputError as exc:
            assert exc.path == path
            assert "ModuleNotFoundError" not in str(exc)
            return
        assert mesh.face_count > 0 and np.isfinite(mesh.radius) and mesh.radius > 0
        for part in mesh.parts:
            assert np.isfinite(part.positions).all() and np.isfinite(part.normals).all()
            assert part.indices.max() < len(part.positions)


@FUZZ
@given(st.sampled_from(sorted({s if s.startswith(".") else "." + s.split(".", 1)[1]
                               for s in IMAGE_SEEDS})), st.binary(max_size=3000))
def test_image_reader_on_random_bytes(suffix, data):
    _read_image(suffix, data)


@FUZZ
@given(mutated(IMAGE_SEEDS))
def test_image_reader_on_mutated_files(case):
    _read_image(*case)


@FUZZ
@given(st.sampled_from([".obj", ".off", ".stl", ".ply", ".glb"]), st.binary(max_size=3000))
def test_mesh_readers_on_random_bytes(suffix, data):
    _read_mesh(suffix, data)


@FUZZ
@given(mutated(MESH_SEEDS))
def test_mesh_readers_on_mutated_files(case):
    _read_mesh(*case)


@pytest.mark.parametrize("key", sorted(IMAGE_SEEDS))
def test_image_seeds_read(key):
    """The seeds themselves are good files (so the mutations start from something real)."""
    suffix = "." + key.rsplit(".", 1)[1]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"seed{suffix}"
        path.write_bytes(IMAGE_SEEDS[key])
        assert load_image(path).size in ((24, 20), (11, 9))


@pytest.mark.parametrize("key", sorted(k for k in MESH_SEEDS if k != ".off"))
def test_mesh_seeds_read(key):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"seed.{key.rsplit('.', 1)[1]}"
        path.write_bytes(MESH_SEEDS[key])
        assert load_mesh(path).face_count == 80
