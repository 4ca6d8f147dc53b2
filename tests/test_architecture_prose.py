"""docs/architecture.md's prose names functions, classes and their parameters: each named one
exists in the module it is named with, and each parameter it lists is one of its parameters
(issue 19: the prose had drifted, e.g. ``check_bake_memory(resolution, supersample)``)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "architecture.md"
#: `module.Name` or `module.Name(params...)` inside backticks; a leading dot (a method) is skipped.
REFERENCE = re.compile(r"`(?P<mod>[a-z_][a-z0-9_]*)\.(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
                       r"(?:\((?P<params>[^`]*?)\))?")


def modules() -> dict[str, list[Path]]:
    """Module base name -> its files under litsphere/ (a name can exist in two layers)."""
    found: dict[str, list[Path]] = {}
    for path in (REPO / "litsphere").rglob("*.py"):
        if "__pycache__" not in path.parts:
            found.setdefault(path.stem, []).append(path)
    return found


def top_level(path: Path) -> dict[str, ast.AST]:
    """Every name a module defines or imports at its top level (classes and functions kept)."""
    names: dict[str, ast.AST] = {}
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                for n in ast.walk(t):
                    if isinstance(n, ast.Name):
                        names[n.id] = node
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for a in node.names:
                names[(a.asname or a.name).split(".")[0]] = node
    return names


def parameters(node: ast.AST) -> set[str] | None:
    """A function's parameters, a class's __init__ parameters or dataclass fields; None: unknown."""
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        a = node.args
        return {x.arg for x in [*a.posonlyargs, *a.args, *a.kwonlyargs]} | (
            {a.vararg.arg} if a.vararg else set()) | ({a.kwarg.arg} if a.kwarg else set())
    if isinstance(node, ast.ClassDef):
        fields = {s.target.id for s in node.body
                  if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)}
        for s in node.body:
            if isinstance(s, ast.FunctionDef) and s.name == "__init__":
                fields |= parameters(s) or set()
        return fields or None
    return None


def named_parameters(params: str) -> list[str]:
    """The parameter names a reference lists: 'a, b=1, *, c: int' -> ['a', 'b', 'c']; a list
    that is not plain names (shapes, literals, calls) gives what it can."""
    out = []
    depth = 0
    token = ""
    for ch in params + ",":
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            m = re.match(r"\s*\**([A-Za-z_][A-Za-z0-9_]*)\s*(?:[=:]|$)", token)
            if m and m.group(1) not in ("None", "True", "False"):
                out.append(m.group(1))
            token = ""
        else:
            token += ch
    return out


def problems(text: str) -> list[str]:
    mods = modules()
    out = []
    for m in REFERENCE.finditer(text):
        package = [d for d in (REPO / "litsphere").rglob(m["mod"]) if d.is_dir()]
        if any((d / f"{m['name']}.py").exists() or (d / m["name"]).is_dir() for d in package):
            continue  # `render.bake_choice`: a module of a package
        files = mods.get(m["mod"])
        if not files:
            continue  # not a module of ours (e.g. `numpy.float32`)
        defs = [top_level(f).get(m["name"]) for f in files]
        found = [d for d in defs if d is not None]
        if not found:
            out.append(f"`{m['mod']}.{m['name']}`: no such name in "
                       + ", ".join(f.relative_to(REPO).as_posix() for f in files))
            continue
        if m["params"] is None:
            continue
        for name in named_parameters(m["params"]):
            known = [parameters(d) for d in found]
            if all(k is not None and name not in k for k in known):
                out.append(f"`{m['mod']}.{m['name']}({m['params']})`: it has no parameter "
                           f"{name!r}")
    return out


def test_every_function_the_prose_names_exists_with_the_parameters_it_lists():
    assert problems(DOC.read_text(encoding="utf-8")) == []


def test_the_check_finds_a_missing_function_and_a_wrong_parameter():
    text = ("`limits.check_bake_memory(resolution, supersample)` and `spheremap.no_such_thing` "
            "and `spheremap.texel_normals`")
    found = problems(text)
    assert any("no such name" in p and "no_such_thing" in p for p in found)
    assert any("no parameter 'resolution'" in p for p in found)
    assert not any("texel_normals" in p for p in found)
