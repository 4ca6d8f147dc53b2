"""`litsphere bench [--quick] [-o DIR]`: what accuracy costs in time (issue 5).

Prints a Markdown table (error against analytic or supersampled ground truth, median time, time
relative to each knob's default) and writes DIR/bench.md, DIR/bench.csv and, when matplotlib is
installed (``pip install 'litsphere[bench]'``), the plot DIR/bench.png. Without matplotlib the
table and the CSV are written all the same and one line says how to get the plot: the check is
made before the run, not after it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from litsphere.cli.numbers import integer
from litsphere.core.files.atomic import check_writable, ensure_folder
from litsphere.errors import InputError

#: Timed runs per row at most: a median of 100 is steady, and 10^9 would run for ever.
MAX_REPEATS = 100


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench",
        help="measure what accuracy costs in time (table, CSV, plot)",
        description="Measure every quality/speed knob against known answers, in one run.",
    )
    p.add_argument("--quick", action="store_true", help="small sizes, few repeats (under a minute)")
    p.add_argument("-o", "--output", metavar="DIR", type=Path, default=Path("bench-out"),
                   help="folder for bench.md, bench.csv and bench.png (the plot needs matplotlib; "
                        "default: ./bench-out)")
    p.add_argument("--no-gl", action="store_true", help="skip the rows that need OpenGL")
    p.add_argument("--repeats", type=integer, default=None, help=f"timed runs per row (median), 1 to {MAX_REPEATS}")
    return p


def run(args: argparse.Namespace) -> int:
    from litsphere.bench.report import PLOT_HINT, can_plot  # lazy: +3 ms to every command
    from litsphere.bench.runner import run_bench  # lazy: scipy, renderer: +250 ms to every command

    out: Path = args.output
    if out.exists() and not out.is_dir():
        raise InputError("is not a folder (bench writes bench.md, bench.csv, bench.png into it)", out)
    if args.repeats is not None and not 1 <= args.repeats <= MAX_REPEATS:
        raise InputError(f"--repeats must be from 1 to {MAX_REPEATS}, got {args.repeats}")
    check_writable(ensure_folder(out))  # before the run, not after it
    plot_too = can_plot()
    if not plot_too:
        print(f"note: {PLOT_HINT} (the table and bench.csv are written without it)",
              file=sys.stderr)
    result = run_bench(quick=args.quick, use_gl=not args.no_gl, repeats=args.repeats)
    text = result.markdown()
    sys.stdout.write(text)
    written = result.write(out, plot_too=plot_too)
    print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    return 0
