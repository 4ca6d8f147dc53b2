"""Exports that fit the ecosystem: Blender's user MatCap folder on the three systems (faked
homes), `litsphere bake --blender`, power-of-two sizes, and a rim extended past the disk so that
mipmapped look-ups never fetch the background."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from litsphere.cli import main
from litsphere.core.files import blender
from litsphere.core.files.images import encode
from litsphere.core.geometry.circle import Circle, circle_sphere
from litsphere.core.geometry.synthetic import painted_sphere
from litsphere.core.projectfile.project import ImageRef, Project


def _versions(root, *names):
    for n in names:
        (root / n).mkdir(parents=True)


@pytest.mark.parametrize(
    "system,parts",
    [
        ("Linux", (".config", "blender")),
        ("Darwin", ("Library", "Application Support", "Blender")),
        ("Windows", ("AppData", "Roaming", "Blender Foundation", "Blender")),
    ],
)
def test_newest_config_on_each_system(tmp_path, system, parts):
    root = tmp_path.joinpath(*parts)
    _versions(root, "2.93", "4.2", "4.10", "3.6", "config", "4.x")
    (root / "5.0").write_text("a file, not a config folder")
    env = {"APPDATA": str(tmp_path / "AppData" / "Roaming")} if system == "Windows" else {}
    found = blender.find_configs(system, home=tmp_path, env=env)
    assert [c.version for c in found] == [(4, 10), (4, 2), (3, 6), (2, 93)]
    newest = blender.newest_config(system, home=tmp_path, env=env)
    assert newest.folder == root / "4.10" and newest.label == "Blender 4.10"
    assert newest.matcap_folder == root / "4.10" / "datafiles" / "studiolights" / "matcap"


def test_linux_honours_xdg_config_home_and_windows_appdata(tmp_path):
    xdg = tmp_path / "xdg"
    _versions(xdg / "blender", "4.1")
    c = blender.newest_config("Linux", home=tmp_path / "nobody", env={"XDG_CONFIG_HOME": str(xdg)})
    assert c.folder == xdg / "blender" / "4.1"
    appdata = tmp_path / "roaming"
    _versions(appdata / "Blender Foundation" / "Blender", "3.3")
    c = blender.newest_config("Windows", home=tmp_path / "nobody", env={"APPDATA": str(appdata)})
    assert c.folder == appdata / "Blender Foundation" / "Blender" / "3.3"


@pytest.mark.parametrize("system", blender.SYSTEMS)
def test_no_blender_is_a_clear_error(tmp_path, system):
    with pytest.raises(blender.BlenderNotFound, match="no Blender user configuration found") as e:
        blender.newest_config(system, home=tmp_path, env={})
    assert str(blender.config_root(system, home=tmp_path, env={})) in str(e.value)


def test_install_writes_a_png_with_a_safe_name(tmp_path):
    _versions(tmp_path / "Library" / "Application Support" / "Blender", "4.2")
    rgb = np.full((32, 32, 3), 0.25, np.float32)
    config, path = blender.install_matcap(
        rgb, "../../etc/skin tone", system="Darwin", home=tmp_path
    )
    assert path.parent == config.matcap_folder and path.suffix == ".png"  # created, inside it
    assert np.array_equal(np.asarray(Image.open(path)), encode(rgb))
    # Installing the same name again replaces it.
    blender.install_matcap(rgb * 2, "../../etc/skin tone", system="Darwin", home=tmp_path)
    assert np.array_equal(np.asarray(Image.open(path)), encode(rgb * 2))
    for nasty in ("", "...", "C:\\x\\y", "../a/b", "con"):
        name = blender.matcap_file_name(nasty)
        assert name.endswith(".png") and "/" not in name and "\\" not in name and name != ".png"


@pytest.fixture
def project(tmp_path):
    art = painted_sphere(128, 56.0)
    Image.fromarray(encode(art.rgb, alpha=art.alpha)).save(tmp_path / "ball.png")
    sphere = circle_sphere("art", Circle(64.0, 64.0, 56.0), 3, 12, resolution=64)
    p = Project(images={"art": ImageRef(path=tmp_path / "ball.png")}, spheres={"ball": sphere})
    return p.save(tmp_path / "ball.litsphere.json")


def test_bake_blender_installs_and_says_where(project, tmp_path, monkeypatch, capsys):
    xdg = tmp_path / "cfg"
    _versions(xdg / "blender", "3.6", "4.2")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(xdg))
    monkeypatch.setattr(blender.platform, "system", lambda: "Linux")
    assert main(["bake", str(project), "--blender"]) == 0
    out = capsys.readouterr().out
    installed = xdg / "blender" / "4.2" / "datafiles" / "studiolights" / "matcap" / "ball_ball.png"
    assert f"installed into Blender 4.2's MatCaps -> {installed}" in out
    assert np.array_equal(
        np.asarray(Image.open(installed)), np.asarray(Image.open(tmp_path / "ball_ball.png"))
    )


def test_bake_blender_without_blender_exits_2(project, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "empty"))
    monkeypatch.setattr(blender.platform, "system", lambda: "Linux")
    assert main(["bake", str(project), "--blender"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no Blender user configuration found" in err
    assert not (tmp_path / "ball_ball.png").exists()  # nothing baked


def test_power_of_two_note(project, capsys):
    assert main(["bake", str(project), "--resolution", "100"]) == 0
    assert "100x100 is not a power of two" in capsys.readouterr().err
    assert main(["bake", str(project), "--resolution", "128"]) == 0
    assert "power of two" not in capsys.readouterr().err


def _mips(codes: np.ndarray) -> list[np.ndarray]:
    """Box-filtered mip chain of an 8-bit image (as glGenerateMipmap does, in float)."""
    level = codes.astype(np.float64)
    out = [level]
    while level.shape[0] > 1:
        level = level.reshape(level.shape[0] // 2, 2, level.shape[1] // 2, 2, -1).mean(axis=(1, 3))
        out.append(level)
    return out


def test_rim_is_extended_so_mip_levels_never_fetch_the_background(tmp_path, capsys):
    """A capture of a uniformly coloured ball on a transparent ground, exported: every texel of
    every mip level of the PNG -- the corners outside the disk included -- is the ball's colour
    (within a code), never the black or transparent background."""
    size = 128
    yy, xx = np.mgrid[0:size, 0:size] + 0.5
    alpha = (np.hypot(xx - 64, yy - 64) <= 50).astype(np.float32)
    colour = np.array([0.6, 0.3, 0.1], np.float32)
    Image.fromarray(encode(np.broadcast_to(colour, (size, size, 3)), alpha=alpha)).save(
        tmp_path / "b.png"
    )
    sphere = circle_sphere("art", Circle(64.0, 64.0, 50.0), resolution=256)
    p = Project(images={"art": ImageRef(path=tmp_path / "b.png")}, spheres={"b": sphere})
    path = p.save(tmp_path / "b.litsphere.json")
    assert main(["bake", str(path), "-o", str(tmp_path / "out.png")]) == 0
    codes = np.asarray(Image.open(tmp_path / "out.png"))
    want = encode(colour[None, None])[0, 0].astype(np.float64)
    for k, level in enumerate(_mips(codes)):
        assert np.abs(level - want).max() <= 1.0, k


def test_rim_mips_of_a_shaded_sphere_stay_near_the_rim_colours(tmp_path, capsys):
    """A shaded sphere: at every mip level the texels that straddle the silhouette stay within
    the range of the colours of the disk's outer ring, radius 0.9 to 1 (no pull towards black)."""
    art = painted_sphere(256, 120.0)
    Image.fromarray(encode(art.rgb, alpha=art.alpha)).save(tmp_path / "s.png")
    sphere = circle_sphere("art", Circle(128.0, 128.0, 120.0), resolution=256)
    p = Project(images={"art": ImageRef(path=tmp_path / "s.png")}, spheres={"s": sphere})
    path = p.save(tmp_path / "s.litsphere.json")
    assert main(["bake", str(path), "-o", str(tmp_path / "out.png")]) == 0
    codes = np.asarray(Image.open(tmp_path / "out.png"))
    r = np.hypot(*np.meshgrid((np.arange(256) + 0.5) / 128 - 1, (np.arange(256) + 0.5) / 128 - 1))
    near_rim = codes[(r > 0.9) & (r <= 1.0)].astype(np.float64)
    lo, hi = near_rim.min(axis=0), near_rim.max(axis=0)
    for k, level in enumerate(_mips(codes)[:6]):
        n = level.shape[0]
        c = (np.arange(n) + 0.5) / (n / 2) - 1
        rr = np.hypot(*np.meshgrid(c, c))
        straddle = np.abs(rr - 1.0) < 2.0 / n
        vals = level[straddle]
        assert (vals >= lo - 3).all() and (vals <= hi + 3).all(), k
