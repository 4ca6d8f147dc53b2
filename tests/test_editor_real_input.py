"""The editor driven with real X input events (XTest through xdotool) under Xvfb, as a person
drives it: no Test Engine, no hook. It catches what the engine's injected events cannot: key taps
shorter than a frame, focus, a layout that hides a control (issue 21, item 7).

The editor runs as its own process (``litsphere edit``) on a copy of the demo; the test reads
only what a person could: the window's pixels and the files it saves.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import xinput_helpers as xi
from conftest import unavailable
from editor_helpers import copy_demo

from litsphere.core.projectfile.project import Project
from litsphere.editor.state.captures import KEY

pytestmark = pytest.mark.gui

W, H = 1366, 768  # a common laptop screen


def _hemisphere_box(win) -> tuple[int, int, int, int]:
    """x0, y0, x1, y1 of the Hemisphere window in the default layout (editor.layout's splits:
    Preview takes the right 30 %, the Hemisphere 44 % of the rest, over the Inspector)."""
    x0, x1 = int(win.w * 0.70 * 0.56) + 4, int(win.w * 0.70) - 4
    return x0, 50, x1, int(win.h * 0.5)


def _selected_outline(win, pixels) -> np.ndarray:
    """(k, 2) window pixels of the selected spherical triangle's outline (its colour, inside the
    Hemisphere window)."""
    x0, y0, x1, y1 = _hemisphere_box(win)
    pts = xi.coloured(pixels[y0:y1, x0:x1], xi.SELECTED, tol=20)
    return pts + np.array([x0, y0])


def _save(win, project, timeout: float = 15.0) -> dict:
    """Ctrl+S, then the project file once it has been written again."""
    before = project.stat().st_mtime_ns
    win.tap("ctrl+s")
    t0 = time.monotonic()
    while project.stat().st_mtime_ns == before:
        assert time.monotonic() - t0 < timeout, "Ctrl+S did not save"
        time.sleep(0.1)
    return json.loads(project.read_text())


def test_real_input_add_drag_capture_undo_save_quit(display, tmp_path):
    why = xi.available()
    if why is not None:
        unavailable("real X input", "LITSPHERE_REQUIRE_GUI", why)
    project = copy_demo(tmp_path, resolution=128)
    original = Project.load(project)
    n_planar, n_sph = len(original.spheres["apple"].planar), len(original.spheres["apple"].spherical)
    env = dict(os.environ, LITSPHERE_CONFIG_DIR=str(tmp_path / "config"),
               LITSPHERE_FILE_DIALOG="builtin")
    proc = subprocess.Popen([sys.executable, "-m", "litsphere.cli", "edit", str(project),
                             "--size", f"{W}x{H}"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        win = xi.Window("demo.litsphere.json - litsphere")
        assert (win.w, win.h) == (W, H)
        start = win.settle(timeout=40)
        # Add triangle: T, then three clicks on the apple in Source art
        cx, cy = win.w * 0.70 * 0.44 / 2, win.h * 0.55
        win.move(cx, cy)
        win.tap("t")
        for dx, dy in ((-70, -30), (40, -60), (10, 60)):
            win.click(cx + dx, cy + dy)
        added = win.settle(after=start)
        first = _save(win, project)
        outline = _selected_outline(win, added)
        assert len(outline) > 30, "the new spherical triangle is not shown selected"
        # drag one of its vertices (the outline's farthest pixel from its centre) inward
        centre = outline.mean(axis=0)
        far = outline[np.argmax(np.linalg.norm(outline - centre, axis=1))]
        win.drag(far, far + (centre - far) * 0.5)
        dragged = win.settle(after=added)
        # circle capture: C, then drag from a centre to the rim
        win.tap("c")
        win.drag((cx, cy), (cx + 90, cy))
        captured = win.settle(after=dragged)
        win.tap("ctrl+z")  # a quick tap: press and release within one frame
        undone = win.settle(after=captured)
        second = _save(win, project)
        win.tap("ctrl+q")
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            from PIL import Image

            Image.fromarray(win.grab()).save(tmp_path / "not_quit.png")
            raise
    finally:
        if proc.poll() is None:
            proc.kill()
        log = proc.communicate()[0]
    from PIL import Image

    for name, pixels in (("start", start), ("added", added), ("dragged", dragged),
                         ("captured", captured), ("undone", undone)):
        Image.fromarray(pixels).save(tmp_path / f"{name}.png")  # for a person, when it fails
    assert proc.returncode == 0, log
    # what the window showed: each step changed the Hemisphere; the undo restored it
    x0, y0, x1, y1 = _hemisphere_box(win)

    def hemi(p):
        return p[y0:y1, x0:x1].astype(int)

    assert np.abs(hemi(added) - hemi(start)).max() > 100
    assert np.abs(hemi(dragged) - hemi(added)).max() > 100
    assert np.abs(hemi(captured) - hemi(dragged)).mean() > 1.0
    assert np.abs(hemi(undone) - hemi(dragged)).mean() < 0.25 * np.abs(
        hemi(captured) - hemi(dragged)).mean()
    # the first save: one planar triangle more, and its spherical triangle
    a1, a2 = first["spheres"]["apple"], second["spheres"]["apple"]
    assert (len(a1["planar"]), len(a1["spherical"])) == (n_planar + 1, n_sph + 1)
    # the second: the same triangles (the capture was undone by the tap) ...
    assert (len(a2["planar"]), len(a2["spherical"])) == (n_planar + 1, n_sph + 1), log
    assert a2.get(KEY) == a1.get(KEY)
    # ... with exactly one spherical vertex moved (the drag)
    n1 = np.array([s["normals"] for s in a1["spherical"]])
    n2 = np.array([s["normals"] for s in a2["spherical"]])
    moved = np.linalg.norm(n2 - n1, axis=-1) > 1e-6
    assert moved.sum() == 1 and moved[-1].sum() == 1, moved.nonzero()
