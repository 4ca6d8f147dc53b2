"""Peak memory of `litsphere bake` from a large source image, measured in a child process.

    .venv/bin/python tools/bench_memory.py                 # 4000², 8000², 13000² sources
    .venv/bin/python tools/bench_memory.py --sizes 8000    # one size

For each side N it writes an N x N RGB PNG (a smooth gradient with noise, so the file is
realistic and small) and a project with one sphere of three triangles over it, runs
``litsphere bake -o out.png`` (512² sphere) in a fresh child process and prints a table: the peak
resident memory of that child (``getrusage(RUSAGE_CHILDREN).ru_maxrss`` of a wrapper that runs
only it), bytes per source pixel, wall time and the exit status (a refused image exits 2).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

WRAPPER = (
    "import resource, subprocess, sys\n"
    "rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)\n"
    "sys.stderr.buffer.write(rc.stderr[-400:])\n"
    "print(rc.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
)


def write_source(path: Path, side: int) -> None:
    """An RGB gradient ``side`` x ``side`` PNG, written in strips (little memory here)."""
    rng = np.random.default_rng(0)
    strip = max(1, 2_000_000 // side)
    im = Image.new("RGB", (side, side))
    x = np.linspace(0, 255, side, dtype=np.float32)
    for y0 in range(0, side, strip):
        h = min(strip, side - y0)
        ys = np.linspace(y0, y0 + h, h, endpoint=False, dtype=np.float32)[:, None] * 255 / side
        rgb = np.empty((h, side, 3), np.uint8)
        rgb[..., 0] = x[None, :]
        rgb[..., 1] = ys
        rgb[..., 2] = rng.integers(100, 104, size=(h, side), dtype=np.uint8)
        im.paste(Image.fromarray(rgb, "RGB"), (0, y0))
    im.save(path, compress_level=1)


def write_project(folder: Path, side: int) -> Path:
    s = float(side)
    project = {
        "litsphere": 1,
        "images": {"art": "art.png"},
        "spheres": {
            "big": {
                "resolution": 512, "blur": 0.0, "fill": "pull-push",
                "planar": [{"id": "p", "image": "art",
                            "points": [[0.1 * s, 0.9 * s], [0.9 * s, 0.9 * s], [0.5 * s, 0.1 * s]],
                            "midpoints": [0.5, 0.5, 0.5]}],
                "spherical": [{"planar": "p",
                               "normals": [[-0.8, -0.3, 0.52], [0.8, -0.3, 0.52], [0.0, 0.8, 0.6]]}],
            }
        },
        "meshes": [],
    }
    path = folder / "big.litsphere.json"
    path.write_text(json.dumps(project))
    return path


def measure(side: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="litsphere-mem-") as tmp:
        folder = Path(tmp)
        write_source(folder / "art.png", side)
        project = write_project(folder, side)
        cmd = [sys.executable, "-c", WRAPPER, sys.executable, "-m", "litsphere.cli", "bake",
               str(project), "-o", str(folder / "out.png"), "--quiet"]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        rc, kib = (int(v) for v in done.stdout.split())
        return {"side": side, "png_mb": (folder / "art.png").stat().st_size / 1e6, "rc": rc,
                "peak_gb": kib * 1024 / 1e9, "b_per_px": kib * 1024 / side**2, "s": wall,
                "stderr": done.stderr.strip().splitlines()[-1:] }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[4000, 8000, 13000])
    args = ap.parse_args()
    print(f"{'source':>12} {'PNG MB':>7} {'exit':>4} {'peak GB':>8} {'B/px':>6} {'s':>6}  message")
    for side in args.sizes:
        r = measure(side)
        msg = r["stderr"][0] if r["stderr"] else ""
        print(f"{side:>6}x{side:<5} {r['png_mb']:7.1f} {r['rc']:4d} {r['peak_gb']:8.2f} "
              f"{r['b_per_px']:6.1f} {r['s']:6.1f}  {msg[:90]}", flush=True)


if __name__ == "__main__":
    main()
