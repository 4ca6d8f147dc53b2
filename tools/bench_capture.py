"""Circle-capture benchmark (issue 10): every measured property of the capture, as printed tables.

Run:  .venv/bin/python tools/bench_capture.py [--quick] [--repeats N]

1. convergence: a painted sphere of known analytic shading (``core.synthetic``) captured with
   rings x sectors from 2 x 8 to 16 x 64, baked at 256², error on the inner 95% of the disk against
   the analytic sphere (8-bit sRGB steps, before rounding) beside the bake time; arc midpoints
   and t = 0.5 side by side, and the rate (error ratio per halving of the triangle size);
2. the MatCap round trip: every MatCap of tests/data/matcaps imported (``core.matcap``), baked
   at its own size, compared with the file on the inner 95% of the disk (8-bit RMS and max) at
   the default density and denser;
3. the automatic circle: painted spheres at random sizes, centres and radii, found on their alpha
   mask and over a random background (edges): centre and radius errors in pixels and % of r;
   and the circle found on each real artwork of tests/data/art.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # real art, meshes and MatCaps (tests/data/LICENSES.md)

from litsphere.bench import capture as cap  # noqa: E402
from litsphere.core.geometry.circle import DEFAULT_RINGS, DEFAULT_SECTORS  # noqa: E402


def convergence_table(repeats: int, quick: bool) -> str:
    dens = cap.DENSITIES[:3] if quick else cap.DENSITIES
    arc = cap.convergence(dens, midpoints="arc", repeats=repeats)
    half = cap.convergence(dens, midpoints="half", repeats=repeats)
    base = arc[0].ms
    lines = [
        "| rings×sectors | triangles | RMS arc | max arc | RMS t=½ | max t=½ | half/arc | rate | ms (arc) | × 2×8 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, (a, h) in enumerate(zip(arc, half, strict=True)):
        rate = "–" if i == 0 else f"{arc[i - 1].rms / a.rms:.2f}"
        lines.append(
            f"| {a.rings}×{a.sectors} | {a.triangles} | {a.rms:.3f} | {a.max:.2f} | {h.rms:.3f} | "
            f"{h.max:.2f} | {h.rms / a.rms:.2f} | {rate} | {a.ms:.0f} | {a.ms / base:.2f} |"
        )
    return "\n".join(lines)


def matcap_table(quick: bool) -> str:
    densities = [(DEFAULT_RINGS, DEFAULT_SECTORS), (8, 32)] + (
        [] if quick else [(12, 48), (16, 64)]
    )
    paths = sorted((DATA / "matcaps").glob("*.png"))
    head = "| MatCap | " + " | ".join(f"{k}×{m} RMS / max" for k, m in densities) + " |"
    lines = [head, "|---|" + "---|" * len(densities)]
    per: dict[tuple[int, int], list[float]] = {d: [] for d in densities}
    for p in paths:
        cells = []
        for k, m in densities:
            rt = cap.matcap_round_trip(p, k, m)
            per[(k, m)].append(rt.rms)
            cells.append(f"{rt.rms:.2f} / {rt.max:.0f}")
        lines.append(f"| {p.stem} | " + " | ".join(cells) + " |")
    lines.append(
        "| **median** | "
        + " | ".join(f"**{statistics.median(per[d]):.2f}**" for d in densities)
        + " |"
    )
    lines.append("| **worst** | " + " | ".join(f"**{max(per[d]):.2f}**" for d in densities) + " |")
    return "\n".join(lines)


def circle_table(quick: bool) -> str:
    trials = cap.circle_trials(6 if quick else 24, seed=10)
    lines = [
        "| method | trials | centre error px (median / worst) | radius error px (median / worst) | worst radius error % of r |",
        "|---|---|---|---|---|",
    ]
    for method in ("alpha", "edges"):
        ts = [t for t in trials if t.method == method]
        c = [t.centre_error for t in ts]
        r = [abs(t.radius_error) for t in ts]
        pct = max(abs(t.radius_error) / t.truth.r * 100 for t in ts)
        lines.append(
            f"| {method} | {len(ts)} | {statistics.median(c):.3f} / {max(c):.3f} | "
            f"{statistics.median(r):.3f} / {max(r):.3f} | {pct:.3f} |"
        )
    lines += ["", "| artwork | size | method | circle found (CX,CY,R) |", "|---|---|---|---|"]
    for name, (w, h), c, method in cap.art_circles(DATA / "art"):
        lines.append(f"| {name} | {w}×{h} | {method} | {c.cx:.1f},{c.cy:.1f},{c.r:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer densities, MatCap sizes and trials")
    ap.add_argument("--repeats", type=int, default=3, help="timed bakes per density (median)")
    args = ap.parse_args(argv)
    import os
    import platform

    print(
        f"tools/bench_capture.py: {os.cpu_count()} CPU cores, {platform.machine()}, numpy {np.__version__}\n"
    )
    print("## 1. Convergence (painted sphere, 256², inner 95% of the disk, 8-bit sRGB steps)\n")
    print(convergence_table(args.repeats, args.quick), "\n")
    print("## 2. MatCap round trip (baked at the MatCap's size, inner 95% of the disk, 8-bit)\n")
    print(matcap_table(args.quick), "\n")
    print("## 3. Automatic circle\n")
    print(circle_table(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
