"""`litsphere capture IMAGE -o PROJECT [--circle CX,CY,R | --matcap] [--rings N] [--sectors M]
[--resolution R] [--name NAME]`, exactly as conventions §5 writes it, then `litsphere bake`."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from PIL import Image

from litsphere.cli import main
from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.files.images import encode, load_image
from litsphere.core.geometry.synthetic import analytic_sphere, painted_sphere
from litsphere.core.projectfile.project import Project


@pytest.fixture
def ball(tmp_path):
    """A painted sphere (radius 45 px, centre (70, 60)) in a 140 x 128 opaque PNG on grey."""
    art = painted_sphere(140, 45.0, (70.0, 60.0))
    a = art.alpha[..., None]
    rgb = art.rgb * a + 0.2 * (1 - a)
    path = tmp_path / "art" / "ball.png"
    path.parent.mkdir()
    Image.fromarray(encode(rgb[:128])).save(path)
    return path


def _bake(project, tmp_path, capsys):
    out = tmp_path / "sphere.png"
    assert main(["bake", str(project), "-o", str(out)]) == 0
    capsys.readouterr()
    return load_image(out).rgb


def test_circle_capture_then_bake_gives_the_lit_sphere(ball, tmp_path, capsys):
    project = tmp_path / "ball.litsphere.json"
    rc = main(
        [
            "capture",
            str(ball),
            "-o",
            str(project),
            "--circle",
            "70,60,45",
            "--resolution",
            "96",
            "--name",
            "ball",
        ]
    )
    assert rc == 0
    assert "264 triangles" in capsys.readouterr().out
    data = json.loads(project.read_text())
    assert data["images"] == {"art": "art/ball.png"}  # relative to the project file
    assert list(data["spheres"]) == ["ball"] and data["spheres"]["ball"]["resolution"] == 96
    # Known landmarks: centre -> (0, 0, 1), top -> (0, 1, 0), right -> (1, 0, 0).
    sph = Project.load(project).spheres["ball"]
    for p, s in zip(sph.planar, sph.spherical, strict=True):
        np.testing.assert_allclose(
            p.points, [[70 + 45 * n[0], 60 - 45 * n[1]] for n in s.normals], atol=1e-9
        )
    rgb = _bake(project, tmp_path, capsys)
    truth, inside = analytic_sphere(96)
    xy = (np.arange(96) + 0.5) / 48 - 1
    inner = np.hypot(xy[None, :], xy[:, None]) <= 0.9
    d = 255 * (linear_to_srgb(rgb) - linear_to_srgb(truth))[inner]
    assert np.sqrt(np.mean(d**2)) < 2.0  # 8-bit file, 45 px ball: a couple of steps at most


def test_circle_found_by_itself_is_printed_and_used(ball, tmp_path, capsys):
    project = tmp_path / "p.json"
    assert main(["capture", str(ball), "-o", str(project), "--rings", "3", "--sectors", "12"]) == 0
    out = capsys.readouterr().out
    line = next(s for s in out.splitlines() if s.startswith("circle: --circle "))
    cx, cy, r = (float(v) for v in line.split()[2].split(","))
    assert abs(cx - 70) < 0.3 and abs(cy - 60) < 0.3 and abs(r - 45) < 0.3
    sph = Project.load(project).spheres["ball"]  # name: the image's stem
    assert len(sph.spherical) == 12 * 5
    # The printed circle, passed back as --circle, gives the same capture (to the print's 0.01 px).
    again = tmp_path / "q.json"
    assert (
        main(
            [
                "capture",
                str(ball),
                "-o",
                str(again),
                "--circle",
                line.split()[2],
                "--rings",
                "3",
                "--sectors",
                "12",
            ]
        )
        == 0
    )
    other = Project.load(again).spheres["ball"]
    for a, b in zip(sph.planar, other.planar, strict=True):
        np.testing.assert_allclose(a.points, b.points, atol=0.02)


def test_matcap_round_trip_from_the_command_line(test_data, tmp_path, capsys):
    src = tmp_path / "jade.png"
    shutil.copy(test_data / "matcaps" / "jade.png", src)
    project = tmp_path / "jade.litsphere.json"
    assert main(["capture", str(src), "--matcap", "-o", str(project)]) == 0
    capsys.readouterr()
    assert Project.load(project).spheres["jade"].resolution == 512  # the MatCap's own size
    out = tmp_path / "back.png"
    assert main(["bake", str(project), "-o", str(out)]) == 0
    a = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    b = np.asarray(Image.open(src).convert("RGB"), dtype=float)
    xy = (np.arange(512) + 0.5) / 256 - 1
    inner = np.hypot(xy[None, :], xy[:, None]) <= 0.95
    assert np.sqrt(np.mean((a - b)[inner] ** 2)) < 1.5


def test_ellipse_form(ball, tmp_path, capsys):
    project = tmp_path / "e.json"
    assert main(["capture", str(ball), "-o", str(project), "--circle", "70,60,45,30,90"]) == 0
    sph = Project.load(project).spheres["ball"]
    # Normal (1, 0, 0) -> 45 px up (the ellipse turned 90° counter-clockwise), (0, 1, 0) -> 30 px left.
    pts = {
        tuple(np.round(n, 9)): p
        for pl, s in zip(sph.planar, sph.spherical, strict=True)
        for n, p in zip(s.normals, pl.points, strict=True)
    }
    np.testing.assert_allclose(pts[(1.0, 0.0, 0.0)], (70, 15), atol=1e-9)
    np.testing.assert_allclose(pts[(0.0, 1.0, 0.0)], (40, 60), atol=1e-9)


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--circle", "70,60,nan"], "--circle must be finite"),
        (["--circle", "70,60"], "--circle must be CX,CY,R"),
        (["--circle", "a,b,c"], "--circle must be numbers"),
        (["--circle", "70,60,0"], "radius must be > 0"),
        (["--circle", "70,60,-5"], "radius must be > 0"),
        (["--circle", "500,60,10"], "is outside the 140x128 image"),
        (["--circle", "70,60,1e12"], "absurd"),
        # a capture made only of lines of the art (it wrote 264 "collinear" warnings' worth)
        (["--circle", "70,60,1e-300"], "1e-300 pixels is too small for 6 rings x 24 sectors: "
                                       "264 of the 264 triangles"),
        (["--circle", "70,60,40,1e-9,0"], "40 x 1e-09 pixels is too small"),
        (["--circle", "70,60,3", "--rings", "64", "--sectors", "256"], "too small for 64 rings"),
        (["--rings", "0"], "--rings must be from 1 to 64"),
        (["--rings", "65"], "--rings must be from 1 to 64"),
        (["--sectors", "2"], "--sectors must be from 3 to 256"),
        (["--sectors", "100000"], "--sectors must be from 3 to 256"),
        (["--resolution", "8"], "--resolution must be from 16 to 8192"),
        (["--name", "../evil"], "--name must be"),
        (["--name", ""], "--name must be"),
    ],
)
def test_bad_arguments(ball, tmp_path, capsys, extra, message):
    project = tmp_path / "x.json"
    assert main(["capture", str(ball), "-o", str(project), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not project.exists()


def test_small_circles_that_still_capture(ball, tmp_path, capsys):
    """The smallest circles whose triangles are all real ones are kept: r = 2 px at the default
    density, 12 px at the densest."""
    from litsphere.core.geometry.circle import Circle, collinear_count

    assert collinear_count(Circle(70, 60, 2.0), 6, 24) == 0
    assert collinear_count(Circle(70, 60, 12.0), 64, 256) == 0
    assert collinear_count(Circle(70, 60, 0.3), 6, 24) > 0
    project = tmp_path / "small.json"
    assert main(["capture", str(ball), "-o", str(project), "--circle", "70,60,2"]) == 0
    assert len(Project.load(project).spheres["ball"].planar) == 264


def test_bad_files(ball, tmp_path, capsys):
    cases = [
        ([str(tmp_path / "missing.png"), "-o", str(tmp_path / "x.json")], "image file not found"),
        ([str(ball), "-o", str(tmp_path / "nowhere" / "x.json")], "output folder does not exist"),
        ([str(ball), "-o", str(tmp_path / "x.png")], "must end in .json"),
        ([str(ball), "-o", str(tmp_path)], "is a folder"),
    ]
    corrupt = tmp_path / "corrupt.png"
    corrupt.write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    cases.append(([str(corrupt), "-o", str(tmp_path / "x.json")], "cannot read image"))
    flat = tmp_path / "flat.png"
    Image.fromarray(np.full((40, 40, 3), 90, np.uint8)).save(flat)
    cases.append(([str(flat), "-o", str(tmp_path / "x.json")], "no round region found"))
    for args, message in cases:
        assert main(["capture", *args]) == 2, args
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err, (args, err)
    assert not (tmp_path / "x.json").exists()


def test_circle_and_matcap_exclude_each_other(ball, tmp_path, capsys):
    assert (
        main(
            ["capture", str(ball), "-o", str(tmp_path / "x.json"), "--matcap", "--circle", "1,1,1"]
        )
        == 2
    )
    assert "not allowed with" in capsys.readouterr().err


def test_circle_past_the_image_edge_is_warned_and_filled(ball, tmp_path, capsys):
    project = tmp_path / "x.json"
    assert (
        main(
            ["capture", str(ball), "-o", str(project), "--circle", "20,60,45", "--resolution", "32"]
        )
        == 0
    )
    assert "reaches outside" in capsys.readouterr().out
    rgb = _bake(project, tmp_path, capsys)
    assert np.isfinite(rgb).all() and rgb.max() > 0  # the holes are filled, not black
