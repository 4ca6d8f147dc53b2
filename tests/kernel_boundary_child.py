"""Run by tests/test_kernel_boundary.py in a child process: hostile calls through the compiled
kernels' wrappers (core/native/compiled.py), one line per case on stdout, flushed before the next
(``name<TAB>OK`` or ``name<TAB>ExceptionType<TAB>message``): a segfault ends the child, and the
cases after it are missing, so it fails the test instead of killing pytest."""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.sourceimage import SourceImage
from litsphere.core.geometry import synthetic
from litsphere.core.native import boundary, compiled, kernels

LIB = kernels.ensure()
F = np.float32


def z(*shape, dtype=F):
    return np.zeros(shape, dtype=dtype)


def ro(a):
    a.flags.writeable = False
    return a


def memmap_ro(shape):
    path = Path(tempfile.mkdtemp()) / "m.bin"
    np.zeros(shape, F).tofile(path)
    return np.memmap(path, dtype=F, mode="r", shape=shape)


def codes_reshaped_then_baked():
    """The issue's case: a SourceImage's public .codes reshaped in place after its planes were
    cached, then a bake: the same result as without the reshape."""
    sph, images = synthetic.synthetic_sphere(4, 12, 64, 128)
    art = next(iter(images.values()))
    codes = np.clip(art.premultiplied() * 255, 0, 255).astype(np.uint8)
    img = SourceImage.from_codes(codes, name=art.name)
    images = {k: img for k in images}
    want = bake_sphere(sph, images, BakeSettings(resolution=64))
    view = img.codes
    view.shape = (codes.shape[1], codes.shape[0], 4) if codes.shape[0] != codes.shape[1] else (
        codes.shape[0] * 2, codes.shape[1] // 2, 4)
    got = bake_sphere(sph, images, BakeSettings(resolution=64))
    assert np.array_equal(got.rgb, want.rgb) and img.size == (codes.shape[1], codes.shape[0])


def codes_written():
    img = SourceImage.from_codes(np.zeros((8, 8, 4), np.uint8))
    img.premultiplied_planes()
    img.codes[0, 0] = 255


def codes_written_through_the_callers_array():
    codes = np.zeros((8, 8, 4), np.uint8)
    SourceImage.from_codes(codes).premultiplied_planes()
    codes[0, 0] = 255


def raster_row(**change):
    """boundary.raster_work on one work row of a 2-triangle, 1-image call, with a field
    changed."""
    fields = dict(item=0, tri=0, img=0, j0=0, i0=0, lo=0, hi=4, width=4, start=0)
    fields.update(change)
    work = np.array([list(fields.values())], np.int64)
    arrays = [z(2, 3, 4, dtype=np.float64), z(2, 3, 4), z(2, 3, 3, dtype=np.float64),
              z(2, 4, 3, 3, dtype=np.float64), z(2, dtype=np.uint8), z(8, dtype=np.float64),
              z(8, dtype=np.float64), z(8), z(8)]
    boundary.raster_work(work, arrays, 1, z(4, 16), 16, 0)


x8, w16 = z(2, 8, 8), z(16, 16)
CASES = {
    "push_holes negative": lambda: compiled.push_holes(LIB, x8, np.array([-1]), w16, z(2, 16, 16)),
    "push_holes past the end": lambda: compiled.push_holes(LIB, x8, np.array([256]), w16,
                                                           z(2, 16, 16)),
    "push_holes huge": lambda: compiled.push_holes(LIB, x8, np.array([2**62]), w16, z(2, 16, 16)),
    "push_holes read-only out": lambda: compiled.push_holes(LIB, x8, np.array([3]), w16,
                                                            ro(z(2, 16, 16))),
    "push_holes out of another shape": lambda: compiled.push_holes(LIB, x8, np.array([3]), w16,
                                                                   z(2, 4, 4)),
    "push_holes coarse too small": lambda: compiled.push_holes(LIB, z(2, 2, 2), np.array([255]),
                                                               w16, z(2, 16, 16)),
    "push_disk spans of another shape": lambda: compiled.push_disk(LIB, x8, z(3, 2, dtype=np.int64),
                                                                   w16, z(2, 16, 16)),
    "push_disk coarse too small": lambda: compiled.push_disk(LIB, z(2, 2, 2),
                                                             z(16, 2, dtype=np.int64), w16,
                                                             z(2, 16, 16)),
    "push_disk read-only out": lambda: compiled.push_disk(LIB, x8, z(16, 2, dtype=np.int64), w16,
                                                          ro(z(2, 16, 16))),
    "over read-only": lambda: compiled.over(LIB, [(ro(z(4, 8, 8)), z(4, 8, 8))]),
    "over read-only memmap": lambda: compiled.over(LIB, [(memmap_ro((4, 64, 64)),
                                                          z(4, 64, 64))]),
    "over shapes differ": lambda: compiled.over(LIB, [(z(4, 8, 8), z(4, 8, 9))]),
    "over three channels": lambda: compiled.over(LIB, [(z(3, 8, 8), z(3, 8, 8))]),
    "over float64": lambda: compiled.over(LIB, [(z(4, 8, 8, dtype=np.float64), z(4, 8, 8))]),
    "over a list": lambda: compiled.over(LIB, [([[0.0]], z(4, 8, 8))]),
    "over odd strides": lambda: compiled.over(LIB, [(np.zeros(4 * 64 * 4 + 1, np.uint8)[1:]
                                                     .view(F).reshape(4, 8, 8), z(4, 8, 8))]),
    "clamp read-only": lambda: compiled.clamp(LIB, ro(z(3, 8, 8))),
    "clamp float64": lambda: compiled.clamp(LIB, z(3, 8, 8, dtype=np.float64)),
    "reduce2 extra of another shape": lambda: compiled.reduce2(LIB, z(2, 8, 8), extra=z(4, 4)),
    "up2_blend coarse too small": lambda: compiled.up2_blend(LIB, z(2, 2, 2), z(2, 16, 16), w16,
                                                             (16, 16)),
    "up2_blend shape differs": lambda: compiled.up2_blend(LIB, x8, z(2, 16, 16), w16, (32, 32)),
    "push_final read-only out": lambda: compiled.push_final(LIB, x8, z(2, 16, 16), w16, None,
                                                            ro(z(16, 16, 2)), False),
    "push_final p of another shape": lambda: compiled.push_final(LIB, x8, z(2, 4, 4), w16, None,
                                                                 z(16, 16, 2), False),
    "push_final where of another shape": lambda: compiled.push_final(
        LIB, x8, z(2, 16, 16), w16, z(3, 3, dtype=bool), z(16, 16, 2), False),
    "gaussian rows outside": lambda: compiled.gaussian(LIB, z(1, 8, 8), 1.0, 4, rows=(0, 99)),
    "gaussian mult of another shape": lambda: compiled.gaussian(LIB, z(1, 8, 8), 1.0, 4,
                                                                mult=z(4, 4)),
    "gaussian spans of another shape": lambda: compiled.gaussian(LIB, z(1, 8, 8), 1.0, 4,
                                                                 spans=z(2, 2, dtype=np.int64)),
    "gaussian negative radius": lambda: compiled.gaussian(LIB, z(1, 8, 8), 1.0, -3),
    "srgb8_rgba short table": lambda: compiled.srgb8_rgba(LIB, z(4, 3), z(10, dtype=np.uint8)),
    "push_levels not a chain": lambda: compiled.push_levels(LIB, [z(3, 16, 16), z(3, 4, 4)]),
    "push_levels one plane": lambda: compiled.push_levels(LIB, [z(1, 2, 2), z(1, 1, 1)]),
    "pull_levels read-only": lambda: compiled.pull_levels(LIB, ro(z(3, 8, 8))),
    "pull_dirty read-only level": lambda: compiled.pull_dirty(
        LIB, [z(3, 8, 8), ro(z(3, 4, 4)), z(3, 2, 2), z(3, 1, 1)], slice(0, 2), slice(0, 2)),
    "pull_dirty a stepped slice": lambda: compiled.pull_dirty(
        LIB, [z(3, 8, 8), z(3, 4, 4), z(3, 2, 2), z(3, 1, 1)], slice(0, 8, 2), slice(0, 2)),
    "pull_scaled factor of another shape": lambda: compiled.pull_scaled(LIB, z(2, 8, 8),
                                                                        [z(3, 3)]),
    "push_disk_levels weights of another shape": lambda: compiled.push_disk_levels(
        LIB, [z(2, 4, 4), z(2, 2, 2)], [z(4, 4), z(3, 3)], [z(4, 2, dtype=np.int64),
                                                            z(2, 2, dtype=np.int64)]),
    "raster triangle out of range": lambda: raster_row(tri=2),
    "raster image out of range": lambda: raster_row(img=1),
    "raster rows past the axis": lambda: raster_row(j0=6),
    "raster box past the buffer": lambda: raster_row(start=4),
    "raster negative column": lambda: raster_row(i0=-1),
    "kernel called with too few arguments": lambda: LIB.c.ls_clamp(LIB.ffi.NULL, 0),
    "kernel called with a double pointer": lambda: LIB.c.ls_clamp(
        LIB.ffi.cast("double *", 0), 0, 0, 0),
    "codes reshaped after the planes, then baked": codes_reshaped_then_baked,
    "codes written after the planes": codes_written,
    "codes written through the caller's array": codes_written_through_the_callers_array,
}


def main() -> int:
    if LIB is None:
        print(f"no kernels: {kernels.status()}", file=sys.stderr)
        return 3
    warnings.simplefilter("ignore")
    for name, case in CASES.items():
        print(f"{name}\tstart", flush=True)
        try:
            case()
        except Exception as exc:  # what the test checks: the kind and the words
            text = str(exc).replace("\n", " ")
            print(f"{name}\t{type(exc).__name__}\t{text}", flush=True)
        else:
            print(f"{name}\tOK", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
