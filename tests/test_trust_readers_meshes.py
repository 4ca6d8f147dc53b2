"""Bad and awkward meshes (OBJ, OFF, PLY, STL, GLB) through `render` and the API, each with its
expected outcome; meshes at any drawable scale render alike. Cases: trust_cases.MESHES."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image
from trust_cases import GOOD, MESHES, assert_one_error, cli, icosphere, scaled_off, write_mesh

from litsphere.cli import main
from litsphere.errors import InputError
from litsphere.render.meshio.meshes import load_mesh


@pytest.mark.parametrize("case", list(MESHES))
def test_mesh_through_the_api(tmp_path, case):
    path = write_mesh(tmp_path, case)
    kind, what = MESHES[case][2]
    if kind == "error":
        with pytest.raises(InputError) as info:
            load_mesh(path)
        assert info.value.path == path and any(w in str(info.value) for w in what), info.value
        assert "ModuleNotFoundError" not in str(info.value)
        return
    mesh = load_mesh(path)
    assert mesh.face_count == len(icosphere().faces)
    for part in mesh.parts:
        assert np.isfinite(part.positions).all()
        assert np.allclose(np.linalg.norm(part.normals, axis=1), 1, atol=1e-5)
        # recentred and intact: the icosphere's radius relative to the mesh radius is 1
        assert np.allclose(np.linalg.norm(part.positions.astype(np.float64), axis=1) / mesh.radius,
                           1.0, atol=1e-4)


@pytest.mark.gl
@pytest.mark.parametrize("case", [c for c in MESHES if MESHES[c][2][0] == "error"])
def test_bad_mesh_render(tmp_path, capsys, case, test_data):
    path = write_mesh(tmp_path, case)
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
    ref.write_bytes(scaled_off(1.0))
    path = write_mesh(tmp_path, case)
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



#: One triangle, its buffer inline; "images" names side.bin, the texture of material "m".
TEXTURED_GLTF = {
    "asset": {"version": "2.0"},
    "buffers": [{"uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAA"
                        "AAAAgD8AAAAAAAABAAIA", "byteLength": 42}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "images": [{"uri": "side.bin"}], "textures": [{"source": 0}],
    "materials": [{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
}
PLY_TEXTURE = (b"ply\nformat ascii 1.0\ncomment TextureFile side.bin\nelement vertex 3\n"
               b"property float x\nproperty float y\nproperty float z\nproperty float s\n"
               b"property float t\nelement face 1\nproperty list uchar int vertex_indices\n"
               b"end_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n")
LOAD = """
import sys
from litsphere.errors import InputError
from litsphere.render.meshio.meshes import load_mesh
try:
    print("faces", load_mesh(sys.argv[1]).face_count)
except InputError as exc:
    print("error", exc)
"""


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("case", ["buffer.gltf", "texture.gltf", "texture.ply"])
def test_a_fifo_named_by_a_mesh_file_never_blocks(tmp_path, case):
    """A FIFO beside a glTF (as its buffer, as a texture) or a PLY (its TextureFile): reading it
    would block for ever. A buffer is refused naming it; a texture (never drawn) is left out."""
    os.mkfifo(tmp_path / "side.bin")
    path = tmp_path / case
    if case == "texture.ply":
        path.write_bytes(PLY_TEXTURE)
    else:
        data = json.loads(json.dumps(TEXTURED_GLTF))
        if case == "buffer.gltf":
            data["buffers"][0]["uri"] = "side.bin"
            del data["images"]
        path.write_text(json.dumps(data))
    proc = subprocess.run([sys.executable, "-c", LOAD, str(path)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    if case == "buffer.gltf":
        assert proc.stdout.startswith("error") and "'side.bin'" in proc.stdout, proc.stdout
        assert "not a regular file" in proc.stdout and case in proc.stdout
    else:
        assert proc.stdout.strip() == "faces 1", proc.stdout
