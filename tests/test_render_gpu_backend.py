"""The GPU bake is a backend of the one pipeline (render.gpu_bake.GpuBackend): it agrees with
the CPU bake, soft seams included (the separate GPU bake used to skip them), and runs its fill
and blur on the CPU backend it was given."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.core.baking import backend as backends
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.geometry import synthetic
from litsphere.core.native import kernels
from litsphere.tolerances import TOL


class CountingCpu(backends.Backend):
    def __init__(self):
        self.gaussians = 0

    def gaussian(self, *args, **kwargs):
        self.gaussians += 1
        return super().gaussian(*args, **kwargs)


@pytest.mark.gl
def test_the_gpu_backend_applies_soft_seams_like_the_cpu(gl_ctx):
    from litsphere.render.gpu_bake import GpuBackend, gpu_bake

    sph, images = synthetic.synthetic_sphere(3, 8, 64, 128)
    st = BakeSettings(resolution=64, blur=1.5)
    plain = gpu_bake(sph, images, st, ctx=gl_ctx)
    sph.extra["seam_width"] = 8.0
    with kernels.using("numpy"):
        want = bake_sphere(sph, images, st)
    cpu = CountingCpu()
    got = bake_sphere(sph, images, st, backend=GpuBackend(gl_ctx, cpu))
    assert np.abs(got.rgb - want.rgb).max() <= TOL.gpu_bake_agreement
    assert np.abs(got.rgb - plain.rgb).max() > 4 * TOL.gpu_bake_agreement  # the seams show
    assert cpu.gaussians >= 1  # the blur ran on the CPU backend given
