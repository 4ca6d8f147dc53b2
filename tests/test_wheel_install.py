"""The built wheel, installed (not editable) into a fresh virtual environment: the compiled
kernels bake in the first process, with no C compiler reachable and nothing written to a cache,
through the CLI (bake, render, capture, edit --screenshot) and the public API.

``.ci/run`` builds the sdist, the wheel from it and that environment (``.venv-wheel``) and names
its Python in ``LITSPHERE_WHEEL_PYTHON``; elsewhere these tests skip (and fail in CI, where
``LITSPHERE_REQUIRE_WHEEL=1``), as tests/test_plain_install.py does for the editable install.
"""

from __future__ import annotations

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
TIMEOUT_S = 300
#: A compiler that leaves a mark where it was called: none may be, at run time.
SPY = '#!/bin/sh\necho "$0 $*" >> "{mark}"\nexit 1\n'


@pytest.fixture(scope="module")
def wheel() -> str:
    python = os.environ.get("LITSPHERE_WHEEL_PYTHON", "")
    if not python or not Path(python).is_file():
        why = "LITSPHERE_WHEEL_PYTHON does not name a Python (bash .ci/run builds .venv-wheel)"
        if os.environ.get("LITSPHERE_REQUIRE_WHEEL") == "1":
            pytest.fail(f"a wheel install is required here but missing: {why}", pytrace=False)
        pytest.skip(why)
    return python


@pytest.fixture
def home(tmp_path) -> Path:
    """An empty home and cache, and a PATH whose cc/gcc/clang only leave a mark."""
    spies = tmp_path / "spies"
    spies.mkdir()
    for name in ("cc", "gcc", "clang"):
        (spies / name).write_text(SPY.format(mark=tmp_path / "compiler-called"))
        (spies / name).chmod(0o755)
    (tmp_path / "home").mkdir()
    return tmp_path


def env_for(home: Path, python: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "LITSPHERE_DEBUG", "LITSPHERE_KERNEL", "LITSPHERE_KERNEL_ISA",
                        "LITSPHERE_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home / "home"), CC=str(home / "spies" / "cc"),
               PATH=f"{home / 'spies'}:{Path(python).parent}:{env.get('PATH', '')}")
    return env


def run(python: str, home: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([python, "-m", "litsphere.cli", *args], cwd=home,
                          env=env_for(home, python), capture_output=True, text=True,
                          timeout=TIMEOUT_S)


def nothing_compiled_or_cached(home: Path) -> None:
    assert not (home / "compiler-called").exists(), (home / "compiler-called").read_text()
    code = [p for p in (home / "home").rglob("*") if p.suffix in (".so", ".dylib", ".dll")]
    assert code == [], code


def test_the_wheel_is_installed_not_editable_and_says_compiled(wheel, home):
    probe = "import litsphere; print(litsphere.__file__)"
    out = subprocess.run([wheel, "-c", probe], capture_output=True, text=True, cwd=home,
                         env=env_for(home, wheel), check=True).stdout.strip()
    where = Path(out).resolve()  # the wheel's site-packages, not this checkout's litsphere/
    assert "site-packages" in where.parts and not where.is_relative_to(REPO / "litsphere"), out
    r = run(wheel, home, "--version")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[1].startswith("bake code: compiled kernels"), r.stdout
    nothing_compiled_or_cached(home)


def test_the_api_bakes_compiled_in_the_first_process(wheel, home):
    script = (
        "from litsphere import Project\n"
        "from litsphere.core.native import kernels\n"
        f"rgb = Project.load({str(APPLE)!r}).bake('skin')\n"
        "print(rgb.shape, kernels.status(), kernels.label())\n"
    )
    r = subprocess.run([wheel, "-c", script], capture_output=True, text=True, cwd=home,
                       env=env_for(home, wheel), timeout=TIMEOUT_S)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("(512, 512, 3) compiled kernels") and r.stdout.split()[-1] == \
        "kernels", r.stdout
    nothing_compiled_or_cached(home)


def test_bake_render_and_capture_from_the_wheel(wheel, home, test_data):
    sphere = home / "apple.png"
    r = run(wheel, home, "bake", str(APPLE), "--resolution", "256", "-o", str(sphere))
    assert r.returncode == 0, r.stderr
    assert "(bake: kernels)" in r.stdout, r.stdout
    assert load_sphere_png(sphere).shape == (256, 256, 3)
    shot = home / "bunny.png"
    r = run(wheel, home, "render", str(test_data / "meshes" / "bunny00.off"), "--sphere",
            str(sphere), "--size", "96x64", "-o", str(shot))
    assert r.returncode == 0, r.stderr
    assert np.asarray(Image.open(shot).convert("RGB")).std() > 5
    project = home / "jade.litsphere.json"
    r = run(wheel, home, "capture", str(test_data / "matcaps" / "jade.png"), "--matcap",
            "--rings", "3", "--sectors", "8", "--resolution", "64", "-o", str(project))
    assert r.returncode == 0, r.stderr
    r = run(wheel, home, "bake", str(project), "-o", str(home / "jade64.png"))
    assert r.returncode == 0 and "(bake: kernels)" in r.stdout, r.stdout + r.stderr
    nothing_compiled_or_cached(home)


def test_edit_screenshot_from_the_wheel(wheel, display, home):
    shot = home / "editor.png"
    r = run(wheel, home, "edit", "--screenshot", str(shot), "--frames", "3", "--size", "640x480")
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape == (480, 640, 3) and img.std() > 10
    nothing_compiled_or_cached(home)
