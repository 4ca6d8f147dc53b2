"""The edits that menus, shortcuts and toolbar buttons share (``App.actions``)."""

from __future__ import annotations

from litsphere.editor.state import captures
from litsphere.editor.state.state import EditorState, Tool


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

    def set_capture_density(self, rings: int | None = None, sectors: int | None = None,
                            prefix: str | None = None) -> None:
        captures.set_density(self.state, rings, sectors, prefix)

    def add_sphere(self) -> None:
        """A new, empty lit sphere, edited next; Source art keeps the image shown."""
        name = self.state.add_sphere()
        art = f" from {self.state.image_name!r}" if self.state.image_name else ""
        self.state.info(f"Added lit sphere {name!r}: press T (triangle) or C (circle) to "
                        f"capture it{art}")

    def add_planar(self, points) -> None:
        self.state.add_planar(points)

    def instance(self) -> None:
        s = self.state
        if s.instance() is not None:
            n = sum(t.planar == s.selected_planar for t in s.sphere.spherical)
            s.info(f"Instanced {s.selected_planar!r}: {n} spherical triangles from it; drag the "
                   "new one into place on the Hemisphere")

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
