"""Bench bookkeeping: metrics on known answers, the Pareto front, relative times, table/CSV."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from litsphere.bench.metrics import RIM_RADIUS, disk_radius, map_error
from litsphere.bench.report import Row, markdown, pareto, relate, write_csv


def test_map_error_known_answer():
    r = 64
    truth = np.full((r, r, 3), 0.5, dtype=np.float32)
    rgb = truth.copy()
    rad = disk_radius(r)
    # One channel off by one sRGB step at every rim texel; nothing elsewhere.
    rim = (rad >= RIM_RADIUS) & (rad <= 1.0)
    srgb_half = 1.055 * 0.5 ** (1 / 2.4) - 0.055
    lin = ((srgb_half + 1 / 255 + 0.055) / 1.055) ** 2.4
    rgb[rim, 0] = lin
    e = map_error(rgb, truth)
    assert e.rim_max == pytest.approx(1.0, abs=1e-4)
    assert e.rim_rms == pytest.approx(1 / math.sqrt(3), abs=1e-4)
    assert e.max == pytest.approx(1.0, abs=1e-4)
    frac = rim.sum() / (rad <= 1.0).sum()
    assert e.rms == pytest.approx(math.sqrt(frac / 3), rel=1e-3)
    # Texels outside the disk do not count.
    rgb2 = truth.copy()
    rgb2[rad > 1.0] = 0.0
    assert map_error(rgb2, truth).max == 0.0


def test_pareto_front():
    pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (0.5, 9.0), (4.0, 2.0)]
    assert pareto(pts) == [4, 0, 1, 3]
    assert pareto([]) == []


def test_relate_and_outputs(tmp_path):
    rows = [
        Row("res", "256", False, 1.0, 2.0, 1.5, 3.0, 5.0),
        Row("res", "512", True, 0.5, 1.0, 0.7, 2.0, 20.0),
        Row("ss", "2", False, 0.4, 1.0, 0.7, 2.0, 30.0),
        Row("ss", "1", True, 0.5, 1.0, 0.7, 2.0, 10.0),
    ]
    relate(rows)
    assert [r.rel for r in rows] == [0.25, 1.0, 3.0, 1.0]
    md = markdown(rows)
    assert md.count("\n|") == 5 and "**512**" in md and "0.25" in md
    write_csv(rows, tmp_path / "b.csv")
    with open(tmp_path / "b.csv", encoding="utf-8") as fh:
        back = list(csv.DictReader(fh))
    assert [float(b["ms"]) for b in back] == [5.0, 20.0, 30.0, 10.0]
    assert back[1]["default"] == "True"


def test_interleaved_ms_runs_in_turns():
    from litsphere.bench.metrics import interleaved_ms

    order = []
    out = interleaved_ms([lambda: order.append("a") or "A", lambda: order.append("b") or "B"], repeats=3, warmup=1)
    assert order == ["a", "b"] * 4
    assert [r for _, r in out] == ["A", "B"] and all(ms >= 0 for ms, _ in out)


def test_gains_and_knee():
    from litsphere.bench.analysis import gains, knee

    rows = [
        Row("res", "128", False, 4.0, 0, 0, 0, 10.0),
        Row("res", "256", True, 2.0, 0, 0, 0, 20.0),
        Row("res", "512", False, 1.0, 0, 0, 0, 40.0),
        Row("res", "1024", False, 0.9, 0, 0, 0, 160.0),
        Row("ss", "1", True, 1.0, 0, 0, 0, 10.0),
        Row("ss", "2", False, 0.5, 0, 0, 0, 12.0),
    ]
    g = gains(rows)
    assert [x.row.setting for x in g] == ["2", "512", "1024"]
    assert g[0].per_ms == pytest.approx(0.25)
    # RMS x ms: 40, 40, 40, 144 -> the first of the smallest (ties go to the cheaper setting).
    assert knee([r for r in rows if r.group == "res"]).setting == "128"
    rows[2].rms = 0.9  # 512 now 36: the knee
    assert knee([r for r in rows if r.group == "res"]).setting == "512"


def test_the_plot_has_one_panel_per_knob_titled_with_its_reference(tmp_path):
    from PIL import Image

    from litsphere.bench.report import Row, plot

    rows = [
        Row("resolution", "256", False, 0.9, 9.0, 2.0, 9.0, 40.0, "look-up vs analytic"),
        Row("resolution", "512", True, 0.5, 5.0, 1.0, 5.0, 100.0, "look-up vs analytic"),
        Row("bake code", "numpy", True, 0.3, 3.0, 0.6, 3.0, 60.0, "vs analytic blurred"),
        Row("bake code", "compiled kernels", False, 0.3, 3.0, 0.6, 3.0, 15.0, "vs analytic blurred"),
        Row("blur", "nan row", True, float("nan"), 0.0, 0.0, 0.0, 5.0, "angular"),
    ]
    titles = plot(rows, tmp_path / "bench.png")
    assert [t.split(",")[0] for t in titles] == ["resolution", "bake code"]  # no NaN panel
    assert "look-up vs analytic" in titles[0] and "default 100 ms" in titles[0]
    assert "vs analytic blurred" in titles[1] and "default 60 ms" in titles[1]
    with Image.open(tmp_path / "bench.png") as im:
        assert im.size[0] == 1100 and im.size[1] > 300
