"""The optional ``stick_detail`` key of mesh entries (issue 13) and ``bake --split``."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from PIL import Image

from litsphere.cli import main
from litsphere.core.files.colour import linear_to_srgb8
from litsphere.core.files.images import load_sphere_png
from litsphere.core.projectfile.project import Project
from litsphere.core.projectfile.stick import KEY, StickView, read_stick, set_stick
from litsphere.core.shading.detail import load_split
from litsphere.errors import InputError
from litsphere.render.camera import OrbitCamera
from litsphere.tolerances import TOL
from tests.test_core_project import GOOD


@pytest.fixture
def folder(tmp_path):
    Image.fromarray(np.full((16, 16, 4), [200, 100, 50, 255], np.uint8), "RGBA").save(
        tmp_path / "art.png")
    return tmp_path


def write(folder, data) -> object:
    f = folder / "p.litsphere.json"
    f.write_text(json.dumps(data))
    return f


def test_older_files_load_and_save_without_the_key(folder):
    p = Project.load(write(folder, GOOD))
    assert read_stick(p.meshes[0].extra) == {}
    assert KEY not in json.dumps(p.to_dict())


def test_the_key_round_trips_and_disappears_when_unused(folder):
    p = Project.load(write(folder, GOOD))
    set_stick(p.meshes[0].extra, "face", StickView(25.0, -10.0))
    saved = p.save(folder / "q.litsphere.json")
    q = Project.load(saved)
    assert read_stick(q.meshes[0].extra) == {"face": StickView(25.0, -10.0)}
    assert Project.from_dict(q.to_dict(), folder).to_dict() == q.to_dict()
    set_stick(q.meshes[0].extra, "face", None)
    assert KEY not in q.to_dict()["meshes"][0]


@pytest.mark.parametrize("bad", [[1, 2], {"face": [0, 0]}, {"face": {"yaw": "x"}},
                                 {"face": {"yaw": float("nan")}}, {"face": {"pitch": 91}},
                                 {"face": {"yaw": 0, "roll": 3}}, {"face": {"yaw": True}}])
def test_a_bad_key_is_an_input_error_naming_the_file(folder, bad):
    data = copy.deepcopy(GOOD)
    data["meshes"][0][KEY] = bad
    f = write(folder, data)
    with pytest.raises(InputError, match="stick_detail") as err:
        Project.load(f)
    assert err.value.path is not None and "p.litsphere.json" in str(err.value.path)


@pytest.mark.parametrize("yaw,pitch", [(0, 0), (30, 10), (-120, 45), (200, -89), (10, 90)])
def test_the_reference_rotation_is_the_cameras(yaw, pitch):
    cam = OrbitCamera(yaw=yaw, pitch=pitch).fit((1.0, 2.0, 3.0), 2.0)
    assert np.allclose(StickView(yaw, pitch).rotation(), cam.view()[:3, :3], atol=1e-12)


def test_bake_split_writes_two_pngs_that_add_up(folder, capsys):
    f = write(folder, GOOD)
    out = folder / "skin.png"
    assert main(["bake", str(f), "--sphere", "skin", "-o", str(out), "--split"]) == 0
    s = load_split(folder / "skin_lighting.png", folder / "skin_detail.png")
    original = load_sphere_png(out)
    off = np.abs(linear_to_srgb8(s.recombine()).astype(int) - linear_to_srgb8(original).astype(int))
    assert off.max() <= TOL.detail_reconstruction_codes
    assert "skin_detail.png" in capsys.readouterr().out
    assert main(["bake", str(f), "--sphere", "other", "-o", str(folder / "o.png")]) == 0
    assert not (folder / "o_lighting.png").exists()  # only on request
