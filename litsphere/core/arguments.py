"""Checks of the public functions' arguments: a misuse is a TypeError or ValueError naming the
argument and what it got, at the call, not an AttributeError, IndexError or MemoryError deep
inside (issue 22, class 10).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np


def kind(value: Any) -> str:
    """A value's type for a message: ``str``, ``ndarray (4, 4) float64``."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and type {value.dtype}"
    return type(value).__name__


def file_path(value: Any, name: str = "path") -> Path:
    """``value`` as a Path; TypeError unless it is a str or os.PathLike (not bytes, None, 3)."""
    if isinstance(value, str | os.PathLike) and not isinstance(value, bytes):
        return Path(value)
    raise TypeError(f"{name} must be a file path (str or os.PathLike), got {kind(value)}")


def count(value: Any, name: str, lo: int, hi: int) -> int:
    """An integer in [lo, hi]; TypeError for a bool, float, str...; ValueError out of range."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {kind(value)}")
    if not lo <= int(value) <= hi:
        raise ValueError(f"{name} must be from {lo} to {hi}, got {int(value)}")
    return int(value)


def image(value: Any, name: str, channels: tuple[int, ...], integer: bool = False,
          planes: bool = True) -> np.ndarray:
    """An image array (H, W, C) with C in ``channels`` (``planes`` False: (H, W)), H and W >= 1,
    of real numbers (``integer``: of uint8); TypeError for what is no such array, ValueError for
    the wrong shape."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers, got {kind(value)}") from exc
    if integer and a.dtype != np.uint8:
        raise TypeError(f"{name} must be an array of uint8, got {kind(a)}")
    if not integer and (a.dtype.kind not in "fiub"):
        raise TypeError(f"{name} must be an array of real numbers, got {kind(a)}")
    want = 3 if planes else 2
    if a.ndim != want or (planes and a.shape[2] not in channels):
        shape = f"(H, W, {' or '.join(map(str, channels))})" if planes else "(H, W)"
        raise ValueError(f"{name} must have shape {shape}, got shape {a.shape}")
    if a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"{name} is empty (shape {a.shape})")
    return a
