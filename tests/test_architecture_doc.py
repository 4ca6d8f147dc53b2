"""docs/architecture.md lists the real tree: every module under litsphere/ with its one-line job
and no line for a module that is gone (issue 11)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "architecture.md"
#: One entry of the listing: indentation, a file or folder name, its job (may be empty on
#: folders; a job that runs on continues on deeper-indented lines without a name).
ENTRY = re.compile(r"^(?P<indent> *)(?P<name>[A-Za-z_][A-Za-z0-9_]*(?:\.py|\.c|/))(?:\s+(?P<job>.*))?$")


def listed_modules(text: str) -> dict[str, str]:
    """Path under the repository ('litsphere/core/baking/bake.py') -> its job, from the first fenced
    block of ``text`` whose first line is ``litsphere/``. Two spaces of indent per level."""
    block = re.search(r"```\n(litsphere/\n.*?)```", text, re.S)
    assert block, f"{DOC.name}: no ``` block starting with 'litsphere/'"
    out: dict[str, str] = {}
    folders: list[str] = []
    for line in block.group(1).splitlines():
        m = ENTRY.match(line)
        if not m or len(m["indent"]) % 2 or len(m["indent"]) // 2 > len(folders):
            continue  # a job's continuation line
        depth = len(m["indent"]) // 2
        folders = folders[:depth]
        if m["name"].endswith("/"):
            folders.append(m["name"].rstrip("/"))
        elif folders and folders[0] == "litsphere":
            out["/".join([*folders, m["name"]])] = (m["job"] or "").strip()
    return out


def tree_modules(root: Path = REPO) -> set[str]:
    """Every .py and .c file under litsphere/, but a package's __init__.py that only holds a
    docstring (the package's folder line describes it)."""
    found = set()
    for path in (root / "litsphere").rglob("*"):
        if path.suffix not in (".py", ".c") or "__pycache__" in path.parts:
            continue
        if path.name == "__init__.py" and path.parent != root / "litsphere":
            body = ast.parse(path.read_text(encoding="utf-8")).body
            if all(isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant) for n in body):
                continue
        found.add(path.relative_to(root).as_posix())
    return found


def test_the_listing_names_every_module_and_nothing_else():
    listed = listed_modules(DOC.read_text(encoding="utf-8"))
    tree = tree_modules()
    missing = sorted(tree - set(listed))
    gone = sorted(set(listed) - tree)
    problems = [f"{m}: exists but has no line in docs/architecture.md (add '<name>  <its job>' "
                f"under {Path(m).parent.as_posix()}/)" for m in missing]
    problems += [f"{m}: docs/architecture.md lists it but there is no such file" for m in gone]
    assert not problems, "\n".join(problems)


def test_every_listed_module_has_a_job():
    listed = listed_modules(DOC.read_text(encoding="utf-8"))
    empty = sorted(m for m, job in listed.items() if len(job) < 8)
    assert not empty, f"docs/architecture.md: no one-line job for {', '.join(empty)}"


def test_the_parser_reads_nesting_and_continuations():
    text = ("```\nlitsphere/\n  a.py         first\n  sub/         a package\n"
            "    b.py       second, which\n               runs on.py\n    c.py       third\n"
            "  d.py         fourth\nshaders/     not ours\n  x.py       no\n```\n")
    assert listed_modules(text) == {"litsphere/a.py": "first", "litsphere/sub/b.py": "second, which",
                                    "litsphere/sub/c.py": "third", "litsphere/d.py": "fourth"}


def test_the_tree_skips_docstring_only_packages(tmp_path):
    for rel, text in (("litsphere/__init__.py", '"""top"""\n'), ("litsphere/p/__init__.py", '"""doc"""\n'),
                      ("litsphere/q/__init__.py", "X = 1\n"), ("litsphere/p/m.py", ""),
                      ("litsphere/p/k.c", ""), ("litsphere/p/data.json", "")):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert tree_modules(tmp_path) == {"litsphere/__init__.py", "litsphere/q/__init__.py",
                                      "litsphere/p/m.py", "litsphere/p/k.c"}
