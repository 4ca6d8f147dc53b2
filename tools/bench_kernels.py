"""The compiled kernels against the numpy bake, in the same run (issue 12): prints Markdown tables.

    .venv/bin/python tools/bench_kernels.py             # bakes, blur, drags (about a minute)
    .venv/bin/python tools/bench_kernels.py --cli       # + one-shot `litsphere bake` processes
    .venv/bin/python tools/bench_kernels.py --quick     # fewer repeats
    .venv/bin/python tools/bench_kernels.py --only-cli --before ../main/.venv/bin/litsphere
    .venv/bin/python tools/bench_kernels.py --only-first --before-python ../main/.venv/bin/python

Each row runs numpy (serial), the kernels on one thread and the kernels on two threads in turn,
repeat after repeat, so all three see the same load on a shared machine; the best of N wall
times is reported with the median, and the ratios are against numpy's best in the same run.
Results are bit-identical (tests/test_core_kernels.py). ``--cli`` times whole processes
(``litsphere bake`` of the apple example): numpy (``LITSPHERE_KERNEL=numpy``), the kernels
loaded from a warm cache, and a cold cache (which a small bake does not build), alternating
(since the kernels are built at install, both of those load the installed ones). ``--first``
times a fresh process's first bake through the API (the 84-triangle capture at 512² with the
fill, an empty cache), this tree against ``--before-python``'s installation.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from bench_bake import drag_step  # tools/ is on the path of a script run from it

from litsphere.core.baking import heap, parallel
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import disk_blur_planes
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.geometry import synthetic
from litsphere.core.native import kernels

REPO = Path(__file__).resolve().parents[1]
DENSITIES = {84: (4, 12), 456: (10, 24)}
#: The issue's targets, ms wall on 2 cores (the kernels' best, two threads).
TARGETS = {"fill, 512², 84": 8.0, "fill, 1024², 456": 40.0, "blur σ=2 alone, 512²": 4.0}
PATHS = (("numpy", 1), ("compiled", 1), ("compiled", 2))


def interleaved(fns: list, repeats: int) -> list[list[float]]:
    """Wall ms of each fn, run in turn repeat after repeat (after one warm-up run each)."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for fn, out in zip(fns, times, strict=True):
            t = time.perf_counter()
            fn()
            out.append((time.perf_counter() - t) * 1e3)
    return times


def on(path: tuple[str, int], fn):
    """fn run on one code path: (kernel mode, threads)."""
    mode, threads = path

    def run():
        with kernels.using(mode), parallel.using_threads(threads):
            return fn()

    return run


def drag(sph, images, st: BakeSettings, edit: str):
    """A step of an editor drag (bench_bake.drag_step), on an IncrementalBaker of its own per
    code path."""
    return drag_step(IncrementalBaker(images), sph, st, edit)


def cases(quick: bool) -> list[tuple[str, object]]:
    """(label, factory) pairs: factory() -> a function that does the work once."""
    from litsphere.core.projectfile.project import Project

    out = []
    for res, n in [(512, 84), (1024, 456)]:
        sph, images = synthetic.synthetic_sphere(*DENSITIES[n], resolution=res, art_size=512)
        for label, kw in [("plain", dict(fill="none")), ("fill", dict()),
                          ("fill + blur σ=2", dict(blur=2.0)), ("fill + supersample 2×2",
                                                               dict(supersample=2))]:
            if res == 1024 and label not in ("fill", "fill + blur σ=2"):
                continue
            st = BakeSettings(resolution=res, **kw)
            out.append((f"{label}, {res}², {n}",
                        lambda sph=sph, images=images, st=st: (
                            lambda: bake_sphere(sph, images, st))))
    filled = bake_sphere(*synthetic.synthetic_sphere(4, 12, 512, 512)).rgb
    planes = np.ascontiguousarray(filled.transpose(2, 0, 1))
    out.append(("blur σ=2 alone, 512²", lambda: (lambda: disk_blur_planes(planes, 2.0))))
    demo = REPO / "examples" / "demo" / "demo.litsphere.json"
    for edit in ("planar", "spherical"):
        def make(edit=edit):
            project = Project.load(demo)
            st = BakeSettings(resolution=512, blur=2.0)
            return drag(project.spheres["skin"], project.source_images(), st, edit)
        layers = "4 layers" if edit == "planar" else "1 layer"
        out.append((f"drag demo skin, {edit} vertex ({layers}), 512², blur 2", make))
    return out


def print_table(repeats: int, quick: bool) -> None:
    print("| case | numpy best | numpy median | kernels 1 thread best | kernels 2 threads best "
          "| kernels 2 threads median | × numpy (1 thread) | × numpy (2 threads) | target |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, factory in cases(quick):
        fns = [on(p, factory()) for p in PATHS]  # each path its own baker (drags)
        (n, k1, k2) = interleaved(fns, repeats)
        target = TARGETS.get(label)
        verdict = "" if target is None else f"≤ {target:g} ms: {'met' if min(k2) <= target else 'missed'}"
        print(f"| {label} | {min(n):.1f} | {statistics.median(n):.1f} | {min(k1):.1f} | "
              f"{min(k2):.1f} | {statistics.median(k2):.1f} | {min(n) / min(k1):.2f} | "
              f"{min(n) / min(k2):.2f} | {verdict} |", flush=True)


def cli_rows(repeats: int, before: str | None = None) -> None:
    """Whole `litsphere bake` processes of the apple example, alternating the setups (and
    ``before``, another installation's `litsphere` executable, e.g. the main branch's)."""
    import resource

    exe = Path(sys.executable).with_name("litsphere")
    project = REPO / "examples" / "apple" / "apple.litsphere.json"
    warm = tempfile.mkdtemp(prefix="bench-warm-cache-")
    env = dict(os.environ, LITSPHERE_CACHE_DIR=warm, LITSPHERE_KERNEL="compiled")
    subprocess.run([str(exe), "bake", str(project), "-o", os.path.join(warm, "a.png"),
                    "--quiet"], env=env, check=True)  # builds the kernels into the warm cache
    setups = {
        "numpy (LITSPHERE_KERNEL=numpy)": dict(LITSPHERE_KERNEL="numpy"),
        "kernels loaded from a warm cache": dict(LITSPHERE_CACHE_DIR=warm, LITSPHERE_KERNEL="auto"),
        "cold cache (small bake: nothing built)": dict(LITSPHERE_KERNEL="auto"),
    }
    exes = dict.fromkeys(setups, exe)
    if before:
        setups = {f"before: {before}": {}, **setups}
        exes[f"before: {before}"] = Path(before)
    times: dict[str, list[float]] = {k: [] for k in setups}
    cpus: dict[str, list[float]] = {k: [] for k in setups}
    for _ in range(repeats):
        for name, extra in setups.items():
            cold = tempfile.mkdtemp(prefix="bench-cold-cache-")
            env = {**os.environ, "LITSPHERE_CACHE_DIR": cold, "PYTHONDONTWRITEBYTECODE": "1", **extra}
            out = os.path.join(cold, "a.png")
            c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run([str(exes[name]), "bake", str(project), "-o", out, "--quiet"],
                           env=env, check=True)
            times[name].append((time.perf_counter() - t) * 1e3)
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus[name].append(1e3 * (c1.ru_utime - c0.ru_utime + c1.ru_stime - c0.ru_stime))
    first = next(iter(setups))
    base, base_cpu = min(times[first]), min(cpus[first])
    print(f"\n`litsphere bake examples/apple/apple.litsphere.json` (512², 18 triangles), whole "
          f"process, {repeats} runs each, alternating; ms wall and CPU (user + system) of the "
          f"process; × against the first row\n")
    print("| setup | wall best | wall median | CPU best | CPU median | × (wall best) | × (CPU best) |")
    print("|---|---|---|---|---|---|---|")
    for name, ts in times.items():
        cs = cpus[name]
        print(f"| {name} | {min(ts):.0f} | {statistics.median(ts):.0f} | {min(cs):.0f} | "
              f"{statistics.median(cs):.0f} | {min(ts) / base:.2f} | {min(cs) / base_cpu:.2f} |")


FIRST = """
import os, sys, time, warnings
t0 = time.perf_counter()
from litsphere.core.geometry import synthetic
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.native import kernels
warnings.simplefilter("ignore")
sph, images = synthetic.synthetic_sphere(4, 12, 512, 256)
t = time.perf_counter()
bake_sphere(sph, images, BakeSettings(resolution=512))
first = (time.perf_counter() - t) * 1e3
t = time.perf_counter()
bake_sphere(sph, images, BakeSettings(resolution=512))
print(first, (time.perf_counter() - t) * 1e3, (time.perf_counter() - t0) * 1e3, kernels.label())
"""


def first_rows(repeats: int, before: str | None) -> None:
    """A fresh process's first bake (and its second), 512² / 84 with the fill, an empty cache
    and the default mode, this tree and ``before`` (another installation's Python) alternating."""
    pythons = {"this tree": sys.executable, **({f"before: {before}": before} if before else {})}
    rows: dict[str, list[list[float]]] = {k: [] for k in pythons}
    labels: dict[str, str] = {}
    for _ in range(repeats):
        for name, python in pythons.items():
            cold = tempfile.mkdtemp(prefix="bench-first-cache-")
            env = {k: v for k, v in os.environ.items() if not k.startswith("LITSPHERE_")}
            env.update(LITSPHERE_CACHE_DIR=cold, PYTHONDONTWRITEBYTECODE="1")
            out = subprocess.run([python, "-c", FIRST], env=env, cwd=cold, check=True,
                                 capture_output=True, text=True).stdout.split()
            rows[name].append([float(v) for v in out[:3]])
            labels[name] = out[3]
    print(f"\nA fresh process's first bake through the API, 512² / 84 with the fill, an empty "
          f"cache, default mode; {repeats} processes each, alternating; ms, best / median\n")
    print("| installation | bake path | first bake | second bake | process to the end |")
    print("|---|---|---|---|---|")
    for name, runs in rows.items():
        cols = list(zip(*runs, strict=True))
        cells = " | ".join(f"{min(c):.1f} / {statistics.median(c):.1f}" for c in cols)
        print(f"| {name} | {labels[name]} | {cells} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--cli", action="store_true", help="also time whole CLI processes")
    ap.add_argument("--only-cli", action="store_true", help="only the CLI processes")
    ap.add_argument("--before", metavar="EXE", help="with --cli: another `litsphere` to compare")
    ap.add_argument("--first", action="store_true", help="also a fresh process's first bake")
    ap.add_argument("--only-first", action="store_true", help="only the first-bake processes")
    ap.add_argument("--before-python", metavar="PYTHON",
                    help="with --first: another installation's Python to compare")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    heap.keep_freed_memory()  # as the litsphere command does
    if kernels.ensure() is None:
        print(f"error: no compiled kernels here: {kernels.status()}", file=sys.stderr)
        return 2
    load = os.getloadavg()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numpy {np.__version__}, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
          "(1 / 5 / 15 min) at start\n")
    repeats = 5 if args.quick else 15
    print(f"bake code: {kernels.status()}\n")
    if not (args.only_cli or args.only_first):
        print_table(repeats, args.quick)
    if (args.cli or args.only_cli) and not args.only_first:
        cli_rows(5 if args.quick else 10, args.before)
    if args.first or args.only_first:
        first_rows(5 if args.quick else 10, args.before_python)
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
