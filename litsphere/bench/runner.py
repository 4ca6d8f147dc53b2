"""`litsphere bench`: run every knob once, in one process, and gather the rows.

``run_bench(quick=True)`` is what ``litsphere bench --quick`` and the CI test run; the full run
is what docs/bench.md and the README table come from (``tools/bench_readme.py``).
"""

from __future__ import annotations

import platform
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from litsphere.bench import bake_knobs, capture, render_knobs
from litsphere.bench.report import Progress, Row, markdown, plot, relate, write_csv
from litsphere.core.atomic import atomic_write_bytes
from litsphere.demo import bunny_path


@dataclass
class BenchResult:
    rows: list[Row]
    machine: str
    config: bake_knobs.Config
    notes: list[str] = field(default_factory=list)

    def markdown(self) -> str:
        kind = "quick" if self.config.quick else "full"
        head = (f"litsphere bench ({kind}): default sphere map {self.config.resolution}², painting "
                f"{self.config.source}², {self.config.rings}×{self.config.sectors} grid; "
                f"median of {self.config.repeats} runs; {self.machine}\n\n")
        notes = "".join(f"- {n}\n" for n in self.notes)
        return head + markdown(self.rows) + ("\n" + notes if notes else "")

    def write(self, out: Path) -> None:
        out = Path(out)
        atomic_write_bytes(out / "bench.md", self.markdown().encode("utf-8"))
        write_csv(self.rows, out / "bench.csv")
        plot(self.rows, out / "bench.png", title=f"litsphere bench ({'quick' if self.config.quick else 'full'})")


def _machine(ctx) -> str:
    import os

    cpu = f"{os.cpu_count()} CPU cores, {platform.machine()}"
    if ctx is None:
        return cpu + ", no OpenGL"
    return f"{cpu}, OpenGL: {ctx.info.get('GL_RENDERER', '?')}"


def _mesh_list(quick: bool):
    from litsphere.render.meshes import load_mesh

    meshes = [("sphere", render_knobs.sphere_mesh(4 if quick else 5))]
    meshes.append(("bunny", load_mesh(bunny_path())))
    return meshes


def run_bench(quick: bool = False, use_gl: bool = True, repeats: int | None = None,
              progress: Progress | None = None) -> BenchResult:
    """Measure every knob; returns the rows (``rel`` filled in) and a description of the machine."""
    cfg = bake_knobs.Config.make(quick, repeats)
    ctx = None
    notes = []
    if use_gl:
        from litsphere.errors import LitsphereError
        from litsphere.render.context import create_headless_context

        try:
            ctx = create_headless_context()
        except LitsphereError as exc:
            notes.append(f"OpenGL unavailable ({exc}): the GPU-bake and render rows are missing.")
    if ctx is not None:
        if "llvmpipe" in ctx.info.get("GL_RENDERER", "").lower():
            notes.append("OpenGL here is Mesa llvmpipe (software): GPU and render times are CPU times.")
    steps = 6 + (2 if ctx is not None else 0)
    bar = progress or Progress(steps)
    rows: list[Row] = []
    inp = bake_knobs.Inputs(cfg)
    bar.step("inputs (painting, exact capture, truth)")
    for label, gen in (
        ("resolution", bake_knobs.resolution_rows),
        ("density", bake_knobs.density_rows),
        ("supersample, filter, colour, fill", bake_knobs.knob_rows),
        ("blur", bake_knobs.blur_rows),
        ("compiled kernels", bake_knobs.kernel_rows),
    ):
        rows.extend(gen(inp))
        bar.step(label)
    rows.extend(capture.capture_rows(quick, cfg.repeats))
    bar.step("circle capture")
    if ctx is not None:
        rows.extend(bake_knobs.gpu_rows(inp, ctx))
        bar.step("GPU bake")
        from litsphere.core.bake import BakeSettings, bake_sphere

        rgb = bake_sphere(inp.case.sphere, inp.case.images, BakeSettings(resolution=cfg.resolution)).rgb
        rows.extend(render_knobs.render_rows(ctx, rgb, _mesh_list(quick), cfg.render_size,
                                             cfg.render_ss, cfg.repeats))
        bar.step("render")
    relate(rows)
    bad = [r for r in rows if not np.isfinite(r.rms)]
    if bad:
        notes.append("rows without an error figure: " + ", ".join(f"{r.group}/{r.setting}" for r in bad))
    while bar.done < bar.total:
        bar.step("done")
    machine = _machine(ctx)
    if ctx is not None:
        ctx.release()
    return BenchResult(rows, machine, cfg, notes)
