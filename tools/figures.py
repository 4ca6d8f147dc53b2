"""Print the accuracy figures that the README and docs quote (litsphere.bench.figures).

    xvfb-run -a .venv/bin/python tools/figures.py     # or without xvfb: EGL needs no display

Deterministic up to the GL driver (measured on Mesa llvmpipe); the tests bound each figure
just above what this prints.
"""

from __future__ import annotations

from pathlib import Path

from litsphere.bench import figures
from litsphere.core.files.images import load_sphere_png
from litsphere.core.geometry import synthetic
from litsphere.render.context import create_headless_context
from litsphere.render.renderer import SceneRenderer

MATCAPS = Path(__file__).resolve().parents[1] / "tests" / "data" / "matcaps"


def main() -> None:
    analytic = synthetic.analytic_sphere(128)[0]
    jade = load_sphere_png(MATCAPS / "jade.png")
    rows = [
        ("self-capture, analytic 128², 12×48", "RMS / max steps", figures.self_capture(analytic)),
        ("self-capture, analytic 128², 3×12", "RMS / max steps", figures.self_capture(analytic, 3, 12)),
        ("self-capture, jade.png 512², 12×48", "RMS / max steps", figures.self_capture(jade)),
    ]
    renderer = SceneRenderer(create_headless_context())
    metal = load_sphere_png(MATCAPS / "metal_shiny.png")
    rows.append(("identity, metal_shiny 512², icosphere 6 (81,920 faces)", "mean / RMS / p99 / max codes",
                 figures.identity(renderer, metal, 6)))
    for sub in (3, 4, 5):
        rows.append((f"identity, metal_shiny 512², icosphere {sub}", "mean / RMS / p99 / max codes",
                     figures.identity(renderer, metal, sub)))
    normals = load_sphere_png(MATCAPS / "check_normal+y.png")
    for ortho in (True, False):
        rows.append((f"check_normal+y decode, {'ortho' if ortho else 'perspective'}", "median / p95 degrees",
                     figures.normal_decode(renderer, normals, ortho)))
    print("| figure | unit | value |\n|---|---|---|")
    for name, unit, value in rows:
        print(f"| {name} | {unit} | {' / '.join(f'{v:.3g}' for v in value)} |")


if __name__ == "__main__":
    main()
