"""Checking values of a project's JSON (conventions §4): the ``Checker`` that raises InputError
naming the file and the place in it, and the check that unknown keys are JSON that reads back
equal. Bounds come from ``core.schema``; ``core.project_read`` and ``core.sphere_read`` use it.
"""

from __future__ import annotations

import copy
import functools
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from litsphere.core.projectfile import limits, schema
from litsphere.core.projectfile.schema import json_problem, number_problem, range_text
from litsphere.errors import InputError, short

__all__ = ["Checker", "check_json", "known"]


def check_json(value: Any, path: Path | None, where: str = "") -> None:
    """InputError unless ``value`` is JSON that reads back equal (``schema.json_problem``:
    string keys, no cycle, nested at most ``limits.MAX_NESTING`` deep; iterative)."""
    problem = json_problem(value, limits.MAX_NESTING)
    if problem is not None:
        if problem.startswith("is nested"):
            raise InputError(f"not a project file: nested more than {limits.MAX_NESTING} levels "
                             "deep", path)
        raise InputError(f"{where}: {problem}" if where else problem, path)


class Checker:
    """Raises InputError naming the file and where in it (``where``) the problem is."""

    def __init__(self, source: Path | None):
        self.source = source

    def fail(self, where: str, message: str):
        raise InputError(f"{where}: {message}" if where else message, self.source)

    def obj(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"must be an object, got {short(value)}")
        return value

    def names(self, value: Any, where: str, what: str) -> dict:
        """An object whose keys name things (spheres, images, parts): strings only."""
        self.obj(value, where)
        for k in value:
            if type(k) is not str:
                self.fail(where, f"{what} names must be strings, got {k!r}")
        return value

    def list(self, value: Any, where: str) -> list:
        if not isinstance(value, list):
            self.fail(where, f"must be a list, got {short(value)}")
        return value

    def number(self, value: Any, where: str, lo: float | None = None, hi: float | None = None,
               unit: str = "") -> float:
        """A finite float in [lo, hi]; the message says the range in words."""
        problem = number_problem(value, lo, hi, unit)
        if problem is not None:
            self.fail(where, problem)
        return float(value)

    def field(self, f: schema.Field, data: dict, where: str, hi: float | None = None) -> Any:
        """Number field ``f`` of ``data`` (its default when absent) checked against its bounds
        (``hi`` given when the bound is another field's value)."""
        value = data.get(f.key, f.default)
        at = f"{where}, field {f.key!r}"
        if f.kind == "int":
            if not schema.is_int(value) or not f.lo <= value <= f.hi:
                self.fail(at, f"must be a whole number{' of ' + f.unit if f.unit else ''} "
                              f"{range_text(f.lo, f.hi)}, got {short(value)}")
            return int(value)
        return self.number(value, at, f.lo, f.hi if hi is None else hi, f.unit)

    def vectors(self, value: Any, where: str, rows: int, cols: int, bound: float,
                unit: str = "") -> np.ndarray:
        """(rows, cols) float64 of finite numbers within ±bound."""
        if (
            not isinstance(value, list)
            or len(value) != rows
            or not all(isinstance(r, list) and len(r) == cols for r in value)
        ):
            self.fail(where, f"must be {rows} lists of {cols} numbers, got {short(value)}")
        for v in (v for r in value for v in r):  # the first bad number, named
            self.number(v, where, -bound, bound, unit)
        return np.array(value, dtype=np.float64)

    def path(self, value: Any, where: str) -> Path:
        if not isinstance(value, str) or not value:
            self.fail(where, f"must be a file path, got {short(value)}")
        if "\0" in value:
            self.fail(where, "must be a file path, got one with a NUL character")
        try:
            os.fsencode(value)  # a lone UTF-16 surrogate ("\ud800") names no file anywhere
        except UnicodeEncodeError as exc:
            self.fail(where, f"must be a file path, got one with a character no file name can "
                             f"hold ({value[exc.start]!r} at position {exc.start})")
        return Path(value)


@functools.lru_cache(maxsize=64)
def _skip(keys: tuple[str, ...]) -> frozenset[str]:
    return frozenset(keys)


def known(data: dict, keys: Iterable[str], source: Path | None = None,
          where: str = "") -> dict[str, Any]:
    """The entries of ``data`` whose keys are not in ``keys`` (copied): unknown keys to keep.
    They must be JSON (``check_json``: string keys, no cycle, nested at most
    ``limits.MAX_NESTING`` deep; the known keys' shapes are checked)."""
    if data.keys() <= _skip(keys):  # the common case: no unknown key
        return {}
    skip = _skip(keys)
    out = {k: v for k, v in data.items() if k not in skip}
    if not out:
        return out
    check_json(out, source, where)
    return copy.deepcopy(out)
