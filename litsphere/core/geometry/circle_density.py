"""How dense a circle capture is: its default and its bounds (pure Python, no numpy, so that the
CLI can show them in ``--help`` without paying for the core's imports at start-up)."""

from __future__ import annotations

from litsphere.core.projectfile.options import MAX_RESOLUTION, MIN_RESOLUTION

#: Sane bounds for a capture's density: at the upper corner a capture is 256·(2·64 − 1) = 32512
#: triangles, far past where the bake's error stops falling (docs/capture.md).
RINGS_RANGE = (1, 64)
SECTORS_RANGE = (3, 256)
#: Default density: 6 rings x 24 sectors = 264 triangles. Measured (tools/bench_capture.py, the
#: MatCap round trip at 512², inner 95% of the disk): median RMS 0.93 of 255 over the test
#: MatCaps, where 4 x 16 gives 1.7 and 8 x 32 gives 0.56; the bake costs about the same.
DEFAULT_RINGS = 6
DEFAULT_SECTORS = 24
#: Sphere resolutions the file format allows (conventions §4).
RESOLUTION_RANGE = (MIN_RESOLUTION, MAX_RESOLUTION)
