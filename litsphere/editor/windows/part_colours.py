"""The editor's part colours (issue 23): a colour picker per part in the Spheres and parts
window (the project key ``colour`` of mesh entries, :mod:`litsphere.core.projectfile.part_colour`), and
their hand-over to the preview's renderer as tints (``diffuse · colour + specular``).

A picker being dragged shows its colour in the preview at once and records one undo step when
it is let go (``EditorState.set_part_colour(..., commit=False)`` while it moves).
"""

from __future__ import annotations

from imgui_bundle import imgui

from litsphere.core.projectfile.part_colour import linear, read_colours
from litsphere.editor.gpu import per_loaded_part

#: The colour a part gets when its tint is switched on (a neutral light grey, sRGB).
DEFAULT = (200, 200, 200)


def picker(app, mi: int, part: str) -> None:
    """A checkbox (tinted or not) and, when tinted, a colour picker for one part (ids
    ``part NAME/##tint`` and ``part NAME/##colour``)."""
    state = app.state
    colour = read_colours(state.project.meshes[mi].extra).get(part)
    imgui.same_line()
    imgui.push_id(f"part {part}")  # (inside the window's push_id of the mesh)
    try:
        _tint_widgets(state, mi, part, colour)
    finally:
        imgui.pop_id()


def _tint_widgets(state, mi: int, part: str, colour) -> None:
    changed, on = imgui.checkbox("##tint", colour is not None)
    if imgui.is_item_hovered():
        imgui.set_tooltip("Tint: diffuse x colour + specular, as Blender's Workbench")
    if changed:
        state.set_part_colour(mi, part, DEFAULT if on else None)
        return
    if colour is None:
        return
    imgui.same_line()
    flags = imgui.ColorEditFlags_.no_inputs | imgui.ColorEditFlags_.no_label
    moved, rgb = imgui.color_edit3("##colour", [c / 255.0 for c in colour], flags)
    if moved:
        new = tuple(int(round(min(max(v, 0.0), 1.0) * 255)) for v in rgb[:3])
        state.set_part_colour(mi, part, new, commit=False)
    if imgui.is_item_deactivated_after_edit():
        state.commit(f"Colour {part}")


def sync(app, loaded_index: list[int | None]) -> tuple:
    """Give the renderer the project's part colours as tints; returns them as a hashable key
    (for the preview's cache). ``loaded_index``: each project mesh's index in the renderer or
    None (not loaded)."""
    r = app.gpu.renderer
    wanted = per_loaded_part(app.state.project.meshes, loaded_index, read_colours)
    have = app.tinted
    for key in have.keys() - wanted.keys():
        r.tint(key[0], key[1], None)
    for key, colour in wanted.items():
        if have.get(key) != colour:
            r.tint(key[0], key[1], linear(colour))
    app.tinted = wanted
    return tuple(sorted(wanted.items()))
