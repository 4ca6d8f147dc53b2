"""Where the blur's two switches belong: prints two Markdown tables, each path against the other
in the same run (calls alternating, paired ratios), on the compiled kernels, two threads.

    .venv/bin/python tools/bench_blur.py [--quick]

1. ``incremental.REBLUR_AREA``: a drag re-blurs only around what changed, or blurs from
   scratch. Per dragged triangle (one spherical vertex turned 0.02 rad back and forth, 512²,
   blur 2): the share of the grid its change covers, and the drag's bake time each way.
2. ``blur_fft.WIDE_RADIUS``: the Gaussian of 3 planes by the direct sum (``ls_gaussian``) or by
   FFT, per resolution and kernel radius.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from bench_bake import drag_spheres  # tools/ is on the path of a script run from it

from litsphere.core.baking import blur, blur_fft, heap, incremental
from litsphere.core.baking.bake import BakeSettings
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.native import compiled, kernels

REPO = Path(__file__).resolve().parents[1]


def paired(a, b, repeats: int) -> tuple[float, float, float]:
    """(median ms of a, of b, median of the per-repeat ratios a / b), a and b alternating."""
    ta, tb = [], []
    for _ in range(repeats + 2):
        for fn, out in ((a, ta), (b, tb)):
            t = time.perf_counter()
            fn()
            out.append((time.perf_counter() - t) * 1e3)
    ta, tb = ta[2:], tb[2:]
    return statistics.median(ta), statistics.median(tb), statistics.median(
        x / y for x, y in zip(ta, tb, strict=True))


def drag(baker, threshold: float, sph, tri, poses, st, share: list[float]):
    """One drag frame of ``baker`` with REBLUR_AREA = threshold (> 1: always re-blur, noting the
    re-blurred share of the grid; 0: always from scratch): the triangle's next pose, baked."""
    state = {"i": 0}  # each baker's own frames: moved, back, moved ...

    def run():
        state["i"] += 1
        incremental.REBLUR_AREA = threshold
        tri.normals = poses[state["i"] % 2].copy()
        baker.bake(sph, st)
        if threshold > 1.0 and baker.last_reblurred is not None:
            rows, cols = baker.last_reblurred
            share.append((rows.stop - rows.start) * (cols.stop - cols.start) / st.resolution**2)
    return run


def reblur_rows(repeats: int) -> None:
    from litsphere.core.projectfile.project import Project

    print("| sphere | triangle | re-blurred share of the grid | re-blur ms | from scratch ms | "
          "re-blur / from scratch |")
    print("|---|---|---|---|---|---|")
    demo = Project.load(REPO / "examples" / "demo" / "demo.litsphere.json")
    spheres = [("demo skin", demo.spheres["skin"], demo.source_images())]
    spheres += [(name, s, i) for name, s, i in drag_spheres(512) if name == "84 triangles"]
    c, s = np.cos(0.02), np.sin(0.02)
    turn = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    st = BakeSettings(resolution=512, blur=2.0)
    for name, sph, images in spheres:
        step = max(1, len(sph.spherical) // 4)
        for k in range(0, len(sph.spherical), step):
            tri = sph.spherical[k]
            start = tri.normals.copy()
            moved = start.copy()
            moved[0] = turn @ start[0]
            share: list[float] = []
            patched, whole = IncrementalBaker(images), IncrementalBaker(images)
            patched.bake(sph, st)
            whole.bake(sph, st)
            a, b, ratio = paired(drag(patched, 2.0, sph, tri, (moved, start), st, share),
                                 drag(whole, 0.0, sph, tri, (moved, start), st, share), repeats)
            tri.normals = start
            print(f"| {name} | {k} | {statistics.median(share):.3f} | {a:.2f} | {b:.2f} | "
                  f"{ratio:.2f} |", flush=True)
    incremental.REBLUR_AREA = 0.25  # the module's value (the rows above set it call by call)


def wide_rows(repeats: int) -> None:
    lib = kernels.get()
    print(f"\n| R | radius | direct ms | FFT ms | direct / FFT | path taken "
          f"(WIDE_RADIUS {blur_fft.WIDE_RADIUS}) |")
    print("|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for r in (512, 1024, 2048):
        img = rng.random((3, r, r), dtype=np.float32)
        for radius in (64, 128, 160, 256, 512):
            sigma = radius / 4.0
            a, b, ratio = paired(lambda i=img, s=sigma, k=radius: compiled.gaussian(lib, i, s, k),
                                 lambda i=img, s=sigma, k=radius: blur_fft.gaussian_fft(i, s, k),
                                 repeats)
            taken = "FFT" if blur_fft.is_wide(blur.gaussian_radius(sigma)) else "direct"
            print(f"| {r} | {radius} | {a:.0f} | {b:.0f} | {ratio:.2f} | {taken} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    heap.keep_freed_memory()
    if kernels.ensure() is None:
        print(f"error: the kernels cannot be built here: {kernels.status()}", file=sys.stderr)
        return 2
    reblur_rows(5 if args.quick else 15)
    wide_rows(2 if args.quick else 4)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
