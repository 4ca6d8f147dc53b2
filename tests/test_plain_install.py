"""Every subcommand on the install the README's first command makes (``pip install -e .``, no
extras): ``.ci/run`` builds that environment once (``.venv-plain``) and names its Python in
``LITSPHERE_PLAIN_PYTHON``. Elsewhere these tests skip (and fail in CI, where
``LITSPHERE_REQUIRE_PLAIN=1``).

A venv built inside the test session would reinstall numpy, scipy, moderngl and imgui-bundle
(minutes, and the package index) every run; one with ``--no-deps`` and system packages would
not be the README's install. So CI builds it, once, beside ``.venv``.
"""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from litsphere.core.files.images import load_sphere_png

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
APPLE = REPO / "examples" / "apple" / "apple.litsphere.json"
#: Longest one subcommand may take here (the quick bench is the longest, well under a minute).
TIMEOUT_S = 300


@pytest.fixture(scope="module")
def plain() -> str:
    python = os.environ.get("LITSPHERE_PLAIN_PYTHON", "")
    if not python or not Path(python).is_file():
        why = "LITSPHERE_PLAIN_PYTHON does not name a Python (bash .ci/run builds .venv-plain)"
        if os.environ.get("LITSPHERE_REQUIRE_PLAIN") == "1":
            pytest.fail(f"a plain install is required here but missing: {why}", pytrace=False)
        pytest.skip(why)
    return python


def run(python: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LITSPHERE_DEBUG")}
    return subprocess.run([python, "-m", "litsphere.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


def test_the_plain_install_has_no_extras(plain, tmp_path):
    probe = ("import importlib.util as u, litsphere; print(litsphere.__file__); "
             "print(*[n for n in ('matplotlib', 'pytest', 'hypothesis') if u.find_spec(n)])")
    out = subprocess.run([plain, "-c", probe], capture_output=True, text=True, cwd=tmp_path,
                         check=True).stdout.splitlines()
    assert Path(out[0]).resolve().is_relative_to(REPO / "litsphere")  # this checkout, editable
    assert out[1:] in ([], [""])  # none of the extras


def test_bake_and_render(plain, tmp_path, test_data):
    sphere = tmp_path / "apple.png"
    r = run(plain, "bake", str(APPLE), "--resolution", "64", "-o", str(sphere), cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    rgb = load_sphere_png(sphere)
    assert rgb.shape == (64, 64, 3) and rgb.std() > 0.02
    shot = tmp_path / "bunny.png"
    r = run(plain, "render", str(test_data / "meshes" / "bunny00.off"), "--sphere", str(sphere),
            "--size", "96x64", "-o", str(shot), cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (64, 96, 3) and img.std() > 5
    spin = tmp_path / "spin.gif"
    r = run(plain, "render", str(test_data / "meshes" / "bunny00.off"), "--sphere", str(sphere),
            "--size", "48x48", "--turntable", "3", "-o", str(spin), cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr  # no progress bar off a terminal
    with Image.open(spin) as im:
        assert im.n_frames == 3


def test_capture_then_bake(plain, tmp_path, test_data):
    project = tmp_path / "jade.litsphere.json"
    r = run(plain, "capture", str(test_data / "matcaps" / "jade.png"), "--matcap",
            "--rings", "3", "--sectors", "8", "--resolution", "64", "-o", str(project),
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = run(plain, "bake", str(project), "-o", str(tmp_path / "jade64.png"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert load_sphere_png(tmp_path / "jade64.png").shape == (64, 64, 3)


def test_edit_screenshot(plain, display, tmp_path):
    shot = tmp_path / "editor.png"
    r = run(plain, "edit", "--screenshot", str(shot), "--frames", "3", "--size", "640x480",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (480, 640, 3) and img.std() > 10


def test_bench_quick_writes_table_and_csv_and_says_how_to_get_the_plot(plain, tmp_path):
    out = tmp_path / "bench"
    r = run(plain, "bench", "--quick", "--repeats", "1", "-o", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert "pip install 'litsphere[bench]'" in lines[0]  # said first, before the work
    assert "internal error" not in r.stderr
    assert r.stdout.startswith("litsphere bench (quick)")
    assert (out / "bench.md").read_text(encoding="utf-8") == r.stdout
    with open(out / "bench.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) >= 30 and not (out / "bench.png").exists()
