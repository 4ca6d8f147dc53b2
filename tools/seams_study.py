"""Soft seams against the global blur at equal seam jump (issue 13). Prints a table.

Run:  .venv/bin/python tools/seams_study.py [--resolution 256]

The lit sphere is the wood grain of ``tests/data/art/coffee.png`` captured by 3 rings x 8
sectors (its triangles meet in visible creases: the art is not a sphere). For each seam width,
``core.seams.figures``: the mean colour jump across shared edges, the texture's own step away
from the seams, and the fraction of the detail (high-pass RMS) kept away from the seams (> 2x
the width); then the global disk blur whose seam jump is the same (bisection over sigma) and
the detail it keeps. Times: the seam geometry (once per triangle set and width) and the blend
(every bake).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"

from litsphere.core.baking.bake import bake_sphere  # noqa: E402
from litsphere.core.baking.blur import disk_blur  # noqa: E402
from litsphere.core.baking.seams import _CACHE, figures, geometry, soften  # noqa: E402
from litsphere.core.files.images import load_image  # noqa: E402
from litsphere.core.geometry.synthetic import exact_capture, rings_sectors  # noqa: E402
from litsphere.core.projectfile.project import Sphere  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--picture", metavar="PNG",
                    help="also write sphere | soft seams 3° | global blur at equal jump (σ 3.35)")
    args = ap.parse_args(argv)
    r = args.resolution
    planar, spherical = exact_capture(rings_sectors(3, 8), 62.0, (535.0, 235.0), "art", "half")
    sphere = Sphere(r, 0.0, "pull-push", planar, spherical, name="wood")
    rgb = bake_sphere(sphere, {"art": load_image(DATA / "art" / "coffee.png")}).rgb
    tris = [s.normals for s in sphere.spherical]
    print(f"wood-grain sphere {r}², {len(tris)} triangles; jump/step in 1/255 of linear light")
    head = ["method", "seam jump", "texture step", "detail kept", "geometry ms", "per bake ms"]
    print("  ".join(f"{h:>22}" for h in head))
    base = None
    for width in (3.0, 6.0, 10.0):
        _CACHE.clear()
        t = time.perf_counter()
        geo = geometry(tris, r, width)
        t_geo = time.perf_counter() - t
        t = time.perf_counter()
        soft = soften(rgb, geo)
        t_soft = time.perf_counter() - t
        far = 2.0 * width
        if base is None:
            base = figures(rgb, rgb, geo, far)
            print("  ".join(f"{c:>22}" for c in ["none", f"{base.jump:.2f}", f"{base.step:.2f}",
                                                  "1.000", "-", "-"]))
        f = figures(soft, rgb, geo, far)
        print("  ".join(f"{c:>22}" for c in [f"soft seams {width:g}°", f"{f.jump:.2f}",
                                              f"{f.step:.2f}", f"{f.detail:.3f}",
                                              f"{t_geo * 1000:.0f}", f"{t_soft * 1000:.0f}"]))
        lo, hi = 0.1, 40.0
        for _ in range(14):
            mid = (lo * hi) ** 0.5
            if figures(disk_blur(rgb, mid), rgb, geo, far).jump > f.jump:
                lo = mid
            else:
                hi = mid
        t = time.perf_counter()
        blurred = disk_blur(rgb, hi)
        t_blur = time.perf_counter() - t
        g = figures(blurred, rgb, geo, far)
        print("  ".join(f"{c:>22}" for c in [f"  global blur σ {hi:.2f}", f"{g.jump:.2f}",
                                              f"{g.step:.2f}", f"{g.detail:.3f}", "-",
                                              f"{t_blur * 1000:.0f}"]))
    if args.picture:
        from PIL import Image

        from litsphere.core.files.colour import linear_to_srgb8

        geo = geometry(tris, r, 3.0)
        tiles = [rgb, soften(rgb, geo), disk_blur(rgb, 3.35)]
        out = Image.new("RGB", (3 * r, r))
        for i, t in enumerate(tiles):
            out.paste(Image.fromarray(linear_to_srgb8(t)), (i * r, 0))
        out.save(args.picture)
        print(f"wrote {args.picture}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
