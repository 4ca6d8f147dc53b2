"""`litsphere bench --quick` end to end: it completes, writes its files, and its error figures
stay under the bounds stated here (errors are deterministic; times are never asserted)."""

from __future__ import annotations

import csv
import re

import pytest
from PIL import Image

from litsphere.cli import main

pytestmark = [pytest.mark.gl, pytest.mark.slow]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, gl_ctx):
    out = tmp_path_factory.mktemp("bench")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["bench", "--quick", "-o", str(out)])
    with open(out / "bench.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("rms", "max", "rim_rms", "rim_max", "ms", "rel"):
            r[k] = float(r[k])
    return code, buf.getvalue(), out, rows


def pick(rows, group, setting=None):
    got = [r for r in rows if r["group"].startswith(group) and (setting is None or r["setting"].startswith(setting))]
    assert got, f"no row {group}/{setting}"
    return got if setting is None else got[0]


def test_completes_and_writes_files(quick_run):
    code, stdout, out, rows = quick_run
    assert code == 0
    assert stdout.startswith("litsphere bench (quick)")
    assert stdout.count("\n| ") == len(rows) + 1  # header + one line per row
    assert (out / "bench.md").read_text(encoding="utf-8") == stdout
    with Image.open(out / "bench.png") as im:
        assert im.size[0] > 800 and im.size[1] > 400
    assert len(rows) >= 30
    for r in rows:
        assert r["ms"] > 0
        for k in ("rms", "max", "rim_rms", "rim_max"):
            assert 0 <= r[k] < 255, (r["group"], r["setting"], k, r[k])
    defaults = {r["group"] for r in rows if r["default"] == "True"}
    assert defaults == {r["group"] for r in rows}  # every knob has its default row
    assert all(r["rel"] == 1.0 for r in rows if r["default"] == "True")


def test_accuracy_bounds(quick_run):
    rows = quick_run[3]
    # The exact capture at the default settings: well under one 8-bit step RMS.
    base = pick(rows, "supersample", "1×1")
    assert base["rms"] < 0.8 and base["rim_rms"] < 2.0
    # Convergence: error falls as resolution and triangle density grow.
    res = pick(rows, "resolution")
    assert all(a["rms"] > b["rms"] for a, b in zip(res, res[1:], strict=False))
    dens = pick(rows, "density")
    assert all(a["rms"] > 1.5 * b["rms"] for a, b in zip(dens, dens[1:], strict=False))
    assert dens[-1]["rms"] < 8.0
    # Supersampling and the footprint filter each reduce the error of plain bilinear sampling.
    ss = pick(rows, "supersample")
    assert ss[2]["rms"] <= ss[1]["rms"] <= ss[0]["rms"]
    assert pick(rows, "source filter", "footprint")["rms"] < pick(rows, "source filter", "bilinear")["rms"]
    # The angular blur is the reference: using all samples beats the image-space Gaussian.
    assert pick(rows, "blur", "angular, all")["rms"] < pick(rows, "blur", "image-space")["rms"]
    # Naive sRGB arithmetic shows where colours are mixed: a blur in sRGB misses the linear one.
    blurred = pick(rows, "colour, blurred")
    assert blurred[1]["rms"] > 2 * blurred[0]["rms"]
    # Filling holes: both fills stay within a few steps of the analytic answer.
    assert pick(rows, "fill", "pull-push")["rms"] < 4.0 and pick(rows, "fill", "nearest")["rms"] < 5.0


def test_gpu_bake_agreement_in_the_table(quick_run):
    rows = quick_run[3]
    for r in pick(rows, "GPU bake"):
        if r["setting"].startswith("GPU"):
            m = re.search(r"max \|GPU − numpy\| = ([0-9.]+)/255", r["note"])
            assert m and float(m.group(1)) <= 1.0
            numpy_row = [q for q in rows if q["group"] == r["group"] and q["default"] == "True"][0]
            assert abs(r["rms"] - numpy_row["rms"]) < 0.05


def test_render_bounds(quick_run):
    rows = quick_run[3]
    meshes = sorted({r["group"] for r in rows if r["group"].startswith("render: ") and " at " not in r["group"]})
    assert len(meshes) == 2  # the sphere and a real mesh (the bunny bundled with the demo)
    small = [r for r in rows if r["group"].startswith("render: sphere at ")]
    assert [r["setting"] for r in small] == ["mips", "no mipmaps"] and all(r["rms"] < 10 for r in small)
    for mesh in meshes:
        default = pick(rows, mesh, "plain, MSAA 4")
        assert default["rms"] < 8.0
        assert pick(rows, mesh, "MSAA 0")["rim_rms"] > default["rim_rms"]  # MSAA helps the silhouette


def test_bad_output_folder(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert main(["bench", "--quick", "-o", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "file.txt" in err and "Traceback" not in err


@pytest.mark.parametrize("repeats", ["0", "-3", "101", "1000000000"])
def test_repeats_out_of_range_is_refused_before_the_run(tmp_path, capsys, repeats, monkeypatch):
    """--repeats 1000000000 ran the bench for ever; refused at once, like 0, naming the flag."""
    from litsphere.bench import runner

    monkeypatch.setattr(runner, "run_bench", lambda **kw: pytest.fail("the bench ran"))
    assert main(["bench", "--quick", "-o", str(tmp_path / "b"), "--repeats", repeats]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: --repeats must be from 1 to 100, got {repeats}"


def test_circle_capture_rows_fall_and_arc_beats_half(quick_run):
    rows = quick_run[3]
    arc = pick(rows, "circle capture, arc midpoints")
    half = pick(rows, "circle capture, half midpoints")
    assert [r["setting"] for r in arc] == [r["setting"] for r in half]
    assert len(arc) == 4  # 2×8, 4×16, 6×24 (the default), 8×32
    rms = [r["rms"] for r in arc]
    assert all(a > b for a, b in zip(rms, rms[1:], strict=False))
    assert all(h["rms"] > a["rms"] for a, h in zip(arc, half, strict=True))
    default = next(r for r in arc if r["default"] == "True")
    assert default["setting"].startswith("6×24") and default["rms"] < 0.6
