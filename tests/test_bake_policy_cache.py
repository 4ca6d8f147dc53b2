"""The bake-choice cache file (core.bake_policy, read by core.cache_files) is read like a user's
file: only a regular file, at most MAX_CACHE_BYTES, parsed after an iterative depth check. A
FIFO does not hang `bake`, a link to /dev/zero reads nothing, 100,000 nested '[' is not a
RecursionError; each broken file is ignored, measured again and rewritten as a regular file."""

from __future__ import annotations

import json
import os
import threading

import pytest

from litsphere.core.baking import bake_policy
from litsphere.core.files import cache_files
from litsphere.core.native import kernels


class FakeGpu:
    """A bake_policy.Gpu without GL whose trial says the GPU is 5x faster, counting trials."""

    def __init__(self):
        self.trials = 0

    def context(self):
        return "ctx"

    def renderer(self, ctx):
        return "GPU X"

    def trial(self, ctx, cpu):
        self.trials += 1
        return 50.0, 10.0

    def backend(self, ctx, cpu):
        return cpu  # what bakes does not matter here


@pytest.fixture
def cache(monkeypatch, tmp_path):
    monkeypatch.setenv("LITSPHERE_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "cache").mkdir()
    return tmp_path / "cache" / bake_policy.FILE


def choose_in_thread(gpu) -> bake_policy.Choice:
    """bake_policy.choose on another thread; fails (instead of hanging the suite) when it does
    not return in 20 s."""
    out = []
    t = threading.Thread(target=lambda: out.append(bake_policy.choose(gpu=gpu, ctx="ctx")),
                         daemon=True)
    t.start()
    t.join(20.0)
    assert not t.is_alive(), "choose() hangs on the cache file"
    return out[0]


def assert_measured_and_rewritten(path, gpu, choice):
    assert choice.use_gpu and choice.measured and gpu.trials == 1
    assert path.is_file() and not path.is_symlink()
    saved = json.loads(path.read_text())
    assert saved["GPU X | cpu: numpy"]["use_gpu"] is True
    again = bake_policy.choose(gpu=gpu, ctx="ctx")  # and read back
    assert again.use_gpu and not again.measured and gpu.trials == 1


def test_a_fifo_does_not_hang_and_is_replaced(cache):
    os.mkfifo(cache)
    gpu = FakeGpu()
    try:
        with kernels.using("numpy"):
            choice = choose_in_thread(gpu)
            assert_measured_and_rewritten(cache, gpu, choice)
    finally:
        if cache.exists() and not cache.is_file():  # old code: unblock the reader it left
            fd = os.open(cache, os.O_WRONLY | os.O_NONBLOCK)
            os.close(fd)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_link_to_dev_zero_reads_nothing_and_is_replaced(cache):
    os.symlink("/dev/zero", cache)
    assert cache_files.read_regular(cache) is None
    gpu = FakeGpu()
    with kernels.using("numpy"):
        assert_measured_and_rewritten(cache, gpu, choose_in_thread(gpu))


@pytest.mark.parametrize("text", ["[" * 100_000, '{"GPU X | cpu: numpy": ' + "[" * 100_000,
                                  "{" * 50_000 + "]" * 50_000, '{"a": ' * 100_000])
def test_deep_nesting_is_no_recursion_error(cache, text):
    cache.write_text(text)
    assert cache_files.read_json(cache) is None
    gpu = FakeGpu()
    with kernels.using("numpy"):
        assert_measured_and_rewritten(cache, gpu, bake_policy.choose(gpu=gpu, ctx="ctx"))


def test_a_cache_file_too_big_is_not_read(cache):
    entry = {"GPU X | cpu: numpy": {"use_gpu": False, "cpu_ms": 1.0, "gpu_ms": 9.0}}
    cache.write_text(json.dumps(entry) + " " * cache_files.MAX_CACHE_BYTES)  # valid, but huge
    gpu = FakeGpu()
    with kernels.using("numpy"):
        assert_measured_and_rewritten(cache, gpu, bake_policy.choose(gpu=gpu, ctx="ctx"))


@pytest.mark.parametrize("content", [
    b"\xff\xfe not utf-8", b"", b"null", b'"a string"', b"1" * 5000,
    b'{"GPU X | cpu: numpy": {"use_gpu": true, "cpu_ms": "x", "gpu_ms": 1}}',
    b'{"GPU X | cpu: numpy": {"use_gpu": true, "cpu_ms": 1e999, "gpu_ms": [1]}}',
    b'{"GPU X | cpu: numpy": {"use_gpu": true, "cpu_ms": ' + b"9" * 400 + b', "gpu_ms": 1}}',
])
def test_a_broken_cache_file_is_measured_again_and_rewritten(cache, content):
    cache.write_bytes(content)
    gpu = FakeGpu()
    with kernels.using("numpy"):
        assert_measured_and_rewritten(cache, gpu, bake_policy.choose(gpu=gpu, ctx="ctx"))


def test_a_folder_in_its_place_still_chooses(cache):
    cache.mkdir()
    gpu = FakeGpu()
    with kernels.using("numpy"):
        assert bake_policy.choose(gpu=gpu, ctx="ctx").use_gpu
        assert bake_policy.choose(gpu=gpu, ctx="ctx").measured and gpu.trials == 2


def test_nesting_counts_brackets_outside_strings_only():
    assert cache_files.nesting('{"a": [1, {"b": "[[[[\\"[["}]}') == 3
    assert cache_files.nesting("[" * 10 + "]" * 10) == 10
    assert cache_files.nesting('"no brackets [ here"') == 0
