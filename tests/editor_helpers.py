"""Helpers for the editor's GUI tests: run the real editor under the ImGui Test Engine.

The test function runs on the engine's thread: it moves the mouse, clicks and types, and reads
Python state (numpy arrays the GUI thread wrote), never GL objects.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from imgui_bundle import imgui  # noqa: F401  (imported before glfw, see the stack notes)
from imgui_bundle.immapp import testing

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "examples" / "demo"


def copy_demo(tmp: Path, resolution: int | None = 256) -> Path:
    """A private copy of the bundled demo (so tests may save over it); returns its project file.

    Its lit spheres are baked at ``resolution`` (256 by default: the tests' bakes cost a
    quarter of the demo's 512²; None keeps the demo's own).
    """
    import json

    dst = tmp / "demo"
    shutil.copytree(DEMO, dst, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    project = dst / "demo.litsphere.json"
    if resolution is not None:
        data = json.loads(project.read_text())
        for sphere in data["spheres"].values():
            sphere["resolution"] = resolution
        project.write_text(json.dumps(data, indent=1))
    return project


def run_editor(project, test_fn, *, size=(1024, 720), recover: bool = False, autosave: bool = False,
               setup=None):
    """Run the editor on ``project`` and drive it with ``test_fn(ctx, app)``; returns the App.

    Raises what ``test_fn`` raised, or RuntimeError when the Test Engine reported a failure
    (an item not found, say), with the engine's log.
    """
    from litsphere.editor.app import App

    app = App(project, recover=recover, autosave=autosave)
    if setup is not None:
        setup(app)
    params = app.runner_params(size=size, ini=False)
    testing.run(test_function=lambda ctx: test_fn(ctx, app), runner_params=params,
                run_speed=testing.TestRunSpeed.fast, raise_on_error=True)
    return app


def frames(ctx, n: int = 2) -> None:
    for _ in range(n):
        ctx.yield_()


def vec(p) -> imgui.ImVec2:
    return imgui.ImVec2(float(p[0]), float(p[1]))


def click_at(ctx, p) -> None:
    ctx.mouse_move_to_pos(vec(p))
    ctx.mouse_click(0)
    frames(ctx, 1)


def drag(ctx, a, b, steps: int = 6) -> None:
    """Press at screen point a, move to b in ``steps`` frames, release."""
    import numpy as np

    a, b = np.asarray(a, float), np.asarray(b, float)
    ctx.mouse_move_to_pos(vec(a))
    ctx.mouse_down(0)
    frames(ctx, 1)
    for k in range(1, steps + 1):
        ctx.mouse_move_to_pos(vec(a + (b - a) * k / steps))
        frames(ctx, 1)
    ctx.mouse_up(0)
    frames(ctx, 2)


def menu(ctx, path: str) -> None:
    """Click a main-menu item, e.g. ``menu(ctx, "File/Save as...")``."""
    ctx.set_ref("##MainMenuBar")
    ctx.menu_click(path)
    frames(ctx, 2)


def answer_path(ctx, path) -> None:
    """Type ``path`` into the in-app file dialog and press Enter (same as OK)."""
    ctx.set_ref("//Choose a file")
    ctx.item_input_value("##path", str(path))
    frames(ctx, 3)


def click_dialog(ctx, popup: str, button: str) -> None:
    ctx.set_ref("//" + popup)
    ctx.item_click(button)
    frames(ctx, 2)
