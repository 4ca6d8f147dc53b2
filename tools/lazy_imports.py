"""Imports of litsphere's own modules inside functions, and the reason each gives (issue 11).

    .venv/bin/python tools/lazy_imports.py            # every one, with its reason; exit 1 if one lacks it
    .venv/bin/python tools/lazy_imports.py --missing  # only those without a reason

The rule (docs/architecture.md, "Rules every module follows"): imports sit at the top of their
module; one of litsphere's own modules (``litsphere...`` or a relative import) may be imported
inside a function only with a comment on that statement's line(s), ``# lazy: <measured reason>``
(``tools/bench_startup.py --lazy`` measures what each would cost at the top).
``tests/test_lazy_imports.py`` enforces it over ``litsphere/``.
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "litsphere"
#: ``# lazy: <reason>``; the reason must say something (at least a few words' worth).
LAZY = re.compile(r"#\s*lazy:\s*(?P<reason>\S.{8,})$")


@dataclass(frozen=True)
class FunctionImport:
    """One import statement of a litsphere module inside a function body."""

    path: Path  # the file, absolute
    line: int  # 1-based line of the statement
    function: str  # the innermost enclosing function's name
    modules: tuple[str, ...]  # the modules it imports from, absolute ("litsphere.core.baking.bake")
    statement: str  # the statement on one line, e.g. "from litsphere.core.native import kernels"
    reason: str | None  # the text after "# lazy:", None when there is none

    def where(self, root: Path = REPO) -> str:
        return f"{self.path.relative_to(root)}:{self.line}"


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _own_modules(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> tuple[str, ...]:
    """The litsphere modules ``node`` imports (absolute names), () when it imports none."""
    if isinstance(node, ast.Import):
        return tuple(a.name for a in node.names if a.name.split(".")[0] == "litsphere")
    if node.level:  # relative: resolve against the module's package
        package = module.split(".") if is_package else module.split(".")[:-1]
        base = package[: len(package) - (node.level - 1)]
        return (".".join([*base, *([node.module] if node.module else [])]),)
    if node.module and node.module.split(".")[0] == "litsphere":
        return (node.module,)
    return ()


def file_imports(path: Path, root: Path = REPO) -> list[FunctionImport]:
    """The imports of litsphere modules inside functions of one file, by line."""
    source = path.read_text(encoding="utf-8")
    lines = source.splitlines()
    module = _module_name(path, root)
    by_line: dict[int, tuple[str, ast.Import | ast.ImportFrom]] = {}
    for func in ast.walk(ast.parse(source, filename=str(path))):
        if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(func):  # outer functions first: the innermost name wins
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    by_line[node.lineno] = (func.name, node)
    found = []
    for line, (function, node) in sorted(by_line.items()):
        mods = _own_modules(node, module, path.name == "__init__.py")
        if mods:
            text = lines[line - 1 : node.end_lineno or line]
            hits = [m for m in (LAZY.search(t) for t in text) if m]
            found.append(FunctionImport(path, line, function, mods, ast.unparse(node),
                                        hits[0]["reason"].strip() if hits else None))
    return found


def function_imports(root: Path = REPO, package: Path = PACKAGE) -> list[FunctionImport]:
    """Every import of a litsphere module inside a function under ``package``, file by file."""
    return [f for path in sorted(package.rglob("*.py")) for f in file_imports(path, root)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missing", action="store_true", help="list only imports without a reason")
    args = ap.parse_args()
    found = function_imports()
    missing = [f for f in found if f.reason is None]
    for f in missing if args.missing else found:
        why = f.reason or "MISSING '# lazy: <measured reason>'"
        print(f"{f.where()}: {f.statement} (in {f.function}): {why}")
    print(f"{len(found)} function-level imports of litsphere modules, {len(missing)} without a "
          "reason", file=sys.stderr)
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
