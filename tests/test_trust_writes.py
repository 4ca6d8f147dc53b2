"""The battery of write cases (issue 9, items 3, 5 and 7): every way a write can fail, and every
sphere name that could make a write escape its folder, through the real CLI.

Each case has its expected outcome: an error exits 2 with one ``error:`` line naming the file and
the problem (never ``internal error``, never a traceback), the files that were there untouched;
a success writes only inside the folder the user chose. Faults are injected into the ``os`` that
core/files/atomic.py sees (tests/write_helpers.py), except where a real one is cheap (a file where a
folder should be, a folder where a file should be, ``ulimit -f``, a name too long).
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from write_helpers import FAULTS, Faults, always, fail_on_temp_open, project_dict, temps

from litsphere.cli import main
from litsphere.core.files import atomic
from litsphere.core.files.images import save_png

OBJ = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n"
NOISE = {"swatch": "noise", "colors": [[0.9, 0.8, 0.7], [0.1, 0.2, 0.3]], "size": [64, 64],
         "seed": 3, "scale": 4}


def make_project(folder: Path, names=("skin", "other"), resolution: int = 16) -> Path:
    """A project of swatch-only spheres (no art file), one per name."""
    data = project_dict(0)
    one = data["spheres"].pop("skin")
    one["resolution"] = resolution
    data["images"]["noise"] = NOISE
    one["planar"][0]["image"] = "noise"
    data["spheres"] = {n: json.loads(json.dumps(one)) for n in names}
    path = folder / "p.litsphere.json"
    path.write_text(json.dumps(data))
    return path


@dataclass
class Case:
    """``argv(tmp)`` run with ``fault`` injected; ``error``: the parts of the one error line
    (``{tmp}`` is the test's folder), or None for a success that ``check(tmp)`` verifies."""

    argv: Callable[[Path], list[str]]
    error: tuple[str, ...] | None = None
    fault: str | Callable[[], Faults] | None = None
    check: Callable[[Path], None] | None = None
    setup: Callable[[Path], None] | None = None
    ulimit_kb: int | None = None  # run as a child process under `ulimit -f`
    marks: tuple = field(default=())


def bake(*args: str) -> Callable[[Path], list[str]]:
    return lambda tmp: ["bake", str(make_project(tmp)), *(a.format(tmp=tmp) for a in args)]


def bake_names(names, *args: str) -> Callable[[Path], list[str]]:
    return lambda tmp: ["bake", str(make_project(tmp, names)), *(a.format(tmp=tmp) for a in args)]


def render(*args: str) -> Callable[[Path], list[str]]:
    def argv(tmp: Path) -> list[str]:
        (tmp / "quad.obj").write_text(OBJ)
        save_png(tmp / "s.png", np.full((16, 16, 3), 0.5, np.float32))
        return ["render", str(tmp / "quad.obj"), "--sphere", str(tmp / "s.png"), "--size", "32x32",
                *(a.format(tmp=tmp) for a in args)]

    return argv


def plain(*args: str) -> Callable[[Path], list[str]]:
    return lambda tmp: [a.format(tmp=tmp) for a in args]


def a_file(name: str) -> Callable[[Path], None]:
    return lambda tmp: (tmp / name).write_bytes(b"someone's file")


def a_folder(name: str) -> Callable[[Path], None]:
    return lambda tmp: (tmp / name).mkdir(parents=True)


def only_inside(folder: str, count: int, names: tuple[str, ...] = ()) -> Callable[[Path], None]:
    """``count`` PNGs in tmp/folder (``names`` among them), and nothing written anywhere else."""
    def check(tmp: Path) -> None:
        out = tmp / folder
        pngs = sorted(p.name for p in out.iterdir() if p.suffix == ".png")
        assert len(pngs) == count, pngs
        assert set(names) <= set(pngs), pngs
        for p in out.iterdir():
            assert p.is_file() and not p.is_symlink()
            Image.open(p).verify()
        assert sorted(p.name for p in tmp.iterdir()) == sorted(["p.litsphere.json", folder])
        for above in (tmp.parent, Path("/tmp")):  # where ../.. and /tmp/... would have led
            assert not list(above.glob("litsphere-escape*")), above
        assert temps(out) == []

    return check


ENOSPC, EACCES = "ENOSPC on write", "permission denied"
CASES = {
    # -- bake: write failures ----------------------------------------------------------------
    "bake disk full": Case(bake("-o", "{tmp}/out"), ("{tmp}/out/", ".png: cannot write: no space left on the disk"), ENOSPC),
    "bake disk full partway": Case(bake("-o", "{tmp}/out"), (".png: cannot write: no space left on the disk",),
                                   "ENOSPC after a partial write"),
    "bake disk full at fsync": Case(bake("-o", "{tmp}/out"), ("cannot write: no space left on the disk",), "ENOSPC on fsync"),
    "bake read-only folder": Case(bake("-o", "{tmp}/out"), ("{tmp}/out/", "cannot write: permission denied"), EACCES),
    "bake read-only file system": Case(bake("-o", "{tmp}/out"), ("cannot write: read-only file system",),
                                       "read-only file system"),
    "bake quota": Case(bake("-o", "{tmp}/out"), ("cannot write: disk quota exceeded",),
                       lambda: Faults(write=always(errno.EDQUOT))),
    "bake file too large": Case(bake("-o", "{tmp}/out"), ("cannot write: file too large",), "file too large"),
    "bake ulimit -f (real EFBIG)": Case(bake("--sphere", "skin", "--resolution", "256", "-o", "{tmp}/big.png"),
                                        ("{tmp}/big.png: cannot write: file too large",), ulimit_kb=4),
    "bake EIO on rename": Case(bake("-o", "{tmp}/out"), ("cannot write: input/output error",), "EIO on rename"),
    "bake -o onto a plain file, several spheres": Case(bake("-o", "{tmp}/taken"),
                                                       ("{tmp}/taken: cannot write: is a file, not a folder",),
                                                       setup=a_file("taken")),
    "bake -o under a plain file": Case(bake("-o", "{tmp}/taken/out"),
                                       ("{tmp}/taken/out: cannot write: a part of the path is a file",),
                                       setup=a_file("taken")),
    "bake -o one sphere, folder missing": Case(bake("--sphere", "skin", "-o", "{tmp}/nope/s.png"),
                                               ("{tmp}/nope: output folder does not exist",)),
    "bake default name is a folder": Case(bake("--sphere", "skin"), ("{tmp}/p_skin.png: cannot write: is a folder",),
                                          setup=a_folder("p_skin.png")),
    "bake -o name too long": Case(bake("--sphere", "skin", "-o", "{tmp}/" + "n" * 300 + ".png"),
                                  ("n.png: cannot write: file name too long",)),
    "bake -o folder named .png, one sphere": Case(bake("--sphere", "skin", "-o", "{tmp}/out.png"),
                                                  check=only_inside("out.png", 1, ("skin.png",)),
                                                  setup=a_folder("out.png")),
    # -- bake: names that must not escape the folder --------------------------------------------
    "names: traversal": Case(bake_names(["../../litsphere-escape", "../x"], "-o", "{tmp}/out"),
                             check=only_inside("out", 2, ("_.._litsphere-escape.png", "_x.png"))),
    "names: absolute path": Case(bake_names(["/tmp/litsphere-escape", "/etc"], "-o", "{tmp}/out"),
                                 check=only_inside("out", 2, ("_tmp_litsphere-escape.png", "_etc.png"))),
    "names: NUL and control characters": Case(bake_names(["a\x00b", "tab\t\n"], "-o", "{tmp}/out"),
                                              check=only_inside("out", 2, ("a_b.png", "tab__.png"))),
    "names: empty and dots": Case(bake_names(["", ".", ".."], "-o", "{tmp}/out"),
                                  check=only_inside("out", 3, ("unnamed.png",))),
    "names: reserved device names": Case(bake_names(["CON", "nul", "com1"], "-o", "{tmp}/out"),
                                         check=only_inside("out", 3, ("_CON.png", "_nul.png", "_com1.png"))),
    "names: collide after sanitizing": Case(bake_names(["a/b", "a_b", "a:b", "Skin", "skin"], "-o", "{tmp}/out"),
                                            check=only_inside("out", 5, ("a_b.png", "Skin.png"))),
    "names: very long and lone surrogate": Case(bake_names(["é" * 300, "\ud800"], "-o", "{tmp}/out"),
                                                check=only_inside("out", 2, ("_.png",))),
    "names: default folder is the project's": Case(bake_names(["../../litsphere-escape"]),
                                                   check=lambda tmp: (tmp / "p__.._litsphere-escape.png").is_file()),
    "names: a symlink in the folder is replaced, not followed": Case(
        bake_names(["skin"], "-o", "{tmp}/out", "--quiet"),
        setup=lambda tmp: ((tmp / "out").mkdir(), (tmp / "out" / "p_skin.png").symlink_to("/etc/hostname")),
        check=lambda tmp: not (tmp / "out" / "p_skin.png").is_symlink()
        and (tmp / "out" / "p_skin.png").stat().st_size > 0),
    # -- render and turntable ----------------------------------------------------------------------
    "render disk full": Case(render("-o", "{tmp}/r.png"), ("{tmp}/r.png: cannot write: no space left on the disk",),
                             ENOSPC, marks=(pytest.mark.gl,)),
    "render onto a folder": Case(render("-o", "{tmp}/r.png"), ("{tmp}/r.png: cannot write: is a folder",),
                                 setup=a_folder("r.png"), marks=(pytest.mark.gl,)),
    "turntable GIF read-only": Case(render("--turntable", "3", "-o", "{tmp}/t.gif"),
                                    ("{tmp}/t.gif: cannot write: permission denied",), EACCES, marks=(pytest.mark.gl,)),
    "turntable APNG too large": Case(render("--turntable", "3", "-o", "{tmp}/t.png"),
                                     ("{tmp}/t.png: cannot write: file too large",), "file too large",
                                     marks=(pytest.mark.gl,)),
    # -- bench -o (fails before the run, not after it) ------------------------------------------
    "bench -o a plain file": Case(plain("bench", "--quick", "-o", "{tmp}/taken"), ("{tmp}/taken: is not a folder",),
                                  setup=a_file("taken")),
    "bench -o read-only": Case(plain("bench", "--quick", "-o", "{tmp}/b"), ("{tmp}/b: cannot write: permission denied",),
                               lambda: Faults(open=fail_on_temp_open(errno.EACCES))),
    "bench -o under a plain file": Case(plain("bench", "--quick", "-o", "{tmp}/taken/b"),
                                        ("{tmp}/taken/b: cannot write: a part of the path is a file",),
                                        setup=a_file("taken")),
    # -- the editor's --screenshot -------------------------------------------------------------------
    "screenshot unknown type": Case(plain("edit", "--new", "--screenshot", "{tmp}/s.xyz"),
                                    ("{tmp}/s.xyz: cannot write images of type '.xyz'",)),
    "screenshot under a plain file": Case(plain("edit", "--new", "--screenshot", "{tmp}/taken/s.png"),
                                          ("{tmp}/taken: cannot write: is a file, not a folder",),
                                          setup=a_file("taken")),
    "screenshot disk full": Case(plain("edit", "--new", "--screenshot", "{tmp}/s.png", "--frames", "2",
                                       "--size", "400x300"),
                                 ("{tmp}/s.png: cannot write: no space left on the disk",), ENOSPC,
                                 marks=(pytest.mark.gui,)),
}


def _run_child(argv: list[str], kb: int) -> tuple[int, str]:
    code = f"import sys; from litsphere.cli import main; sys.exit(main({argv!r}))"
    done = subprocess.run(["bash", "-c", f'ulimit -f {kb}; exec "$0" -c "$1"', sys.executable, code],
                          capture_output=True, text=True, timeout=300)
    return done.returncode, done.stderr


@pytest.mark.parametrize("name", [pytest.param(n, marks=c.marks) for n, c in CASES.items()])
def test_write_case(name, tmp_path, monkeypatch, capsys, request):
    case = CASES[name]
    if any(m.name == "gui" for m in case.marks):
        request.getfixturevalue("display")
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    monkeypatch.chdir(tmp_path)
    if case.setup:
        case.setup(tmp_path)
    argv = case.argv(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and not p.is_symlink()}
    if case.ulimit_kb:
        rc, err = _run_child(argv, case.ulimit_kb)
    else:
        if case.fault is not None:
            fault = FAULTS[case.fault] if isinstance(case.fault, str) else case.fault
            monkeypatch.setattr(atomic, "os", fault())
        rc = main(argv)
        monkeypatch.setattr(atomic, "os", os)
        err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err, err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    if case.error is None:
        assert rc == 0 and errors == [], err
        case.check(tmp_path)
        return
    assert rc == 2, err
    assert len(errors) == 1, err
    for part in case.error:
        assert part.format(tmp=tmp_path) in errors[0], errors[0]
    for p, data in before.items():  # what was there is untouched
        assert p.read_bytes() == data, p
    for folder in {p.parent for p in tmp_path.rglob("*")} | {tmp_path}:
        assert temps(folder) == [], folder


def test_the_battery_is_big_enough():
    assert len(CASES) >= 20


def test_stdout_closed_early_is_not_an_internal_error(tmp_path):
    """`litsphere bake ... | head -1`: the reader goes; the bake stops quietly, no traceback."""
    project = make_project(tmp_path, [f"s{i}" for i in range(300)])
    code = f"import sys; from litsphere.cli import main; sys.exit(main(['bake', {str(project)!r}]))"
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    child.stdout.readline()
    child.stdout.close()  # like `head -1` exiting
    err = child.stderr.read().decode()
    assert child.wait(timeout=120) == 1
    assert "error" not in err and "Traceback" not in err and "Exception" not in err, err
