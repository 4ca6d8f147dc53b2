"""The editor's frame log (editor.frame_stats): kept only when a recorder is attached, one record
per finished frame with that frame's own work."""

from __future__ import annotations

import time

import numpy as np
import pytest
from editor_helpers import copy_demo, drag, frames, run_editor

from litsphere.core.projectfile.project import Project
from litsphere.editor.frame_stats import FrameRecord, FrameStats, FrameWork
from litsphere.editor.windows import hemisphere


def test_the_recorder_logs_each_frame_after_the_first_and_keeps_a_bounded_log():
    stats = FrameStats(keep=5)
    stats.frame(None, FrameWork())  # the first frame: nothing finished yet
    assert stats.log == []
    for k in range(8):
        t0 = time.process_time()
        while time.process_time() - t0 < 0.002:  # some CPU time to measure
            pass
        stats.frame(10.0 + k, FrameWork(bake_ms=k, preview_ms=2.0 * k, rebaked=k % 2,
                                        worker_ms=0.5 * k, dragged=True))
    assert len(stats.log) == 5 and all(isinstance(r, FrameRecord) for r in stats.log)
    assert [r.wall_ms for r in stats.log] == [13.0, 14.0, 15.0, 16.0, 17.0]  # the newest
    last = stats.log[-1]
    assert (last.bake_ms, last.preview_ms, last.rebaked, last.worker_ms) == (7, 14.0, 1, 3.5)
    assert (last.gui_ms, last.draw_ms) == (0.0, 0.0)  # not measured by this caller
    assert all(r.cpu_ms >= 1.5 for r in stats.log)


@pytest.mark.gui  # a window: runs before any EGL context is made (tests/conftest.py)
def test_an_editor_session_logs_its_frames_only_with_a_recorder(display, tmp_path):
    out = {}

    def body(ctx, app):
        frames(ctx, 5)
        out["before"] = app.frame_stats
        stats = app.frame_stats = FrameStats()
        k0, t0 = app.frame_count, time.perf_counter()
        frames(ctx, 12)
        st = app.state
        st.select_sphere("skin")
        st.select_spherical(0)
        frames(ctx, 3)
        p = hemisphere.vertex_positions(app, st.spherical)[0]
        drag(ctx, p, p + np.array([25.0, 10.0]), steps=6)
        frames(ctx, 3)
        out["elapsed"] = (time.perf_counter() - t0) * 1000.0
        out["frames"] = app.frame_count - k0
        out["log"] = list(stats.log)

    app = run_editor(Project.load(copy_demo(tmp_path, resolution=64)), body)
    assert out["before"] is None and not hasattr(app, "frame_log")
    log = out["log"]
    assert len(log) == out["frames"] - 1  # every frame begun since, but the one still running
    walls = np.array([r.wall_ms for r in log])
    assert np.all(walls > 0) and walls.sum() <= out["elapsed"] + 1e-6
    assert walls.sum() > 0.5 * out["elapsed"]  # the frames fill the time
    rebaked = [r for r in log if r.rebaked]
    assert rebaked, "the drag re-baked the sphere"
    assert all(r.bake_ms > 0 for r in rebaked)
    assert all(r.bake_ms <= r.wall_ms for r in log)
    # the frame in three parts, one after another: bake, GUI, ImGui's draw and swap
    assert all(r.gui_ms > 0 and r.draw_ms > 0 for r in log[1:])
    assert all(r.bake_ms + r.gui_ms + r.draw_ms <= r.wall_ms + 0.05 for r in log[1:])
    parts = np.array([r.bake_ms + r.gui_ms + r.draw_ms for r in log[1:]])
    assert parts.sum() > 0.8 * walls[1:].sum()  # little of a frame is outside them
