"""Renderer benchmark: frame times at 1024² beside a bare flat-colour draw, normals, plain vs all.

Run:  .venv/bin/python tools/bench_render.py [--quick] [--size 1024] [--frames 20]

Prints three tables (times are medians; the "bare" draw is the same mesh, buffers and pass with
a one-colour program, measured in the same run):
  1. frame time and fps for the bunny (75k faces) and a subdivided bunny (1.2M faces);
  2. smooth-normal computation for 1.2M faces: ours (bincount) vs np.add.at vs trimesh;
  3. a plain scene (one sphere, plain lookup, no MSAA) vs a scene using every feature;
  4. re-shade (``render(..., reuse_geometry=True)`` with the geometry unchanged, the lit sphere
     replaced between frames as the editor's drag does) vs a full render, bunny at 640x520.

  5. texture that sticks (issue 13): every part sticky vs none, and the split's one-off cost.

``--reshade-only`` prints table 4 alone (a few seconds), ``--stick-only`` table 5.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # real art, meshes and MatCaps (tests/data/LICENSES.md)

from litsphere.core.files.images import load_sphere_png  # noqa: E402
from litsphere.render.camera import OrbitCamera  # noqa: E402
from litsphere.render.context import create_headless_context  # noqa: E402
from litsphere.render.meshio.meshes import build_mesh, load_mesh, smooth_normals  # noqa: E402
from litsphere.render.renderer import SceneRenderer  # noqa: E402


def frame_ms(renderer, camera, size, frames, pick=False, **kw) -> float:
    """Median milliseconds per frame (render [+ one pick] + finish), after two warm-ups."""
    return interleaved_ms(renderer, camera, size, frames, [(None, kw)], pick)[0][0]


def interleaved_ms(renderer, camera, size, frames, configs, pick=False) -> list[tuple[float, float]]:
    """(median, best) ms per frame of each ``(sphere for '*', render kwargs)`` config, in turns
    (frame k of every config before frame k + 1), so that load from other processes on this
    shared machine falls on all of them alike."""
    times: list[list[float]] = [[] for _ in configs]
    for k in range(frames + 2):
        camera.yaw = 3.0 * k
        for i, (sphere, kw) in enumerate(configs):
            if sphere is not None:
                renderer.assign(None, "*", sphere if sphere else None)
            t = time.perf_counter()
            renderer.render(camera, size, **kw)
            if pick:
                renderer.pick(size[0] // 2, size[1] // 2)
            renderer.ctx.finish()
            if k >= 2:
                times[i].append(time.perf_counter() - t)
    return [(1000 * statistics.median(t), 1000 * min(t)) for t in times]


def subdivided_bunny(times: int):
    import trimesh

    bunny = trimesh.load(str(DATA / "meshes" / "bunny00.off"), process=False)
    v, f = np.asarray(bunny.vertices), np.asarray(bunny.faces)
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    return v, f


def table(title: str, header: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    print(f"\n{title}")
    print("  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))


def bench_frames(ctx, size, frames, quick) -> None:
    matcap = load_sphere_png(DATA / "matcaps" / "clay_studio.png")
    bunny = load_mesh(DATA / "meshes" / "bunny00.off")
    v, f = subdivided_bunny(1 if quick else 2)
    big = build_mesh([("bunny", v, f, None)])
    rows = []
    for label, mesh in (("bunny00.off", bunny), (f"bunny subdivided x{1 if quick else 2}", big)):
        r = SceneRenderer(ctx)
        r.set_meshes([mesh])
        r.set_sphere("clay", matcap)
        n = max(5, frames // (4 if mesh.face_count > 500_000 else 1))
        for msaa in (1, 4):
            # "" = no sphere: the bare flat-colour program, same buffers, same pass.
            bare, plain, persp = interleaved_ms(r, OrbitCamera(), size, n, [
                ("", {"msaa": msaa}),
                ("clay", {"msaa": msaa, "lookup": "plain"}),
                ("clay", {"msaa": msaa, "lookup": "perspective"}),
            ])
            for lk, (ms, best) in (("plain", plain), ("perspective", persp)):
                rows.append([label, f"{mesh.face_count:,}", str(msaa), lk, f"{bare[0]:.1f}",
                             f"{ms:.1f}", f"{ms / bare[0]:.2f}", f"{best / bare[1]:.2f}",
                             f"{1000 / ms:.1f}", f"{1000 / best:.1f}"])
        r.release()
    table(f"Frames at {size[0]}x{size[1]} (ms: median; ratio = lit sphere / bare flat colour, of "
          "medians and of best frames; fps of the median and of the best frame)",
          ["mesh", "faces", "msaa", "lookup", "bare ms", "lit ms", "ratio", "best ratio",
           "lit fps", "best fps"], rows)


def bench_normals(quick) -> None:
    import trimesh

    v, f = subdivided_bunny(1 if quick else 2)

    def add_at(v, f):
        fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        acc = np.zeros_like(v)
        for k in range(3):
            np.add.at(acc, f[:, k], fn)
        return acc / np.linalg.norm(acc, axis=1, keepdims=True)

    def with_trimesh(v, f):
        return trimesh.Trimesh(v, f, process=False).vertex_normals

    methods = [("litsphere smooth_normals (bincount)", smooth_normals), ("np.add.at", add_at),
               ("trimesh vertex_normals (with scipy)", with_trimesh)]
    best = {name: float("inf") for name, _ in methods}
    for _ in range(3):  # in turns; the best of three, as other processes share the CPUs
        for name, fn in methods:
            t = time.perf_counter()
            out = fn(v, f)
            best[name] = min(best[name], time.perf_counter() - t)
            if fn is add_at:
                assert np.allclose(out, smooth_normals(v, f), atol=1e-9)
    ours = best[methods[0][0]]
    rows = [[name, f"{t * 1000:.0f}", f"{t / ours:.2f}"] for name, t in best.items()]
    table(f"Smooth normals, {len(f):,} faces / {len(v):,} vertices (best of 3)",
          ["method", "ms", "vs ours"], rows)


def bench_features(ctx, size, frames) -> None:
    fig = REPO / "examples" / "demo" / "figure.obj"
    names = ["skin", "jade", "toon", "clay_studio", "metal_shiny"]
    spheres = {n: load_sphere_png(DATA / "matcaps" / f"{n}.png") for n in names}
    rows = []
    for label, flat, lookup, msaa, many in (
        ("plain: 1 sphere, plain lookup, smooth, msaa 1", False, "plain", 1, False),
        ("everything: 4 spheres + 1 solid part, perspective, flat, msaa 4, pick", True,
         "perspective", 4, True),
    ):
        mesh = load_mesh(fig, flat=flat)
        r = SceneRenderer(ctx)
        r.set_meshes([mesh])
        for n, rgb in spheres.items():
            r.set_sphere(n, rgb)
        if many:
            for part, n in zip(mesh.parts[:-1], names, strict=False):
                r.assign(0, part.name, n)  # the last part has no sphere: drawn solid
        else:
            r.assign(None, "*", "skin")
        ms = frame_ms(r, OrbitCamera(), size, frames, msaa=msaa, lookup=lookup, pick=many)
        plan = r.last_plan
        passes = "+".join(plan.passes) + ("+pick" if many else "")
        rows.append([label, str(len(plan.variants) + many), str(len(plan.textures)), passes,
                     f"{ms:.1f}"])
        r.release()
    base = float(rows[0][-1])
    for row in rows:
        row.append(f"{float(row[-1]) / base:.2f}")
    table(f"Scenes ({fig.name}, {mesh.face_count:,} faces, {size[0]}x{size[1]})",
          ["scene", "programs", "textures", "passes", "ms", "ratio"], rows)


def bench_reshade(ctx, size, frames) -> None:
    """Table 4: per frame a new lit sphere (two alternating textures, uploaded outside the
    timing), then a full render or a re-shade; ctx.finish() around each, in turns."""
    bunny = load_mesh(DATA / "meshes" / "bunny00.off")
    a = load_sphere_png(DATA / "matcaps" / "clay_studio.png")
    b = load_sphere_png(DATA / "matcaps" / "jade.png")
    r = SceneRenderer(ctx)
    r.set_meshes([bunny])
    r.assign(None, "*", "s")

    def timed(out: list[float], k: int, *args, **kwargs) -> None:
        """One r.render between ctx.finish() calls; its wall time kept after two warm-up frames."""
        ctx.finish()
        t = time.perf_counter()
        r.render(*args, **kwargs)
        ctx.finish()
        if k >= 2:
            out.append(time.perf_counter() - t)

    rows = []
    for msaa in (1, 4):
        for lookup in ("plain", "perspective"):
            cam = OrbitCamera(yaw=30, pitch=10)
            times: dict[str, list[float]] = {"full": [], "reshade": [], "first": [], "half": []}
            half = (size[0] // 2, size[1] // 2)
            for k in range(frames + 2):
                r.set_sphere("s", a if k % 2 else b)
                # the editor's drag before: half size, no MSAA
                timed(times["half"], k, cam, half, lookup, 1)
                for mode in ("full", "reshade"):
                    r.set_sphere("s", a if k % 2 else b)
                    reuse = mode == "reshade"
                    if reuse and k == 0:
                        r.render(cam, size, lookup, msaa, reuse_geometry=True)  # a new key: draws
                    timed(times[mode], k, cam, size, lookup, msaa, reuse_geometry=reuse)
                    assert not reuse or r.last_plan.passes == ("reshade",)
                cam.yaw += 1e-3  # a new camera: the lookup buffer is redrawn (geometry + re-shade)
                timed(times["first"], k, cam, size, lookup, msaa, reuse_geometry=True)
            med = {m: 1000 * statistics.median(v) for m, v in times.items()}
            best = {m: 1000 * min(v) for m, v in times.items()}
            rows.append([str(msaa), lookup, f"{med['full']:.2f}", f"{med['reshade']:.2f}",
                         f"{best['reshade']:.2f}", f"{med['reshade'] / med['full']:.2f}",
                         f"{best['reshade'] / best['full']:.2f}", f"{med['first']:.2f}",
                         f"{med['first'] / med['full']:.2f}", f"{med['half']:.2f}",
                         f"{med['reshade'] / med['half']:.2f}"])
    r.release()
    table(f"Re-shade vs full render (bunny00.off, {bunny.face_count:,} faces, {size[0]}x{size[1]}, "
          f"{frames} frames each, in turns; ms: median unless 'best'; ratio = re-shade / full; "
          "'geometry changed' = a reuse_geometry frame after a camera change: lookup pass + "
          f"re-shade; 'half size' = a full render at {size[0] // 2}x{size[1] // 2} without MSAA, "
          "the editor's drag-time preview before)",
          ["msaa", "lookup", "full ms", "reshade ms", "reshade best", "ratio", "best ratio",
           "geometry changed ms", "its ratio", "half size msaa 1 ms", "reshade / half"], rows)


def bench_stick(ctx, size, frames) -> None:
    """Texture that sticks (issue 13): a frame with every part sticky vs none, in turns, and
    the one-off split a sticky part's sphere costs whenever it changes."""
    from litsphere.core.projectfile.stick import StickView
    from litsphere.core.shading.detail import split_sphere

    mesh = load_mesh(DATA / "meshes" / "bunny00.off")
    sphere = load_sphere_png(DATA / "matcaps" / "clay_studio.png")
    r = SceneRenderer(ctx)
    r.set_meshes([mesh])
    r.set_sphere("s", sphere)
    r.assign(None, "*", "s")
    cam = OrbitCamera()
    rows, times = [], {False: [], True: []}
    plans = {}
    for k in range(frames + 2):
        cam.yaw = 3.0 * k
        for on in (False, True):
            r.stick_detail(None, "*", StickView(0.0, 0.0).rotation() if on else None)
            t = time.perf_counter()
            r.render(cam, size, msaa=1)
            ctx.finish()
            if k >= 2:
                times[on].append(time.perf_counter() - t)
            plans[on] = r.last_plan
    base = statistics.median(times[False])
    for on, label in ((False, "no sticky part (today)"), (True, "every part sticky")):
        plan, ms = plans[on], statistics.median(times[on])
        rows.append([label, str(len(plan.variants)), str(len(plan.textures)),
                     "+".join(plan.passes), f"{ms * 1000:.1f}", f"{1000 * min(times[on]):.1f}",
                     f"{ms / base:.2f}"])
    split = []
    for _ in range(3):
        t = time.perf_counter()
        split_sphere(sphere)
        split.append(time.perf_counter() - t)
    rows.append(["split of the 512² sphere (once per change)", "-", "-", "-",
                 f"{1000 * min(split):.0f}", f"{1000 * min(split):.0f}", "-"])
    r.release()
    table(f"Texture that sticks (bunny00.off, {mesh.face_count:,} faces, {size[0]}x{size[1]}, "
          "plain lookup, msaa 1)",
          ["scene", "programs", "textures", "passes", "median ms", "best ms", "ratio"], rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer frames, 300k-face mesh instead of 1.2M")
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--frames", type=int, default=20)
    p.add_argument("--reshade-only", action="store_true", help="only the re-shade table")
    p.add_argument("--stick-only", action="store_true", help="only the texture-that-sticks table")
    args = p.parse_args(argv)
    frames = 5 if args.quick else args.frames
    ctx = create_headless_context()
    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"GL: {ctx.info['GL_RENDERER']} | {ctx.info['GL_VERSION']} | {os.cpu_count()} CPUs, "
          f"load average {load:.1f} at start (other processes share the CPUs)")
    if args.reshade_only:
        bench_reshade(ctx, (640, 520), frames)
        return 0
    size = (args.size, args.size)
    if args.stick_only:
        bench_stick(ctx, size, frames)
        return 0
    bench_frames(ctx, size, frames, args.quick)
    bench_normals(args.quick)
    bench_features(ctx, size, frames)
    bench_reshade(ctx, (640, 520), frames)
    bench_stick(ctx, size, frames)
    return 0


if __name__ == "__main__":
    sys.exit(main())
