"""The wheel carries what an installed litsphere needs: shaders, the bundled demo and the compiled
kernels (with the note of their sizes and checksums, which match the files)."""

from __future__ import annotations

import hashlib
import importlib.resources
import json
import platform
import subprocess
import sys
import zipfile

import pytest
from conftest import REPO


def test_demo_is_a_package_resource():
    demo = importlib.resources.files("litsphere.demo")
    data = json.loads((demo / "demo.litsphere.json").read_text())
    assert data["litsphere"] == 1
    for rel in data["images"].values():
        if isinstance(rel, str):  # else a generated swatch
            assert (demo / rel).is_file(), rel
    for mesh in data["meshes"]:
        assert (demo / mesh["path"]).is_file(), mesh["path"]
    assert (demo / "LICENSES.md").is_file()


@pytest.mark.slow
def test_wheel_contains_shaders_and_demo(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
         "-w", str(tmp_path), str(REPO)],
        check=True, capture_output=True,
    )
    (wheel,) = tmp_path.glob("litsphere-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shaders = [n for n in names if n.startswith("litsphere/shaders/") and n.endswith(".glsl")]
    assert shaders, "no GLSL program in the wheel"
    for needed in ("litsphere/demo/demo.litsphere.json", "litsphere/demo/figure.obj",
                   "litsphere/demo/art/apple.png", "litsphere/cli/__init__.py"):
        assert needed in names, needed
    zf = zipfile.ZipFile(wheel)
    assert not wheel.name.endswith("-none-any.whl")  # a platform wheel: compiled code inside
    note = json.loads(zf.read("litsphere/core/native/_kernels.json"))
    want = {"portable", "avx2", "avx512"} if platform.machine().lower() in ("x86_64",
                                                                          "amd64") else {"portable"}
    assert set(note["modules"]) == want, note
    for entry in note["modules"].values():
        data = zf.read(f"litsphere/core/native/{entry['file']}")
        assert len(data) == entry["size"] and hashlib.sha256(data).hexdigest() == entry["sha256"]
    assert "litsphere/core/native/kernel.c" not in names  # compiled at install: the sdist carries it
