"""Reading the program's own files (cache, config: recent files, the crash-recovery autosave, a
bake choice) like a user's: whatever was planted there is ignored, never followed into a hang,
a flood or a crash.

:func:`read_own_json` returns the JSON value of a regular file (a symlink to one counts) of at
most ``max_bytes``, nested at most ``max_depth`` deep (counted without recursion, before parsing),
or None for anything else: missing, a FIFO (reading would block), a device (``/dev/zero`` never
ends), a folder, a symlink loop, too large, not UTF-8, not JSON, nested too deep, an integer of
more than MAX_INT_DIGITS digits. The caller then uses its default and may rewrite the file
(``atomic_write_bytes(..., own=True)`` replaces whatever is there, never following it).
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import numpy as np

#: Longest integer read from an own file (Python's int() of a huge string costs quadratic time).
MAX_INT_DIGITS = 40
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def nesting(data: bytes) -> int:
    """How deep ``[`` and ``{`` nest in JSON text (brackets inside strings not counted), by one
    vectorized pass: no recursion, whatever the depth."""
    code = np.frombuffer(_STRING.sub(b'""', data), np.uint8)
    step = (np.isin(code, (ord("["), ord("{"))).astype(np.int64)
            - np.isin(code, (ord("]"), ord("}"))).astype(np.int64))
    return int(np.cumsum(step).max(initial=0))


def _integer(digits: str) -> int:
    if len(digits) > MAX_INT_DIGITS:
        raise ValueError("integer too long")
    return int(digits)


def read_own_json(path: str | Path, max_bytes: int = 1 << 20, max_depth: int = 32) -> Any | None:
    """The JSON value of an own file, or None when it is missing or not what we wrote (above)."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        with open(path, "rb") as fh:  # a regular file: opening it cannot block
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # swapped since the stat
                return None
            data = fh.read(max_bytes + 1)
    except (OSError, ValueError):
        return None
    if len(data) > max_bytes or nesting(data) > max_depth:
        return None
    try:
        return json.loads(data.decode("utf-8-sig"), parse_int=_integer)
    except (ValueError, RecursionError, UnicodeDecodeError):
        return None
