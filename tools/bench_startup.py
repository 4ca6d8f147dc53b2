"""Start-up time of the `litsphere` command, this tree against a baseline in the same run (issue 11).

    .venv/bin/python tools/bench_startup.py                  # baseline: git ref main, 7 repeats
    .venv/bin/python tools/bench_startup.py --baseline b9442e3 --repeats 11
    .venv/bin/python tools/bench_startup.py --only help,bake
    .venv/bin/python tools/bench_startup.py --lazy           # what each lazy import saves

Each row is one whole process (``python -c`` that runs ``litsphere.cli.main``, as the console
script does). The baseline is the ref's ``litsphere/`` (with ``shaders/`` and ``examples/demo``
as the packages they ship as) exported by ``git archive`` into a temporary folder and put first
on ``sys.path``; the same interpreter and venv run both. The rows alternate, baseline then tree
then tree then baseline..., repeat after repeat, so both see the same load on a shared machine;
the median and the best wall time are reported with the ratios tree / baseline (on a shared
machine the best is the steadier figure: load only ever adds time). The last column names the heavy
third-party packages the tree's process loaded (one extra run that lists ``sys.modules``): a
subcommand must load only what it uses (``bake`` no GL or UI, ``--help`` nothing heavy).

``--editor`` measures the editor's start on the bundled demo instead (issue 21, item 5): from
the process's start to the first frame that shows every lit sphere (usable: drafts count) and to
the frame where all are at their own resolutions, cold (empty cache and config folders: the
kernels not built, no GPU trial remembered) and warm (the same folders again), for this tree and
the baseline, with a one-shot ``litsphere render`` of the bundled bunny in the same run as the
yardstick (needs a display: run under xvfb-run).

``--lazy`` measures the reason of every function-level import of a litsphere module
(``tools/lazy_imports.py``): in a fresh process, what its module has loaded when imported (for
``litsphere/cli/*`` the whole parser, which every subcommand builds; for ``litsphere/__init__``
``import litsphere``), then the ms the import statement itself takes there, median of the
repeats, and the third-party packages it adds: what it would cost at the top of its module.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

from lazy_imports import function_imports  # tools/ is on the path of a script run from it

REPO = Path(__file__).resolve().parents[1]
#: Third-party packages worth naming when a process loads them (import cost on this machine).
HEAVY = ("numpy", "PIL", "scipy", "trimesh", "moderngl", "glcontext", "glfw", "imgui_bundle",
         "matplotlib", "tqdm")
#: Runs ``litsphere.cli.main(argv)`` from the tree at argv[1]; argv[2] (if not "-") gets the
#: names of the heavy packages loaded, one a line. ``python -c`` puts "" (the cwd) on sys.path.
RUNNER = (
    "import sys\n"
    "root, dump = sys.argv[1], sys.argv[2]\n"
    "sys.path.insert(0, root)\n"
    "argv = sys.argv[3:]\n"
    "if argv == ['--import-only']:\n"
    "    import litsphere; rc = 0\n"
    "else:\n"
    "    from litsphere.cli import main; rc = main(argv)\n"
    "if dump != '-':\n"
    "    top = sorted({m.split('.')[0] for m in sys.modules})\n"
    f"    heavy = [m for m in top if m in {HEAVY!r}]\n"
    "    open(dump, 'w').write('\\n'.join(heavy))\n"
    "sys.exit(rc)\n"
)


@dataclass(frozen=True)
class Row:
    """One command line of the table: its short name and the argv given to ``main``."""

    name: str
    argv: list[str]


def rows(out: Path) -> list[Row]:
    apple = REPO / "examples" / "apple"
    return [
        Row("import litsphere", ["--import-only"]),
        Row("litsphere --help", ["--help"]),
        Row("litsphere bake --help", ["bake", "--help"]),
        Row("litsphere bake apple", [
            "bake", str(apple / "apple.litsphere.json"), "-o", str(out / "apple.png")]),
        Row("litsphere capture apple", [
            "capture", str(apple / "apple.png"), "-o", str(out / "c.litsphere.json")]),
        Row("litsphere render bunny", [
            "render", str(REPO / "examples" / "demo" / "bunny00.off"), "--sphere",
            str(apple / "apple_sphere.png"), "--size", "256x256", "-o", str(out / "bunny.png")]),
        Row("litsphere bench --help", ["bench", "--help"]),
        Row("litsphere edit --help", ["edit", "--help"]),
    ]


def export_ref(ref: str, into: Path) -> Path:
    """The ref's package tree under ``into`` (litsphere/, litsphere/shaders, litsphere/demo)."""
    for path, dest in (("litsphere", "."), ("shaders", "litsphere/shaders"),
                       ("examples/demo", "litsphere/demo")):
        data = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", ref, path],
                              capture_output=True, check=True).stdout
        with tarfile.open(fileobj=BytesIO(data)) as tar:
            tar.extractall(into / "staging", filter="data")
        src = into / "staging" / path
        target = into / dest if dest != "." else into / path
        target.parent.mkdir(parents=True, exist_ok=True)
        src.rename(target)
    return into


def run_once(root: Path, argv: list[str], dump: str = "-") -> float:
    """Wall seconds of one process; a failing command stops the bench with its stderr."""
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", RUNNER, str(root), dump, *argv],
                          capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t
    if proc.returncode != 0 and "--help" not in argv:
        raise SystemExit(f"{root}: {' '.join(argv)} exited {proc.returncode}:\n{proc.stderr}")
    return wall


def heavy_loaded(root: Path, argv: list[str], scratch: Path) -> str:
    dump = scratch / "modules.txt"
    run_once(root, argv, str(dump))
    return ", ".join(dump.read_text().split()) or "-"


#: Times ``exec(argv[2])`` after ``argv[1]`` ran; prints ms and the new top-level packages.
COST = (
    "import sys, time\n"
    "exec(sys.argv[1])\n"
    "before = {m.split('.')[0] for m in sys.modules}\n"
    "t = time.perf_counter()\n"
    "exec(sys.argv[2])\n"
    "ms = (time.perf_counter() - t) * 1e3\n"
    "new = sorted({m.split('.')[0] for m in sys.modules} - before)\n"
    "print(ms, ','.join(m for m in new if not m.startswith('_')))\n"
)


def setup_of(module: str) -> str:
    """What is loaded when a function of ``module`` runs (at the least)."""
    if module.startswith("litsphere.cli"):
        return "from litsphere.cli import build_parser; build_parser()"
    return f"import {module}"


def lazy_costs(repeats: int) -> None:
    """The table of ``--lazy``: each function-level import and what it costs at the top."""
    print(f"function-level imports of litsphere modules: ms each adds where it would sit at the "
          f"top of its module, median of {repeats} fresh processes ({platform.node()})\n")
    print("| where | import | ms | heavy packages it adds | reason given |")
    print("|---|---|---:|---|---|")
    for f in function_imports(REPO):
        module = ".".join(f.path.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
        runs, new = [], ""
        for _ in range(repeats):
            out = subprocess.run([sys.executable, "-c", COST, setup_of(module), f.statement],
                                 capture_output=True, text=True, cwd=REPO, check=True)
            ms, _, names = out.stdout.strip().partition(" ")
            runs.append(float(ms))
            new = ", ".join(n for n in names.split(",") if n in HEAVY)
        print(f"| {f.where()} | `{f.statement}` | {statistics.median(runs):.1f} | {new or '-'} | "
              f"{f.reason or 'MISSING'} |")


#: Starts the editor of the tree at argv[1] on the demo and prints the seconds since argv[2]
#: (time.time() of the parent just before the process started) to the first frame showing every
#: lit sphere and to the frame showing all at their own sizes.
EDITOR = (
    "import sys, time, json\n"
    "root, t0 = sys.argv[1], float(sys.argv[2])\n"
    "sys.path.insert(0, root)\n"
    "from imgui_bundle import hello_imgui, immapp\n"
    "try:\n"
    "    from litsphere.core.projectfile.project import Project\n"
    "except ImportError:  # a baseline before the layout of packages (issue 19)\n"
    "    from litsphere.core.project import Project\n"
    "from litsphere.editor.app import App\n"
    "app = App(Project.load(sys.argv[3]), recover=False, autosave=False)\n"
    "marks = {}\n"
    "def hook(a):\n"
    "    b, now = a.baking, time.time() - t0\n"
    "    marks.setdefault('window', now)\n"
    "    if set(b.results) >= set(a.state.project.spheres):\n"
    "        marks.setdefault('spheres', now)\n"
    "    if a.gpu is not None and a.gpu.renderer.meshes and not a.loading():\n"
    "        marks.setdefault('meshes', now)\n"
    "    if 'spheres' in marks and 'meshes' in marks:\n"
    "        marks.setdefault('usable', now)\n"
    "    drafts = b.drafts() if hasattr(b, 'drafts') else []\n"
    "    if 'usable' in marks and not drafts and not b.busy:\n"
    "        marks['complete'] = now\n"
    "        hello_imgui.get_runner_params().app_shall_exit = True\n"
    "app.on_frame = hook\n"
    "immapp.run(app.runner_params(size=(1440, 900), ini=False), immapp.AddOnsParams())\n"
    "print(json.dumps(marks))\n"
)


MARKS = ("window", "spheres", "meshes", "usable", "complete")


def editor_once(root: Path, env: dict) -> dict:
    import json
    import os

    t0 = time.time()
    proc = subprocess.run([sys.executable, "-c", EDITOR, str(root), repr(t0),
                           str(root / "litsphere" / "demo" / "demo.litsphere.json")
                           if (root / "litsphere" / "demo").is_dir()
                           else str(REPO / "examples" / "demo" / "demo.litsphere.json")],
                          capture_output=True, text=True, cwd=REPO, env={**os.environ, **env})
    if proc.returncode != 0:
        raise SystemExit(f"{root}: editor exited {proc.returncode}:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def editor_bench(baseline: str, repeats: int) -> None:
    """The table of ``--editor``: cold and warm start of the editor on the demo, both trees,
    against a one-shot render of the bunny, alternating."""
    with tempfile.TemporaryDirectory(prefix="bench_editor_start_") as tmp:
        scratch = Path(tmp)
        trees = {"baseline": export_ref(baseline, scratch / "base"), "tree": REPO}
        render = next(r for r in rows(scratch) if r.name == "litsphere render bunny")
        runs: dict[tuple[str, str, str], list[float]] = {}
        renders: list[float] = []
        for i in range(repeats):
            for key in (("baseline", "tree") if i % 2 == 0 else ("tree", "baseline")):
                for temp in ("cold", "warm"):
                    folder = scratch / f"{key}-{temp}-{i if temp == 'cold' else 0}"
                    env = {"LITSPHERE_CACHE_DIR": str(folder / "cache"),
                           "LITSPHERE_CONFIG_DIR": str(folder / "config")}
                    if temp == "warm" and not folder.exists():
                        editor_once(trees[key], env)  # warms the folders
                    marks = editor_once(trees[key], env)
                    for what in MARKS:
                        runs.setdefault((key, temp, what), []).append(marks.get(what, float("nan")))
            renders.append(run_once(REPO, render.argv))
        with open("/proc/loadavg") as f:
            load = " ".join(f.read().split()[:3])
        r = statistics.median(renders)
        print(f"editor start on the demo, {repeats} alternating runs, seconds from process start "
              f"(median); baseline = {baseline}; load {load}; one-shot render of the bunny: "
              f"{r:.2f} s\n")
        print("window: first frame; spheres: every lit sphere shown (a draft counts); meshes: the "
              "Preview's meshes loaded; usable: both; complete: every sphere at its own size\n")
        print("| tree | start | window s | spheres s | meshes s | usable s | usable / render "
              "| complete s |")
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        for key in ("baseline", "tree"):
            for temp in ("cold", "warm"):
                m = {w: statistics.median(runs[(key, temp, w)]) for w in MARKS}
                print(f"| {key} | {temp} | {m['window']:.2f} | {m['spheres']:.2f} | "
                      f"{m['meshes']:.2f} | {m['usable']:.2f} | {m['usable'] / r:.2f} | "
                      f"{m['complete']:.2f} |")


def _row(name: str, runs: dict[str, list[float]], heavy: str) -> str:
    med = [statistics.median(runs[k]) * 1e3 for k in ("base", "tree")]
    best = [min(runs[k]) * 1e3 for k in ("base", "tree")]
    return (f"| {name} | {med[0]:.0f} | {med[1]:.0f} | {med[1] / med[0]:.2f} | {best[0]:.0f} | "
            f"{best[1]:.0f} | {best[1] / best[0]:.2f} | {heavy} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="main", help="git ref to compare with (default main)")
    ap.add_argument("--repeats", type=int, default=7, help="runs of each command (default 7)")
    ap.add_argument("--only", help="comma-separated words; keep rows whose name has one")
    ap.add_argument("--editor", action="store_true",
                    help="instead: the editor's cold and warm start on the demo (a display needed)")
    ap.add_argument("--lazy", action="store_true",
                    help="instead: what each function-level import of litsphere would cost at the top")
    args = ap.parse_args()
    if args.lazy:
        lazy_costs(args.repeats)
        return 0
    if args.editor:
        editor_bench(args.baseline, args.repeats)
        return 0
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        scratch = Path(tmp)
        base = export_ref(args.baseline, scratch / "base")
        table = rows(scratch)
        if args.only:
            words = args.only.split(",")
            table = [r for r in table if any(w in r.name for w in words)]
        floor: dict[str, list[float]] = {"base": [], "tree": []}
        times = {r.name: {"base": [], "tree": []} for r in table}
        for r in table:  # warm-up: the file cache, the compiled kernels' user cache
            run_once(base, r.argv)
            run_once(REPO, r.argv)
        for i in range(args.repeats):
            order = ("base", "tree") if i % 2 == 0 else ("tree", "base")
            for key in order:
                t = time.perf_counter()
                subprocess.run([sys.executable, "-c", "pass"], check=True)
                floor[key].append(time.perf_counter() - t)
            for r in table:
                for key in order:
                    times[r.name][key].append(run_once(base if key == "base" else REPO, r.argv))
        print(f"litsphere start-up, {args.repeats} alternating runs each, ms wall "
              f"({platform.node()}, {platform.python_implementation()} "
              f"{platform.python_version()}); baseline = {args.baseline}\n")
        print("| command | baseline ms | this tree ms | tree / baseline | best: baseline | tree "
              "| tree / baseline | heavy packages loaded (tree) |")
        print("|---|---:|---:|---:|---:|---:|---:|---|")
        print(_row("python -c pass", floor, "-"))
        for r in table:
            print(_row(r.name, times[r.name], heavy_loaded(REPO, r.argv, scratch)))
        print("\nbaseline's heavy packages: " + "; ".join(
            f"{r.name}: {heavy_loaded(base, r.argv, scratch)}" for r in table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
