"""Start the editor: a normal session, or N frames and a screenshot (``--screenshot``)."""

from __future__ import annotations

from pathlib import Path

from imgui_bundle import hello_imgui, immapp

from litsphere.core.files.atomic import ensure_folder
from litsphere.core.files.images import save_pixels
from litsphere.editor.app import App
from litsphere.editor.state import files, userdirs


def write_screenshot(path: Path, pixels) -> None:
    """The window's pixels ``(H, W, 3|4) uint8`` -> ``path`` (type by suffix), atomically; a
    WriteError naming ``path`` when it cannot be written."""
    ensure_folder(path.parent)
    save_pixels(path, pixels)


def run_editor(project=None, *, screenshot: Path | None = None, frames: int = 10,
               size: tuple[int, int] = (1440, 900), sphere: str | None = None,
               select: int | None = None, walkthrough: bool = False) -> int:
    """Run the editor on ``project`` (None: a new empty one). Returns the exit status."""
    if project is None:
        project = files.empty_project()
    scripted = screenshot is not None
    app = App(project, recover=not scripted, autosave=not scripted)
    params = app.runner_params(size=size, ini=not scripted, fit=not scripted)
    if sphere is not None:
        app.state.select_sphere(sphere)
    if select is not None:
        app.state.select_spherical(select)
    app.show_help = walkthrough
    if scripted:
        def count(a):
            if (a.frame_count >= frames and a.gpu is not None and not a.loading()  # meshes shown
                    and not a.baking.drafts() and not a.baking.busy):  # at their own sizes
                hello_imgui.get_runner_params().app_shall_exit = True

        app.on_frame = count
    immapp.run(params, immapp.AddOnsParams())
    if scripted:
        pixels = hello_imgui.final_app_window_screenshot()
        write_screenshot(Path(screenshot), pixels)
        print(f"wrote {screenshot} ({pixels.shape[1]}x{pixels.shape[0]})")
    else:
        if not app.state.dirty:
            userdirs.clear_recovery()
    return 0
