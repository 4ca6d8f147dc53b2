"""Bench output: the Row record, the Markdown table, the CSV, the error-vs-time plot, a progress bar."""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from litsphere.core.atomic import atomic_write_bytes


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


def _panel(ax, rows: Sequence[Row], fronts: list[list[Row]], title: str) -> None:
    groups = list(dict.fromkeys(r.group for r in rows))
    markers = "osD^v<>pPX*h"
    for gi, g in enumerate(groups):
        rs = [r for r in rows if r.group == g]
        ax.scatter([r.ms for r in rs], [r.rms for r in rs], marker=markers[gi % len(markers)], label=g, s=36)
        for r in rs:
            ax.annotate(r.setting, (r.ms, r.rms), fontsize=6, xytext=(3, 3), textcoords="offset points")
    for k, front in enumerate(fronts):
        if not front:
            continue
        ax.step([r.ms for r in front], [r.rms for r in front], where="post", color="k", lw=1, alpha=0.6)
        ax.scatter([r.ms for r in front], [r.rms for r in front], s=140, facecolors="none",
                   edgecolors="k", label="Pareto front" if k == 0 else None)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time (ms, median; log)")
    ax.set_ylabel("RMS error over the disk / object (8-bit sRGB units; log)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)


def front_of(rows: Sequence[Row]) -> list[Row]:
    """The Pareto front (time, RMS) of rows, sorted by time."""
    return [rows[i] for i in pareto([(r.ms, r.rms) for r in rows])]


#: The bake rows that share one error measure and whose Pareto front the plot marks.
BAKE_MEASURE = "sphere map vs analytic"


def plot(rows: Sequence[Row], path: Path, title: str = "litsphere bench") -> None:
    """Error (RMS, 8-bit) against time (ms) as a PNG: the bake knobs (left, the Pareto front of the
    rows measured against the analytic map at the default resolution marked) and the render knobs
    (right, one front per mesh)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.ms > 0 and np.isfinite(r.rms) and r.rms > 0]
    bake = [r for r in ok if not r.group.startswith("render")]
    render = [r for r in ok if r.group.startswith("render")]
    panels = [p for p in ((bake, "bake knobs"), (render, "render knobs")) if p[0]]
    fig, axes = plt.subplots(1, len(panels), figsize=(7 * len(panels), 5.5), dpi=110, squeeze=False)
    for ax, (rs, name) in zip(axes[0], panels, strict=True):
        if name == "bake knobs":
            fronts = [front_of([r for r in rs if r.measure == BAKE_MEASURE])]
        else:
            fronts = [front_of([r for r in rs if r.group == g]) for g in dict.fromkeys(r.group for r in rs)]
        _panel(ax, rs, fronts, f"{title}: {name}")
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    plt.close(fig)
    atomic_write_bytes(path, png.getvalue())


class Progress:
    """A one-line progress bar on stderr (a plain line per step when stderr is not a terminal)."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total, self.done, self.width = max(1, total), 0, width
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def step(self, label: str) -> None:
        self.done += 1
        fill = int(self.width * self.done / self.total)
        bar = "#" * fill + "." * (self.width - fill)
        line = f"[{bar}] {self.done}/{self.total} {label}"
        if self.tty:
            self.stream.write("\r" + line[:100].ljust(100))
            if self.done >= self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
