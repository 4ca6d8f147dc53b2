"""Frame times of the editor while dragging (issue 4, item 2), scripted through the Test Engine.

The scene: the 75k-face bunny from the shared data wearing the demo's 'skin' lit sphere at 512²
(the other demo spheres stay, as in a real session). The Test Engine drags a planar vertex, an
edge midpoint and a spherical vertex, each over many frames; every frame re-bakes the touched
triangle (in the worker thread, overlapping the frame; the 'sync' rows bake on the GUI thread
for comparison), refills, reblurs, uploads and renders the preview. Prints frame-time
percentiles per phase, with the idle frames of the same run as the baseline.

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python tools/bench_editor.py [--frames 60]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
from imgui_bundle import imgui  # before glfw
from imgui_bundle.immapp import testing

REPO = Path(__file__).resolve().parents[1]
BUNNY = REPO.parent / "shared" / "data" / "meshes" / "bunny00.off"


def build_project(resolution: int):
    from litsphere.core.project import Project

    demo = REPO / "examples" / "demo"
    data = Project.load(demo / "demo.litsphere.json").to_dict()
    for sphere in data["spheres"].values():
        sphere["resolution"] = resolution
    data["meshes"] = [{"path": str(BUNNY), "parts": {"*": "skin"}}]
    return Project.from_dict(data, demo)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60, help="frames per dragged handle")
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--size", default="1280x800", help="window size (default 1280x800)")
    ap.add_argument("--lod", type=int, default=256, help="drag-time bake resolution to compare")
    args = ap.parse_args(argv)
    if not os.environ.get("DISPLAY"):
        print("error: needs a display: run under xvfb-run -a", file=sys.stderr)
        return 2
    from litsphere.editor import hemisphere, source_art
    from litsphere.editor.app import App
    from litsphere.editor.baking import sphere_key

    os.environ.setdefault("LITSPHERE_CONFIG_DIR", "/tmp/litsphere-bench-config")
    app = App(build_project(args.resolution), recover=False, autosave=False)
    w, h = (int(v) for v in args.size.split("x"))
    phases: dict[str, tuple[int, int]] = {}
    releases: list[tuple[int, int]] = []  # the frames of each mouse-up: the exact full bake
    revisions: dict[int, int] = {}  # frame -> hash of the edited sphere as the frame began

    def on_frame(a) -> None:
        sphere = a.state.sphere
        revisions[a.frame_count] = hash(sphere_key(sphere)) if sphere is not None else 0

    app.on_frame = on_frame

    def drag(ctx, a, path):
        ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, a)))
        ctx.mouse_down(0)
        ctx.yield_()
        for p in path:
            ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, p)))
            ctx.yield_()
        ctx.yield_()  # the last drag frame's bake comes in
        k = app.frame_count
        ctx.mouse_up(0)
        ctx.yield_()
        ctx.yield_()
        releases.append((k, app.frame_count))

    def circle(centre, radius, n):
        ang = np.linspace(0, 2 * np.pi, n)
        return centre + radius * np.stack([np.cos(ang) - 1.0, np.sin(ang)], axis=1)

    def body(ctx):
        for _ in range(20):  # settle: first bakes, texture uploads
            ctx.yield_()
        st = app.state
        st.select_sphere("skin")
        st.select_planar(st.sphere.planar[0].id)
        for _ in range(5):
            ctx.yield_()
        k = app.frame_count
        for _ in range(args.frames):
            ctx.yield_()
        phases["idle (baseline)"] = (k, app.frame_count)
        for lod in (0, args.lod):
            st.view.drag_resolution = lod
            tag = "full 512" if lod == 0 else f"drag at {lod}"
            verts, mids = source_art.handle_positions(app, st.planar)
            k = app.frame_count
            drag(ctx, verts[0], circle(verts[0], 25.0, args.frames))
            phases[f"planar vertex, {tag}"] = (k, releases[-1][0])
            verts, mids = source_art.handle_positions(app, st.planar)
            edge = verts[1] - verts[0]
            k = app.frame_count
            ts = 0.5 + 0.35 * np.sin(np.linspace(0, 6.28, args.frames))
            drag(ctx, mids[0], [verts[0] + edge * t for t in ts])
            phases[f"midpoint, {tag}"] = (k, releases[-1][0])
            p = hemisphere.vertex_positions(app, st.spherical)[0]
            k = app.frame_count
            drag(ctx, p, circle(p, 40.0, args.frames))
            phases[f"spherical vertex, {tag}"] = (k, releases[-1][0])
        # the same drags with the bake on the GUI thread (as before the worker thread)
        app.baking.asynchronous = False
        verts, mids = source_art.handle_positions(app, st.planar)
        k = app.frame_count
        drag(ctx, verts[0], circle(verts[0], 25.0, args.frames))
        phases[f"planar vertex, {args.lod}, sync bake"] = (k, releases[-1][0])
        k = app.frame_count
        drag(ctx, p, circle(p, 40.0, args.frames))
        phases[f"spherical vertex, {args.lod}, sync"] = (k, releases[-1][0])
        app.baking.asynchronous = True
        # the same drag with the Preview window closed: what the 75k-face render costs
        render = app.render_preview
        app.render_preview = lambda *a, **k: None
        k = app.frame_count
        drag(ctx, p, circle(p, 40.0, args.frames))
        phases[f"spherical vertex, {args.lod}, no preview"] = (k, releases[-1][0])
        app.render_preview = render

    params = app.runner_params(size=(w, h), ini=False)
    testing.run(test_function=body, runner_params=params, run_speed=testing.TestRunSpeed.fast)
    log = np.array(app.frame_log)
    first = app.frame_count - len(log)  # frame_log[i] is the frame that began at first + i + 1
    print(f"editor frame times: bunny {75408} faces, lit sphere {args.resolution}², window {w}x{h}, "
          f"{os.cpu_count()} CPUs, {_renderer_name(app)}")
    print("drag rows: frames of a drag (the release frames apart: last row) in which a re-baked")
    print("sphere came in. bake: the bake itself (in the worker thread while dragging, overlapping")
    print("the frame; 'sync' rows: on the GUI thread); GUI bake: what the GUI thread spent on it")
    print("(taking the result in, uploads); preview: its draw calls (llvmpipe rasterizes at swap);")
    print("CPU: process CPU time per frame, all threads (llvmpipe's too): steadier than wall time")
    print("on a shared machine; above one core's worth the frame waits for CPU however idle.")
    print("edits: frames in which the drag changed the sphere; bakes: frames in which a new bake came")
    print("in (fewer than edits: the worker fell behind and skipped to the newest edit).")
    print(f"{'phase':32s} {'frames':>6s} {'p50 ms':>8s} {'p90 ms':>8s} {'p99 ms':>8s} {'max ms':>8s}"
          f" {'bake p90':>9s} {'GUI bake p90':>12s} {'preview p90':>11s} {'p50 / idle':>10s} {'<33ms':>6s} {'CPU p50':>8s}")
    base = None
    rel = [log[max(0, k0 - first): max(0, k1 - first)] for k0, k1 in releases]
    phases["release (exact full bake)"] = (0, 0)
    for name, (k0, k1) in phases.items():
        rows = log[max(0, k0 - first): max(0, k1 - first)]
        if name.startswith("release"):
            rows = np.concatenate(rel) if rel else rows
        # frames in which the drag changed the edited sphere: it keeps up when as many bakes came in
        edits = sum(revisions.get(f + 1, 0) != revisions.get(f, 0) for f in range(k0, k1))
        bakes = int(np.sum(rows[:, 3] > 0)) if len(rows) else 0
        if name != "idle (baseline)":
            rows = rows[rows[:, 3] > 0]  # frames in which the drag re-baked the sphere
        if len(rows) == 0:
            continue
        ft = rows[:, 0]
        p50, p90, p99 = np.percentile(ft, [50, 90, 99])
        base = p50 if base is None else base
        bake = np.maximum(rows[:, 5], rows[:, 1])  # worker time, or the GUI thread's when sync
        print(f"{name:32s} {len(rows):6d} {p50:8.1f} {p90:8.1f} {p99:8.1f} {ft.max():8.1f}"
              f" {np.percentile(bake, 90):9.1f} {np.percentile(rows[:, 1], 90):12.1f}"
              f" {np.percentile(rows[:, 2], 90):11.1f}"
              f" {p50 / base:10.2f} {100.0 * np.mean(ft < 33.0):5.0f}% {np.percentile(rows[:, 4], 50):8.1f}"
              f" {edits:6d} {bakes:6d}")
    return 0


def _renderer_name(app) -> str:
    try:
        return app.gpu.ctx.info["GL_RENDERER"]
    except Exception:  # noqa: BLE001
        return "?"


if __name__ == "__main__":
    sys.exit(main())
