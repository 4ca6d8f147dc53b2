"""Print the diffuse/specular split and turned-light tables of issue 23 (Markdown).

    python tools/bench_split.py [--resolution 256]

The same rows as ``litsphere bench``'s *split* and *light* sections (litsphere/bench/split.py),
with the machine's load beside them.
"""

from __future__ import annotations

import argparse
import os

from litsphere.bench.report import markdown
from litsphere.bench.split import light_rows, split_rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--resolution", type=int, default=256)
    args = p.parse_args()
    load = " ".join(open("/proc/loadavg").read().split()[:3]) if os.path.exists("/proc/loadavg") else "?"
    print(f"load before: {load}, {os.cpu_count()} cores\n")
    print(markdown(split_rows(resolution=args.resolution), "diffuse/specular split "
                   "(RMS: diffuse, max: specular; linear x 255)"))
    print()
    print(markdown(light_rows(resolution=args.resolution), "turned light (8-bit RMS)"))
    load = " ".join(open("/proc/loadavg").read().split()[:3]) if os.path.exists("/proc/loadavg") else "?"
    print(f"\nload after: {load}")


if __name__ == "__main__":
    main()
