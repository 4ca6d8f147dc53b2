"""Hostile calls through the compiled kernels' wrappers end in a clear TypeError / ValueError
naming the kernel and the argument, never a segfault or a write into a read-only array: out of
range indices (push_holes, raster work rows), read-only outputs and memmaps, shapes that do not
fit, wrong dtypes and strides, a wrong pointer type or argument count at the cffi boundary, and a
SourceImage's public ``.codes`` reshaped after its planes were cached.

The cases run in one child process (tests/kernel_boundary_child.py), each announced before it
runs, so a crash fails the cases from the one that crashed on instead of killing pytest."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import unavailable

from litsphere.core.native import kernels

HERE = Path(__file__).resolve().parent

#: case -> (the exception's type, words its message must hold); None: it must succeed.
EXPECTED = {
    "push_holes negative": ("ValueError", "push_holes: holes has indices outside [0, 256)"),
    "push_holes past the end": ("ValueError", "outside [0, 256): 256"),
    "push_holes huge": ("ValueError", "outside [0, 256)"),
    "push_holes read-only out": ("ValueError", "push_holes: out is read-only"),
    "push_holes out of another shape": ("ValueError", "out (C, H, W) expected"),
    "push_holes coarse too small": ("ValueError", "not the reduction"),
    "push_disk spans of another shape": ("ValueError", "push_disk: spans must have shape (16, 2)"),
    "push_disk coarse too small": ("ValueError", "not the reduction"),
    "push_disk read-only out": ("ValueError", "push_disk: out is read-only"),
    "over read-only": ("ValueError", "over: dst 0 is read-only"),
    "over read-only memmap": ("ValueError", "over: dst 0 is read-only"),
    "over shapes differ": ("ValueError", "of one shape expected"),
    "over three channels": ("ValueError", "(4, h, w) views"),
    "over float64": ("TypeError", "over: dst 0 must be float32, got float64"),
    "over a list": ("TypeError", "must be a numpy array, got list"),
    "over odd strides": ("ValueError", "are not whole elements"),
    "clamp read-only": ("ValueError", "clamp: q is read-only"),
    "clamp float64": ("TypeError", "clamp: q must be float32"),
    "reduce2 extra of another shape": ("ValueError", "reduce2: extra must have shape (8, 8)"),
    "up2_blend coarse too small": ("ValueError", "not the reduction"),
    "up2_blend shape differs": ("ValueError", "up2_blend: x (C, hc, wc)"),
    "push_final read-only out": ("ValueError", "push_final: out is read-only"),
    "push_final p of another shape": ("ValueError", "push_final: p (2, 16, 16)"),
    "push_final where of another shape": ("ValueError", "where (16, 16) expected"),
    "gaussian rows outside": ("ValueError", "gaussian: rows (0, 99) outside [0, 8]"),
    "gaussian mult of another shape": ("ValueError", "gaussian: mult must have shape (8, 8)"),
    "gaussian spans of another shape": ("ValueError", "gaussian: spans must have shape (8, 2)"),
    "gaussian negative radius": ("ValueError", "radius >= 0"),
    "srgb8_rgba short table": ("ValueError", "a table of 65536 codes expected, got 10"),
    "push_levels not a chain": ("ValueError", "is not the reduction of (3, 16, 16)"),
    "push_levels one plane": ("ValueError", "C + 1 >= 2 planes"),
    "pull_levels read-only": ("ValueError", "pull_levels: q is read-only"),
    "pull_dirty read-only level": ("ValueError", "pull_dirty: levels[1] is read-only"),
    "pull_dirty a stepped slice": ("ValueError", "forward slices"),
    "pull_scaled factor of another shape": ("ValueError", "one factor per level"),
    "push_disk_levels weights of another shape": ("ValueError", "weights[1] (3, 3) is not (2, 2)"),
    "raster triangle out of range": ("ValueError", "ls_raster: work row 0 indexes outside"),
    "raster image out of range": ("ValueError", "ls_raster: work row 0 indexes outside"),
    "raster rows past the axis": ("ValueError", "ls_raster: work row 0 indexes outside"),
    "raster box past the buffer": ("ValueError", "ls_raster: work row 0 indexes outside"),
    "raster negative column": ("ValueError", "ls_raster: work row 0 indexes outside"),
    "kernel called with too few arguments": ("TypeError", "ls_clamp expected 4 arguments"),
    "kernel called with a double pointer": ("TypeError", "'float *'"),
    "codes reshaped after the planes, then baked": None,
    "codes written after the planes": ("ValueError", "read-only"),
    "codes written through the caller's array": ("ValueError", "read-only"),
}


@pytest.fixture(scope="module")
def results() -> dict[str, list[str]]:
    if kernels.ensure() is None:
        unavailable("the compiled kernels", "LITSPHERE_REQUIRE_KERNELS", kernels.status())
    run = subprocess.run([sys.executable, str(HERE / "kernel_boundary_child.py")], cwd=HERE,
                         capture_output=True, text=True, timeout=300,
                         env={**os.environ, "LITSPHERE_KERNEL": "auto"})
    lines = [ln.split("\t") for ln in run.stdout.splitlines()]
    out = {parts[0]: parts[1:] for parts in lines if parts[1:] != ["start"]}
    out["_exit"] = [str(run.returncode), run.stderr[-2000:]]
    return out


def test_the_child_ran_every_case_and_exited_cleanly(results):
    code, err = results["_exit"]
    assert code == "0", f"the child died (exit {code}): {err}"
    assert set(results) - {"_exit"} == set(EXPECTED)


@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_a_hostile_call_is_refused_by_name(results, case):
    assert case in results, f"not reached: the child died before it (exit {results['_exit']})"
    want = EXPECTED[case]
    if want is None:
        assert results[case] == ["OK"], results[case]
        return
    kind, words = want
    assert results[case][0] == kind and words in results[case][1], results[case]
