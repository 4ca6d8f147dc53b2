"""Imports of litsphere's own modules sit at the top of their module, or say why not (issue 11).

The rule: an import of a litsphere module (absolute or relative) inside a function carries a
comment ``# lazy: <measured reason>`` on its line (``tools/bench_startup.py --lazy`` measures
what each would cost at the top). ``tools/lazy_imports.py`` lists them; this enforces it.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("lazy_imports", REPO / "tools" / "lazy_imports.py")
lazy_imports = importlib.util.module_from_spec(_spec)
sys.modules["lazy_imports"] = lazy_imports  # dataclasses look their module up
_spec.loader.exec_module(lazy_imports)

def _unexplained(files=None) -> list[str]:
    found = lazy_imports.function_imports(REPO)
    return [f"{f.where()}: `{f.statement}` in {f.function}() has no '# lazy: <reason>'"
            for f in found if f.reason is None
            and (files is None or str(f.path.relative_to(REPO)) in files)]


def test_own_imports_inside_functions_say_why():
    bad = _unexplained()
    assert not bad, "move these to the top of their module, or say why not:\n" + "\n".join(bad)


def _write(tmp_path: Path, rel: str, text: str) -> Path:
    path = tmp_path / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("body", "flagged"),
    [
        ("    from litsphere.core.baking import bake\n", True),
        ("    import litsphere.core.baking.bake\n", True),
        ("    from . import sibling\n", True),
        ("    from ..core.bake import bake_sphere\n", True),
        ("    import numpy\n", False),  # not one of ours
        ("    from litsphere.core.baking import bake  # lazy: scipy, +200 ms to every command\n", False),
        ("    from litsphere.core.baking import bake  # lazy:\n", True),  # a reason must say something
        ("    from litsphere.core import (  # lazy: scipy, +200 ms to all\n        bake,\n    )\n",
         False),
        ("    def inner():\n        from litsphere import errors\n", True),
    ],
)
def test_the_walker_finds_what_the_rule_means(tmp_path, body, flagged):
    path = _write(tmp_path, "litsphere/render/mod.py", "import os\n\n\ndef f():\n" + body)
    found = lazy_imports.file_imports(path, tmp_path)
    assert [f.reason is None for f in found] == ([True] if flagged else [False] * len(found))
    if found:
        assert found[0].path == path and found[0].line >= 5


def test_module_level_and_relative_names(tmp_path):
    text = ("from litsphere.core.baking import bake\n\n\nclass A:\n    def m(self):\n"
            "        from .. import errors\n        from .meshes import load_mesh\n")
    path = _write(tmp_path, "litsphere/render/mod.py", text)
    found = lazy_imports.file_imports(path, tmp_path)  # the top-level import is fine
    assert [(f.line, f.function, f.modules) for f in found] == [
        (6, "m", ("litsphere",)), (7, "m", ("litsphere.render.meshes",))]
    init = _write(tmp_path, "litsphere/render/__init__.py", "def f():\n    from . import meshes\n")
    assert lazy_imports.file_imports(init, tmp_path)[0].modules == ("litsphere.render",)


#: What a command may not load: (argv after `litsphere`, packages it must leave alone). Every
#: command builds the whole parser, so an import moved to the top of a cli/ module shows here.
GL_UI = ("moderngl", "glcontext", "glfw", "imgui_bundle", "matplotlib")
APPLE = REPO / "examples" / "apple"
COMMANDS = {
    "help": (["--help"], ("scipy", "PIL", "trimesh", *GL_UI)),
    "bake": (["bake", str(APPLE / "apple.litsphere.json"), "-o", "{tmp}/a.png"], ("trimesh", *GL_UI)),
    "capture": (["capture", str(APPLE / "apple.png"), "-o", "{tmp}/c.litsphere.json"],
                ("trimesh", *GL_UI)),
    "render --help": (["render", "--help"], ("scipy", *GL_UI)),
}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_a_command_loads_only_what_it_uses(tmp_path, name):
    argv, banned = COMMANDS[name]
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code = ("import sys\nfrom litsphere.cli import main\nrc = main(sys.argv[1:])\n"
            "print('MODULES', *sorted({m.split('.')[0] for m in sys.modules}))\nsys.exit(rc)\n")
    # a cache of its own: a bake choice remembered by another test (a GPU trial) would open GL
    env = {**os.environ, "LITSPHERE_CACHE_DIR": str(tmp_path / "cache")}
    out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    loaded = set(out.stdout.splitlines()[-1].split()[1:])
    assert "numpy" in loaded or name == "help"  # the probe sees what the command loads
    assert not loaded & set(banned), f"`litsphere {' '.join(argv)}` loaded {sorted(loaded & set(banned))}"
