"""Texture that sticks, measured (issue 13): detail variation across turntables, and pictures.

Run:  .venv/bin/python tools/stick_turntable.py [--frames 24] [--size 400] [--no-pictures]

The lit sphere is captured from the wood grain of ``tests/data/art/coffee.png`` (3 rings x 8
sectors of a 62 px circle, a texture that "swims" with today's lookup). For each shared mesh it
prints :func:`litsphere.render.stick_probe.measure`'s figures (1/255 of linear light), and writes
``docs/images/detail_split.png`` (sphere | lighting | detail x4) and
``docs/images/stick_turntable.gif`` (today's lookup | detail that sticks, side by side).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # real art, meshes and MatCaps (tests/data/LICENSES.md)
OUT = REPO / "docs" / "images"
MESHES = ("bunny00.off", "cow.off", "head.off", "nefertiti.off", "mannequin-devil.off")
BACKGROUND = (48 / 255, 48 / 255, 54 / 255)

from litsphere.cli.render import save_animation  # noqa: E402
from litsphere.core.baking.bake import bake_sphere  # noqa: E402
from litsphere.core.files.colour import linear_to_srgb8  # noqa: E402
from litsphere.core.files.images import load_image  # noqa: E402
from litsphere.core.geometry.synthetic import exact_capture, rings_sectors  # noqa: E402
from litsphere.core.projectfile.project import Sphere  # noqa: E402
from litsphere.core.projectfile.stick import StickView  # noqa: E402
from litsphere.core.shading.detail import split_sphere  # noqa: E402
from litsphere.render.camera import OrbitCamera  # noqa: E402
from litsphere.render.context import create_headless_context  # noqa: E402
from litsphere.render.meshio.meshes import load_mesh  # noqa: E402
from litsphere.render.renderer import SceneRenderer  # noqa: E402
from litsphere.render.stick_probe import measure  # noqa: E402


def wood_sphere(resolution: int = 256) -> np.ndarray:
    """The wood-grain lit sphere (R, R, 3) float32 linear."""
    planar, spherical = exact_capture(rings_sectors(3, 8), 62.0, (535.0, 235.0), "art", "half")
    sphere = Sphere(resolution, 0.0, "pull-push", planar, spherical, name="wood")
    return bake_sphere(sphere, {"art": load_image(DATA / "art" / "coffee.png")}).rgb


def split_picture(rgb: np.ndarray, path: Path, size: int = 256) -> None:
    s = split_sphere(rgb)
    tiles = [linear_to_srgb8(rgb), linear_to_srgb8(s.lighting),
             linear_to_srgb8(np.clip(0.5 + 4.0 * s.detail, 0.0, 1.0))]
    ims = [Image.fromarray(t).resize((size, size), Image.Resampling.LANCZOS) for t in tiles]
    out = Image.new("RGB", (3 * size, size))
    for i, im in enumerate(ims):
        out.paste(im, (i * size, 0))
    out.save(path)


def turntable(r: SceneRenderer, rgb: np.ndarray, mesh: str, path: Path, frames: int = 36,
              size: int = 180, pitch: float = 10.0) -> None:
    r.set_meshes([load_mesh(DATA / "meshes" / mesh)])
    r.set_sphere("wood", rgb)
    r.assign(None, "*", "wood")
    cam = OrbitCamera(pitch=pitch)
    pics = []
    for k in range(frames):
        cam.yaw = 360.0 * k / frames
        row = []
        for stick in (None, StickView(0.0, pitch).rotation()):
            r.stick_detail(None, "*", stick)
            r.render(cam, (size, size), msaa=4, background=BACKGROUND)
            row.append(r.read())
        pics.append(np.concatenate(row, axis=1))
    r.stick_detail(None, "*", None)
    save_animation(path, pics, 80)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--size", type=int, default=400)
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args(argv)
    rgb = wood_sphere()
    ctx = create_headless_context()
    r = SceneRenderer(ctx)
    print(f"GL: {ctx.info['GL_RENDERER']}; wood-grain sphere 256², {args.frames} frames at "
          f"{args.size}², plain lookup, msaa 1; detail glued at yaw 0, pitch 10")
    print("std across frames at fixed vertices, 1/255 of linear light (mean over points); "
          "follows = correlation of the render's change with the lighting render's")
    head = ["mesh", "points", "detail today", "detail sticky", "ratio", "lighting",
            "follows today", "follows sticky"]
    print("  ".join(f"{h:>14}" for h in head))
    for mesh in MESHES:
        r.set_meshes([load_mesh(DATA / "meshes" / mesh)])
        for m in measure(r, rgb, frames=args.frames, size=(args.size, args.size)):
            name = mesh if m.facing == 0 else f"  facing ref > {m.facing}"
            cells = [name, m.points, f"{m.detail_today:.2f}", f"{m.detail_stuck:.2f}",
                     f"{m.detail_stuck / m.detail_today:.2f}", f"{m.lighting:.2f}",
                     f"{m.follows_today:.3f}", f"{m.follows_stuck:.3f}"]
            print("  ".join(f"{c:>14}" for c in cells))
        sys.stdout.flush()
    if not args.no_pictures:
        split_picture(rgb, OUT / "detail_split.png")
        turntable(r, rgb, "head.off", OUT / "stick_turntable.gif")
        print(f"wrote {OUT / 'detail_split.png'}, {OUT / 'stick_turntable.gif'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
