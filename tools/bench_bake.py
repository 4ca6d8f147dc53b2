"""Benchmark of the numpy bake (issue 2, item 8): prints Markdown tables.

    .venv/bin/python tools/bench_bake.py            # times (about a minute on 2 cores)
    .venv/bin/python tools/bench_bake.py --quick    # fewer repeats
    .venv/bin/python tools/bench_bake.py --accuracy # + error against the analytic lit sphere
    .venv/bin/python tools/bench_bake.py --drag     # only the editor-drag tables (re-blur, threads)

Every time is the best of several runs (the machine is shared; the best run is the one least
disturbed), with the median wall time and the best CPU time of this process beside it. The ratio column compares each row with the *plain* bake
of the same sphere (no fill, no blur, 1 sample per texel) measured in the same run, so the table
says what each feature costs on whatever machine runs it. With ``--gpu`` a row for
``litsphere.render.gpu_bake`` (moderngl, headless EGL) is added: what would reach the targets.
Those tables run serially; the last table times the editor's drags and full bakes on threads
(``litsphere.core.baking.parallel``) against serial, frame by frame alternately, with a probe of how
free the second core was before and after it.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import warnings

import numpy as np

from litsphere.core.baking import heap, parallel
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.geometry import synthetic

# sectors x (2 rings - 1) triangles: 16, 84, 456
DENSITIES = {16: (1, 16), 84: (4, 12), 456: (10, 24)}
TARGETS = {
    ("fill", 512, 84): 20.0,
    ("re-bake one triangle, fill", 512, 84): 5.0,
    ("fill", 1024, 456): 150.0,
}


def timed(fn, repeats: int) -> tuple[float, float, float]:
    """(best wall, median wall, best CPU time of this process) in ms. On a shared machine the
    CPU time is the steadier measure of what the bake costs (it leaves out waiting for a core)."""
    fn()  # warm caches (texel grids, premultiplied images)
    walls, cpus = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return min(walls) * 1e3, statistics.median(walls) * 1e3, min(cpus) * 1e3


def speed_rows(repeats: int, big: bool, gpu: bool = False) -> list[tuple]:
    rows = []
    cases = [(512, n) for n in DENSITIES] + ([(1024, 456)] if big else [])
    for res, n in cases:
        sph, images = synthetic.synthetic_sphere(*DENSITIES[n], resolution=res, art_size=512)
        assert len(sph.spherical) == n

        def full(sph=sph, images=images, res=res, **kw):
            return lambda: bake_sphere(sph, images, BakeSettings(resolution=res, **kw))

        plain = timed(full(fill="none"), repeats)
        rows.append(("plain (baseline)", res, n, plain, plain))
        variants = [("fill", dict()), ("fill + blur σ=2", dict(blur=2.0))]
        if res == 512:
            variants += [
                ("fill + supersample 2×2", dict(supersample=2)),
                ("fill + supersample 4×4", dict(supersample=4)),
            ]
        for label, kw in variants:
            rows.append((label, res, n, timed(full(**kw), repeats), plain))
        if res == 512 and n == 84:
            rows.append(
                (
                    "re-bake one triangle, fill",
                    res,
                    n,
                    rebake_time(sph, images, res, repeats),
                    plain,
                )
            )
            rows.append(
                (
                    "re-bake one triangle, no fill",
                    res,
                    n,
                    rebake_time(sph, images, res, repeats, "none"),
                    plain,
                )
            )
        if gpu:
            rows.append(
                (
                    "GPU bake (render.gpu_bake), fill",
                    res,
                    n,
                    gpu_time(sph, images, res, repeats),
                    plain,
                )
            )
    return rows


def gpu_time(sph, images, res: int, repeats: int) -> tuple[float, float]:
    from litsphere.render.context import create_headless_context
    from litsphere.render.gpu_bake import gpu_bake

    ctx = create_headless_context()
    try:
        return timed(lambda: gpu_bake(sph, images, BakeSettings(resolution=res), ctx=ctx), repeats)
    finally:
        ctx.release()


def rebake_time(
    sph, images, res: int, repeats: int, fill: str = "pull-push"
) -> tuple[float, float]:
    """One spherical triangle moves back and forth (an editor drag); the others are cached."""
    baker = IncrementalBaker(images)
    st = BakeSettings(resolution=res, fill=fill)
    baker.bake(sph, st)
    tri = sph.spherical[len(sph.spherical) // 2]
    start = tri.normals.copy()
    c, s = np.cos(0.02), np.sin(0.02)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    state = {"i": 0}

    def step():
        state["i"] += 1
        tri.normals = start @ rot if state["i"] % 2 else start.copy()
        baker.bake(sph, st)
        assert baker.last_rebaked == 1

    t = timed(step, repeats * 3)
    tri.normals = start
    return t


def drag_spheres(res: int) -> list[tuple[str, object, dict]]:
    """The editor's spheres for the drag rows: the demo's skin (4 spherical triangles instancing
    one planar one) and the 84-triangle synthetic capture, both at ``res``."""

    from litsphere.demo import demo_path

    from litsphere.core.projectfile.project import Project

    project = Project.load(demo_path())
    skin = project.spheres["skin"]
    sph, images = synthetic.synthetic_sphere(*DENSITIES[84], resolution=res, art_size=512)
    return [("demo skin", skin, project.source_images()), ("84 triangles", sph, images)]


def vertex_drag_time(sph, images, st: BakeSettings, repeats: int, reblur: bool) -> tuple:
    """One spherical vertex (S0 of the middle triangle) moves back and forth by 0.02 rad, as an
    editor drag does; every frame re-bakes one layer."""
    baker = IncrementalBaker(images, reblur=reblur)
    baker.bake(sph, st)
    tri = sph.spherical[len(sph.spherical) // 2]
    start = tri.normals.copy()
    moved = start.copy()
    c, s = np.cos(0.02), np.sin(0.02)
    moved[0] = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]) @ start[0]
    state = {"i": 0}

    def step():
        state["i"] += 1
        tri.normals = moved.copy() if state["i"] % 2 else start.copy()
        baker.bake(sph, st)
        assert baker.last_rebaked == 1

    try:
        return timed(step, repeats * 3)
    finally:
        tri.normals = start


def drag_rows(repeats: int, res: int = 512) -> list[tuple]:
    """(sphere, label, (best, median, cpu) ms, full bake's times) for the drag table."""
    st = BakeSettings(resolution=res, blur=2.0, fill="pull-push")
    rows = []
    for name, sph, images in drag_spheres(res):
        full = timed(lambda sph=sph, images=images: bake_sphere(sph, images, st), repeats)
        rows.append((name, "full bake (baseline)", full, full))
        for label, reblur in (
            ("re-bake one vertex, whole re-blur (before)", False),
            ("re-bake one vertex, dirty re-blur (after)", True),
        ):
            rows.append((name, label, vertex_drag_time(sph, images, st, repeats, reblur), full))
    return rows


def print_drag_rows(rows: list[tuple], res: int = 512) -> None:
    print(
        f"\nEditor drag at {res}², fill pull-push + blur σ=2 (IncrementalBaker; ms; × columns "
        "against the full bake and the 'before' row of the same sphere, on median wall time)\n"
    )
    print(
        "| sphere | bake | ms wall, median | ms wall, best | ms CPU, best | × full bake | × before |"
    )
    print("|---|---|---|---|---|---|---|")
    before = {}
    for name, label, (best, med, cpu), (_, full_med, _) in rows:
        if "before" in label:
            before[name] = med
        ratio = f"{med / before[name]:.2f}" if name in before else ""
        print(
            f"| {name} | {label} | {med:.1f} | {best:.1f} | {cpu:.1f} | {med / full_med:.2f} | {ratio} |"
        )


def ab_time(step, repeats: int) -> tuple[list[float], list[float]]:
    """Wall times (ms) of ``step`` serial (threads off) and on threads, alternating frame by frame
    (in both orders) so that both see the same load on a shared machine."""
    with parallel.using_threads(1):
        step()
    step()  # warm both paths
    serial, threaded = [], []
    for i in range(repeats):
        order = ((1, serial), (None, threaded))
        for n, out in order if i % 2 else order[::-1]:  # each sees both states of a drag
            with parallel.using_threads(n):
                t = time.perf_counter()
                step()
                out.append((time.perf_counter() - t) * 1e3)
    return serial, threaded


def drag_step(baker, sph, st: BakeSettings, edit: str):
    """A step that moves one spherical vertex (S0 of the middle triangle, 0.02 rad) or one planar
    vertex (P0 of the first planar triangle, 2 px) back and forth and re-bakes."""
    if edit == "spherical":
        tri = sph.spherical[len(sph.spherical) // 2]
        start = tri.normals.copy()
        moved = start.copy()
        c, s = np.cos(0.02), np.sin(0.02)
        moved[0] = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]) @ start[0]
        obj, attr = tri, "normals"
    else:
        planar = sph.planar[0]
        start = planar.points.copy()
        moved = start.copy()
        moved[0] += (2.0, 1.0)
        obj, attr = planar, "points"
    state = {"i": 0}

    def step():
        state["i"] += 1
        setattr(obj, attr, (moved if state["i"] % 2 else start).copy())
        baker.bake(sph, st)

    return step


def thread_rows(repeats: int) -> list[tuple]:
    """(case, serial ms list, threaded ms list) for the editor's drags and a full bake, fill
    pull-push + blur σ=2."""
    rows = []
    for res, name, edit in (
        (512, "demo skin", "spherical"),
        (512, "demo skin", "planar"),
        (256, "demo skin", "planar"),
        (512, "84 triangles", "spherical"),
        (256, "84 triangles", "spherical"),
    ):
        sph, images = dict((n, (s, i)) for n, s, i in drag_spheres(res))[name]
        st = BakeSettings(resolution=res, blur=2.0, fill="pull-push")
        baker = IncrementalBaker(images)
        baker.bake(sph, st)
        layers = "4 layers" if edit == "planar" and name == "demo skin" else "1 layer"
        label = f"{name}: {edit}-vertex drag ({layers})"
        rows.append((label, res, *ab_time(drag_step(baker, sph, st, edit), repeats * 3)))
    for name, sph, images in drag_spheres(512):
        st = BakeSettings(resolution=512, blur=2.0, fill="pull-push")
        full = lambda sph=sph, images=images, st=st: bake_sphere(sph, images, st)  # noqa: E731
        rows.append((f"{name}: full bake", 512, *ab_time(full, repeats)))
    return rows


def headroom(repeats: int = 5) -> float:
    """How much faster two threads run a plain numpy workload than one, now: about 1.8-2 on an
    idle 2-core machine, about 1 when another process holds the second core."""
    x = np.random.default_rng(0).random(1 << 15)
    idx = np.random.default_rng(1).integers(0, len(x), len(x))

    def work() -> None:
        for _ in range(40):
            y = x * 1.5 + x.take(idx)
            np.sqrt(y, out=y)

    ratios = []
    with parallel.using_threads(2):
        for _ in range(repeats):
            t = time.perf_counter()
            work()
            work()
            serial = time.perf_counter() - t
            t = time.perf_counter()
            parallel.run_all([work, work])
            ratios.append(serial / (time.perf_counter() - t))
    return statistics.median(ratios)


def print_thread_rows(rows: list[tuple], before: float, after: float) -> None:
    print(
        f"\nBake on threads (litsphere.core.baking.parallel, {parallel.threads()} threads) against serial "
        "(LITSPHERE_THREADS=1), fill pull-push + blur σ=2; frames alternate serial / threaded; "
        "ms wall; results bit-identical. Second-core headroom (2 threads on plain numpy work, "
        f"× over 1 thread): {before:.2f} before, {after:.2f} after the table\n"
    )
    print(
        "| case | R | serial, median | threaded, median | serial, best | threaded, best | × (medians) |"
    )
    print("|---|---|---|---|---|---|---|")
    for label, res, ser, par in rows:
        ms, mp = statistics.median(ser), statistics.median(par)
        print(
            f"| {label} | {res}² | {ms:.1f} | {mp:.1f} | {min(ser):.1f} | {min(par):.1f} | {ms / mp:.2f} |"
        )


def print_threads(repeats: int) -> None:
    before = headroom()
    rows = thread_rows(repeats)
    print_thread_rows(rows, before, headroom())


def accuracy_rows(res: int) -> list[tuple]:
    truth, inside = synthetic.analytic_sphere(res)
    rows = []
    for rings, sectors in [(2, 6), (3, 9), (4, 12), (6, 18), (8, 24), (12, 36), (16, 48)]:
        row = [f"{rings} × {sectors}", sectors * (2 * rings - 1), f"{90 / rings:.1f}°"]
        for mode in ("half", "projected"):
            sph, images = synthetic.synthetic_sphere(rings, sectors, res, 2 * res, midpoints=mode)
            rgb = bake_sphere(sph, images).rgb
            row += [
                synthetic.disk_error(rgb, truth, inside, 0.95),
                synthetic.disk_error(rgb, truth, inside),
            ]
        rows.append(tuple(row))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, no 1024² case")
    ap.add_argument("--accuracy", action="store_true", help="also print the accuracy table")
    ap.add_argument("--gpu", action="store_true", help="add rows for the GPU bake (needs EGL)")
    ap.add_argument(
        "--drag", action="store_true", help="only the editor-drag table (one vertex, blur 2)"
    )
    args = ap.parse_args(argv)
    heap.keep_freed_memory()  # as the litsphere command does
    warnings.simplefilter("ignore")
    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"numpy {np.__version__}, load average at start {load:.1f}\n"
    )
    repeats = 3 if args.quick else 7
    if args.drag:
        with parallel.using_threads(1):
            print_drag_rows(drag_rows(repeats))
        print_threads(repeats)
        return 0
    with parallel.using_threads(1):  # the feature tables: serial (the threads get their own)
        rows = speed_rows(repeats, big=not args.quick, gpu=args.gpu)
    print(
        "| bake | R | triangles | ms wall, best | ms wall, median | ms CPU, best | × plain (CPU) | target (CPU) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, res, n, (best, med, cpu), (_, _, plain) in rows:
        target = TARGETS.get((label, res, n))
        verdict = (
            "" if target is None else f"≤ {target:g} ms: {'met' if cpu <= target else 'missed'}"
        )
        print(
            f"| {label} | {res}² | {n} | {best:.1f} | {med:.1f} | {cpu:.1f} | {cpu / plain:.2f} | {verdict} |"
        )
    with parallel.using_threads(1):
        print_drag_rows(drag_rows(repeats))
    print_threads(repeats)
    if args.accuracy:
        res = 256
        print(
            f"\nError of the bake against the analytic lit sphere ({res}², art {2 * res}², "
            "8-bit sRGB steps, RMS / max; 'disk ≤ 0.95' leaves out the silhouette's anti-aliasing)\n"
        )
        print(
            "| rings × sectors | triangles | ring width | t = 0.5: disk ≤ 0.95 | t = 0.5: whole disk "
            "| projected t: disk ≤ 0.95 | projected t: whole disk |"
        )
        print("|---|---|---|---|---|---|---|")
        for row in accuracy_rows(res):
            cells = [f"{a:.2f} / {b:.1f}" for a, b in row[3:]]
            print(f"| {row[0]} | {row[1]} | {row[2]} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
