"""Issue 22 class 3 (links and what is at an output path), 7 (derived names colliding) and 8
(--blender version folders): each is named for what it is, nothing not ours is replaced."""

from __future__ import annotations

import json
import os
import socket
import stat
from pathlib import Path

import numpy as np
import pytest
from trust2_helpers import assert_one_error, disk_png, tiny_project

from litsphere.cli import main
from litsphere.core.files import blender
from litsphere.core.files.atomic import WriteError, atomic_write_bytes
from litsphere.core.files.images import load_sphere_png


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    return tiny_project(tmp_path_factory.mktemp("links"), ("a", "b"))


def _plant(folder: Path, kind: str, name: str) -> tuple[str, list[str]]:
    """Plant ``kind`` at ``folder/name``; (the -o argument, words the error must hold)."""
    p = folder / name
    if kind == "loop":
        p.symlink_to(p.name)
        return str(p), ["symlink loop"]
    if kind == "loop2":
        (folder / "other").symlink_to(p.name)
        p.symlink_to("other")
        return str(p), ["symlink loop"]
    if kind == "loop in folder":
        (folder / "d").symlink_to("d")
        return str(folder / "d" / name), ["symlink loop"]
    if kind == "dangling folder":
        (folder / "d").symlink_to("nowhere")
        return str(folder / "d" / name), ["dangling"]
    if kind == "fifo":
        os.mkfifo(p)
        return str(p), ["FIFO"]
    if kind == "link to fifo":
        os.mkfifo(folder / "fifo")
        p.symlink_to("fifo")
        return str(p), ["FIFO"]
    if kind == "device":  # a null device of our own: a regression replaces it, not /dev/null
        try:
            os.mknod(p, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        except PermissionError:
            pytest.skip("making a device node needs root (CI runs as root)")
        return str(p), ["character device"]
    if kind == "link to device":  # replacing the link (a regression) leaves /dev/null alone
        p.symlink_to(os.devnull)
        return str(p), ["character device"]
    if kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))
        s.close()
        return str(p), ["socket"]
    if kind == "folder":
        p.mkdir()
        return str(p), ["folder"]
    raise AssertionError(kind)


KINDS = ["loop", "loop2", "loop in folder", "dangling folder", "fifo", "link to fifo", "device",
         "link to device", "socket", "folder"]


def _untouched(out: str, kind: str) -> None:
    if kind in ("fifo", "link to fifo"):
        assert stat.S_ISFIFO(os.stat(out).st_mode)
    if kind in ("device", "link to device"):
        assert stat.S_ISCHR(os.stat(out).st_mode)
    if kind == "socket":
        assert stat.S_ISSOCK(os.lstat(out).st_mode)


@pytest.mark.parametrize("kind", KINDS)
def test_render_output(tmp_path, capsys, kind):
    out, words = _plant(tmp_path, kind, "r.png")
    rc = main(["render", str(tmp_path / "m.obj"), "--sphere", "s.png", "-o", out])
    assert_one_error(rc, capsys.readouterr().err, *words)
    _untouched(out, kind)


@pytest.mark.parametrize("kind", KINDS)
def test_bake_output(tmp_path, capsys, project, kind):
    out, words = _plant(tmp_path, kind, "o.png")
    if kind == "device":
        words = ["character device"]
    rc = main(["bake", str(project), "--sphere", "a", "-o", out])
    if kind == "folder":  # one sphere into an existing folder: written there
        assert rc == 0 and (Path(out) / "a.png").is_file()
        return
    assert_one_error(rc, capsys.readouterr().err, *words)
    _untouched(out, kind)


@pytest.mark.parametrize("kind", KINDS)
def test_capture_output(tmp_path, capsys, kind):
    art = disk_png(tmp_path / "art.png")
    out, words = _plant(tmp_path, kind, "p.json")

    rc = main(["capture", str(art), "-o", out, "--circle", "16,16,12"])
    assert_one_error(rc, capsys.readouterr().err, *words)
    _untouched(out, kind)


@pytest.mark.parametrize("kind,words", [("loop", ["symlink loop"]), ("dangling", ["dangling"]),
                                        ("fifo", ["FIFO"]), ("file", ["is a file"])])
def test_bake_output_folder(tmp_path, capsys, project, kind, words):
    out = tmp_path / "outdir"
    if kind == "loop":
        out.symlink_to("outdir")
    elif kind == "dangling":
        out.symlink_to("nowhere")
    elif kind == "fifo":
        os.mkfifo(out)
    else:
        out.write_text("mine")
    rc = main(["bake", str(project), "-o", str(out)])
    line = assert_one_error(rc, capsys.readouterr().err, *words)
    assert "a .png" not in line
    if kind == "file":
        assert out.read_text() == "mine"


@pytest.mark.parametrize("kind,words", [("loop", ["symlink loop"]), ("loop2", ["symlink loop"]),
                                        ("dangling", ["dangling", "nowhere"]),
                                        ("loop in folder", ["symlink loop"])])
@pytest.mark.parametrize("command", ["render", "bake", "capture"])
def test_input_links_are_named(tmp_path, capsys, kind, words, command):
    p = tmp_path / "in.x"
    if kind == "loop":
        p.symlink_to("in.x")
    elif kind == "loop2":
        (tmp_path / "b").symlink_to("in.x")
        p.symlink_to("b")
    elif kind == "dangling":
        p.symlink_to("nowhere")
    else:
        (tmp_path / "d").symlink_to("d")
        p = tmp_path / "d" / "in.x"
    argv = {"render": ["render", str(p), "--sphere", "s.png", "-o", str(tmp_path / "r.png")],
            "bake": ["bake", str(p)],
            "capture": ["capture", str(p), "-o", str(tmp_path / "p.json"), "--circle", "1,1,1"]}
    rc = main(argv[command])
    line = assert_one_error(rc, capsys.readouterr().err, *words)
    assert "not found" not in line and "no such" not in line


@pytest.mark.parametrize("kind", KINDS)
def test_atomic_write_names_what_is_there(tmp_path, kind):
    out, words = _plant(tmp_path, kind, "f.bin")
    with pytest.raises(WriteError) as info:
        atomic_write_bytes(out, b"data")
    assert all(w.lower() in str(info.value).lower() for w in words)
    _untouched(out, kind)
    assert not [p for p in tmp_path.iterdir() if "litsphere-tmp" in p.name]


@pytest.mark.parametrize("kind", ["dangling link", "link to a file"])
def test_atomic_write_replaces_a_link_to_a_file_or_nothing(tmp_path, kind):
    target = tmp_path / "t.bin"
    if kind == "link to a file":
        (tmp_path / "real").write_bytes(b"old")
    (target).symlink_to("real")
    atomic_write_bytes(target, b"new")
    assert not target.is_symlink() and target.read_bytes() == b"new"
    if kind == "link to a file":
        assert (tmp_path / "real").read_bytes() == b"old"  # never followed


NOT_PROJECTS = {
    "object": b'{"a": 1}', "list": b"[1, 2, 3]", "text": b"hello\n", "binary": bytes(range(256)),
    "key later": b'{"images": {}, "litsphere": 1}', "bom": b'\xef\xbb\xbf{"litsphere": 1}',
    "nested": b'{"x": {"litsphere": 1}}',
}


@pytest.mark.parametrize("content", NOT_PROJECTS.values(), ids=NOT_PROJECTS.keys())
def test_capture_does_not_overwrite_a_json_that_is_not_a_project(tmp_path, capsys, content):
    art = disk_png(tmp_path / "art.png")
    out = tmp_path / "notes.json"
    out.write_bytes(content)
    argv = ["capture", str(art), "-o", str(out), "--circle", "16,16,12", "--rings", "2",
            "--sectors", "6"]
    assert_one_error(main(argv), capsys.readouterr().err, "notes.json", "not a litsphere project")
    assert out.read_bytes() == content
    assert main([*argv, "--overwrite"]) == 0
    assert json.loads(out.read_text())["litsphere"] == 1


@pytest.mark.parametrize("content", [b"", b"  \n", None, "project"])
def test_capture_replaces_its_own_or_nothing(tmp_path, content):
    art = disk_png(tmp_path / "art.png")
    out = tmp_path / "p.json"
    argv = ["capture", str(art), "-o", str(out), "--circle", "16,16,12", "--rings", "2",
            "--sectors", "6"]
    if content == "project":
        assert main(argv) == 0
    elif content is not None:
        out.write_bytes(content)
    assert main([*argv, "--name", "again"]) == 0
    assert "again" in json.loads(out.read_text())["spheres"]


# -- class 7: derived names -----------------------------------------------------------------------
@pytest.mark.parametrize("names", [("a", "a_lighting"), ("x", "x_detail"), ("a_lighting", "a"),
                                   ("A", "a_LIGHTING"), ("a", "a_lighting", "a_detail"),
                                   ("a", "a_lighting", "a_lighting_lighting")])
def test_bake_split_never_writes_one_file_twice(tmp_path, capsys, names):
    project = tiny_project(tmp_path, names)
    out = tmp_path / "out"
    rc = main(["bake", str(project), "-o", str(out), "--split"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    pngs = sorted(p.name for p in out.iterdir())
    assert len(pngs) == 3 * len(names), pngs  # nothing lost
    assert "is another sphere's file" in cap.err
    for n in names:  # each sphere's own PNG is its bake, not a split written over it
        assert load_sphere_png(out / f"{n}.png").shape == (16, 16, 3)


@pytest.mark.parametrize("names,renamed", [
    (["a", "b"], 0), (["a", "a_lighting"], 1), (["a", "a_detail", "a_lighting"], 2),
    (["Q", "q_Lighting"], 1), (["é", "é_lighting"], 1),
])
def test_derived_paths_distinct(tmp_path, names, renamed):
    from litsphere.core.files.filenames import derived_paths

    primary = {n: tmp_path / f"{n}.png" for n in names}
    paths, ren = derived_paths(primary, ("_lighting", "_detail"))
    every = [p.name.casefold() for p in primary.values()]
    every += [p.name.casefold() for ps in paths.values() for p in ps]
    assert len(set(every)) == len(every) and len(ren) == renamed
    again, _ = derived_paths(primary, ("_lighting", "_detail"))
    assert again == paths  # deterministic


def test_single_sphere_split_keeps_clear_of_its_folder(tmp_path, capsys):
    project = tiny_project(tmp_path, ("a", "a_lighting"))
    out = tmp_path / "out"
    assert main(["bake", str(project), "-o", str(out)]) == 0
    before = (out / "a_lighting.png").read_bytes()
    assert main(["bake", str(project), "--sphere", "a", "-o", str(out), "--split"]) == 0
    assert (out / "a_lighting.png").read_bytes() == before  # sphere a_lighting's file kept


# -- class 8: --blender version folders -----------------------------------------------------------
GOOD = ["4.2", "4.10", "2.79", "3.0", "10.1", "2.80"]
BAD = ["04.02", "٤.٢", "9999999999999999999.1", "4.02", "4.2.1", "4", "v4.2", " 4.2", "4.2 ",
       "４.２", "4.2a", "1.2e3", "0.9", "4.100", "4.-1", "+4.2", "4,2", "4.2\n", "१.२"]


def _root(tmp_path):
    return blender.config_root("Linux", tmp_path, {"XDG_CONFIG_HOME": str(tmp_path / "cfg")})


@pytest.mark.parametrize("name", GOOD)
def test_blender_version_folder_counts(tmp_path, name):
    (_root(tmp_path) / name).mkdir(parents=True)
    found = blender.find_configs("Linux", tmp_path, {"XDG_CONFIG_HOME": str(tmp_path / "cfg")})
    assert [f.folder.name for f in found] == [name]


@pytest.mark.parametrize("name", BAD)
def test_blender_folder_not_named_by_blender_is_ignored(tmp_path, name):
    root = _root(tmp_path)
    (root / name).mkdir(parents=True)
    (root / "3.6").mkdir()
    env = {"XDG_CONFIG_HOME": str(tmp_path / "cfg")}
    assert [f.label for f in blender.find_configs("Linux", tmp_path, env)] == ["Blender 3.6"]


@pytest.mark.parametrize("kind", ["file", "dangling", "loop"])
def test_blender_version_that_is_no_folder_is_ignored(tmp_path, kind):
    root = _root(tmp_path)
    root.mkdir(parents=True)
    v = root / "4.2"
    if kind == "file":
        v.write_text("x")
    elif kind == "dangling":
        v.symlink_to("nowhere")
    else:
        v.symlink_to("4.2")
    env = {"XDG_CONFIG_HOME": str(tmp_path / "cfg")}
    assert blender.find_configs("Linux", tmp_path, env) == []


@pytest.mark.parametrize("errno_,words", [(28, "no space"), (122, "quota"), (30, "read-only")])
def test_blender_install_failure_says_both(tmp_path, capsys, monkeypatch, errno_, words):
    project = tiny_project(tmp_path)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    (tmp_path / "cfg" / "blender" / "4.2").mkdir(parents=True)

    def full(path, *a, **k):
        raise WriteError(words, path, errno_)

    monkeypatch.setattr(blender, "save_png", full)
    out = tmp_path / "o.png"
    rc = main(["bake", str(project), "-o", str(out), "--blender"])
    line = assert_one_error(rc, capsys.readouterr().err, "installing", "Blender 4.2", words, "o.png")
    assert "matcap" in line.lower() and out.is_file()


def test_blender_matcap_folder_as_a_file(tmp_path, capsys, monkeypatch):
    project = tiny_project(tmp_path)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    studio = tmp_path / "cfg" / "blender" / "4.2" / "datafiles" / "studiolights"
    studio.mkdir(parents=True)
    (studio / "matcap").write_text("not a folder")
    rc = main(["bake", str(project), "-o", str(tmp_path / "o.png"), "--blender"])
    assert_one_error(rc, capsys.readouterr().err, "matcap", "not a folder")
    assert (studio / "matcap").read_text() == "not a folder"
    assert np.isfinite(load_sphere_png(tmp_path / "o.png")).all()
