"""``#if`` expressions (render/shader_expr.py, used by render/shaders.py): evaluated by a small
parser with C's meaning, never by ``eval``; hostile expressions are a ShaderError naming the
file, never a hang, a huge number or a RecursionError."""

from __future__ import annotations

import pytest

from litsphere.render import shaders
from litsphere.render.shader_expr import MAX_EXPRESSION, ExpressionError, evaluate
from litsphere.render.shaders import ShaderError, preprocess


def branch(condition: str, defines: dict | None = None) -> str:
    """'yes' or 'no': which branch of ``#if condition`` the preprocessor keeps."""
    prog = f"#version 330\n#if {condition}\nyes\n#else\nno\n#endif\n"
    src = preprocess("t.glsl", "VERTEX_SHADER", defines or {}, {"t.glsl": prog}.__getitem__)
    kept = {line for line in src.splitlines() if line in ("yes", "no")}
    assert len(kept) == 1, src
    return kept.pop()


@pytest.mark.parametrize(
    ("condition", "defines", "want"),
    [
        ("defined(A)", {"A": True}, "yes"),
        ("defined A", {}, "no"),
        ("defined ( A ) && !defined(B)", {"A": True}, "yes"),
        ("!defined(A) || defined(B)", {"A": True, "B": True}, "yes"),
        ("N > 2 && N <= 4", {"N": 4}, "yes"),
        ("N == 3 || N != 3 && 0", {"N": 2}, "no"),  # && binds tighter than ||
        ("(N == 3 || N != 3) && 0", {"N": 2}, "no"),
        ("N == 3 || (N != 3 && 1)", {"N": 2}, "yes"),
        ("1 + 2 * 3 == 7", {}, "yes"),
        ("(1 + 2) * 3 == 9", {}, "yes"),
        ("-N + 5 == 2", {"N": 3}, "yes"),
        ("- - 1", {}, "yes"),
        ("!!N", {"N": 7}, "yes"),
        ("!N == 0", {"N": 7}, "yes"),  # (!N) == 0, unary first
        ("UNDEFINED_NAME", {}, "no"),  # an undefined name is 0, as in C
        ("N", {"N": "-1"}, "yes"),
        ("3 > 2 > 1", {}, "no"),  # C: (3 > 2) > 1 is 1 > 1; Python's chain said yes
        ("1 < 2 == 1", {}, "yes"),
        ("True", {}, "no"),  # a name like any other (undefined: 0); eval read it as Python's True
        ("0 // a comment", {}, "no"),
        ("(" * 1000 + "1" + ")" * 1000, {}, "yes"),  # deep nesting: no recursion (eval: 200 levels)
    ],
)
def test_conditions_mean_what_c_means(condition, defines, want):
    assert branch(condition, defines) == want


@pytest.mark.parametrize(
    ("condition", "defines", "message"),
    [
        ("2 ** 64", {}, "bad"),  # eval computed it
        ("9 ** 9 ** 9", {}, "bad"),  # eval would compute it for ever
        ("N * N * N * N", {"N": "99999999999"}, "64-bit"),
        ("1" * 40, {}, "digits"),
        ("__import__('os')", {}, "unsupported"),
        ("A.b", {}, "unsupported"),
        ("1 if 1 else 0", {}, "bad"),
        ("lambda: 1", {}, "unsupported"),
        ("'1'", {}, "unsupported"),
        ("1 +", {}, "bad"),
        ("()", {}, "bad"),
        ("1 2", {}, "bad"),
        ("(1", {}, "bad"),
        ("1)", {}, "bad"),
        ("", {}, "bad"),
        ("&& 1", {}, "bad"),
        ("1 & 2", {}, "unsupported"),
        ("1 / 0", {}, "unsupported"),
        ("N", {"N": "1.5"}, "not an integer"),
        ("N", {"N": "x"}, "not an integer"),
        ("defined(", {}, "unsupported"),
        ("(" * 100_000 + "1" + ")" * 100_000, {}, "longer than"),
        ("!" * 3000 + "(", {}, "bad"),
    ],
)
def test_hostile_conditions_are_a_shader_error_naming_the_file(condition, defines, message):
    with pytest.raises(ShaderError, match=message) as info:
        branch(condition, defines)
    assert info.value.file == "t.glsl" and "line 2" in str(info.value)


def test_evaluate_alone_raises_a_value_error():
    with pytest.raises(ValueError):
        evaluate("1 +", {})
    with pytest.raises(ExpressionError, match="longer"):
        evaluate("1" + " " * MAX_EXPRESSION, {})
    assert evaluate("defined(X) && Y == 2", {"X": "", "Y": "2"})


def test_no_eval_in_the_preprocessor():
    text = open(shaders.__file__, encoding="utf-8").read()
    assert "eval(" not in text.replace("_eval_condition(", "")
