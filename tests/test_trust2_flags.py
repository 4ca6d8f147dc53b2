"""Issue 22 class 4 (flags), 5 (streams and locales) and 6 (no OpenGL): every refused flag value
is one ``error:`` line naming the flag (exit 2, no usage block), a value that looks like a negative
number is a value, any stream or encoding keeps the exit status, no EGL is exit 2."""

from __future__ import annotations

import io
import sys

import pytest
from trust2_helpers import assert_one_error, disk_png, run_cli, tiny_project

from litsphere.cli import main

CAPTURE_BAD = [
    ("--rings", "1e9"), ("--rings", "x"), ("--rings", "1.5"), ("--rings", ""), ("--rings", "0x10"),
    ("--rings", "١٠"), ("--sectors", "1e9"), ("--sectors", "-0x10"), ("--sectors", "inf"),
    ("--resolution", "1e3"), ("--resolution", "nan"), ("--resolution", "512.0"),
]
BAKE_BAD = [
    ("--bits", "7"), ("--bits", "16.0"), ("--bits", "x"), ("--bits", "-8"), ("--bits", "0"),
    ("--supersample", "1e2"), ("--supersample", "2.5"), ("--resolution", "1e3"),
    ("--resolution", "8192.5"), ("--resolution", "9" * 400 + ".0"),
]
RENDER_BAD = [
    ("--yaw", "9" * 5000), ("--frame-ms", "9" * 400), ("--msaa", "4_0"),
    ("--turntable", "1e6"), ("--turntable", "2.5"), ("--msaa", "x"), ("--msaa", "4.0"),
    ("--yaw", "abc"), ("--pitch", "1,5"), ("--frame-ms", "1e3"), ("--lookup", "bogus"),
    ("--fov", "thirty"),
]


@pytest.mark.parametrize("flag,value", CAPTURE_BAD)
def test_capture_flag_refused_in_one_line(tmp_path, capsys, flag, value):
    rc = main(["capture", str(tmp_path / "a.png"), "-o", str(tmp_path / "p.json"), flag, value])
    assert_one_error(rc, capsys.readouterr().err, flag)


@pytest.mark.parametrize("flag,value", BAKE_BAD)
def test_bake_flag_refused_in_one_line(tmp_path, capsys, flag, value):
    rc = main(["bake", str(tmp_path / "p.json"), flag, value])
    assert_one_error(rc, capsys.readouterr().err, flag)


@pytest.mark.parametrize("flag,value", RENDER_BAD)
def test_render_flag_refused_in_one_line(tmp_path, capsys, flag, value):
    rc = main(["render", str(tmp_path / "m.obj"), "-o", str(tmp_path / "r.png"), flag, value])
    assert_one_error(rc, capsys.readouterr().err, flag)


@pytest.mark.parametrize("argv,word", [
    (["capture", "a.png"], "-o"),                      # a required flag missing
    (["capture", "a.png", "-o", "p.json", "--bogus"], "--bogus"),
    (["capture", "a.png", "-o", "p.json", "--matcap", "--circle", "1,1,1"], "--circle"),
    (["capture", "a.png", "-o", "p.json", "--rings"], "--rings"),  # a value missing
    (["bake"], "project"),
    (["bake", "p.json", "--sphere"], "--sphere"),
    (["render", "m.obj", "-o"], "-o"),
    (["render", "m.obj", "-o", "r.png", "--size"], "--size"),
    (["nosuchcommand"], "nosuchcommand"),
    (["--nosuchflag"], "--nosuchflag"),
])
def test_argument_errors_are_one_line(tmp_path, capsys, monkeypatch, argv, word):
    monkeypatch.chdir(tmp_path)
    assert_one_error(main(argv), capsys.readouterr().err, word)


@pytest.mark.parametrize("fov", ["1e-300", "-1e-300", "5e-324", "0", "0.001", "180", "179.5",
                                 "1e300", "inf", "-inf", "nan", "-30"])
def test_render_fov_out_of_range(tmp_path, capsys, fov):
    rc = main(["render", str(tmp_path / "m.obj"), "-o", str(tmp_path / "r.png"), "--fov", fov])
    assert_one_error(rc, capsys.readouterr().err, "--fov")


@pytest.mark.parametrize("size", ["-5x5", "-0x0", "-1x-1", "5x-5", "0x5", "1e3x1e3", "8193x1",
                                  "9" * 5000 + "x5", "5x" + "9" * 399, "٥x٥", "5_0x50"])
def test_render_size_refused_by_our_check(tmp_path, capsys, size):
    rc = main(["render", str(tmp_path / "m.obj"), "-o", str(tmp_path / "r.png"), "--size", size])
    assert_one_error(rc, capsys.readouterr().err, "--size")


@pytest.mark.parametrize("argv,flag", [
    (["--size", "x"], "--size"), (["--size", "199x150"], "--size"), (["--size", "16385x900"], "--size"),
    (["--size", "٢٠٠x٢٠٠"], "--size"), (["--size", "2_000x900"], "--size"),
    (["--size", "9" * 5000 + "x900"], "--size"), (["--frames", "0"], "--frames"),
    (["--frames", "100001"], "--frames"), (["--frames", "1e3"], "--frames"),
    (["--frames", "9" * 19], "--frames"),
])
def test_edit_flags_refused_before_a_window(capsys, argv, flag):
    assert_one_error(main(["edit", *argv]), capsys.readouterr().err, flag)


@pytest.mark.parametrize("circle", ["-10,20,30", "-1e1,5,5", "-.5,3,3", "-10,20,30,20,0",
                                    "-20,-20,5"])
def test_negative_circle_without_equals_is_a_value(tmp_path, capsys, circle):
    art = disk_png(tmp_path / "a.png")
    rc = main(["capture", str(art), "-o", str(tmp_path / "p.json"), "--circle", circle])
    line = assert_one_error(rc, capsys.readouterr().err, "a.png")
    assert "circle" in line and "expected one argument" not in line


def test_negative_zero_circle_is_taken_with_a_warning(tmp_path, capsys):
    art = disk_png(tmp_path / "a.png")
    rc = main(["capture", str(art), "-o", str(tmp_path / "p.json"), "--circle", "-0,16,10",
               "--rings", "2", "--sectors", "6"])
    out = capsys.readouterr().out
    assert rc == 0 and "reaches outside" in out and (tmp_path / "p.json").is_file()


@pytest.mark.parametrize("yaw", ["-30", "-1e2", "-.5", "-0"])
def test_negative_angle_values_reach_the_command(tmp_path, capsys, yaw):
    rc = main(["render", str(tmp_path / "none.obj"), "-o", str(tmp_path / "r.png"), "--yaw", yaw])
    assert_one_error(rc, capsys.readouterr().err, "none.obj")  # past parsing: the missing mesh


# -- streams (class 5) ----------------------------------------------------------------------------
TEXTS = ["Äpfel", "→ arrow", "emoji 😀", "bidi \u202e x", "surrogate \udcc3", "日本語", "ß" * 3]


@pytest.mark.parametrize("encoding", ["ascii", "latin-1", "cp1252"])
@pytest.mark.parametrize("text", TEXTS)
def test_guarded_stream_escapes_what_it_cannot_encode(encoding, text):
    from litsphere.cli import streams

    raw = io.TextIOWrapper(io.BytesIO(), encoding=encoding, errors="strict")
    g = streams.Guarded(raw, pipe_raises=True)
    assert g.write(text + "\n") == len(text) + 1
    g.flush()
    out = raw.buffer.getvalue().decode(encoding)
    assert g.failure is None and out.endswith("\n")
    assert all(c in out for c in text if c.isascii())


class _Full(io.StringIO):
    def __init__(self, exc):
        super().__init__()
        self.exc = exc

    def write(self, text):
        raise self.exc


@pytest.mark.parametrize("errno_,words", [(28, "no space"), (5, "input/output"), (13, "permission")])
def test_guarded_stream_remembers_a_failed_write(errno_, words):
    from litsphere.cli import streams

    g = streams.Guarded(_Full(OSError(errno_, "x")), pipe_raises=True)
    g.write("hello\n")
    g.write("again\n")
    assert g.failure.errno == errno_ and words in streams.problem(g.failure)


def test_guarded_stdout_still_raises_a_closed_pipe():
    from litsphere.cli import streams

    g = streams.Guarded(_Full(BrokenPipeError(32, "pipe")), pipe_raises=True)
    with pytest.raises(BrokenPipeError):
        g.write("x")
    quiet = streams.Guarded(_Full(BrokenPipeError(32, "pipe")), pipe_raises=False)
    quiet.write("x")
    assert quiet.failure is not None


def test_guard_restores_the_streams_and_reports_stdout(monkeypatch):
    from litsphere.cli import streams

    err = io.StringIO()
    monkeypatch.setattr(sys, "stdout", _Full(OSError(28, "full")))
    monkeypatch.setattr(sys, "stderr", err)
    guard = streams.install()
    print("result")
    assert guard.finish(0) == 2 and sys.stderr is err
    assert err.getvalue().startswith("error: standard output: cannot write: no space")
    guard = streams.install()
    print("result")
    assert guard.finish(2) == 2  # an error already said keeps its status


NAMES = ["Äpfel", "日本", "naïve→", "x\u200by"]
LOCALES = [{"PYTHONIOENCODING": "ascii"}, {"LC_ALL": "C", "PYTHONUTF8": "0", "PYTHONIOENCODING": ""},
           {"PYTHONIOENCODING": "latin-1"}]


@pytest.mark.parametrize("env", LOCALES, ids=["ascii", "C-locale", "latin-1"])
@pytest.mark.parametrize("name", NAMES)
def test_bake_non_ascii_names_in_any_locale(tmp_path, env, name):
    project = tiny_project(tmp_path, (name,))
    r = run_cli(["bake", project, "-o", tmp_path / "out.png"], env=env)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out.png").is_file()
    assert b"Error" not in r.stderr and r.stdout.decode("ascii", "replace").strip()


@pytest.mark.parametrize("env", LOCALES, ids=["ascii", "C-locale", "latin-1"])
def test_error_naming_a_non_ascii_file_in_any_locale(tmp_path, env):
    r = run_cli(["bake", tmp_path / "Ünïcødé→.json"], env=env)
    assert_one_error(r.returncode, r.stderr, "not found")


def test_stdout_on_dev_full_is_an_error_line(tmp_path):
    project = tiny_project(tmp_path)
    with open("/dev/full", "w") as full:
        r = run_cli(["bake", project, "-o", tmp_path / "o.png"], stdout=full)
    assert_one_error(r.returncode, r.stderr, "standard output", "no space")
    assert (tmp_path / "o.png").is_file()  # the work was done; the status says what failed


@pytest.mark.parametrize("argv,status", [
    (["bake", "missing.json"], 2), (["capture", "a.png"], 2), (["render", "x.obj", "-o", "r.png"], 2),
    (["bake", "p.json", "-o", "o.png"], 0),
])
def test_stderr_on_dev_full_keeps_the_status(tmp_path, argv, status):
    tiny_project(tmp_path)
    with open("/dev/full", "w") as full:
        r = run_cli(argv, cwd=tmp_path, stderr=full)
    assert r.returncode == status


def test_both_streams_on_dev_full(tmp_path):
    with open("/dev/full", "w") as full:
        r = run_cli(["bake", "missing.json"], cwd=tmp_path, stdout=full, stderr=full)
    assert r.returncode == 2


# -- no OpenGL (class 6) --------------------------------------------------------------------------
def _mesh(folder):
    obj = folder / "t.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    disk_png(folder / "s.png", 16)
    return obj


@pytest.mark.parametrize("exc", [Exception("requested device index 0, but found 0 devices"),
                                 OSError("libEGL.so.1: cannot open shared object file"),
                                 RuntimeError("eglCreateContext failed (0x3009)"),
                                 ImportError("no moderngl")])
def test_render_without_egl_is_exit_2(tmp_path, capsys, monkeypatch, exc):
    import moderngl

    def fail(*a, **k):
        raise exc

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    obj = _mesh(tmp_path)
    rc = main(["render", str(obj), "--sphere", str(tmp_path / "s.png"), "-o", str(tmp_path / "r.png")])
    line = assert_one_error(rc, capsys.readouterr().err, "OpenGL")
    assert "LitsphereError" not in line and not (tmp_path / "r.png").exists()


@pytest.mark.parametrize("env", [{"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/vendor.json"},
                                 {"MESA_GL_VERSION_OVERRIDE": "2.1"},
                                 {"EGL_PLATFORM": "nonexistent"},
                                 {"MESA_LOADER_DRIVER_OVERRIDE": "nonexistent"}],
                         ids=["no-vendor-file", "gl-2.1", "bad-platform", "no-driver"])
def test_render_with_a_broken_egl_environment(tmp_path, env):
    obj = _mesh(tmp_path)
    r = run_cli(["render", obj, "--sphere", tmp_path / "s.png", "-o", tmp_path / "r.png"], env=env)
    assert r.returncode in (0, 2), r.stderr  # whatever this machine's EGL makes of it: never 1
    if r.returncode == 2:
        assert_one_error(r.returncode, r.stderr, "OpenGL")
    else:
        assert (tmp_path / "r.png").is_file()
