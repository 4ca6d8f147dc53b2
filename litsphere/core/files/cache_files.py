"""Reading the small files the program keeps for itself (the user cache, e.g. the bake-choice
trial of ``core.bake_policy``) as carefully as a user's file: they can be damaged, or replaced
by anything, by whoever can write there.

:func:`read_json` opens without blocking (a FIFO answers at once), reads only a regular file and
at most ``limit`` bytes of it (a link to /dev/zero is refused from its fstat, before a byte is
read), and parses JSON only after an iterative scan has checked how deep it nests (100,000 ``[``
are refused without recursion). Whatever fails gives None: the caller measures again and
rewrites the file.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

#: The most a cache file of ours holds (the bake choice: a few hundred bytes per GL renderer).
MAX_CACHE_BYTES = 1 << 20
#: How deep a cache file's JSON may nest (the bake choice: an object of objects, 2).
MAX_CACHE_NESTING = 8


def read_regular(path: Path, limit: int = MAX_CACHE_BYTES) -> bytes | None:
    """The bytes of ``path`` when it is (or links to) a regular file of at most ``limit`` bytes;
    None for anything else (missing, a FIFO, a device, a folder, too big, unreadable). Never
    blocks: the open is non-blocking and the file's type is checked on the open descriptor."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except (OSError, ValueError):
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > limit:
            return None
        chunks, left = [], limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 16))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        data = b"".join(chunks)
        return data if len(data) <= limit else None
    except OSError:
        return None
    finally:
        os.close(fd)


def nesting(text: str) -> int:
    """How deep the arrays and objects of JSON ``text`` nest (brackets inside strings do not
    count), found by one pass with a counter: no recursion, whatever the text."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def read_json(path: Path, limit: int = MAX_CACHE_BYTES, max_nesting: int = MAX_CACHE_NESTING) -> Any:
    """The JSON value in the cache file ``path``, or None when it is not a regular file of at
    most ``limit`` bytes of UTF-8 JSON nested at most ``max_nesting`` deep."""
    data = read_regular(path, limit)
    if data is None:
        return None
    try:
        text = data.decode("utf-8")
        if nesting(text) > max_nesting:
            return None
        return json.loads(text)
    except (ValueError, RecursionError):  # RecursionError: cannot happen after the scan
        return None
