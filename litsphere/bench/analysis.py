"""Reading the bench: the knee of each knob's error-vs-time curve, and accuracy bought per ms."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from litsphere.bench.report import Row


@dataclass(frozen=True)
class Gain:
    """What one setting buys over its knob's default: RMS drop per extra millisecond."""

    row: Row
    drop: float  # default RMS - row RMS (8-bit units)
    extra_ms: float

    @property
    def per_ms(self) -> float:
        return self.drop / self.extra_ms


def gains(rows: Sequence[Row], min_drop: float = 0.05, min_extra: float = 0.05) -> list[Gain]:
    """Settings that are both more accurate and slower than their group's default, best first.

    Differences within timing or rounding noise do not count: the RMS must drop by at least
    ``min_drop`` of the default's and the time grow by at least ``min_extra`` of it.
    """
    default = {r.group: r for r in rows if r.default}
    out = []
    for r in rows:
        d = default.get(r.group)
        if d is None or r is d or r.group.startswith("GPU"):
            continue
        if r.rms < (1 - min_drop) * d.rms and r.ms > (1 + min_extra) * d.ms:
            out.append(Gain(r, d.rms - r.rms, r.ms - d.ms))
    return sorted(out, key=lambda g: g.per_ms, reverse=True)


def knee(rows: Sequence[Row]) -> Row | None:
    """The knee of one knob's error-vs-time curve: the setting with the smallest RMS x time.

    Scale-free: going from a to b pays when the error falls by a larger factor than the time
    grows (err_b / err_a < ms_a / ms_b). Past the knee, doubling the time buys less than halving
    the error. It is also robust to the small timing noise of a shared machine, unlike slopes.
    """
    rs = [r for r in rows if r.ms > 0 and r.rms >= 0]
    return min(rs, key=lambda r: r.rms * r.ms) if rs else None


def group(rows: Sequence[Row], name: str) -> list[Row]:
    return [r for r in rows if r.group == name]
