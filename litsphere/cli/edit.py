"""`litsphere edit [PROJECT]`: the interactive editor; `--screenshot PNG --frames N` for scripts."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from litsphere.cli.numbers import integer
from litsphere.core.files.atomic import ensure_folder
from litsphere.core.files.images import image_format
from litsphere.demo import demo_path
from litsphere.errors import InputError, short

NO_DISPLAY = ("error: no display to open the editor on: run `litsphere edit` in a desktop "
              "session, or under a virtual one with `xvfb-run -a litsphere edit`")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("edit", help="open the interactive editor (the bundled demo by default)",
                              description="Capture lit spheres from 2D art and preview them live.")
    p.add_argument("project", nargs="?", help="a .litsphere.json project (default: the bundled demo)")
    p.add_argument("--new", action="store_true", help="start with an empty project")
    p.add_argument("--screenshot", metavar="PNG", help="render --frames frames, save the window, exit")
    p.add_argument("--frames", type=integer, default=10, metavar="N", help="frames before the screenshot")
    p.add_argument("--size", default="1440x900", metavar="WxH", help="window size (default 1440x900)")
    p.add_argument("--sphere", metavar="NAME", help="start editing this lit sphere")
    p.add_argument("--select", type=integer, metavar="INDEX", help="select this spherical triangle")
    p.add_argument("--walkthrough", action="store_true", help="open the walkthrough window")
    return p


#: Largest --size side (pixels): beyond any screen, and a window's buffers grow with it.
MAX_WINDOW = 16384
#: Most --frames before the screenshot (at 60 frames a second, half an hour).
MAX_FRAMES = 100_000


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*([0-9]{1,6})\s*[xX]\s*([0-9]{1,6})\s*", text)
    w, h = (int(m.group(1)), int(m.group(2))) if m else (0, 0)
    if not (200 <= w <= MAX_WINDOW and 150 <= h <= MAX_WINDOW):
        raise InputError(f"--size must be WxH with W >= 200 and H >= 150 (at most {MAX_WINDOW}), "
                         f"got {short(text)}")
    return w, h


def has_display() -> bool:
    """Whether a window can be opened: a display is named and GLFW can initialise on it."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False
    try:
        import importlib

        import imgui_bundle  # noqa: F401  (points glfw at imgui_bundle's GLFW library first)

        glfw = importlib.import_module("glfw")  # after imgui_bundle, whatever isort says

        glfw.ERROR_REPORTING = "ignore"
        ok = bool(glfw.init())
        glfw.terminate()
        return ok
    except Exception:  # noqa: BLE001 - let the runner try and report
        return True


def run(args: argparse.Namespace) -> int:
    from litsphere.core.projectfile.project import Project  # lazy: scipy, +200 ms to every command

    size = _size(args.size)
    if not 1 <= args.frames <= MAX_FRAMES:
        raise InputError(f"--frames must be from 1 to {MAX_FRAMES}, got {args.frames}")
    if args.new:
        project = None
    else:
        project = Project.load(Path(args.project) if args.project else demo_path())
    if args.sphere is not None and project is not None and args.sphere not in project.spheres:
        have = ", ".join(project.spheres) or "none"
        raise InputError(f"--sphere: no lit sphere named {args.sphere!r} (the project has: {have})")
    if args.screenshot:  # a bad name or folder fails now, not after the frames
        image_format(args.screenshot)
        ensure_folder(Path(args.screenshot).parent)
    if not has_display():
        print(NO_DISPLAY, file=sys.stderr)
        return 2
    from litsphere.editor.run import run_editor  # lazy: imgui-bundle: +400 ms to every command

    try:
        return run_editor(project, screenshot=Path(args.screenshot) if args.screenshot else None,
                          frames=args.frames, size=size, sphere=args.sphere, select=args.select,
                          walkthrough=args.walkthrough)
    except RuntimeError as exc:
        if "glfwInit" in str(exc) or "glfw" in str(exc).lower():
            print(NO_DISPLAY, file=sys.stderr)
            return 2
        raise
