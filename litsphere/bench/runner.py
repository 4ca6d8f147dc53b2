"""`litsphere bench`: run every knob once, in one process, and gather the rows.

``run_bench(quick=True)`` is what ``litsphere bench --quick`` and the CI test run; the full run
is what docs/bench.md and the README table come from (``tools/bench_readme.py``).
"""

from __future__ import annotations

import os
import platform
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from litsphere.bench import bake_knobs, capture, render_knobs, split
from litsphere.bench.report import Row, markdown, plot, relate, write_csv
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.atomic import atomic_write_bytes
from litsphere.demo import bunny_path
from litsphere.errors import LitsphereError
from litsphere.progress import Steps
from litsphere.render.context import create_headless_context
from litsphere.render.meshio.meshes import load_mesh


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

    def write(self, out: Path, plot_too: bool = True) -> list[Path]:
        """bench.md, bench.csv and (``plot_too``, which needs matplotlib) bench.png in ``out``."""
        out = Path(out)
        written = [out / "bench.md", out / "bench.csv"]
        atomic_write_bytes(written[0], self.markdown().encode("utf-8"))
        write_csv(self.rows, written[1])
        if plot_too:
            written.append(out / "bench.png")
            plot(self.rows, written[2],
                 title=f"litsphere bench ({'quick' if self.config.quick else 'full'})")
        return written


def _machine(ctx) -> str:
    cpu = f"{os.cpu_count()} CPU cores, {platform.machine()}"
    if ctx is None:
        return cpu + ", no OpenGL"
    return f"{cpu}, OpenGL: {ctx.info.get('GL_RENDERER', '?')}"


def _mesh_list(quick: bool):
    meshes = [("sphere", render_knobs.sphere_mesh(4 if quick else 5))]
    meshes.append(("bunny", load_mesh(bunny_path())))
    return meshes


def run_bench(quick: bool = False, use_gl: bool = True, repeats: int | None = None,
              progress: Steps | None = None) -> BenchResult:
    """Measure every knob; returns the rows (``rel`` filled in) and a description of the machine."""
    cfg = bake_knobs.Config.make(quick, repeats)
    ctx = None
    notes = []
    if use_gl:
        try:
            ctx = create_headless_context()
        except LitsphereError as exc:
            notes.append(f"OpenGL unavailable ({exc}): the GPU-bake and render rows are missing.")
    if ctx is not None:
        if "llvmpipe" in ctx.info.get("GL_RENDERER", "").lower():
            notes.append("OpenGL here is Mesa llvmpipe (software): GPU and render times are CPU times.")
    steps = 8 + (2 if ctx is not None else 0)
    bar = progress or Steps(steps, "bench")
    rows: list[Row] = []
    with bar.step("inputs (painting, exact capture, truth)"):
        inp = bake_knobs.Inputs(cfg)
    for label, gen in (
        ("resolution", bake_knobs.resolution_rows),
        ("density", bake_knobs.density_rows),
        ("supersample, filter, colour, fill", bake_knobs.knob_rows),
        ("blur", bake_knobs.blur_rows),
        ("compiled kernels", bake_knobs.kernel_rows),
    ):
        with bar.step(label):
            rows.extend(gen(inp))
    with bar.step("circle capture"):
        rows.extend(capture.capture_rows(quick, cfg.repeats))
    with bar.step("diffuse/specular split"):
        rows.extend(split.split_rows(quick))
    with bar.step("turned light"):
        rows.extend(split.light_rows(quick))
    if ctx is not None:
        with bar.step("GPU bake"):
            rows.extend(bake_knobs.gpu_rows(inp, ctx))
        with bar.step("render"):
            rgb = bake_sphere(inp.case.sphere, inp.case.images,
                              BakeSettings(resolution=cfg.resolution)).rgb
            rows.extend(render_knobs.render_rows(ctx, rgb, _mesh_list(quick), cfg.render_size,
                                                 cfg.render_ss, cfg.repeats))
    relate(rows)
    bad = [r for r in rows if not np.isfinite(r.rms)]
    if bad:
        notes.append("rows without an error figure: " + ", ".join(f"{r.group}/{r.setting}" for r in bad))
    if progress is None:
        bar.close()
    machine = _machine(ctx)
    if ctx is not None:
        ctx.release()
    return BenchResult(rows, machine, cfg, notes)
