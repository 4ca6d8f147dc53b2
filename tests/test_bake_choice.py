"""The one bake policy (core.bake_policy), driven by faked trial timings: the faster backend is
chosen, remembered per GL renderer and CPU path, re-measured when the cache is unreadable (or
hostile: a FIFO, a link to /dev/zero, deep nesting, huge), and used by the editor's Baking, by
`litsphere bake` and by Project.bake; the editor warms the kernels without waiting."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.cli import bake as cli_bake
from litsphere.core.baking import backend as backends
from litsphere.core.baking import bake_policy
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.geometry import synthetic
from litsphere.core.native import kernels
from litsphere.core.projectfile.project import Project
from litsphere.editor.baking import Baking
from litsphere.editor.state.imagecache import ImageCache
from litsphere.editor.state.state import EditorState


@pytest.fixture
def cache(monkeypatch, tmp_path):
    monkeypatch.setenv("LITSPHERE_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


class Trial:
    """A fake trial returning fixed (cpu ms, gpu ms), counting its calls."""

    def __init__(self, cpu: float, gpu: float):
        self.timings, self.calls = (cpu, gpu), 0

    def __call__(self) -> tuple[float, float]:
        self.calls += 1
        return self.timings


class FakeBackend:
    """A GPU backend that bakes on its CPU backend, recording the contexts it baked on."""

    name = "GPU"

    def __init__(self, ctx, cpu, calls):
        self.ctx, self.cpu, self.calls = ctx, cpu, calls

    def composite(self, items, settings, sampler=None):
        self.calls.append(self.ctx)
        return self.cpu.composite(items, settings, sampler)


class FakeGpu:
    """A bake_policy.Gpu without GL: renderer 'renderer of <ctx>', a fixed trial."""

    def __init__(self, trial=None, ctx="a ctx"):
        self.trial_fn, self.ctx, self.calls, self.contexts = trial, ctx, [], 0

    def context(self):
        self.contexts += 1
        return self.ctx

    def renderer(self, ctx):
        return f"renderer of {ctx}"

    def trial(self, ctx, cpu):
        return self.trial_fn()

    def backend(self, ctx, cpu):
        return FakeBackend(ctx, cpu, self.calls)


def choose(renderer: str, trial):
    """The policy with a GPU whose renderer is ``renderer`` and whose trial is ``trial``."""
    gpu = FakeGpu(trial)
    gpu.renderer = lambda ctx: renderer
    return bake_policy.choose(gpu=gpu, ctx="ctx")


def test_the_faster_bake_is_chosen_and_remembered_per_renderer(cache):
    fast_gpu = Trial(cpu=30.0, gpu=5.0)
    choice = choose("NVIDIA RTX", fast_gpu)
    assert choice.use_gpu and choice.measured and choice.label == "GPU"
    again = choose("NVIDIA RTX", fast_gpu)  # read back, not measured again
    assert fast_gpu.calls == 1 and again.use_gpu and not again.measured
    assert (again.cpu_ms, again.gpu_ms) == (30.0, 5.0)
    slow_gpu = Trial(cpu=10.0, gpu=35.0)
    llvmpipe = choose("llvmpipe (LLVM 15.0.6, 256 bits)", slow_gpu)
    assert not llvmpipe.use_gpu and llvmpipe.label == backends.cpu().name and slow_gpu.calls == 1
    assert bake_policy.any_gpu_wins()
    saved = json.loads((cache / bake_policy.FILE).read_text())
    assert len(saved) == 2


def test_a_tie_keeps_the_cpu(cache):
    assert not choose("tie", Trial(cpu=10.0, gpu=9.5)).use_gpu
    assert choose("gpu by far", Trial(cpu=10.0, gpu=8.0)).use_gpu


def test_the_cpu_path_is_part_of_the_key(cache):
    with kernels.using("numpy"):
        choose("GPU X", Trial(cpu=40.0, gpu=10.0))
        assert bake_policy.remembered("GPU X", "numpy").use_gpu
    assert bake_policy.remembered("GPU X", "kernels") is None


@pytest.mark.parametrize("content", [b"{not json", b"[1, 2]", b'{"GPU X | cpu: numpy": 7}'])
def test_an_unreadable_cache_is_measured_again(cache, content):
    cache.mkdir(parents=True)
    (cache / bake_policy.FILE).write_bytes(content)
    trial = Trial(cpu=10.0, gpu=3.0)
    with kernels.using("numpy"):
        assert choose("GPU X", trial).use_gpu
        assert trial.calls == 1
        assert bake_policy.remembered("GPU X").use_gpu  # and written over


def test_an_unwritable_cache_still_chooses(cache):
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text("a file where the cache folder should be")
    trial = Trial(cpu=10.0, gpu=3.0)
    assert choose("GPU X", trial).use_gpu
    assert choose("GPU X", trial).use_gpu and trial.calls == 2  # not remembered


def test_the_editor_uses_the_chosen_bake_and_says_so(cache):
    with kernels.using("numpy"):
        baking = Baking(warm=False)
        assert baking.path == "numpy"
        gpu = FakeGpu()
        baking.choose_bake("the ctx", trial=Trial(cpu=30.0, gpu=5.0), gpu=gpu)
        assert baking.path == "GPU" and baking.choice.use_gpu
        assert baking.choice.backend.ctx == "the ctx" and baking.choice.backend.cpu is backends.NUMPY
        project = Project.load(DEMO / "demo.litsphere.json")
        for sphere in project.spheres.values():
            sphere.resolution = 64
        state = EditorState(project)
        images = ImageCache().get(project, lambda msg: pytest.fail(msg))
        changed = baking.update(state, images)
        assert sorted(changed) == sorted(project.spheres) and len(gpu.calls) == len(changed)
        assert set(gpu.calls) == {"the ctx"} and gpu.contexts == 0  # the editor's own context
        for name, sphere in project.spheres.items():
            want = bake_sphere(sphere, images, BakeSettings.for_sphere(sphere, supersample=1))
            assert np.array_equal(baking.rgb(name), want.rgb)
        other = Baking(warm=False)
        other.choose_bake("ctx", trial=Trial(cpu=5.0, gpu=30.0), gpu=FakeGpu())
        assert other.path == "numpy" and other.gpu_bake is None


def test_the_choice_waits_for_the_cpu_path(cache, monkeypatch):
    monkeypatch.setattr(kernels, "settled", lambda: False)
    baking = Baking(warm=False)
    trial = Trial(cpu=30.0, gpu=5.0)
    baking.choose_bake("ctx", trial=trial)
    assert baking.choice is None and trial.calls == 0


def test_the_editor_warms_the_kernels_in_the_background(cache, monkeypatch):
    """Baking() returns at once while the kernels load; bakes run (on numpy) meanwhile."""
    if not kernels.NOTE.is_file():
        pytest.skip("no compiled kernels installed")
    gate, entered = threading.Event(), threading.Event()
    real = kernels._load_or_build

    def slow_build():
        entered.set()
        gate.wait(10.0)
        return real()

    monkeypatch.setenv("LITSPHERE_KERNEL", "auto")
    monkeypatch.setattr(kernels, "_load_or_build", slow_build)
    kernels._reset_for_tests()
    try:
        t = time.perf_counter()
        Baking()
        assert time.perf_counter() - t < 0.5
        assert entered.wait(10.0)  # the background thread is loading
        assert kernels.get() is None and not kernels.settled()  # not ready: numpy bakes
        sph, images = synthetic.synthetic_sphere(2, 6, 64, 64)
        bake_sphere(sph, images)
        gate.set()
        kernels._warm.join(30.0)
        assert kernels.ready() and kernels.label() == "kernels"
    finally:
        gate.set()
        kernels._reset_for_tests()


def test_the_cli_opens_no_gl_context_for_a_small_bake_on_a_cpu_machine(cache, monkeypatch):
    import litsphere.render.context as context

    def no_gl():
        raise AssertionError("a GL context was made")

    monkeypatch.setattr(context, "create_headless_context", no_gl)
    with kernels.using("numpy"):
        bake, label = cli_bake.choose_bake(bake_policy.predicted_numpy_ms([(512, 1, 0.0)]))
    assert label == "numpy" and bake.func is bake_sphere
    assert bake.keywords["backend"] is backends.NUMPY


def test_the_cli_bakes_on_the_gpu_when_a_trial_chose_it(cache, monkeypatch):
    from litsphere.render import gpu_bake

    monkeypatch.setattr(gpu_bake, "GPU", FakeGpu(ctx="cli ctx"))
    with kernels.using("numpy"):
        choose("renderer of cli ctx", Trial(cpu=40.0, gpu=4.0))
        bake, label = cli_bake.choose_bake(10.0)
    assert label == "GPU" and bake.keywords["backend"].ctx == "cli ctx"


def test_the_policy_predicts_what_pays():
    small = bake_policy.predicted_numpy_ms([(512, 1, 0.0)])
    assert small < bake_policy.BUILD_PAYS_MS
    big = bake_policy.predicted_numpy_ms([(4096, 1, 2.0), (2048, 2, 0.0)])
    assert big > bake_policy.TRIAL_PAYS_MS


def test_without_a_gpu_the_policy_gives_the_cpu_backend_and_no_trial(cache):
    with kernels.using("numpy"):
        choice = bake_policy.choose(10**9)  # however long: no GPU offered, none tried
        assert choice.backend is backends.NUMPY and choice.label == "numpy"
        assert not (cache / bake_policy.FILE).exists()
    if kernels.get() is not None:
        assert isinstance(bake_policy.choose().backend, backends.Compiled)


def test_a_long_bake_tries_the_gpu_a_short_one_does_not(cache):
    gpu = FakeGpu(Trial(cpu=10.0, gpu=1.0))
    with kernels.using("numpy"):
        assert not bake_policy.choose(bake_policy.TRIAL_PAYS_MS / 2, gpu=gpu).use_gpu
        assert gpu.contexts == 0
        assert bake_policy.choose(bake_policy.TRIAL_PAYS_MS * 2, gpu=gpu).use_gpu
        assert gpu.contexts == 1
        assert bake_policy.choose(1.0, gpu=gpu).use_gpu  # remembered: a context, no trial
        assert gpu.contexts == 2 and gpu.trial_fn.calls == 1


def test_a_gpu_that_fails_leaves_the_cpu(cache):
    class Broken(FakeGpu):
        def context(self):
            raise RuntimeError("no EGL")

    with kernels.using("numpy"):
        choice = bake_policy.choose(10**9, gpu=Broken())
    assert not choice.use_gpu and choice.backend is backends.NUMPY


def test_project_bake_goes_through_the_policy(cache, monkeypatch):
    project = Project.load(DEMO / "demo.litsphere.json")
    name = next(iter(project.spheres))
    project.spheres[name].resolution = 32
    seen = []
    real = bake_policy.choose

    def spy(*args, **kw):
        choice = real(*args, **kw)
        seen.append(choice.backend)
        return choice

    monkeypatch.setattr(bake_policy, "choose", spy)
    with kernels.using("numpy"):
        rgb = project.bake(name)
    assert seen == [backends.NUMPY]
    assert np.array_equal(rgb, project.bake(name, backend=backends.NUMPY))
    assert len(seen) == 1  # a backend given: no choice made
