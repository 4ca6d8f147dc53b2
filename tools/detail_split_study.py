"""Which lighting fit separates a lit sphere's lighting from its detail best? Prints a table.

A synthetic lit sphere with a known answer: the lighting is ``core.synthetic.shade`` (half-Lambert
key, cool fill, a soft highlight about 6° wide) and the detail is band-limited noise (brush-sized
features, a Gaussian of ``--feature`` texels over white noise, ``--amplitude`` in linear light)
added to it. Each candidate fit (spherical-harmonic order, or the angular Gaussian blur of
``core.blur``) is scored inside the disk by the RMS error of its lighting against the true
lighting and by how much of the true detail its detail keeps (correlation). Usage:

    .venv/bin/python tools/detail_split_study.py [--resolution 192]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from litsphere.core.baking.blur import angular_blur
from litsphere.core.geometry.synthetic import textured_sphere
from litsphere.core.shading.detail import fit_lighting


def score(est_light: np.ndarray, lighting: np.ndarray, detail: np.ndarray, original: np.ndarray,
          inside: np.ndarray) -> tuple[float, float]:
    """(RMS lighting error in 1/255 of linear light, correlation of the detail with the truth)."""
    err = (est_light - lighting)[inside]
    est_detail = (original - est_light)[inside].ravel()
    corr = float(np.corrcoef(est_detail, detail[inside].ravel())[0, 1])
    return float(np.sqrt((err**2).mean()) * 255.0), corr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=192)
    ap.add_argument("--feature", type=float, default=1.0, help="detail feature size, texels")
    ap.add_argument("--amplitude", type=float, default=0.04)
    args = ap.parse_args()
    lighting, detail, inside = textured_sphere(args.resolution, args.feature, args.amplitude)
    original = np.clip(lighting + detail, 0.0, 1.0)
    print(f"synthetic sphere {args.resolution}², detail feature {args.feature} texels, "
          f"amplitude {args.amplitude} (linear)")
    print(f"{'fit':<22} {'lighting RMS err (/255)':>24} {'detail corr':>12} {'ms':>8}")
    rows = [(f"SH order {k}", lambda o=original, k=k: fit_lighting(o, k)) for k in
            (2, 4, 6, 8, 12, 16, 20)]
    rows += [(f"angular blur {d}°", lambda o=original, d=d: angular_blur(o, np.radians(d)))
             for d in (3, 5, 10, 20)]
    for name, fit in rows:
        t = time.perf_counter()
        est = fit()
        ms = (time.perf_counter() - t) * 1000.0
        rms, corr = score(est, lighting, detail, original, inside)
        print(f"{name:<22} {rms:>24.2f} {corr:>12.3f} {ms:>8.0f}")


if __name__ == "__main__":
    main()
