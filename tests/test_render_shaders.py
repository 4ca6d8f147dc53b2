"""Shader preprocessing (no GPU): stage blocks, defines + #line, #include, conditionals, errors."""

from __future__ import annotations

import re
from importlib import resources

import pytest

from litsphere.render.shaders import MAX_INCLUDE_DEPTH, ShaderError, build_program, preprocess

PROG = """#version 330 core
// line 2
#if defined(VERTEX_SHADER)
in vec3 pos;   // line 4
void main() { gl_Position = vec4(pos, 1.0); }
#endif
#if defined(FRAGMENT_SHADER)
out vec4 colour;
#ifdef RED
void main() { colour = vec4(1.0, 0.0, 0.0, 1.0); }  // line 10
#elif defined(GREEN) && !defined(DIM)
void main() { colour = vec4(0.0, 1.0, 0.0, 1.0); }  // line 12
#else
void main() { colour = vec4(LEVEL); }  // line 14
#endif
#endif
"""


def loader_of(files: dict[str, str]):
    def load(name: str) -> str:
        if name not in files:
            raise ShaderError(name, "not found")
        return files[name]

    return load


def body_lines(src: str) -> list[str]:
    """Output lines after the '#line 2 0' directive, which must map 1:1 to file lines 2..."""
    lines = src.splitlines()
    k = lines.index("#line 2 0")
    return lines[k + 1 :]


def test_version_first_then_defines_then_line():
    src = preprocess("p.glsl", "VERTEX_SHADER", {"RED": True, "LEVEL": 3}, loader_of({"p.glsl": PROG}))
    lines = src.splitlines()
    assert lines[0] == "#version 330 core"
    assert lines[1:4] == ["#define VERTEX_SHADER", "#define RED", "#define LEVEL 3"]
    assert lines[4] == "#line 2 0"


def test_line_numbers_are_the_files_own():
    src = preprocess("p.glsl", "FRAGMENT_SHADER", {"RED": True}, loader_of({"p.glsl": PROG}))
    body = body_lines(src)
    file_lines = PROG.splitlines()
    for k, line in enumerate(body, start=2):
        if line:  # kept lines are verbatim at their own line number
            assert line == file_lines[k - 1]
    assert len(body) == len(file_lines) - 1


def test_stage_blocks_and_branches_are_selected():
    load = loader_of({"p.glsl": PROG})
    vs = preprocess("p.glsl", "VERTEX_SHADER", {}, load)
    assert "gl_Position" in vs and "colour" not in vs
    red = preprocess("p.glsl", "FRAGMENT_SHADER", {"RED": True}, load)
    assert "vec4(1.0, 0.0, 0.0" in red and "vec4(0.0, 1.0" not in red and "in vec3 pos" not in red
    green = preprocess("p.glsl", "FRAGMENT_SHADER", {"GREEN": True}, load)
    assert "vec4(0.0, 1.0" in green and "vec4(1.0, 0.0" not in green and "LEVEL" not in green
    dim = preprocess("p.glsl", "FRAGMENT_SHADER", {"GREEN": True, "DIM": True, "LEVEL": 2}, load)
    assert "vec4(LEVEL)" in dim and "vec4(0.0, 1.0" not in dim
    assert not re.search(r"^\s*#\s*(if|ifdef|elif|else|endif)", dim, re.M)


def test_numeric_conditions():
    prog = "#version 330\n#if N > 2 && !defined(X)\nbig\n#else\nsmall\n#endif\n"
    load = loader_of({"n.glsl": prog})
    assert "big" in preprocess("n.glsl", "VERTEX_SHADER", {"N": 3}, load)
    assert "small" in preprocess("n.glsl", "VERTEX_SHADER", {"N": 2}, load)
    assert "small" in preprocess("n.glsl", "VERTEX_SHADER", {"N": 5, "X": True}, load)
    assert "small" in preprocess("n.glsl", "VERTEX_SHADER", {}, load)  # undefined is 0, as in C


def test_include_is_inlined_between_line_directives():
    files = {
        "main.glsl": '#version 330\n#include "lib.glsl"\nvoid main() {}\n',
        "lib.glsl": "float twice(float x) { return 2.0 * x; }\n",
    }
    src = preprocess("main.glsl", "VERTEX_SHADER", {}, loader_of(files))
    lines = src.splitlines()
    k = lines.index("float twice(float x) { return 2.0 * x; }")
    assert lines[k - 1] == "#line 1 1"
    assert lines[k + 1] == "#line 3 0" and lines[k + 2] == "void main() {}"


def test_include_depth_limit_stops_cycles():
    files = {"a.glsl": '#version 330\n#include "b.glsl"\n', "b.glsl": '#include "b.glsl"\n'}
    with pytest.raises(ShaderError, match=f"deeper than {MAX_INCLUDE_DEPTH}") as info:
        preprocess("a.glsl", "VERTEX_SHADER", {}, loader_of(files))
    assert info.value.file == "b.glsl"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("#version 330\n#if defined(A)\nx\n", "unterminated"),
        ("#version 330\n#endif\n", "without #if"),
        ("// no version\nvoid main() {}\n", "#version"),
        ("#version 330\n#if A.b\n#endif\n", "unsupported"),
    ],
)
def test_malformed_sources_raise_shader_error_naming_the_file(text, message):
    with pytest.raises(ShaderError, match=message) as info:
        preprocess("bad.glsl", "VERTEX_SHADER", {}, loader_of({"bad.glsl": text}))
    assert info.value.file == "bad.glsl"
    assert str(info.value).startswith("bad.glsl: ")


def test_missing_package_shader_names_the_file():
    with pytest.raises(ShaderError, match="not found") as info:
        preprocess("no_such_program.glsl", "VERTEX_SHADER")
    assert info.value.file == "no_such_program.glsl"


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="stage"):
        preprocess("matcap.glsl", "GEOMETRY")
    with pytest.raises(ValueError, match="identifier"):
        preprocess("matcap.glsl", "VERTEX_SHADER", {"1BAD": True})


def test_shaders_come_from_the_installed_package():
    pkg = resources.files("litsphere.shaders")
    assert pkg.joinpath("matcap.glsl").is_file()
    src = preprocess("matcap.glsl", "FRAGMENT_SHADER", {"ENCODE_SRGB": True})
    assert "vec3 encode_srgb(vec3 linear)" in src  # common.glsl was found through the package too


@pytest.mark.gl
def test_compile_errors_point_at_the_file_line(gl_ctx):
    text = PROG.replace("void main() { colour = vec4(1.0, 0.0, 0.0, 1.0); }", "void main() { colour = oops; }")
    with pytest.raises(ShaderError) as info:
        build_program(gl_ctx, "p.glsl", {"RED": True}, loader_of({"p.glsl": text}))
    assert info.value.file == "p.glsl"
    assert re.search(r"\b0:10\(", info.value.log), info.value.log  # line 10 of the file
    assert "oops" in info.value.log
