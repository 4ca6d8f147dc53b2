"""Undo/redo over ``Project.to_dict()`` snapshots; a drag is committed once, at its end.

The current snapshot is a live dict; the steps behind and ahead of it are kept packed (compact
JSON, zlib-compressed): a snapshot is plain JSON data, so unpacking gives back an equal dict, bit
for bit (floats round-trip: shortest digits that read back as the same double), at a tenth of its
size as Python objects or less. Two bounds hold the memory: at most ``limit`` steps, and at most
``max_bytes`` of packed snapshots (the oldest steps go first; the last one is always kept).

Every edit packs the whole project once (its release frame pays for it), so the JSON is written
by orjson, 10x the standard library's speed (the demo 13.8 → 1.5 ms, 17,700 triangles 290 → 25
ms); a snapshot orjson cannot write as it is (an integer beyond 64 bits, a NaN, which it would
write as null) is written by ``json`` instead. The first byte says which, and the choice
depends only on the content, so equal projects still pack to equal bytes.
"""

from __future__ import annotations

import json
import time
import zlib
from typing import Any, NamedTuple

import orjson

Snapshot = dict[str, Any]

#: Undo steps kept (the oldest are dropped beyond it).
DEPTH_LIMIT = 200
#: Packed bytes of undo and redo steps kept, each: bounds a project with many triangles.
MAX_BYTES = 64 * 2**20


class Step(NamedTuple):
    """One undo or redo step: its label and the packed snapshot on the other side of it."""

    label: str
    packed: bytes


#: The first byte of a packed snapshot: whose JSON follows.
BY_ORJSON, BY_JSON = b"o", b"j"


def pack(snapshot: Snapshot) -> bytes:
    """A snapshot as compressed compact JSON (keys in their order, floats exact)."""
    try:
        text = orjson.dumps(snapshot)
    except (TypeError, orjson.JSONEncodeError):  # an int beyond 64 bits, a key not a str
        text = None
    if text is not None and b"null" not in text:  # NaN and infinities come out as null
        return BY_ORJSON + zlib.compress(text, 1)
    text = json.dumps(snapshot, separators=(",", ":")).encode("utf-8")
    return BY_JSON + zlib.compress(text, 1)


def unpack(packed: bytes) -> Snapshot:
    text = zlib.decompress(packed[1:])
    return orjson.loads(text) if packed[:1] == BY_ORJSON else json.loads(text.decode("utf-8"))


class History:
    """Snapshots of the project around the current one.

    ``current`` is the project as of the last commit. An edit changes the live project and then
    calls :meth:`commit`; a drag changes it every frame and commits once when the mouse is
    released, so the whole drag is one undo step. Commits that change nothing are ignored.
    """

    def __init__(self, current: Snapshot, limit: int = DEPTH_LIMIT, max_bytes: int = MAX_BYTES):
        self.undo_stack: list[Step] = []
        self.redo_stack: list[Step] = []
        self.limit = limit
        self.max_bytes = max_bytes
        self.current = current
        #: (label, time.time()) of the latest commit, undo or redo: the status line names it.
        self.last_commit: tuple[str, float] | None = None

    @property
    def current(self) -> Snapshot:
        """The project as of the last commit (unpacked when first asked for; do not modify)."""
        if self._current is None:
            self._current = unpack(self._packed)  # our own copy
        return self._current

    @current.setter
    def current(self, snapshot: Snapshot) -> None:
        self._packed, self._current = pack(snapshot), None

    @property
    def packed(self) -> bytes:
        """:attr:`current` packed: equal bytes mean equal projects (what "unsaved" compares)."""
        return self._packed

    def commit(self, snapshot: Snapshot, label: str) -> bool:
        """Record ``snapshot`` as the new current state; returns False when nothing changed."""
        packed = pack(snapshot)
        if packed == self._packed:
            return False
        self.undo_stack.append(Step(label, self._packed))
        self._trim(self.undo_stack)
        self._packed, self._current = packed, None
        self.redo_stack.clear()
        self.last_commit = (label, time.time())
        return True

    def _trim(self, stack: list[Step]) -> None:
        del stack[: max(0, len(stack) - self.limit)]
        total = sum(len(s.packed) for s in stack)
        drop = 0
        while total > self.max_bytes and drop < len(stack) - 1:
            total -= len(stack[drop].packed)
            drop += 1
        del stack[:drop]

    def undo(self) -> Snapshot | None:
        """Step back: returns the snapshot to restore, or None when there is nothing to undo."""
        if not self.undo_stack:
            return None
        label, previous = self.undo_stack.pop()
        self.redo_stack.append(Step(label, self._packed))
        self._packed, self._current = previous, None
        return unpack(previous)  # the caller's own copy

    def redo(self) -> Snapshot | None:
        """Step forward again after an undo; None when there is nothing to redo."""
        if not self.redo_stack:
            return None
        label, following = self.redo_stack.pop()
        self.undo_stack.append(Step(label, self._packed))
        self._packed, self._current = following, None
        return unpack(following)

    def rebase(self, convert) -> None:
        """Rewrite every snapshot with ``convert`` (the project moved: relative paths change)."""
        self.current = convert(self.current)
        self.undo_stack = [Step(s.label, pack(convert(unpack(s.packed)))) for s in self.undo_stack]
        self.redo_stack = [Step(s.label, pack(convert(unpack(s.packed)))) for s in self.redo_stack]

    @property
    def packed_bytes(self) -> int:
        """Bytes the undo and redo steps hold, packed."""
        return sum(len(s.packed) for s in self.undo_stack + self.redo_stack)

    @property
    def undo_label(self) -> str | None:
        return self.undo_stack[-1][0] if self.undo_stack else None

    @property
    def redo_label(self) -> str | None:
        return self.redo_stack[-1][0] if self.redo_stack else None
