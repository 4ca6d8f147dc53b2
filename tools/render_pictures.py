"""Regenerate the renderer's documentation pictures, docs/images/render_*.{png,gif}.

Run:  .venv/bin/python tools/render_pictures.py      (about half a minute on 2 cores, llvmpipe)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # real art, meshes and MatCaps (tests/data/LICENSES.md)
OUT = REPO / "docs" / "images"
BACKGROUND = (48 / 255, 48 / 255, 54 / 255)

from litsphere.bench.render_knobs import sphere_mesh  # noqa: E402
from litsphere.cli import main as cli  # noqa: E402
from litsphere.core.files.images import load_sphere_png  # noqa: E402
from litsphere.render.camera import FIT_MARGIN, OrbitCamera  # noqa: E402
from litsphere.render.context import create_headless_context  # noqa: E402
from litsphere.render.meshio.meshes import load_mesh  # noqa: E402
from litsphere.render.renderer import SceneRenderer  # noqa: E402


def matcap(name: str) -> np.ndarray:
    return load_sphere_png(DATA / "matcaps" / f"{name}.png")


def shot(r: SceneRenderer, mesh, sphere: str, size: int, **kw) -> Image.Image:
    cam = kw.pop("camera", None) or OrbitCamera(**{k: kw.pop(k) for k in list(kw) if k in (
        "yaw", "pitch", "fov", "ortho", "distance_scale")})
    r.set_meshes([mesh])
    r.set_sphere("s", matcap(sphere))
    r.assign(None, "*", "s")
    r.render(cam, (size, size), background=BACKGROUND, **kw)
    return Image.fromarray(r.read())


def label(im: Image.Image, text: str) -> Image.Image:
    d = ImageDraw.Draw(im)
    box = d.textbbox((8, 6), text)
    d.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(30, 30, 34))
    d.text((8, 6), text, fill=(230, 230, 230))
    return im


def row(images: list[Image.Image]) -> Image.Image:
    w = sum(i.width for i in images)
    out = Image.new("RGB", (w, max(i.height for i in images)))
    x = 0
    for im in images:
        out.paste(im, (x, 0))
        x += im.width
    return out


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    r = SceneRenderer(create_headless_context())
    meshes = DATA / "meshes"

    gallery = [
        ("bunny00", "clay_studio", {}),
        ("cow", "jade", {"yaw": 60, "pitch": 15}),
        ("mannequin-devil", "skin", {"pitch": -75}),  # z-up mesh, face on -y
        ("head", "metal_shiny", {"yaw": -30}),
        ("nefertiti", "toon", {}),
    ]
    tiles = [label(shot(r, load_mesh(meshes / f"{m}.off"), mc, 256, lookup="perspective", **kw),
                   f"{m} / {mc}") for m, mc, kw in gallery]
    row(tiles).save(OUT / "render_gallery.png", optimize=True)

    bunny = load_mesh(meshes / "bunny00.off")
    tiles = []
    for mc in ("toon", "metal_shiny"):
        for lk in ("plain", "perspective"):
            tiles.append(label(shot(r, bunny, mc, 320, fov=75, lookup=lk), f"fov 75, --lookup {lk}"))
    row(tiles).save(OUT / "render_lookup.png", optimize=True)

    tiles = [label(shot(r, load_mesh(meshes / "head.off", flat=flat), "clay_studio", 320, yaw=-35),
                   "--flat" if flat else "smooth normals") for flat in (False, True)]
    row(tiles).save(OUT / "render_flat.png", optimize=True)

    # The identity behind the tests: an orthographic unit sphere reproduces its lit sphere.
    sphere = sphere_mesh(6)
    lit = Image.open(DATA / "matcaps" / "metal_shiny.png").convert("RGB").resize((256, 256), Image.LANCZOS)
    r.set_meshes([sphere])
    r.set_sphere("s", load_sphere_png(DATA / "matcaps" / "metal_shiny.png"))
    r.assign(None, "*", "s")
    r.render(OrbitCamera(ortho=True, distance_scale=1 / FIT_MARGIN), (512, 512), msaa=1)
    rendered = r.read()
    src = np.asarray(Image.open(DATA / "matcaps" / "metal_shiny.png").convert("RGB"))
    diff = np.clip(np.abs(rendered.astype(int) - src.astype(int)) * 32, 0, 255).astype(np.uint8)
    row([label(lit, "lit sphere (metal_shiny)"),
         label(Image.fromarray(rendered).resize((256, 256)), "rendered unit sphere"),
         label(Image.fromarray(diff).resize((256, 256)), "|difference| x 32")]).save(
        OUT / "render_identity.png", optimize=True)
    r.release()

    # Through the command line: the demo's still life (ten parts and the bunny), and a turntable.
    demo = REPO / "examples" / "demo" / "demo.litsphere.json"
    rc = cli(["render", str(demo), "-o", str(OUT / "render_demo_parts.png"), "--size", "480x480",
              "--lookup", "perspective", "--yaw", "25", "--pitch", "10"])
    rc |= cli(["render", str(meshes / "cow.off"), "--sphere", str(DATA / "matcaps" / "jade.png"),
               "-o", str(OUT / "render_turntable.gif"), "--size", "200x200", "--turntable", "36",
               "--pitch", "15", "--lookup", "perspective"])
    return rc


if __name__ == "__main__":
    sys.exit(main())
