"""The installed kernel builds against a -march=native build of the same kernel.c (what the old
run-time build made), in one process, calls alternating, so all see the same load (issue 20).

    .venv/bin/python tools/bench_isa.py            # 15 repeats
    .venv/bin/python tools/bench_isa.py --repeats 31

The native build is compiled here by cffi into a temporary folder with the old run-time flags
(-O3 -march=native -mprefer-vector-width=512 -ffp-contract=off ...): a C compiler is needed for
this bench only. Each row: best and median wall ms of the bake on two threads, and the ratio
of each build's best to the native build's. The results are the same bits (checked here too).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from litsphere.core.baking import heap
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import disk_blur_planes
from litsphere.core.geometry import synthetic
from litsphere.core.native import kernels

CORE = Path(kernels.__file__).parent
NATIVE_FLAGS = ["-O3", "-march=native", "-mprefer-vector-width=512", "-ffp-contract=off",
                "-fno-math-errno", "-fno-trapping-math", "-std=c99"]


def native() -> kernels.Library:
    import cffi

    header = (CORE / "kernel.h").read_text()
    decls = header.split("/* BEGIN DECLARATIONS */")[1].split("/* END DECLARATIONS */")[0]
    ffi = cffi.FFI()
    ffi.cdef("typedef int64_t i64;\n" + decls)
    ffi.set_source("_bench_kernel_native", '#include "kernel.c"', include_dirs=[str(CORE)],
                   extra_compile_args=NATIVE_FLAGS)
    folder = tempfile.mkdtemp(prefix="bench-isa-")
    path = ffi.compile(tmpdir=folder, verbose=False)
    spec = importlib.util.spec_from_file_location("_bench_kernel_native", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return kernels.Library(mod.lib, mod.ffi, "native")


def builds() -> dict[str, kernels.Library]:
    out = {"native (old run-time flags)": native()}
    for isa in ("avx512", "avx2", "portable"):
        with kernels.using_isa(isa):
            lib = kernels.ensure()
        if lib is not None:
            out[f"installed {isa}"] = lib
    return out


def cases():
    """tools/bench_kernels.py's rows (the same captures and settings)."""
    s84 = synthetic.synthetic_sphere(4, 12, 512, 512)
    s456 = synthetic.synthetic_sphere(10, 24, 1024, 512)
    filled = bake_sphere(*s84).rgb
    planes = np.ascontiguousarray(filled.transpose(2, 0, 1))
    return {
        "fill, 512², 84": lambda: bake_sphere(*s84, BakeSettings(resolution=512)).rgb,
        "fill + blur σ=2, 512², 84": lambda: bake_sphere(
            *s84, BakeSettings(resolution=512, blur=2.0)).rgb,
        "fill, 1024², 456": lambda: bake_sphere(*s456, BakeSettings(resolution=1024)).rgb,
        "blur σ=2 alone, 512²": lambda: disk_blur_planes(planes, 2.0),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    heap.keep_freed_memory()
    libs = builds()
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} at start; "
          f"{args.repeats} repeats, builds alternating call by call; ms wall, two threads\n")
    names = list(libs)
    print("| case | " + " | ".join(f"{n} best / median" for n in names) + " | "
          + " | ".join(f"{n} / native" for n in names[1:]) + " |")
    print("|---|" + "---|" * (2 * len(names) - 1))
    for case, fn in cases().items():
        times = {n: [] for n in names}
        results = {}
        for _ in range(args.repeats + 1):
            for n in names:
                kernels._lib, kernels._tried = libs[n], True
                t = time.perf_counter()
                results[n] = fn()
                times[n].append((time.perf_counter() - t) * 1e3)
        for n in names[1:]:
            assert np.array_equal(results[n], results[names[0]]), (case, n)
        best = {n: min(v[1:]) for n, v in times.items()}
        cells = [f"{best[n]:.1f} / {statistics.median(times[n][1:]):.1f}" for n in names]
        ratios = [f"{best[n] / best[names[0]]:.2f}" for n in names[1:]]
        print(f"| {case} | " + " | ".join(cells + ratios) + " |")
    kernels._reset_for_tests()
    print(f"\nload at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
