"""Undo/redo as a stack of ``Project.to_dict()`` snapshots; a drag is committed once, at its end."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from litsphere.core.project_read import copy_json

Snapshot = dict[str, Any]


@dataclass
class History:
    """Snapshots of the project around the current one.

    ``current`` is the project as of the last commit. An edit changes the live project and then
    calls :meth:`commit`; a drag changes it every frame and commits once when the mouse is
    released, so the whole drag is one undo step. Commits that change nothing are ignored.
    """

    current: Snapshot
    undo_stack: list[tuple[str, Snapshot]] = field(default_factory=list)
    redo_stack: list[tuple[str, Snapshot]] = field(default_factory=list)
    limit: int = 200

    def commit(self, snapshot: Snapshot, label: str) -> bool:
        """Record ``snapshot`` as the new current state; returns False when nothing changed."""
        if snapshot == self.current:
            return False
        self.undo_stack.append((label, self.current))
        del self.undo_stack[: max(0, len(self.undo_stack) - self.limit)]
        self.current = copy_json(snapshot)
        self.redo_stack.clear()
        return True

    def undo(self) -> Snapshot | None:
        """Step back: returns the snapshot to restore, or None when there is nothing to undo."""
        if not self.undo_stack:
            return None
        label, previous = self.undo_stack.pop()
        self.redo_stack.append((label, self.current))
        self.current = previous
        return copy_json(previous)

    def redo(self) -> Snapshot | None:
        """Step forward again after an undo; None when there is nothing to redo."""
        if not self.redo_stack:
            return None
        label, following = self.redo_stack.pop()
        self.undo_stack.append((label, self.current))
        self.current = following
        return copy_json(following)

    def reset(self, snapshot: Snapshot) -> None:
        """Forget every step (a new or newly opened project)."""
        self.current = copy_json(snapshot)
        self.undo_stack.clear()
        self.redo_stack.clear()

    def rebase(self, convert) -> None:
        """Rewrite every snapshot with ``convert`` (the project moved: relative paths change)."""
        self.current = convert(self.current)
        self.undo_stack = [(label, convert(s)) for label, s in self.undo_stack]
        self.redo_stack = [(label, convert(s)) for label, s in self.redo_stack]

    @property
    def undo_label(self) -> str | None:
        return self.undo_stack[-1][0] if self.undo_stack else None

    @property
    def redo_label(self) -> str | None:
        return self.redo_stack[-1][0] if self.redo_stack else None
