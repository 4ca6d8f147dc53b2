"""`litsphere bench [--quick] [-o DIR]`: what accuracy costs in time (issue 5).

Prints a Markdown table (error against analytic or supersampled ground truth, median time, time
relative to each knob's default) and writes DIR/bench.md, DIR/bench.csv and DIR/bench.png.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from litsphere.core.atomic import check_writable, ensure_folder
from litsphere.errors import InputError


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench",
        help="measure what accuracy costs in time (table, CSV, plot)",
        description="Measure every quality/speed knob against known answers, in one run.",
    )
    p.add_argument("--quick", action="store_true", help="small sizes, few repeats (under a minute)")
    p.add_argument("-o", "--output", metavar="DIR", type=Path, default=Path("bench-out"),
                   help="folder for bench.md, bench.csv, bench.png (default: ./bench-out)")
    p.add_argument("--no-gl", action="store_true", help="skip the rows that need OpenGL")
    p.add_argument("--repeats", type=int, default=None, help="timed runs per row (median)")
    return p


def run(args: argparse.Namespace) -> int:
    from litsphere.bench.runner import run_bench

    out: Path = args.output
    if out.exists() and not out.is_dir():
        raise InputError("is not a folder (bench writes bench.md, bench.csv, bench.png into it)", out)
    if args.repeats is not None and args.repeats < 1:
        raise InputError(f"--repeats must be at least 1, got {args.repeats}")
    check_writable(ensure_folder(out))  # before the run, not after it
    result = run_bench(quick=args.quick, use_gl=not args.no_gl, repeats=args.repeats)
    text = result.markdown()
    sys.stdout.write(text)
    result.write(out)
    print(f"wrote {out / 'bench.md'}, {out / 'bench.csv'}, {out / 'bench.png'}", file=sys.stderr)
    return 0
