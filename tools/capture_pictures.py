"""Regenerate docs/images/capture_auto.png: `litsphere capture` (circle found by itself) and
`litsphere bake` on real art of tests/data/art -- each artwork with the circle and triangles it
got, beside the lit sphere baked from them.

Run:  .venv/bin/python tools/capture_pictures.py      (a few seconds)
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

from PIL import Image, ImageDraw

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # real art, meshes and MatCaps (tests/data/LICENSES.md)
OUT = REPO / "docs" / "images" / "capture_auto.png"
ART = ("apple", "orange", "green_pear_01", "astronaut", "coffee")
TILE = 256

from litsphere.cli import main as cli  # noqa: E402
from litsphere.core.projectfile.project import Project  # noqa: E402


def tile(name: str, work: Path) -> Image.Image:
    project = work / f"{name}.litsphere.json"
    sphere_png = work / f"{name}.png"
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli(["capture", str(DATA / "art" / f"{name}.png"), "-o", str(project), "--resolution", "256"]) == 0
        assert cli(["bake", str(project), "-o", str(sphere_png)]) == 0
    p = Project.load(project)
    sphere = next(iter(p.spheres.values()))
    art = Image.open(DATA / "art" / f"{name}.png").convert("RGBA")
    ground = Image.new("RGBA", art.size, (96, 96, 104, 255))
    ground.alpha_composite(art)
    art = ground.convert("RGB")
    draw = ImageDraw.Draw(art)
    for t in sphere.planar:
        draw.polygon([tuple(q) for q in t.points], outline=(255, 230, 40))
    scale = TILE / max(art.size)
    art = art.resize((round(art.width * scale), round(art.height * scale)), Image.LANCZOS)
    out = Image.new("RGB", (2 * TILE + 8, TILE), (48, 48, 54))
    out.paste(art, ((TILE - art.width) // 2, (TILE - art.height) // 2))
    out.paste(Image.open(sphere_png).convert("RGB").resize((TILE, TILE)), (TILE + 8, 0))
    return out


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tiles = [tile(name, Path(tmp)) for name in ART]
    w = tiles[0].width
    sheet = Image.new("RGB", (w, len(tiles) * (TILE + 8) - 8), (48, 48, 54))
    for i, t in enumerate(tiles):
        sheet.paste(t, (0, i * (TILE + 8)))
    sheet.save(OUT, optimize=True)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
