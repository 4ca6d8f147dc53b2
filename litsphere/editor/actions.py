"""The edits that menus, shortcuts and toolbar buttons share (``App.actions``)."""

from __future__ import annotations

from litsphere.editor import captures
from litsphere.editor.state import EditorState, Tool


class Actions:
    """Edits that menus, shortcuts and toolbar buttons share."""

    def __init__(self, app):
        self.app = app  # the editor.app.App that owns them

    @property
    def state(self) -> EditorState:
        return self.app.state

    def toggle_add_tool(self) -> None:
        self._toggle(Tool.ADD_TRIANGLE)

    def toggle_circle_tool(self) -> None:
        self._toggle(Tool.CIRCLE)

    def _toggle(self, tool: Tool) -> None:
        s = self.state
        s.tool = Tool.SELECT if s.tool == tool else tool
        s.pending.clear()
        s.gesture = None

    def capture_circle(self, circle) -> None:
        """Capture ``circle`` (core.circle.Circle, image pixels) of the shown image."""
        captures.capture(self.state, circle)

    def set_capture_density(self, rings: int | None = None, sectors: int | None = None) -> None:
        captures.set_density(self.state, rings, sectors)

    def add_planar(self, points) -> None:
        self.state.add_planar(points)

    def instance(self) -> None:
        self.state.instance()

    def delete(self) -> None:
        self.state.delete_selected()

    def undo(self) -> None:
        if not self.state.undo():
            self.state.info("Nothing to undo")

    def redo(self) -> None:
        if not self.state.redo():
            self.state.info("Nothing to redo")

    def cancel(self) -> None:
        s = self.state
        if s.tool != Tool.SELECT:
            s.tool, s.pending, s.gesture = Tool.SELECT, [], None
        else:
            s.select_planar(None)
