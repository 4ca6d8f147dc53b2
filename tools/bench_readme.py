"""Regenerate the bench material of the README: docs/images/bench.png, docs/images/bench.csv and
the generated blocks of docs/bench.md (the table, and the paragraph on the defaults with the
measured knee and the best accuracy per millisecond).

    .venv/bin/python tools/bench_readme.py            # the full run (about 1.5 min on 2 cores)
    .venv/bin/python tools/bench_readme.py --quick    # a check that the tool works (not for the README)
    .venv/bin/python tools/bench_readme.py --kernel-rows  # only the compiled-kernel rows, then the plot

Everything between ``<!-- bench:BEGIN name -->`` and ``<!-- bench:END name -->`` in docs/bench.md is
replaced; the prose around it is kept. The README's copy of the table block is replaced too.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from litsphere.bench.analysis import gains, group, knee  # noqa: E402
from litsphere.bench.report import markdown, plot, write_csv  # noqa: E402
from litsphere.bench.runner import run_bench  # noqa: E402


def _fmt_row(r) -> str:
    return f"{r.setting} ({r.rms:.2f} RMS, {r.ms:.0f} ms)"


def _series(rs, what: str = "rms") -> str:
    return ", ".join(f"{r.setting}: {getattr(r, what):.2f} RMS ({r.rim_rms:.2f} rim) at {r.rel:.2f}x" for r in rs)


def defaults_text(res) -> str:
    """The measured facts behind each default, one line per knob (numbers only; the prose that
    interprets them is hand-written around the block)."""
    rows = res.rows
    lines = []
    for name in ("resolution", "density (rings×sectors)", "supersample"):
        rs = group(rows, name)
        k = knee(rs)
        lines.append(f"- **{name}**: {_series(rs)}; knee (least RMS x time) at **{k.setting if k else '?'}**.")
    for name in ("source filter", "colour", "colour, blurred", "fill (1 in 7 triangles missing)", "blur"):
        lines.append(f"- **{name}**: {_series(group(rows, name))}.")
    for mesh in sorted({r.group for r in rows if r.group.startswith("render: ")}):
        lines.append(f"- **{mesh}**: {_series(group(rows, mesh))}.")
    code = group(rows, "bake code")
    if code:
        lines.append("- **bake code** (the same bits): " + ", ".join(
            f"{r.setting}: {r.ms:.0f} ms ({r.rel:.2f}x)" for r in code) + ".")
    gpu = [r for r in rows if r.group.startswith("GPU") and not r.default]
    for r in gpu:
        lines.append(f"- **{r.group}**: GPU at {r.rel:.2f}x the numpy time; {r.note}.")
    g = gains(rows)
    if g:
        lines.append("")
        lines.append(
            "Accuracy bought per second of extra time, over each knob's default (every setting that "
            "is both more accurate and slower): "
            + "; ".join(f"{x.row.group} = {x.row.setting}: {1000 * x.per_ms:.2f} RMS/s "
                        f"(−{x.drop:.2f} RMS for +{x.extra_ms:.0f} ms)" for x in g) + "."
        )
    return "\n".join(lines)


def read_rows(path: Path) -> list:
    import csv

    from litsphere.bench.report import Row

    rows = []
    with open(path, encoding="utf-8") as fh:
        for d in csv.DictReader(fh):
            kw = {k: float(v) for k, v in d.items() if k not in ("group", "setting", "default", "measure", "note")}
            rows.append(Row(group=d["group"], setting=d["setting"], default=d["default"] == "True",
                            measure=d["measure"], note=d["note"], **kw))
    return rows


def from_csv(out: Path) -> int:
    from types import SimpleNamespace

    rows = read_rows(out / "images" / "bench.csv")
    plot(rows, out / "images" / "bench.png", title="litsphere bench (full)")
    doc = out / "bench.md"
    doc.write_text(replace_block(doc.read_text(encoding="utf-8"), "defaults",
                                 defaults_text(SimpleNamespace(rows=rows))), encoding="utf-8")
    print(f"rebuilt {doc} (defaults block) and the plot from {out / 'images' / 'bench.csv'}")
    return 0


def kernel_rows_into_csv(out: Path) -> int:
    """Measure only the 'bake code' rows (numpy against the compiled kernels, in one run) and
    put them into docs/images/bench.csv in place of the old ones, then rebuild the plot."""
    from litsphere.bench import bake_knobs
    from litsphere.bench.report import relate

    path = out / "images" / "bench.csv"
    rows = [r for r in read_rows(path) if r.group != "bake code"]
    new = list(bake_knobs.kernel_rows(bake_knobs.Inputs(bake_knobs.Config.make(False))))
    if not new:
        raise SystemExit("error: the compiled kernels cannot be built here")
    at = next((i for i, r in enumerate(rows) if r.group.startswith("GPU")), len(rows))
    rows[at:at] = new
    relate(rows)
    write_csv(rows, path)
    return from_csv(out)


def replace_block(text: str, name: str, body: str) -> str:
    pat = re.compile(rf"(<!-- bench:BEGIN {name} -->\n).*?(<!-- bench:END {name} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"no block {name!r} to replace (<!-- bench:BEGIN {name} -->)")
    return pat.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="quick sizes (checks the tool; do not commit)")
    ap.add_argument("--out", type=Path, default=REPO / "docs", help="docs folder (default: docs/)")
    ap.add_argument("--from-csv", action="store_true",
                    help="measure nothing: rebuild the plot and the defaults block from docs/images/bench.csv")
    ap.add_argument("--kernel-rows", action="store_true",
                    help="measure only the compiled-kernel rows into docs/images/bench.csv, rebuild the plot")
    args = ap.parse_args(argv)
    if args.kernel_rows:
        return kernel_rows_into_csv(args.out)
    if args.from_csv:
        return from_csv(args.out)
    res = run_bench(quick=args.quick)
    images = args.out / "images"
    images.mkdir(parents=True, exist_ok=True)
    plot(res.rows, images / "bench.png", title=f"litsphere bench ({'quick' if args.quick else 'full'})")
    write_csv(res.rows, images / "bench.csv")
    doc = args.out / "bench.md"
    text = doc.read_text(encoding="utf-8")
    head = res.markdown().split("\n\n", 1)[0]
    text = replace_block(text, "table", head + "\n\n" + markdown(res.rows) + "".join(f"\n- {n}" for n in res.notes))
    text = replace_block(text, "defaults", defaults_text(res))
    doc.write_text(text, encoding="utf-8")
    table = re.search(r"<!-- bench:BEGIN table -->\n(.*?)<!-- bench:END table -->", text, re.S).group(1)
    readme = args.out.parent / "README.md"
    if args.out == REPO / "docs" and readme.is_file():
        readme.write_text(replace_block(readme.read_text(encoding="utf-8"), "table", table), encoding="utf-8")
    print(f"wrote {images / 'bench.png'}, {images / 'bench.csv'}, {doc}, {readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
