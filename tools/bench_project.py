"""Project file load and save against the number of triangles (issue 9, item 4): prints a table.

    .venv/bin/python tools/bench_project.py                       # 2k / 16k / 64k triangles
    .venv/bin/python tools/bench_project.py --baseline /work/main # + the same rows for another
                                                                  #   checkout, in the same run

A project of N planar triangles and N spherical triangles (one sphere, one image) is built in
memory, saved with ``Project.save`` and read back with ``Project.load``; each time is the best of
``--repeats`` runs. The µs-per-triangle columns say whether the cost is linear: they stay flat
from row to row when it is. With ``--baseline DIR`` each row is also timed with the
``litsphere`` package of DIR (in a subprocess, on the same machine, in the same run); a baseline
row that would take longer than ``--baseline-limit`` seconds (estimated from the previous row,
assuming quadratic cost) is left out.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIZES = (2_000, 16_000, 64_000)


def build_data(n: int) -> dict:
    """The JSON of a project with ``n`` planar and ``n`` spherical triangles (one sphere)."""
    planar, spherical = [], []
    for i in range(n):
        x, y = float(i % 500), float(i // 500)
        planar.append({"id": f"t{i}", "image": "art",
                       "points": [[x, y], [x + 1.0, y], [x, y + 1.0]],
                       "midpoints": [0.5, 0.5, 0.5]})
        spherical.append({"planar": f"t{i}",
                          "normals": [[0.0, 0.0, 1.0], [0.1, 0.0, 1.0], [0.0, 0.1, 1.0]]})
    return {"litsphere": 1, "images": {"art": {"swatch": "flat"}},
            "spheres": {"s": {"resolution": 64, "planar": planar, "spherical": spherical}}}


def measure(n: int, repeats: int) -> tuple[float, float]:
    """(best load s, best save s) of a project of ``n`` triangles, with the litsphere that
    ``import litsphere`` finds."""
    try:
        from litsphere.core.projectfile.project import Project
    except ImportError:  # a baseline before the layout of packages (issue 19)
        from litsphere.core.project import Project

    data = build_data(n)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.litsphere.json"
        path.write_text(json.dumps(data))
        project = Project.load(path)
        saves, loads = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            project.save(Path(tmp) / f"copy{len(saves)}.litsphere.json")
            saves.append(time.perf_counter() - t)
            t = time.perf_counter()
            Project.load(path)
            loads.append(time.perf_counter() - t)
    return min(loads), min(saves)


def measure_in(src: Path, n: int, repeats: int) -> tuple[float, float]:
    """:func:`measure` run with the litsphere package of the checkout ``src``."""
    code = (f"import sys; sys.path.insert(0, {str(src)!r}); sys.path.insert(1, {str(REPO / 'tools')!r});"
            f"import bench_project as b; print(*b.measure({n}, {repeats}))")
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True, cwd=src)
    load, save = out.stdout.split()
    return float(load), float(save)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", type=Path, help="another checkout to time in the same run")
    parser.add_argument("--baseline-limit", type=float, default=60.0,
                        help="skip baseline rows estimated to take longer (s, default 60)")
    args = parser.parse_args(argv)
    print(f"# Project load/save ({platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, best of {args.repeats})\n")
    head = ["triangles", "code", "load s", "load µs/tri", "save s", "save µs/tri"]
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" for _ in head) + "|")
    last_base: tuple[int, float] | None = None
    for n in args.sizes:
        rows = [("this", measure(n, args.repeats))]
        if args.baseline is not None:
            estimate = 0.0 if last_base is None else last_base[1] * (n / last_base[0]) ** 2
            if estimate * (args.repeats + 1) <= args.baseline_limit:
                base = measure_in(args.baseline.resolve(), n, args.repeats)
                rows.append((str(args.baseline), base))
                last_base = (n, base[0] + base[1])
            else:
                rows.append((str(args.baseline), None))
        for code, times in rows:
            if times is None:
                print(f"| {n} | {code} | skipped (est. > {args.baseline_limit:g} s) | | | |")
                continue
            load, save = times
            print(f"| {n} | {code} | {load:.3f} | {load / n * 1e6:.1f} | {save:.3f} | "
                  f"{save / n * 1e6:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
