"""The ``#if`` / ``#elif`` expressions of the shader preprocessor (render/shaders.py), evaluated
without ``eval``: a tokenizer and an operator-precedence (shunting-yard) evaluator with explicit
stacks, so no expression, however nested, recurses in Python.

The language is the part of the C preprocessor's that shaders use: ``defined(X)`` and
``defined X``; decimal integers; names (a define's value, which must be an integer; a name that
is not defined is 0, as in C); unary ``!``, ``-``, ``+``; binary ``*``, ``+``, ``-``, ``<``,
``<=``, ``>``, ``>=``, ``==``, ``!=``, ``&&``, ``||`` (C precedence, left to right); parentheses.
Anything else is refused with :class:`ExpressionError`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

#: Longest expression and longest integer literal accepted (an #if line of a shader is short).
MAX_EXPRESSION = 4096
MAX_DIGITS = 18

_TOKEN = re.compile(
    r"\s*(?:(?P<defined>defined\s*\(\s*(?P<dname>[A-Za-z_]\w*)\s*\)|defined\s+(?P<bare>[A-Za-z_]\w*))"
    r"|(?P<int>\d+)|(?P<name>[A-Za-z_]\w*)|(?P<op>&&|\|\||==|!=|<=|>=|[()<>!+\-*]))"
)
#: Binary operators by precedence (higher binds tighter); all left-associative.
_BINARY = {"||": 1, "&&": 2, "==": 3, "!=": 3, "<": 4, "<=": 4, ">": 4, ">=": 4,
           "+": 5, "-": 5, "*": 6}
_UNARY = 7  # the precedence of unary !, - and + (right-associative)


class ExpressionError(ValueError):
    """An ``#if`` expression that is not in the language above; ``unsupported`` tells a
    character or word outside it from a malformed arrangement of valid tokens."""

    def __init__(self, message: str, unsupported: bool = False):
        super().__init__(message)
        self.unsupported = unsupported


def _tokens(expr: str, defines: Mapping[str, str]) -> list[tuple[str, object]]:
    """(kind, value) pairs: ('num', int), ('op', str), ('(', None), (')', None)."""
    out: list[tuple[str, object]] = []
    pos, end = 0, len(expr.rstrip())
    while pos < end:
        m = _TOKEN.match(expr, pos)
        if m is None or m.end() == pos:
            raise ExpressionError(f"unexpected {expr[pos:].strip()[:20]!r}", unsupported=True)
        pos = m.end()
        if m.group("defined"):
            out.append(("num", int((m.group("dname") or m.group("bare")) in defines)))
        elif m.group("int"):
            out.append(("num", _integer(m.group("int"))))
        elif m.group("name"):
            word = m.group("name")
            if word == "defined":
                raise ExpressionError("'defined' without a name", unsupported=True)
            value = str(defines.get(word, "0")).strip()
            if not re.fullmatch(r"[-+]?\d+", value):
                raise ExpressionError(f"{word}={value!r} is not an integer")
            out.append(("num", _integer(value)))
        elif m.group("op") in "()":
            out.append((m.group("op"), None))
        else:
            out.append(("op", m.group("op")))
    return out


def _integer(text: str) -> int:
    if len(text.lstrip("+-")) > MAX_DIGITS:
        raise ExpressionError(f"integer {text[:24]}... has more than {MAX_DIGITS} digits")
    return int(text)


def _apply(op: str, values: list[int]) -> None:
    """Pop the operands of ``op`` (a binary one, or 'u!' 'u-' 'u+') and push its result."""
    if op.startswith("u"):
        if not values:
            raise ExpressionError("an operator lacks its operand")
        v = values.pop()
        values.append(int(not v) if op == "u!" else -v if op == "u-" else v)
        return
    if len(values) < 2:
        raise ExpressionError(f"{op!r} lacks an operand")
    b, a = values.pop(), values.pop()
    result = {
        "||": lambda: int(bool(a) or bool(b)), "&&": lambda: int(bool(a) and bool(b)),
        "==": lambda: int(a == b), "!=": lambda: int(a != b), "<": lambda: int(a < b),
        "<=": lambda: int(a <= b), ">": lambda: int(a > b), ">=": lambda: int(a >= b),
        "+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b,
    }[op]()
    if abs(result) >= 1 << 63:
        raise ExpressionError("a value outside 64-bit integers")
    values.append(result)


def evaluate(expr: str, defines: Mapping[str, str]) -> bool:
    """Whether the ``#if`` expression ``expr`` holds with ``defines`` (name -> value text).

    Raises ExpressionError (a ValueError) for anything outside the language, an empty or
    unbalanced expression, a name whose value is not an integer, or a value beyond 64 bits.
    """
    if len(expr) > MAX_EXPRESSION:
        raise ExpressionError(f"longer than {MAX_EXPRESSION} characters")
    values: list[int] = []
    ops: list[str] = []  # binary operators, 'u!'/'u-'/'u+' and '('
    want_operand = True
    for kind, value in _tokens(expr, defines):
        if want_operand:
            if kind == "num":
                values.append(value)  # type: ignore[arg-type]
                want_operand = False
            elif kind == "(":
                ops.append("(")
            elif kind == "op" and value in ("!", "-", "+"):
                ops.append(f"u{value}")
            else:
                raise ExpressionError(f"expected a value, found {value or kind!r}")
            continue
        if kind == ")":
            while ops and ops[-1] != "(":
                _apply(ops.pop(), values)
            if not ops:
                raise ExpressionError("')' without '('")
            ops.pop()
        elif kind == "op" and value in _BINARY:
            prec = _BINARY[value]  # type: ignore[index]
            while ops and ops[-1] != "(" and _precedence(ops[-1]) >= prec:
                _apply(ops.pop(), values)
            ops.append(value)  # type: ignore[arg-type]
            want_operand = True
        else:
            raise ExpressionError(f"expected an operator, found {value if value else kind!r}")
    if want_operand:
        raise ExpressionError("the expression ends without a value")
    while ops:
        op = ops.pop()
        if op == "(":
            raise ExpressionError("'(' without ')'")
        _apply(op, values)
    if len(values) != 1:
        raise ExpressionError("malformed expression")
    return bool(values[0])


def _precedence(op: str) -> int:
    return _UNARY if op.startswith("u") else _BINARY[op]
