"""The bake's backend is an object chosen once and passed in (core/baking/backend.py): whatever backend
is passed is what computes every step, whatever the kernel mode says; the compiled backend
equals the numpy reference bit for bit through the one pipeline, the incremental baker included;
the step modules never choose one themselves; the core loads no GL."""

from __future__ import annotations

import ast
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from test_core_incremental import holey_sphere

from litsphere.core.baking import backend as backends
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.geometry import synthetic
from litsphere.core.native import kernels

REPO = Path(__file__).resolve().parents[1]
STEPS = ["bake", "blur", "colour", "fill", "raster", "incremental"]


class Spy(backends.Backend):
    """The numpy reference, counting which of its methods ran."""

    def __init__(self):
        self.calls = Counter()

    def __getattribute__(self, name):
        attr = super().__getattribute__(name)
        if callable(attr) and not name.startswith("_") and hasattr(backends.Backend, name):
            super().__getattribute__("calls")[name] += 1
        return attr


def compiled_or_skip() -> backends.Compiled:
    lib = kernels.ensure()
    if lib is None:
        pytest.skip("no compiled kernels here")
    return backends.Compiled(lib)


SETTINGS = [BakeSettings(resolution=96), BakeSettings(resolution=64, blur=2.5),
            BakeSettings(resolution=48, supersample=2, fill="nearest", blur=1.0),
            BakeSettings(resolution=64, fill="none", blur=1.5, colour="srgb")]


@pytest.mark.parametrize("st", SETTINGS)
def test_the_backend_passed_is_the_one_that_bakes(st):
    sph, images = synthetic.synthetic_sphere(3, 8, 64, 128)
    spy = Spy()
    with kernels.using("compiled" if kernels.ensure() is not None else "numpy"):  # the mode is not asked
        got = bake_sphere(sph, images, st, backend=spy)
    with kernels.using("numpy"):
        want = bake_sphere(sph, images, st)
    assert np.array_equal(got.rgb, want.rgb) and np.array_equal(got.coverage, want.coverage)
    assert spy.calls["composite"] == 1 and spy.calls["rasterize"] == 1
    if st.fill == "pull-push":
        assert spy.calls["pull_levels"] >= 1 and spy.calls["first_reduction"] >= 1
    if st.blur > 0:
        assert spy.calls["gaussian"] >= 1


@pytest.mark.parametrize("st", SETTINGS)
def test_the_compiled_backend_equals_the_numpy_reference(st):
    fast = compiled_or_skip()
    sph, images = holey_sphere(64) if st.resolution == 64 else synthetic.synthetic_sphere(3, 8, 64, 128)
    with kernels.using("numpy"):  # the objects decide, not the mode
        want = bake_sphere(sph, images, st, backend=backends.NUMPY)
        got = bake_sphere(sph, images, st, backend=fast)
    assert np.array_equal(got.rgb, want.rgb) and np.array_equal(got.coverage, want.coverage)


def test_the_incremental_baker_bakes_on_its_backend():
    sph, images = synthetic.synthetic_sphere(3, 8, 64, 128)
    st = BakeSettings(resolution=64, blur=1.5)
    spy = Spy()
    baker = IncrementalBaker(images, backend=spy)
    first = baker.bake(sph, st)
    sph.spherical[2].normals = sph.spherical[2].normals + np.array([0.01, -0.02, 0.0])
    dragged = baker.bake(sph, st)
    with kernels.using("numpy"):
        assert np.array_equal(dragged.rgb, bake_sphere(sph, images, st).rgb)
    assert not np.array_equal(first.rgb, dragged.rgb)
    assert spy.calls["rasterize"] == 2 and spy.calls["over_all"] >= 2 and spy.calls["gaussian"] >= 2


def test_cpu_is_the_one_choice_and_follows_the_mode():
    with kernels.using("numpy"):
        assert backends.cpu() is backends.NUMPY and backends.resolve(None) is backends.NUMPY
    if kernels.ensure() is not None:
        with kernels.using("compiled"):
            assert isinstance(backends.cpu(), backends.Compiled)
            assert backends.cpu() is backends.cpu()  # one object per library
    assert backends.resolve(backends.NUMPY) is backends.NUMPY


@pytest.mark.parametrize("module", STEPS)
def test_no_step_module_chooses_a_backend(module):
    """The numpy-or-compiled decision is made in core/baking/backend.py only: the steps import neither
    the kernel loader nor the compiled wrappers' library getter."""
    tree = ast.parse(next((REPO / "litsphere" / "core").rglob(f"{module}.py")).read_text())
    names = {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
             for alias in node.names} | {
        alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    assert "kernels" not in names and "litsphere.core.native.kernels" not in names
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Compare)
             and isinstance(n.left, ast.Name) and n.left.id == "lib"]
    assert not calls, f"{module}.py compares 'lib' at lines {[c.lineno for c in calls]}"


def test_the_core_pipeline_loads_no_gl():
    code = ("import sys; import litsphere.core.baking.backend, litsphere.core.baking.bake_policy, "
            "litsphere.core.projectfile.project, litsphere.core.baking.incremental; "
            "from litsphere.core.baking import bake_policy; bake_policy.choose(); "
            "bad = [m for m in ('moderngl', 'glcontext', 'litsphere.render') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_backend_module_decides_numpy_or_compiled_in_three_places_at_most():
    """Issue 19: the per-step branches are gone; what is left lives in core/baking/backend.py:
    cpu() (kernels loaded or not), resolve() (a Python sampler: the numpy raster) and
    Compiled.extend_disk (the kernel needs a disk over 2 texels). No other Compiled method
    hands a step back to the numpy reference."""
    path = REPO / "litsphere" / "core" / "baking" / "backend.py"
    tree = ast.parse(path.read_text())
    compiled_cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Compiled")
    falls_back = sorted(
        f.name for f in compiled_cls.body if isinstance(f, ast.FunctionDef)
        for n in ast.walk(f) if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
        and isinstance(n.func.value, ast.Call) and getattr(n.func.value.func, "id", "") == "super")
    assert falls_back == ["extend_disk"], falls_back
    chooses = sorted(f.name for f in tree.body if isinstance(f, ast.FunctionDef)
                     and any(isinstance(n, ast.Name) and n.id == "NUMPY" for n in ast.walk(f)))
    assert chooses == ["cpu", "resolve"], chooses


def test_a_sampler_bakes_on_the_numpy_reference_whatever_the_backend_passed():
    sampler = object()
    assert backends.resolve(backends.Compiled(None), sampler) is backends.NUMPY
    assert backends.resolve(None, sampler) is backends.NUMPY
    explicit = backends.Compiled(None)
    assert backends.resolve(explicit) is explicit
