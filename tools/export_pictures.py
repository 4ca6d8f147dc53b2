"""The picture of docs/export.md: a demo lit sphere, its two passes, Blender's tinted render of
the two-pass EXR beside litsphere's, and the light turned.

    python tools/export_pictures.py [--sphere apple] [--colour 90,160,230]

Needs bpy (the dev extras, Python 3.11); Blender runs in a child process (tests/blender_child.py).
Writes docs/images/export_blender.png and prints the Blender comparison.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from litsphere.demo import demo_path
from PIL import Image

from litsphere.bench.split import LobeCase, capture_case
from litsphere.cli import main as cli
from litsphere.core.files.colour import linear_to_srgb8, srgb_to_linear
from litsphere.core.files.exr import save_matcap_exr, split_for_export
from litsphere.core.files.images import save_png
from litsphere.core.projectfile.project import Project

REPO = Path(__file__).resolve().parents[1]
SIZE = 256


def tile(rgb_linear: np.ndarray) -> Image.Image:
    return Image.fromarray(linear_to_srgb8(np.clip(rgb_linear, 0, 1))).resize((SIZE, SIZE))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sphere", default="painted",
                   help="a demo sphere, or 'painted': warm grey clay painted as Lambert + a "
                        "white Blinn-Phong lobe (bench/split.py) and captured like art")
    p.add_argument("--colour", default="90,160,230")
    p.add_argument("--light", default="40,20")
    args = p.parse_args()
    if args.sphere == "painted":
        clay = LobeCase("clay", (-0.45, 0.55, 0.70), (0.60, 0.56, 0.50), (0.05, 0.05, 0.06),
                        0.32, 40.0)
        rgb = capture_case(clay, 512, 1024)
    else:
        rgb = Project.load(demo_path()).bake(args.sphere)
    split = split_for_export(rgb)
    colour = tuple(int(c) for c in args.colour.split(","))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        save_matcap_exr(d / "m.exr", split)
        save_png(d / "m.png", rgb)
        trimesh.creation.icosphere(subdivisions=6).export(d / "ball.obj")
        lin = srgb_to_linear(np.array(colour) / 255.0)
        run = subprocess.run([sys.executable, str(REPO / "tests" / "blender_child.py"),
                              str(d / "m.exr"), str(d / "blender.png"),
                              ",".join(f"{c:.6f}" for c in lin), str(SIZE)],
                             capture_output=True, text=True, check=True)
        print(run.stdout.strip().splitlines()[-1])
        common = ["--size", f"{SIZE}x{SIZE}", "--ortho", "--background", "0,0,0"]
        cli(["render", str(d / "ball.obj"), "--sphere", str(d / "m.exr"), "--colour",
             args.colour, "-o", str(d / "ours.png"), *common])
        cli(["render", str(d / "ball.obj"), "--sphere", str(d / "m.exr"), "--colour",
             args.colour, f"--light={args.light}", "-o", str(d / "light.png"), *common])
        blender = Image.open(d / "blender.png").convert("RGBA")
        flat = Image.new("RGB", blender.size)
        flat.paste(blender, mask=blender.split()[3])
        ours = Image.open(d / "ours.png").convert("RGB")
        light = Image.open(d / "light.png").convert("RGB")
        a = np.asarray(blender, dtype=float)
        sel = a[..., 3] >= 250
        diff = np.abs(np.asarray(ours, dtype=float) - a[..., :3])[sel]
        print(f"Blender vs litsphere, {args.sphere}, colour {args.colour}: mean "
              f"{diff.mean():.2f}, 99th percentile {np.percentile(diff, 99):.1f} levels")
    tiles = [tile(rgb), tile(split.diffuse), tile(split.specular), flat, ours, light]
    sheet = Image.new("RGB", (SIZE * len(tiles) + 8 * (len(tiles) - 1), SIZE), (255, 255, 255))
    for i, t in enumerate(tiles):
        sheet.paste(t, (i * (SIZE + 8), 0))
    out = REPO / "docs" / "images" / "export_blender.png"
    sheet.save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
