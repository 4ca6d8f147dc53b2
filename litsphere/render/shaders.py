"""GLSL source loading and preprocessing: stage blocks, injected defines with #line, #include, ShaderError.

A program lives in one file under ``shaders/`` (shipped as the package ``litsphere.shaders``) with
``#if defined(VERTEX_SHADER)`` / ``#if defined(FRAGMENT_SHADER)`` blocks. :func:`preprocess`
produces the source of one stage:

- the ``#version`` line stays first; the stage define and the feature defines follow it, then
  ``#line 2`` so the compiler's line numbers are the file's own;
- ``#include "name.glsl"`` is replaced by that file (depth limited, ``#line`` before and after);
- conditionals (``#if``/``#ifdef``/``#ifndef``/``#elif``/``#else``/``#endif``) are evaluated here
  (``#if`` expressions by ``render.shader_expr``'s small parser, never ``eval``),
  and the lines of inactive branches become empty lines (numbering is kept). So the generated
  source holds *only* the code of the features asked for, which tests can check without a GPU.

Nothing here needs a GL context except :func:`build_program`.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from importlib import resources

from litsphere.errors import LitsphereError
from litsphere.render.shader_expr import ExpressionError, evaluate

#: Deepest chain of nested ``#include`` allowed before we assume a cycle.
MAX_INCLUDE_DEPTH = 8

STAGES = ("VERTEX_SHADER", "FRAGMENT_SHADER")

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_DIRECTIVE = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif|else|endif)\b(.*)$")
_VERSION = re.compile(r"^\s*#\s*version\b")


class ShaderError(LitsphereError):
    """A shader failed to preprocess or compile.

    Attributes
    ----------
    file : str
        The program file (``matcap.glsl``), or the included file the problem was found in.
    log : str
        The preprocessor's message or the GL compiler's log.
    """

    def __init__(self, file: str, log: str):
        self.file = file
        self.log = log
        super().__init__(f"{file}: {log.strip()}")


def read_shader(name: str) -> str:
    """The text of ``shaders/<name>`` from the installed package ``litsphere.shaders``."""
    path = resources.files("litsphere.shaders").joinpath(name)
    try:
        return path.read_text(encoding="utf-8")
    except (FileNotFoundError, OSError) as exc:
        raise ShaderError(name, f"shader file not found in litsphere.shaders ({exc})") from exc


def _eval_condition(expr: str, defines: Mapping[str, str], file: str, lineno: int) -> bool:
    """Evaluate a preprocessor condition (``render.shader_expr``: no ``eval``)."""
    try:
        return evaluate(expr, defines)
    except ExpressionError as exc:
        what = "unsupported" if exc.unsupported else "bad"
        raise ShaderError(file, f"line {lineno}: {what} #if expression {expr.strip()[:80]!r}: {exc}") from None


def _expand(
    file: str,
    defines: Mapping[str, str],
    loader: Callable[[str], str],
    depth: int,
    files: list[str],
) -> list[str]:
    """Lines of ``file`` with includes inlined and inactive branches blanked."""
    if depth > MAX_INCLUDE_DEPTH:
        raise ShaderError(file, f"#include nested deeper than {MAX_INCLUDE_DEPTH} (a cycle?)")
    if file not in files:
        files.append(file)
    source_number = files.index(file)
    out: list[str] = []
    # Stack of (this branch active, some branch already taken, parent active).
    stack: list[tuple[bool, bool, bool]] = []
    active = True
    for lineno, line in enumerate(loader(file).splitlines(), start=1):
        m = _DIRECTIVE.match(line)
        if m:
            kind, rest = m.group(1), m.group(2).split("//")[0]
            if kind in ("if", "ifdef", "ifndef"):
                if kind == "if":
                    cond = _eval_condition(rest, defines, file, lineno) if active else False
                else:
                    name = rest.strip()
                    cond = (name in defines) == (kind == "ifdef")
                stack.append((active and cond, active and cond, active))
            elif not stack:
                raise ShaderError(file, f"line {lineno}: #{kind} without #if")
            elif kind == "elif":
                _, taken, parent = stack[-1]
                cond = (not taken) and parent and _eval_condition(rest, defines, file, lineno)
                stack[-1] = (cond, taken or cond, parent)
            elif kind == "else":
                _, taken, parent = stack[-1]
                stack[-1] = (parent and not taken, True, parent)
            else:  # endif
                stack.pop()
            active = stack[-1][0] if stack else True
            out.append("")
            continue
        if not active:
            out.append("")
            continue
        inc = _INCLUDE.match(line)
        if inc:
            name = inc.group(1)
            body = _expand(name, defines, loader, depth + 1, files)
            out.append(f"#line 1 {files.index(name)}")
            out.extend(body)
            out.append(f"#line {lineno + 1} {source_number}")
            continue
        out.append(line)
    if stack:
        raise ShaderError(file, "unterminated #if at end of file")
    return out


def preprocess(
    file: str,
    stage: str,
    defines: Mapping[str, object] | None = None,
    loader: Callable[[str], str] = read_shader,
) -> str:
    """The GLSL source of one stage of the program in ``file``.

    Parameters
    ----------
    file : str
        Program file name inside ``litsphere.shaders`` (e.g. ``"matcap.glsl"``).
    stage : str
        ``"VERTEX_SHADER"`` or ``"FRAGMENT_SHADER"``; defined for that stage.
    defines : mapping name -> value
        Feature defines; a value of ``True`` or ``""`` gives a bare ``#define NAME``.
    loader : callable name -> text
        Where files come from (tests pass a dict's ``__getitem__``).

    Returns
    -------
    str
        ``#version`` first, then the defines, then ``#line 2 0`` and the file's lines (inactive
        branches blanked, includes inlined between ``#line`` directives).
    """
    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    table: dict[str, str] = {stage: ""}
    for key, value in (defines or {}).items():
        if not re.fullmatch(r"[A-Za-z_]\w*", key):
            raise ValueError(f"define name {key!r} is not an identifier")
        table[key] = "" if value is True or value == "" else str(value)
    text, _ = preprocess_with_files(file, stage, table, loader)
    return text


def preprocess_with_files(
    file: str, stage: str, table: Mapping[str, str], loader: Callable[[str], str] = read_shader
) -> tuple[str, list[str]]:
    """:func:`preprocess` on a ready define table, also returning the files by source number."""
    files: list[str] = []
    lines = _expand(file, table, loader, 0, files)
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None or not _VERSION.match(lines[first]):
        raise ShaderError(file, "the first line must be #version")
    header = [f"#define {k} {v}".rstrip() for k, v in table.items()]
    body = lines[first + 1 :]
    text = "\n".join([*lines[: first + 1], *header, f"#line {first + 2} 0", *body]) + "\n"
    return text, files


_PROGRAMS: dict[tuple[int, str, tuple[tuple[str, str], ...]], object] = {}


def build_program(
    ctx,
    file: str,
    defines: Mapping[str, object] | None = None,
    loader: Callable[[str], str] | None = None,
):
    """Compile (once per context, file and defines) the program in ``file``.

    ``loader`` replaces the package's files (tests); such programs are not cached.
    Raises :class:`ShaderError` with the file name and the compiler log on failure.
    """
    key_defs = tuple(sorted((k, str(v)) for k, v in (defines or {}).items()))
    key = (id(ctx), file, key_defs)
    program = _PROGRAMS.get(key) if loader is None else None
    if program is not None and getattr(program, "ctx", None) is ctx:
        return program
    load = read_shader if loader is None else loader
    vs = preprocess(file, "VERTEX_SHADER", defines, load)
    fs = preprocess(file, "FRAGMENT_SHADER", defines, load)
    try:
        ctx.__enter__()  # compile in this context, whichever was current (see with_current_context)
        program = ctx.program(vertex_shader=vs, fragment_shader=fs)
    except Exception as exc:  # moderngl raises a plain Error with the log
        _, files = preprocess_with_files(file, "VERTEX_SHADER", {"VERTEX_SHADER": ""}, load)
        where = ", ".join(f"{i}={name}" for i, name in enumerate(files))
        raise ShaderError(file, f"{exc}\n(line numbers are the file's own; source strings {where})") from exc
    if loader is None:
        _PROGRAMS[key] = program
    return program
