"""Bad project files through `litsphere bake`, `litsphere render` and the Python API (issue 9,
items 4-7): each gives exit 2 and one `error:` line naming the file and the problem, never an
internal error, a hang or a traceback; plus a hypothesis fuzz of the project loader.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from core_helpers import set_at
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from litsphere import Project
from litsphere.cli import main
from litsphere.core.baking.bake import BakeSettings
from litsphere.core.projectfile import limits
from litsphere.core.projectfile.options import FILE_FILLS
from litsphere.errors import DegenerateWarning, InputError

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = [REPO / "examples/apple/apple.litsphere.json", REPO / "examples/demo/demo.litsphere.json"]


def good() -> dict:
    """A small valid project: one 16x16 image, one sphere with one triangle, no mesh."""
    return {
        "litsphere": 1,
        "images": {"art": "art.png"},
        "spheres": {"skin": {
            "resolution": 32, "blur": 0.0, "fill": "pull-push",
            "planar": [{"id": "t0", "image": "art", "points": [[1, 1], [15, 1], [8, 14]],
                        "midpoints": [0.5, 0.5, 0.5]}],
            "spherical": [{"planar": "t0", "normals": [[0, 0, 1], [0.7, 0, 0.7], [0, 0.7, 0.7]]}],
        }},
    }


def edit(path: str, value):
    """A case: ``good()`` with the value at ``path`` ("spheres.skin.blur", list indices as
    numbers) replaced (``DELETE``: removed)."""

    def make() -> str:
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        return json.dumps(set_at(good(), keys, value, delete=value is DELETE))

    return make


DELETE = object()
P0 = "spheres.skin.planar.0"
S0 = "spheres.skin.spherical.0"

#: (id, file content (text, bytes or a callable making text), expected words of the message)
CASES = [
    ("empty", "", "is empty"),
    ("blank", "  \n\t ", "is empty"),
    ("truncated", '{"litsphere": 1, "spheres": {', "not valid JSON"),
    ("binary", bytes(range(256)) * 4, "not UTF-8"),
    ("list", "[1, 2, 3]", "must be an object"),
    ("no-version", '{"spheres": {}}', "no 'litsphere' version key"),
    ("newer", '{"litsphere": 2}', "newer litsphere"),
    ("version-string", '{"litsphere": "1"}', "file version 1"),
    ("nested-100000", "[" * 100_000 + "]" * 100_000, "nested more than"),
    ("nested-500-in-unknown-key", lambda: json.dumps({**good(), "x": json.loads("[" * 500 + "]" * 500)}),
     "nested more than"),
    ("long-integer", '{"litsphere": 1, "x": ' + "9" * 5000 + "}", "a number of 5000 digits"),
    ("resolution-0", edit("spheres.skin.resolution", 0), "from 16 to 8192"),
    ("resolution-huge", edit("spheres.skin.resolution", 10**9), "from 16 to 8192"),
    ("resolution-fraction", edit("spheres.skin.resolution", 32.5), "whole number"),
    ("resolution-bool", edit("spheres.skin.resolution", True), "whole number"),
    ("blur-negative", edit("spheres.skin.blur", -1), "'blur': must be at least 0"),
    ("blur-1e6", edit("spheres.skin.blur", 1e6), "at most the sphere's resolution, 32 texels"),
    ("blur-1e300", edit("spheres.skin.blur", 1e300), "at most the sphere's resolution"),
    ("blur-nan", lambda: edit("spheres.skin.blur", 0)().replace('"blur": 0', '"blur": NaN'),
     "'blur': must be a finite number"),
    ("blur-text", edit("spheres.skin.blur", "soft"), "'blur': must be a number"),
    ("blur-huge-int", edit("spheres.skin.blur", 10**350), "'blur': must be a finite number"),
    ("fill-nearest", edit("spheres.skin.fill", "nearest"), "'pull-push' or 'none'"),
    ("points-nan", lambda: edit(P0 + ".points", [[0, 0], [1, 0], [0, 1]])().replace(
        "[0, 0], [1, 0]", "[NaN, 0], [1, 0]"), "'points': must be a finite number"),
    ("points-1e308", edit(P0 + ".points", [[1e308, 0], [1, 0], [0, 1]]), "'points': must be from -1e+07"),
    ("points-shape", edit(P0 + ".points", [[1, 2, 3], [1, 0], [0, 1]]), "3 lists of 2 numbers"),
    ("points-missing", edit(P0 + ".points", DELETE), "3 lists of 2 numbers"),
    ("midpoint-2", edit(P0 + ".midpoints", [0.5, 2, 0.5]), "'midpoints': must be from 0 to 1"),
    ("midpoints-short", edit(P0 + ".midpoints", [0.5]), "3 numbers from 0 to 1"),
    ("normals-inf", lambda: edit(S0 + ".normals", [[0, 0, 1], [1, 0, 1], [0, 1, 1]])().replace(
        "[1, 0, 1]", "[Infinity, 0, 1]"), "'normals': must be a finite number"),
    ("normals-1e308", edit(S0 + ".normals", [[0, 0, 1e308], [1, 0, 1], [0, 1, 1]]), "'normals': must be from"),
    ("normal-zero", edit(S0 + ".normals", [[0, 0, 0], [1, 0, 1], [0, 1, 1]]), "normal 0 is zero"),
    ("normal-back", edit(S0 + ".normals", [[0, 0, -1], [1, 0, 1], [0, 1, 1]]), "faces away"),
    ("spherical-dangling", edit(S0 + ".planar", "t9"), "names planar triangle \"t9\""),
    ("planar-image-missing", edit(P0 + ".image", "paint"), "names image \"paint\""),
    ("planar-id-duplicate", lambda: json.dumps({**good(), "spheres": {"skin": {
        **good()["spheres"]["skin"], "planar": good()["spheres"]["skin"]["planar"] * 2}}}),
     "used by an earlier planar triangle"),
    ("planar-id-empty", edit(P0 + ".id", ""), "'id': must be a non-empty string"),
    ("mesh-part-dangling", edit("meshes", [{"path": "m.obj", "parts": {"*": "gold"}}]),
     "names sphere \"gold\""),
    ("mesh-path-nul", edit("meshes", [{"path": "m\0.obj"}]), "NUL character"),
    ("mesh-path-missing", edit("meshes", [{"parts": {}}]), "'path': must be a file path"),
    ("image-path-empty", edit("images.art", ""), "path is empty"),
    ("image-path-nul", edit("images.art", "a\0b.png"), "NUL character"),
    ("image-path-surrogate", edit("images.art", "\ud800.png"), "no file name can hold"),
    ("mesh-path-surrogate", edit("meshes", [{"path": "m\udfff.obj"}]), "no file name can hold"),
    ("spheres-list", edit("spheres", []), "'spheres': must be an object"),
    ("swatch-kind", edit("images.art", {"swatch": "plaid"}), "'swatch' must be one of"),
    ("swatch-scale-0", edit("images.art", {"swatch": "noise", "scale": 0}), "'scale' must be"),
    ("swatch-scale-negative", edit("images.art", {"swatch": "noise", "scale": -5}), "'scale' must be"),
    ("swatch-scale-1e-3", edit("images.art", {"swatch": "noise", "scale": 1e-3}),  # 488 GiB lattice
     "'scale' must be a finite number of pixels, at least 1"),
    ("swatch-scale-nan", lambda: edit("images.art", {"swatch": "noise", "scale": 1})().replace(
        '"scale": 1', '"scale": NaN'), "'scale' must be"),
    ("swatch-seed-negative", edit("images.art", {"swatch": "noise", "seed": -1}), "'seed' must be"),
    ("swatch-seed-inf", lambda: edit("images.art", {"swatch": "noise", "seed": 1})().replace(
        '"seed": 1', '"seed": Infinity'), "'seed' must be a finite number"),
    ("swatch-colour-beyond-float", edit("images.art", {"swatch": "flat", "colors": [[10**399, 0, 0]]}),
     "'colors' entry 0 must be"),
    ("swatch-colour-bool", edit("images.art", {"swatch": "flat", "colors": [[True, 0, 0]]}),
     "'colors' entry 0 must be"),
    ("swatch-colours-long", edit("images.art", {"swatch": "flat", "colors": [[0.5] * 3] * 10**5
                                                 + [[2, 0, 0]]}), "entry 100000 must be"),
]


def write_case(tmp_path: Path, content) -> Path:
    (tmp_path / "art.png").parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.full((16, 16, 3), 180, np.uint8)).save(tmp_path / "art.png")
    path = tmp_path / "case.litsphere.json"
    content = content() if callable(content) else content
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def one_error_line(capsys, path: Path, words: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("error:")]
    assert len(errors) == 1 and len(err) == 1, err
    line = errors[0]
    assert len(line) < 1000, line[:1000]  # one readable line, not the file's content echoed
    assert "internal error" not in line and "Traceback" not in line
    assert str(path) in line, line
    assert words in line, line
    return line


@pytest.mark.parametrize("case_id, content, words", CASES, ids=[c[0] for c in CASES])
def test_bad_project_cli_bake(tmp_path, capsys, case_id, content, words):
    path = write_case(tmp_path, content)
    assert main(["bake", str(path), "-o", str(tmp_path / "out")]) == 2
    one_error_line(capsys, path, words)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.gl  # render makes its GL context before it reads the project
@pytest.mark.parametrize("case_id, content, words", CASES, ids=[c[0] for c in CASES])
def test_bad_project_cli_render(tmp_path, capsys, case_id, content, words):
    path = write_case(tmp_path, content)
    assert main(["render", str(path), "-o", str(tmp_path / "out.png"), "--size", "32x32"]) == 2
    one_error_line(capsys, path, words)
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("case_id, content, words", CASES, ids=[c[0] for c in CASES])
def test_bad_project_api(tmp_path, case_id, content, words):
    path = write_case(tmp_path, content)
    with pytest.raises(InputError) as info:
        Project.load(path)
    assert info.value.path == path and words in str(info.value)


@pytest.mark.gl
def test_unknown_part_with_a_project_is_refused_like_with_a_mesh(tmp_path, capsys):
    """`render PROJECT --part NAME=PNG` with a NAME no mesh of the project has: exit 2 and one
    line, as `render MESH --part` does (it was ignored in silence)."""
    from litsphere.core.files.images import save_png

    (tmp_path / "two.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\ng left\nf 1 2 3\n")
    save_png(tmp_path / "red.png", np.full((16, 16, 3), 0.5, np.float32))
    data = good()
    data["meshes"] = [{"path": "two.obj", "parts": {"*": "skin"}}]
    path = write_case(tmp_path, json.dumps(data))
    out = tmp_path / "out.png"
    common = ["-o", str(out), "--size", "16x16"]
    assert main(["render", str(path), "--part", f"torso={tmp_path / 'red.png'}", *common]) == 2
    line = one_error_line(capsys, path, "--part torso: no mesh of the project has such a part")
    assert "left" in line and not out.exists()
    assert main(["render", str(path), "--part", f"left={tmp_path / 'red.png'}", *common]) == 0
    assert out.is_file()


def special_files(tmp_path: Path) -> list[tuple[Path, str]]:
    fifo = tmp_path / "fifo.litsphere.json"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.litsphere.json"
    folder.mkdir()
    return [(tmp_path / "missing.litsphere.json", "project file not found"),
            (folder, "is a folder"),
            (fifo, "not a regular file"),  # would block for ever on open without the check
            (Path("/dev/zero"), "not a regular file")]  # would read for ever


@pytest.mark.skipif(sys.platform == "win32", reason="FIFOs and /dev/zero are POSIX")
def test_special_files_never_block(tmp_path, capsys):
    for path, words in special_files(tmp_path):
        assert main(["bake", str(path)]) == 2
        one_error_line(capsys, path, words)
        with pytest.raises(InputError, match=words):
            Project.load(path)


def test_names_from_a_file_cannot_split_or_forge_a_message_line(tmp_path, capsys):
    """An image path or a part name holding a newline and a terminal escape: the error names
    it in one line, escaped (it printed the escape raw across two lines); so do warnings."""
    data = good()
    data["images"]["art"] = "evil\n\x1b[2Jart.png"
    path = write_case(tmp_path, json.dumps(data))
    with pytest.raises(InputError) as info:
        Project.load(path).bake("skin")
    assert "\n" not in str(info.value) and "\x1b" not in str(info.value)
    assert main(["bake", str(path), "-o", str(tmp_path / "o.png")]) == 2
    line = one_error_line(capsys, tmp_path, "image 'art' not found")
    assert "evil\\n\\x1b[2Jart.png" in line and "\x1b" not in line
    with warnings.catch_warnings():
        from litsphere.cli import route_warnings

        route_warnings()
        warnings.warn("part 'a\x1b[31mb' of\nm.obj", DegenerateWarning, stacklevel=1)
    assert capsys.readouterr().err == "warning: part 'a\\x1b[31mb' of m.obj\n"


def test_unusable_file_names_through_the_api(tmp_path):
    """A path no file system can hold (a NUL, a lone surrogate), set in place or given to save:
    InputError naming it, not a UnicodeEncodeError or ValueError from the OS layer."""
    from litsphere.core.projectfile.model import ImageRef

    project = Project.load(write_case(tmp_path, json.dumps(good())))
    project.images["art"] = ImageRef(path=Path("\ud800.png"))
    with pytest.raises(InputError, match="image 'art' not found"):
        project.bake("skin")
    for name in ("\ud800.litsphere.json", "a\0.litsphere.json"):
        with pytest.raises(InputError, match="not a usable file name"):
            project.save(tmp_path / name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["art.png", "case.litsphere.json"]


@pytest.mark.parametrize("field", ["blur", "points", "midpoints", "normals"])
def test_save_refuses_what_load_would_refuse(tmp_path, field):
    """A NaN or infinity set in place through the API: save() used to write it (a NaN token),
    so the file it left behind could not be opened again. Now InputError naming the field; the
    file on disk is untouched."""
    path = write_case(tmp_path, json.dumps(good()))
    before = path.read_bytes()
    project = Project.load(path)
    sphere = project.spheres["skin"]
    if field == "blur":
        sphere.blur = float("nan")
    elif field == "normals":
        sphere.spherical[0].normals[1, 2] = np.inf
    else:
        getattr(sphere.planar[0], field)[0] = -np.inf
    with pytest.raises(InputError, match=rf"not saved: sphere 'skin', .*field '{field}': must "
                                         "be .*finite") as info:
        project.save()
    assert info.value.path == path and path.read_bytes() == before
    with pytest.raises(InputError, match="not saved"):
        project.save(tmp_path / "copy.litsphere.json")
    assert not (tmp_path / "copy.litsphere.json").exists()


def test_oversized_file_refused_before_reading(tmp_path, monkeypatch):
    path = write_case(tmp_path, json.dumps(good()))
    monkeypatch.setattr(limits, "MAX_PROJECT_BYTES", 100)
    with pytest.raises(InputError, match="at most 0 MB"):
        Project.load(path)


def test_missing_image_names_the_image(tmp_path, capsys):
    path = write_case(tmp_path, json.dumps(good()))
    (tmp_path / "art.png").unlink()
    assert main(["bake", str(path), "-o", str(tmp_path / "o.png")]) == 2
    one_error_line(capsys, tmp_path / "art.png", "image 'art' not found")


def test_bake_memory_refused_before_allocating(tmp_path, capsys, monkeypatch):
    """An 8192² sphere with pull-push needs ~7.4 GB: on a machine with 4 GB available it is
    refused with the estimate, before anything is allocated; small bakes are never refused."""
    data = good()
    data["spheres"]["skin"]["resolution"] = 8192
    path = write_case(tmp_path, json.dumps(data))
    monkeypatch.setattr(limits, "available_memory", lambda: 4 * 10**9)
    assert main(["bake", str(path), "-o", str(tmp_path / "o.png")]) == 2
    line = capsys.readouterr().err.strip()
    need = limits.gb(limits.bake_bytes(8192, 1, True, False))
    assert need == "7.4 GB"
    assert line.startswith("error:") and "8192²" in line and need in line and "4.0 GB" in line
    assert not (tmp_path / "o.png").exists()
    with pytest.raises(InputError, match="lower the resolution"):
        Project.load(path).bake("skin")
    from litsphere.render.gpu_bake import gpu_bake  # the CLI may pick it: it refuses too

    with pytest.raises(InputError, match="lower the resolution"):
        gpu_bake(Project.load(path).spheres["skin"], {})
    limits.check_bake_memory(BakeSettings(resolution=1024))  # under the floor: no look-up
    monkeypatch.setattr(limits, "available_memory", lambda: None)  # unknown: not refused
    limits.check_bake_memory(BakeSettings(resolution=8192, blur=4.0))


@pytest.mark.parametrize("knobs", [dict(), dict(blur=2.0), dict(fill="none"), dict(supersample=2)],
                         ids=["fill", "fill+blur", "none", "supersample-2"])
@pytest.mark.parametrize("mode", ["numpy", "compiled"])
def test_bake_memory_estimate_covers_a_real_bake(knobs, mode):
    """The estimate bounds the peak that tracemalloc sees for a 1024² bake from above on both
    code paths, and within 1.6x on the numpy one, the hungrier (so it refuses little that would
    fit)."""
    import tracemalloc

    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.geometry import synthetic
    from litsphere.core.native import kernels

    sph, images = synthetic.synthetic_sphere(4, 12, resolution=1024, art_size=64)
    st = BakeSettings(resolution=1024, **knobs)
    with kernels.using(mode):
        tracemalloc.start()
        bake_sphere(sph, images, st)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    estimate = limits.bake_bytes(1024, st.supersample, st.fill != "none", st.blur > 0)
    assert peak <= estimate, (peak, estimate)
    if mode == "numpy":
        assert estimate <= 1.6 * peak, (peak, estimate)


def test_a_wide_blur_is_in_the_memory_estimate(monkeypatch):
    """The compiled direct blur's scratch grows as sigma·(R + 8 sigma); a wide blur (radius over
    blur_fft.WIDE_RADIUS) runs by FFT in bounded batches instead. The estimate covers a real
    bake's peak on both sides of the switch, and the widest blur a file may ask for at 8192²
    (~86 GB of scratch by the direct sum) needs no more than the bake itself."""
    import tracemalloc

    from litsphere.core.baking import blur_fft
    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.geometry import synthetic
    from litsphere.core.native import kernels

    sph, images = synthetic.synthetic_sphere(4, 12, resolution=256, art_size=64)
    for sigma in (blur_fft.WIDE_RADIUS / 4.0, 256.0):  # the direct sum's widest, and by FFT
        st = BakeSettings(resolution=256, blur=sigma)
        with kernels.using("compiled"):
            tracemalloc.start()
            bake_sphere(sph, images, st)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        assert peak <= limits.bake_bytes(256, 1, True, sigma), (sigma, peak)
    wide = limits.bake_bytes(8192, 1, True, 8192.0)
    assert wide <= 2 * limits.bake_bytes(8192, 1, True, 2.0), wide
    monkeypatch.setattr(limits, "available_memory", lambda: 64 * 10**9)
    limits.check_bake_memory(BakeSettings(resolution=8192, blur=8192.0))  # fits now
    monkeypatch.setattr(limits, "available_memory", lambda: 10**9)
    with pytest.raises(InputError, match=r"8192² needs about .* lower the resolution"):
        limits.check_bake_memory(BakeSettings(resolution=8192, blur=8192.0))


def test_resolution_override_scales_the_blur(tmp_path):
    """`bake --resolution R` bakes the same sphere at another size: its blur (texels) is scaled
    by R over the sphere's resolution, as the editor's drag preview does. A file blurred 8192 at
    8192² and --resolution 16 asked for 32 GB of blur scratch (an internal MemoryError): now it
    is blur 16 at 16², and a 64² bake of a 512² sphere with blur 8 equals a plain bake at blur 1."""
    from trust_cases import cli

    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.files.colour import linear_to_srgb8_rgba
    from litsphere.core.projectfile.project import Project

    data = good()
    data["spheres"]["skin"].update(resolution=512, blur=512.0)
    path = write_case(tmp_path, json.dumps(data))
    proc = cli("bake", path, "--resolution", "16", "-o", tmp_path / "o.png", "--quiet")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert np.asarray(Image.open(tmp_path / "o.png")).shape == (16, 16, 3)
    data["spheres"]["skin"].update(blur=8.0)
    path = write_case(tmp_path, json.dumps(data))
    ramp = np.linspace(0, 255, 16).astype(np.uint8)  # art with something to blur
    Image.fromarray(np.stack([np.tile(ramp, (16, 1))] * 3, axis=2)).save(tmp_path / "art.png")
    proc = cli("bake", path, "--resolution", "64", "-o", tmp_path / "s.png", "--quiet")
    assert proc.returncode == 0, proc.stderr
    project = Project.load(path)
    want = bake_sphere(project.spheres["skin"], project.source_images(),
                       BakeSettings(resolution=64, blur=1.0)).rgb
    got = np.asarray(Image.open(tmp_path / "s.png").convert("RGB"), dtype=np.int16)
    codes = linear_to_srgb8_rgba(want)[..., :3].astype(np.int16)
    assert np.abs(got - codes).max() <= 1  # the same bake (the writer's rounding aside)
    blurrier = bake_sphere(project.spheres["skin"], project.source_images(),
                           BakeSettings(resolution=64, blur=8.0)).rgb
    assert np.abs(linear_to_srgb8_rgba(blurrier)[..., :3].astype(np.int16) - got).max() > 1


def test_duplicate_keys_warn_naming_key_and_file(tmp_path):
    text = json.dumps(good()).replace('"blur": 0.0', '"blur": 4.0, "blur": 0.0')
    path = write_case(tmp_path, text)
    with pytest.warns(DegenerateWarning, match=r"case\.litsphere\.json: key 'blur' appears twice"):
        project = Project.load(path)
    assert project.spheres["skin"].blur == 0.0  # the last value, as JSON readers do


def test_human_range_messages():
    from litsphere.core.projectfile.project_read import range_text

    assert range_text(0.0, None, "texels") == "at least 0 texels"
    assert range_text(0.0, 1.0) == "from 0 to 1"
    assert range_text(None, 5.0) == "at most 5"


@pytest.mark.parametrize("points, words", [
    ([[4, 4], [4, 4], [9, 12]], "points P0 and P1 coincide"),
    ([[1, 1], [8, 8], [15, 15]], "collinear"),
    ([[100, 100], [120, 100], [110, 120]], "lies outside its image"),
    ([[1, 1], [7, 1], [4, 7]], "samples only transparent or out-of-image pixels"),
])
def test_degenerate_planar_triangles_warn_and_bake(tmp_path, capsys, points, words):
    """Each warns once, naming the sphere, the triangle id and the problem; the bake succeeds."""
    rgba = np.full((16, 16, 4), 200, np.uint8)
    rgba[:8, :8, 3] = 0  # the top-left quarter is transparent
    data = good()
    data["spheres"]["skin"]["planar"][0]["points"] = points
    path = write_case(tmp_path, json.dumps(data))
    Image.fromarray(rgba, "RGBA").save(tmp_path / "art.png")
    with pytest.warns(DegenerateWarning, match=f"sphere 'skin': planar triangle 't0': .*{words}"):
        result = Project.load(path).bake_result("skin")
    assert result.rgb.shape == (32, 32, 3) and not result.skipped
    assert sum(words in m for m in result.warnings) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["bake", str(path), "-o", str(tmp_path / "o.png")]) == 0
    err = capsys.readouterr().err
    assert "planar triangle 't0': " in err and words in err and (tmp_path / "o.png").is_file()


def test_one_pixel_source_warns(tmp_path):
    path = write_case(tmp_path, json.dumps(good()))
    Image.fromarray(np.full((1, 1, 3), 90, np.uint8)).save(tmp_path / "art.png")
    # One warning, where the image is read, naming its file (core/files/images.py owns it).
    with pytest.warns(DegenerateWarning, match=r"art\.png: the image is 1x1 pixel"):
        rgb = Project.load(path).bake("skin")
    assert np.ptp(rgb) < 1e-6  # one colour everywhere


def test_a_good_triangle_does_not_warn(tmp_path):
    path = write_case(tmp_path, json.dumps(good()))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DegenerateWarning)
        assert Project.load(path).bake_result("skin").warnings == []


def test_every_value_the_editor_offers_saves_loads_and_bakes(tmp_path):
    """The Inspector's fills and the CLI's --lookup choices come from core.options; every fill
    survives save -> load -> bake, with the look the fill promises (holes black with 'none')."""
    from litsphere.cli import build_parser
    from litsphere.editor.state.state import EditorState
    from litsphere.editor.windows import inspector

    assert tuple(inspector.FILLS) == FILE_FILLS
    lookup = next(a for a in build_parser()._subparsers._group_actions[0].choices["render"]._actions
                  if "--lookup" in a.option_strings)
    assert tuple(lookup.choices) == inspector.LOOKUPS
    path = write_case(tmp_path, json.dumps(good()))
    state = EditorState(Project.load(path))
    for fill in inspector.FILLS:
        state.set_sphere_field("fill", fill)
        for k in inspector.SUPERSAMPLES:
            state.project.save(tmp_path / "walk.litsphere.json")
            back = Project.load(tmp_path / "walk.litsphere.json")
            assert back.spheres["skin"].fill == fill
            result = back.bake_result("skin", BakeSettings.for_sphere(back.spheres["skin"],
                                                                       supersample=k))
            corner = result.rgb[0, 0]
            if fill == "none":
                assert np.all(corner == 0.0)  # a hole outside every triangle
            else:
                assert corner.max() > 0.1  # filled from the triangle's colour
    for res, blur in ((16, 1e6), (8192, -3.0), (64, float("nan"))):  # typed into the Inspector
        state.set_resolution(res)
        state.set_sphere_field("blur", blur)  # bounded as core.limits.blur_in_bounds
        state.project.save(tmp_path / "walk.litsphere.json")
        back = Project.load(tmp_path / "walk.litsphere.json").spheres["skin"]
        assert 0.0 <= back.blur <= back.resolution and 16 <= back.resolution <= 8192


# -- fuzz --------------------------------------------------------------------------------------
def _containers(inner):
    return st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8), _containers,
    max_leaves=20,
)
FUZZ = settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.function_scoped_fixture])


def load_or_refuse(path: Path) -> None:
    """Only InputError or success; a success saves and loads back to the same JSON."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        try:
            project = Project.load(path)
        except InputError as exc:
            assert exc.path == path and "\n" not in str(exc)
            return
        again = path.with_name("again.litsphere.json")
        project.save(again)
        assert Project.load(again).to_dict() == project.to_dict()


@FUZZ
@given(data=st.binary(max_size=400))
def test_fuzz_random_bytes(tmp_path, data):
    path = tmp_path / "fuzz.litsphere.json"
    path.write_bytes(data)
    load_or_refuse(path)


@FUZZ
@given(value=json_values)
def test_fuzz_random_json(tmp_path, value):
    path = tmp_path / "fuzz.litsphere.json"
    path.write_text(json.dumps(value))
    load_or_refuse(path)


def _mutate(data, draw):
    """Walk to a random node of ``data`` and replace, delete or wrap it."""
    node = data
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            break
        key = draw(st.sampled_from(keys))
        child = node[key]
        if isinstance(child, (dict, list)) and child and draw(st.booleans()):
            node = child
            continue
        action = draw(st.sampled_from(["replace", "delete", "wrap", "number"]))
        if action == "replace":
            node[key] = draw(json_values)
        elif action == "delete":
            del node[key]
        elif action == "wrap":
            node[key] = [child]
        else:
            node[key] = draw(st.sampled_from([0, -1, 1e308, -1e308, 1e-320, 10**30, 8193, 0.5]))
        break
    return data


@FUZZ
@given(example=st.sampled_from(EXAMPLES), data=st.data())
def test_fuzz_mutated_examples(tmp_path, example, data):
    original = json.loads(example.read_text())
    mutated = _mutate(copy.deepcopy(original), data.draw)
    path = tmp_path / "fuzz.litsphere.json"
    text = json.dumps(mutated)  # loading reads no image: relative paths may dangle
    path.write_text(text)
    load_or_refuse(path)


@FUZZ
@given(example=st.sampled_from(EXAMPLES), data=st.data())
def test_fuzz_mutated_example_bytes(tmp_path, example, data):
    raw = bytearray(example.read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(raw) - 1))
        op = data.draw(st.sampled_from(["flip", "delete", "insert"]))
        if op == "flip":
            raw[i] = data.draw(st.integers(0, 255))
        elif op == "delete":
            del raw[i]
        else:
            raw.insert(i, data.draw(st.sampled_from(b'[]{}",:0-e.9 \\')))
    path = tmp_path / "fuzz.litsphere.json"
    path.write_bytes(bytes(raw))
    load_or_refuse(path)


@pytest.mark.parametrize("content, words", [
    ("[" * 100_000 + "]" * 100_000, "nested more than"),
    (edit("spheres.skin.blur", 1e300), "at most the sphere's resolution"),
    (edit("spheres.skin.fill", "nearest"), "'pull-push' or 'none'"),
], ids=["nested-100000", "blur-1e300", "fill-nearest"])
def test_editor_open_shows_a_message_and_keeps_the_project(tmp_path, content, words):
    """The editor's File > Open on a bad file: one message naming the file and the problem,
    the open project intact (the same object, unchanged)."""
    from litsphere.editor.state import files
    from litsphere.editor.state.state import EditorState

    class FakeApp:  # files.open_path needs .state, .recent, .fail and .reset_views
        recent: list = []

        def __init__(self, state):
            self.state, self.failures = state, []

        def fail(self, text):
            self.failures.append(text)

        def reset_views(self):
            raise AssertionError("a bad file must not replace the project")

    state = EditorState(Project.load(write_case(tmp_path / "ok", json.dumps(good()))))
    before = state.project.to_dict()
    app = FakeApp(state)
    bad = write_case(tmp_path, content)
    assert files.open_path(app, bad) is False
    assert len(app.failures) == 1 and str(bad) in app.failures[0] and words in app.failures[0]
    assert state.project.to_dict() == before


def test_a_bake_the_machine_cannot_hold_names_the_file_and_sphere(tmp_path, monkeypatch, capsys):
    """The memory refusal comes from below the layer that knows the file: bake, render and the
    API still say which project and which sphere (one error line, exit 2)."""
    from litsphere.cli import main
    from litsphere.core.projectfile.project import Project

    data = good()
    data["spheres"]["skin"]["resolution"] = 4096
    path = write_case(tmp_path, json.dumps(data))
    monkeypatch.setattr(limits, "available_memory", lambda: 10**6)
    assert main(["bake", str(path), "-o", str(tmp_path / "o.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: sphere 'skin': the bake at 4096²")
    with pytest.raises(InputError) as info:
        Project.load(path).bake("skin")
    assert info.value.path == path and "sphere 'skin': the bake at 4096²" in str(info.value)
    assert not (tmp_path / "o.png").exists()
