"""Blender is the judge (issue 23): Blender itself (the bpy wheel, Workbench, headless) loads
our EXR as a two-pass MatCap, recolours it, and ``litsphere render --colour ... --ortho`` of a
sphere shows the same tint; our PNG export renders in Blender as its own disk.

Blender runs in a child process (tests/blender_child.py). These tests skip where bpy is not
installed, and fail instead in CI (``.ci/run`` sets LITSPHERE_REQUIRE_BLENDER=1).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import unavailable
from PIL import Image

from litsphere.bench.split import CASES, capture_case
from litsphere.cli import main
from litsphere.core.files.colour import srgb_to_linear
from litsphere.core.files.exr import load_exr_passes, load_matcap_exr, save_matcap_exr
from litsphere.core.files.images import save_png
from litsphere.core.shading.specular import split_specular
from litsphere.tolerances import TOL

pytestmark = [pytest.mark.gl, pytest.mark.slow]
CHILD = Path(__file__).resolve().parent / "blender_child.py"
SIZE = 256
COLOUR = (90, 160, 230)  # sRGB codes, as --colour takes them


#: A Python that has bpy (.ci/run's .venv-blender: bpy pins numpy < 2, so it lives apart).
BLENDER_PYTHON = os.environ.get("LITSPHERE_BLENDER_PYTHON", sys.executable)


@pytest.fixture(scope="module")
def bpy_ready() -> Path:
    """The folder of the bpy package (Blender's own files), asked of BLENDER_PYTHON."""
    probe = ("import importlib.util, os; "  # the wheel's folder (bpy.__file__, once imported, is
             "print(os.path.dirname(importlib.util.find_spec('bpy').origin))")  # inside it)
    try:
        run = subprocess.run([BLENDER_PYTHON, "-c", probe], capture_output=True, text=True,
                             timeout=300)
        why = None if run.returncode == 0 else (run.stderr.strip().splitlines() or ["?"])[-1]
    except OSError as exc:
        why = str(exc)
    if why is not None:
        unavailable("Blender (bpy)", "LITSPHERE_REQUIRE_BLENDER",
                    f"{BLENDER_PYTHON} cannot import bpy ({why}): pip install 'bpy==4.5.*' on "
                    "Python 3.11 and set LITSPHERE_BLENDER_PYTHON to that Python")
    return Path(run.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def files(tmp_path_factory, bpy_ready):
    d = tmp_path_factory.mktemp("judge")
    rgb = capture_case(CASES[0], SIZE, 2 * SIZE)
    save_png(d / "lit.png", rgb)
    save_matcap_exr(d / "lit.exr", split_specular(np.clip(rgb, 0, 1)))
    s = trimesh.creation.icosphere(subdivisions=6, radius=1.0)
    s.export(d / "ball.obj")
    return d


def blender(matcap: Path, out: Path, colour_linear) -> dict:
    run = subprocess.run(
        [BLENDER_PYTHON, str(CHILD), str(matcap), str(out), ",".join(f"{c:.6f}" for c in colour_linear),
         str(SIZE)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


def litsphere(args: list[str], out: Path) -> np.ndarray:
    assert main(["render", *args, "-o", str(out), "--size", f"{SIZE}x{SIZE}", "--ortho"]) == 0
    return np.asarray(Image.open(out).convert("RGB"), dtype=np.float64)


def inner_disk(alpha: np.ndarray) -> np.ndarray:
    """Pixels Blender covered fully, a few pixels inside the silhouette."""
    from scipy import ndimage

    return ndimage.binary_erosion(alpha >= 250, iterations=3)


def compare(ours: np.ndarray, theirs_rgba: np.ndarray) -> tuple[float, float]:
    sel = inner_disk(theirs_rgba[..., 3])
    d = np.abs(ours - theirs_rgba[..., :3].astype(np.float64))[sel]
    return float(d.mean()), float(np.percentile(d, 99))


def test_blender_recolours_our_exr_and_litsphere_renders_the_same_tint(files):
    colour = srgb_to_linear(np.array(COLOUR) / 255.0)
    info = blender(files / "lit.exr", files / "blender.png", colour)
    assert info["specular_pass"], info  # Blender read it as two passes
    theirs = np.asarray(Image.open(files / "blender.png").convert("RGBA"))
    ours = litsphere([str(files / "ball.obj"), "--sphere", str(files / "lit.exr"),
                      "--colour", ",".join(map(str, COLOUR))], files / "ours.png")
    mean, p99 = compare(ours, theirs)
    assert mean <= TOL.blender_mean_levels and p99 <= TOL.blender_p99_levels, (mean, p99)
    # and the tint is a tint: untinted, both differ from it by far more
    plain = litsphere([str(files / "ball.obj"), "--sphere", str(files / "lit.exr")],
                      files / "plain.png")
    assert compare(plain, theirs)[0] > 5 * max(mean, 1.0)


def test_blender_renders_our_png_as_its_own_disk(files):
    info = blender(files / "lit.png", files / "blender_png.png", (1.0, 1.0, 1.0))
    assert not info["specular_pass"]
    theirs = np.asarray(Image.open(files / "blender_png.png").convert("RGBA"))
    ours = litsphere([str(files / "ball.obj"), "--sphere", str(files / "lit.png")],
                     files / "ours_png.png")
    mean, p99 = compare(ours, theirs)
    assert mean <= TOL.blender_mean_levels and p99 <= TOL.blender_p99_levels, (mean, p99)


def test_blenders_own_matcaps_are_read(bpy_ready):
    root = bpy_ready
    exrs = sorted(root.rglob("studiolights/matcap/*.exr"))
    assert len(exrs) >= 10, root
    for path in exrs:
        layers = load_exr_passes(path)
        diffuse, specular = load_matcap_exr(path)
        assert diffuse.shape[0] == diffuse.shape[1] >= 64 and diffuse.dtype == np.float32
        assert np.isfinite(diffuse).all() and diffuse.max() > 0.05, path.name
        assert specular is None or specular.shape == diffuse.shape
        assert list(layers) == [""] or "diffuse" in layers, (path.name, list(layers))
