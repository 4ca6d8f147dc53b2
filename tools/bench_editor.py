"""Frame times of the editor while dragging (issue 4, item 2), scripted through the Test Engine.

The scene: the 75k-face bunny bundled with the demo wearing the demo's 'skin' lit sphere at 512²
(the other demo spheres stay, as in a real session). The Test Engine drags a planar vertex, an
edge midpoint and a spherical vertex, each over many frames. Every drag frame moves the handle
to that frame's mouse, re-bakes what the edit touched (at the drag resolution, on the GUI
thread), uploads it and renders the preview, all before the frame is drawn; the release's exact
bake runs in the worker thread. Prints frame-time percentiles per phase, with the idle frames of
the same run as the baseline, and checks that every drag frame showed its own edit.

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
BUNNY = REPO / "examples" / "demo" / "bunny00.off"
HEADER = ("phase", "frames", "p50 ms", "p90 ms", "p99 ms", "max ms", "bake p90", "preview p90",
          "p50 / idle", "<33ms", "CPU p50", "own edit", "px", "bake p50", "GUI p50", "draw p50")


def build_project(resolution: int):
    from litsphere.core.projectfile.project import Project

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
    ap.add_argument("--lods", default="-1,0,256,128",
                    help="drag-time bake resolutions to compare (0: the sphere's own, -1: auto)")
    ap.add_argument("--dense", action="store_true",
                    help="instead: idle and drag frames with a 4- and a 400-triangle sphere "
                         "selected, in one run (issue 21, item 4)")
    args = ap.parse_args(argv)
    if not os.environ.get("DISPLAY"):
        print("error: needs a display: run under xvfb-run -a", file=sys.stderr)
        return 2
    if args.dense:
        return dense(args)
    from litsphere.core.baking import heap
    from litsphere.editor.app import App
    from litsphere.editor.baking import sphere_key
    from litsphere.editor.frame_stats import FrameStats
    from litsphere.editor.windows import hemisphere, source_art

    os.environ.setdefault("LITSPHERE_CONFIG_DIR", "/tmp/litsphere-bench-config")
    heap.keep_freed_memory()  # as the litsphere command does
    app = App(build_project(args.resolution), recover=False, autosave=False)
    stats = app.frame_stats = FrameStats()
    w, h = (int(v) for v in args.size.split("x"))
    phases: dict[str, tuple[int, int]] = {}
    releases: list[tuple[int, int]] = []  # from each mouse-up to the exact bake being in
    own_edit: dict[int, bool] = {}  # drag frame -> it showed the bake and preview of its state
    shown_res: dict[int, int] = {}  # drag frame -> resolution of the sphere it showed

    def frame_end(a) -> None:
        st, name = a.state, a.state.sphere_name
        if st.drag is not None and name in a.baking.keys:
            own_edit[a.frame_count] = (a.baking.keys[name][0] == sphere_key(st.sphere)
                                       and a.preview_uploads == a.gpu.uploads)
            shown_res[a.frame_count] = a.baking.rgb(name).shape[0]

    app.on_frame_end = frame_end

    def drag(ctx, a, path):
        ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, a)))
        ctx.mouse_down(0)
        ctx.yield_()
        for p in path:
            ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, p)))
            ctx.yield_()
        k = app.frame_count
        ctx.mouse_up(0)
        ctx.yield_()
        for _ in range(200):
            if not app.baking.busy:
                break
            ctx.yield_()
        ctx.yield_()
        releases.append((k, app.frame_count))
        return k

    def circle(centre, radius, n):
        ang = np.linspace(0, 2 * np.pi, n)
        return centre + radius * np.stack([np.cos(ang) - 1.0, np.sin(ang)], axis=1)

    def body(ctx):
        for _ in range(20):  # settle: first bakes, texture uploads
            ctx.yield_()
        while app.loading():  # the bunny loads in the background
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
        for lod in (int(v) for v in args.lods.split(",")):
            st.view.drag_resolution = lod
            tag = {0: f"full {args.resolution}", -1: "auto"}.get(lod, f"drag at {lod}")
            verts, mids = source_art.handle_positions(app, st.planar)
            k = app.frame_count
            phases[f"planar vertex, {tag}"] = (k, drag(ctx, verts[0], circle(verts[0], 25.0, args.frames)))
            verts, mids = source_art.handle_positions(app, st.planar)
            edge = verts[1] - verts[0]
            ts = 0.5 + 0.35 * np.sin(np.linspace(0, 6.28, args.frames))
            k = app.frame_count
            phases[f"midpoint, {tag}"] = (k, drag(ctx, mids[0], [verts[0] + edge * t for t in ts]))
            p = hemisphere.vertex_positions(app, st.spherical)[0]
            k = app.frame_count
            phases[f"spherical vertex, {tag}"] = (k, drag(ctx, p, circle(p, 40.0, args.frames)))
        # orbiting the preview: every frame draws the meshes (half size, no MSAA while it moves)
        x, y, pw, ph = app.preview_rect
        c = np.array([x + pw / 2, y + ph / 2])
        k = app.frame_count
        phases["orbit the preview"] = (k, drag(ctx, c, circle(c, 60.0, args.frames)))
        # the same drag with the Preview window closed: what the 75k-face preview costs
        render = app.render_preview
        app.render_preview = lambda *a, **k: None
        k = app.frame_count
        phases[f"spherical vertex, {tag}, no preview"] = (k, drag(ctx, p, circle(p, 40.0, args.frames)))
        app.render_preview = render

    params = app.runner_params(size=(w, h), ini=False)
    testing.run(test_function=body, runner_params=params, run_speed=testing.TestRunSpeed.fast)
    log = np.array(stats.log)  # columns: the fields of frame_stats.FrameRecord
    first = app.frame_count - len(log)  # stats.log[i] is the frame that began at first + i + 1
    print(f"editor frame times: bunny {75408} faces, lit sphere {args.resolution}², window {w}x{h}, "
          f"{os.cpu_count()} CPUs, {_renderer_name(app)}")
    print("drag rows: the frames of a drag in which the handle moved (the sphere re-baked). bake:")
    print("the GUI thread's bake and upload; preview: its draw calls; CPU: process CPU time per")
    print("frame, all threads (llvmpipe's too). own edit: share of the drag frames that showed the")
    print("sphere and preview of their own edit. release: from mouse-up until the exact bake (in")
    print("the worker thread) is on screen. orbit: every frame of an orbit of the preview.")
    print("px: the resolution(s) the drag frames showed the sphere at. The frame in three: bake")
    print("(and uploads), GUI (the windows built, the preview's draw calls included), draw (ImGui's")
    print("draw and the swap, with llvmpipe's raster of the whole frame, till the next frame).")
    print(" ".join(f"{c:>{32 if i == 0 else 9}s}" if i else f"{c:32s}" for i, c in enumerate(HEADER)))
    base = None
    phases["release (exact bake in worker)"] = (0, 0)
    for name, (k0, k1) in phases.items():
        def rows_of(a: int, b: int) -> np.ndarray:
            return log[max(0, a - first): max(0, b - first)]
        if name.startswith("release"):
            rows = np.concatenate([rows_of(a, b) for a, b in releases]) if releases else log[:0]
            frames = range(0)
        else:
            rows = rows_of(k0, k1)
            frames = range(k0 + 1, k1 + 1)
        if name not in ("idle (baseline)", "orbit the preview") and not name.startswith("release"):
            keep = rows[:, 3] > 0  # frames in which the drag re-baked the sphere
            frames = [f for f, kp in zip(frames, keep, strict=False) if kp]
            rows = rows[keep]
        if len(rows) == 0:
            continue
        ft = rows[:, 0]
        p50, p90, p99 = np.percentile(ft, [50, 90, 99])
        base = p50 if base is None else base
        own = [own_edit[f] for f in frames if f in own_edit and "no preview" not in name]
        own_s = f"{100.0 * np.mean(own):8.0f}%" if own else f"{'-':>9s}"
        res = sorted({shown_res[f] for f in frames if f in shown_res})
        res_s = "/".join(str(r) for r in res) if res else "-"
        print(f"{name:32s} {len(rows):9d} {p50:9.1f} {p90:9.1f} {p99:9.1f} {ft.max():9.1f}"
              f" {np.percentile(rows[:, 1], 90):9.1f} {np.percentile(rows[:, 2], 90):9.1f}"
              f" {p50 / base:9.2f} {100.0 * np.mean(ft < 33.0):8.0f}% {np.percentile(rows[:, 4], 50):9.1f}"
              f" {own_s} {res_s:>9s} {np.percentile(rows[:, 1], 50):9.1f}"
              f" {np.percentile(rows[:, 6], 50):9.1f} {np.percentile(rows[:, 7], 50):9.1f}")
    return 0


def dense_project(resolution: int):
    """The demo (its meshes) with two more lit spheres on the apple: 'sparse', 4 planar
    triangles, and 'dense', a 13 rings x 16 sectors circle capture (400 triangles)."""
    from litsphere.core.geometry.circle import Circle
    from litsphere.core.projectfile.project import Project
    from litsphere.editor.state import captures
    from litsphere.editor.state.state import EditorState

    demo = REPO / "examples" / "demo"
    state = EditorState(Project.load(demo / "demo.litsphere.json"))
    state.select_sphere(state.add_sphere("sparse"))
    state.image_name = "apple"
    for pts in ([[150, 200], [250, 180], [200, 300]], [[260, 200], [360, 220], [300, 320]],
                [[150, 320], [240, 330], [200, 420]], [[270, 340], [350, 330], [320, 430]]):
        state.add_planar(pts)
    state.select_sphere(state.add_sphere("dense"))
    state.image_name = "apple"
    captures.capture(state, Circle(248.0, 298.0, 160.0), rings=13, sectors=16)
    data = state.project.to_dict()
    for sphere in data["spheres"].values():
        sphere["resolution"] = resolution
    return Project.from_dict(data, demo)


def dense(args) -> int:
    """Idle frames with the 4-triangle sphere selected, then with the 400-triangle one, then a
    drag of one of the dense sphere's spherical vertices, all in one run (the load alike)."""
    from litsphere.editor.app import App
    from litsphere.editor.frame_stats import FrameStats
    from litsphere.editor.windows import hemisphere

    os.environ.setdefault("LITSPHERE_CONFIG_DIR", "/tmp/litsphere-bench-config")
    app = App(dense_project(args.resolution), recover=False, autosave=False)
    stats = app.frame_stats = FrameStats()
    w, h = (int(v) for v in args.size.split("x"))
    phases: dict[str, tuple[int, int]] = {}

    def idle(ctx, name: str, n: int, rnd: int) -> None:
        st = app.state
        st.select_sphere(name)
        st.select_planar(st.sphere.planar[len(st.sphere.planar) // 2].id)
        for _ in range(10):  # its first bake and upload
            ctx.yield_()
        while app.baking.busy:
            ctx.yield_()
        k = app.frame_count
        for _ in range(n):
            ctx.yield_()
        phases[f"idle, {name} ({len(st.sphere.spherical)} tri), round {rnd}"] = (k, app.frame_count)

    def body(ctx):
        for _ in range(20):
            ctx.yield_()
        while app.loading():
            ctx.yield_()
        for rnd in range(2):  # twice, interleaved: a load that changes shows as a difference
            idle(ctx, "sparse", args.frames, rnd + 1)
            idle(ctx, "dense", args.frames, rnd + 1)
        st = app.state
        st.view.drag_resolution = 128
        p = hemisphere.vertex_positions(app, st.spherical)[0]
        ang = np.linspace(0, 2 * np.pi, args.frames)
        path = p + 30.0 * np.stack([np.cos(ang) - 1.0, np.sin(ang)], axis=1)
        ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, p)))
        ctx.mouse_down(0)
        ctx.yield_()
        k = app.frame_count
        for q in path:
            ctx.mouse_move_to_pos(imgui.ImVec2(*map(float, q)))
            ctx.yield_()
        phases["drag a dense vertex, 128 px"] = (k, app.frame_count)
        ctx.mouse_up(0)
        for _ in range(5):
            ctx.yield_()

    params = app.runner_params(size=(w, h), ini=False)
    testing.run(test_function=body, runner_params=params, run_speed=testing.TestRunSpeed.fast)
    log = np.array(stats.log)
    first = app.frame_count - len(log)
    with open("/proc/loadavg") as f:
        load = f.read().split()[:3]
    print(f"editor idle frames, sparse vs dense selection: window {w}x{h}, {os.cpu_count()} CPUs, "
          f"{_renderer_name(app)}, load {' '.join(load)}")
    print(f"{'phase':40s} {'frames':>7s} {'p50 ms':>8s} {'p90 ms':>8s} {'GUI p50':>8s} {'draw p50':>9s}")
    for name, (k0, k1) in phases.items():
        rows = log[max(0, k0 - first): max(0, k1 - first)]
        if len(rows) == 0:
            continue
        ft = rows[:, 0]
        print(f"{name:40s} {len(rows):7d} {np.percentile(ft, 50):8.1f} {np.percentile(ft, 90):8.1f}"
              f" {np.percentile(rows[:, 6], 50):8.1f} {np.percentile(rows[:, 7], 50):9.1f}")
    return 0


def _renderer_name(app) -> str:
    try:
        return app.gpu.ctx.info["GL_RENDERER"]
    except Exception:  # noqa: BLE001
        return "?"


if __name__ == "__main__":
    sys.exit(main())
