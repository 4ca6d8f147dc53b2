"""Bench output: the Row record, the Markdown table, the CSV, the error-vs-time plot.

The plot needs matplotlib (``pip install 'litsphere[bench]'``): :func:`can_plot` says whether it
is there, so the bench can say so before it runs rather than fail after.
"""

from __future__ import annotations

import csv
import importlib.util
import io
import math
import textwrap
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from litsphere.core.files.atomic import atomic_write_bytes


@dataclass
class Row:
    """One measured setting. Errors in 8-bit sRGB units, time in ms (median of repeats).

    ``rel`` is the time relative to the group's default row (filled by :func:`relate`).
    """

    group: str
    setting: str
    default: bool
    rms: float
    max: float
    rim_rms: float
    rim_max: float
    ms: float
    measure: str = ""
    rel: float = float("nan")
    note: str = ""


def relate(rows: Sequence[Row]) -> None:
    """Set ``rel`` of every row to its time over the time of its group's default row."""
    base = {r.group: r.ms for r in rows if r.default}
    for r in rows:
        b = base.get(r.group)
        r.rel = r.ms / b if b else float("nan")


def _f(x: float, digits: int = 2) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def markdown(rows: Sequence[Row], title: str = "") -> str:
    """The table: one block of rows per group, the default row in bold."""
    head = "| knob | setting | RMS | max | rim RMS | rim max | ms | × default | error of |"
    out = [f"### {title}", ""] if title else []
    out += [head, "|" + "---|" * 9]
    for r in rows:
        s = f"**{r.setting}**" if r.default else r.setting
        out.append(
            f"| {r.group} | {s} | {_f(r.rms)} | {_f(r.max, 1)} | {_f(r.rim_rms)} | {_f(r.rim_max, 1)} "
            f"| {_f(r.ms, 1)} | {_f(r.rel)} | {r.measure} |"
        )
    return "\n".join(out) + "\n"


def write_csv(rows: Sequence[Row], path: Path) -> None:
    names = [f.name for f in fields(Row)]
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=names)
    w.writeheader()
    for r in rows:
        w.writerow(asdict(r))
    atomic_write_bytes(path, text.getvalue().encode("utf-8"))


def pareto(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points (time, error) that no other point beats in both, sorted by time."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


#: Label positions tried, in points from the marker, until one overlaps no label placed before.
_OFFSETS = [(5, 4), (5, -11), (-5, 4), (-5, -11), (5, 14), (5, -21), (-5, 14), (-5, -21),
            *((dx, dy) for d in (26, 38, 50, 62) for dx in (12, -12) for dy in (d - 4, -d - 7))]


def _place_labels(ax, rows: Sequence[Row]) -> None:
    """Label each point with its setting (bold for the default), greedily at the first offset
    whose text box (estimated from its length) overlaps no earlier label nor marker."""
    import matplotlib.pyplot as plt

    fig = ax.figure
    scale = fig.dpi / 72.0
    placed: list[tuple[float, float, float, float]] = []
    pts = [ax.transData.transform((r.ms, r.rms)) for r in rows]
    markers = [(x - 4, y - 4, x + 4, y + 4) for x, y in pts]
    order = sorted(range(len(rows)), key=lambda i: (not rows[i].default, rows[i].ms))
    frame = ax.bbox.extents
    for i in order:
        r, (x, y) = rows[i], pts[i]
        text = r.setting
        w, h = 4.6 * len(text) * scale, 9.0 * scale
        for dx, dy in [*_OFFSETS, _OFFSETS[0]]:  # none fits: the first
            x0 = x + dx * scale - (w if dx < 0 else 0.0)
            y0 = y + dy * scale
            box = (x0, y0, x0 + w, y0 + h)
            others = placed + [m for j, m in enumerate(markers) if j != i]
            inside = frame[0] <= box[0] and box[2] <= frame[2] and frame[1] <= box[1] and box[3] <= frame[3]
            if inside and not any(box[0] < o[2] and o[0] < box[2] and box[1] < o[3] and o[1] < box[3]
                       for o in others):
                break
        placed.append(box)
        far = abs(dy) > 24  # a label moved away from a crowd gets a leader line
        ax.annotate(text, (r.ms, r.rms), xytext=(dx, dy), textcoords="offset points",
                    fontsize=8, ha="right" if dx < 0 else "left", va="bottom",
                    fontweight="bold" if r.default else "normal",
                    arrowprops=dict(arrowstyle="-", lw=0.5, color="0.5") if far else None)
    plt.setp(ax.get_xticklabels(minor=True), visible=False)


def _panel(ax, rows: Sequence[Row], title: str) -> None:
    """One knob family: error against time, the default red and ringed, the family's Pareto
    front stepped in grey; ``title`` names the family and its reference."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    front = front_of(rows)
    xs, ys = [r.ms for r in rows], [r.rms for r in rows]
    ax.step([r.ms for r in front], [r.rms for r in front], where="post", color="0.6", lw=1,
            zorder=1)
    for r in rows:
        ax.scatter([r.ms], [r.rms], s=60 if r.default else 34, zorder=3,
                   color="tab:red" if r.default else "tab:blue",
                   edgecolors="k" if r.default else "none", linewidths=1.2)
    ax.set_xscale("log")
    ax.set_xlim(min(xs) / 1.8, max(xs) * 3.5)  # room for the labels
    lo, hi = min(ys), max(ys)
    if lo > 0 and hi / lo > 4:
        ax.set_yscale("log")
        ax.set_ylim(lo / 2.0, hi * 2.5)
    else:
        pad = max(hi - lo, 0.05 * hi, 1e-6)
        ax.set_ylim(lo - 0.6 * pad, hi + 0.8 * pad)
    for axis, (a, b) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() == "log":
            subs = (1.0,) if b / a > 300 else (1.0, 2.0, 5.0)  # ticks that do not collide
            axis.set_major_locator(LogLocator(base=10.0, subs=subs))
            axis.set_major_formatter(ScalarFormatter())
            axis.set_minor_formatter(NullFormatter())
    ax.set_title(title, fontsize=8.5, loc="left")
    ax.tick_params(labelsize=7.5)
    ax.grid(True, which="major", alpha=0.3)


def front_of(rows: Sequence[Row]) -> list[Row]:
    """The Pareto front (time, RMS) of rows, sorted by time."""
    return [rows[i] for i in pareto([(r.ms, r.rms) for r in rows])]


#: The one line that says how to get the plot when matplotlib is missing.
PLOT_HINT = "bench.png needs matplotlib: pip install 'litsphere[bench]'"


def can_plot() -> bool:
    """Whether matplotlib is installed (without importing it: that takes a second)."""
    return importlib.util.find_spec("matplotlib") is not None


def plot(rows: Sequence[Row], path: Path, title: str = "litsphere bench") -> list[str]:
    """Small multiples as a PNG: one panel per knob family (the bake's and the render's), error
    (RMS, 8-bit sRGB units) against time (ms, log), each titled with the family, its error
    reference and the default's time, the default marked; legible at README width (three
    panels a row, 8-point labels). Returns the panels' titles, in order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.ms > 0 and np.isfinite(r.rms) and r.rms > 0]
    families = list(dict.fromkeys(r.group for r in ok))
    titles = []
    cols = 3
    n_rows = max(1, -(-len(families) // cols))
    fig, axes = plt.subplots(n_rows, cols, figsize=(11, 3.1 * n_rows + 0.5), dpi=100,
                             squeeze=False)
    for ax, fam in zip(axes.flat, families, strict=False):
        rs = [r for r in ok if r.group == fam]
        ref = next((r.measure for r in rs if r.default), rs[0].measure)
        base = next((r for r in rs if r.default), None)
        when = f", default {base.ms:.0f} ms" if base is not None else ""
        titles.append(f"{fam}{when}\n" + "\n".join(textwrap.wrap(f"error: {ref}", 52)))
        _panel(ax, rs, titles[-1])
    for ax in list(axes.flat)[len(families):]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("RMS error (8-bit)", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("time (ms, median; log)", fontsize=8)
    fig.suptitle(f"{title}: error against time, one panel per knob (red ringed: the default; "
                 "grey: the Pareto front)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    for ax, fam in zip(axes.flat, families, strict=False):  # once the layout is final
        _place_labels(ax, [r for r in ok if r.group == fam])
    png = io.BytesIO()
    fig.savefig(png, format="png")
    plt.close(fig)
    atomic_write_bytes(path, png.getvalue())
    return titles
