"""The Inspector window: the edited sphere's settings and exact fields of the selected triangle."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from litsphere.core.baking.seams import KEY as SEAM_KEY
from litsphere.core.projectfile.options import DRAG_LABELS, LOOKUPS, SUPERSAMPLES
from litsphere.core.projectfile.options import DRAG_RESOLUTIONS as DRAG_RES
from litsphere.core.projectfile.options import FILE_FILLS as FILLS
from litsphere.editor.state import captures
from litsphere.editor.windows import detail_panel

TITLE = "Inspector"


def gui(app) -> None:
    state = app.state
    sphere = state.sphere
    if sphere is None:
        imgui.text_disabled("No lit sphere")
        return
    imgui.separator_text(f"Lit sphere {state.sphere_name!r}")
    w = imgui.get_font_size() * 10
    imgui.set_next_item_width(w)
    _, res = imgui.input_int("Resolution", int(sphere.resolution), 64, 256)
    if res != sphere.resolution:
        state.set_resolution(res)
    imgui.set_next_item_width(w)
    _, blur = imgui.slider_float("Blur (sigma, texels)", float(sphere.blur), 0.0, 16.0, "%.2f")
    if blur != sphere.blur:  # Ctrl+click types any number: bounded like the file's (core.limits)
        state.set_sphere_field("blur", blur, commit=False)
    _slider_drag(state)
    if imgui.is_item_deactivated_after_edit():
        state.commit("Set blur")
    _seams(state, w)
    imgui.set_next_item_width(w)
    fi = FILLS.index(sphere.fill) if sphere.fill in FILLS else 0
    changed, fi = imgui.combo("Fill", fi, list(FILLS))
    if changed:
        state.set_sphere_field("fill", FILLS[fi])
    imgui.set_next_item_width(w)
    si = SUPERSAMPLES.index(state.view.supersample) if state.view.supersample in SUPERSAMPLES else 0
    changed, si = imgui.combo("Supersampling", si, [f"{k} x {k}" for k in SUPERSAMPLES])
    if changed:
        state.view.supersample = SUPERSAMPLES[si]
        state.changed()
    imgui.set_next_item_width(w)
    li = LOOKUPS.index(state.view.lookup) if state.view.lookup in LOOKUPS else 0
    changed, li = imgui.combo("Preview lookup", li, list(LOOKUPS))
    if changed:
        state.view.lookup = LOOKUPS[li]
    if imgui.is_item_hovered():
        imgui.set_tooltip("plain: the view-space normal picks the texel (MatCap); perspective: "
                          "corrected for the direction to the eye")
    imgui.set_next_item_width(w)
    di = DRAG_RES.index(state.view.drag_resolution) if state.view.drag_resolution in DRAG_RES else 0
    changed, di = imgui.combo("Bake while dragging", di, [DRAG_LABELS[r] for r in DRAG_RES])
    if changed:
        state.view.drag_resolution = DRAG_RES[di]
    if imgui.is_item_hovered():
        imgui.set_tooltip("A drag re-bakes the edited sphere every frame; at a lower resolution "
                          "it keeps up on slow machines. Releasing bakes at full resolution.\n"
                          "auto: the finest resolution that keeps frames under 33 ms here.")
    for line in state.warnings.get(state.sphere_name, [])[:4]:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.7, 0.3, 1.0))
        imgui.text_wrapped(line)
        imgui.pop_style_color()
    _capture(app)
    detail_panel.gui(app)
    _planar(app)
    _spherical(app)
    _image(app)


def _seams(state, w: float) -> None:
    """Soft seams (issue 13, core.seams): the sphere's optional ``seam_width`` in degrees."""
    sphere = state.sphere
    imgui.set_next_item_width(w)
    width = float(sphere.extra.get(SEAM_KEY, 0.0))
    _, new = imgui.slider_float("Soft seams (degrees)", width, 0.0, 20.0, "%.1f")
    if imgui.is_item_hovered():
        imgui.set_tooltip("Blend neighbouring triangles across their shared edges over this "
                          "width; detail away from the seams is kept (0: off)")
    if new != width:
        state.set_sphere_field("seam_width", new, commit=False)
    _slider_drag(state)
    if imgui.is_item_deactivated_after_edit():
        state.commit("Set soft seams")


def _slider_drag(state) -> None:
    """A slider held down is a drag, like a handle's: the sphere bakes at the drag resolution
    while it moves and exactly once it is let go."""
    if imgui.is_item_active() and state.drag is None:
        state.begin_drag("slider")
    elif imgui.is_item_deactivated() and state.drag is not None and state.drag.kind == "slider":
        state.end_drag()  # records nothing: the exact bake (the widget commits its edit)


def _capture(app) -> None:
    """Every circle capture of the edited sphere (the selected triangle's first): its circle,
    and its rings and sectors (made again on every change, one undo step each), shown whenever
    the sphere is edited, not only with one of its triangles selected."""
    sets = captures.sets_of(app.state.sphere)
    chosen = captures.selected(app.state)
    order = sorted(sets.values(), key=lambda cs: chosen is None or cs.prefix != chosen.prefix)
    for cs in order:
        imgui.push_id(cs.prefix)
        _capture_set(app, cs)
        imgui.pop_id()


def _capture_set(app, cs) -> None:
    imgui.separator_text(f"Circle capture {cs.prefix.rstrip('_')!r}")
    c = cs.circle
    ry = c.radius_y
    shape = f"r {c.r:.1f}" if ry == c.r else f"r {c.r:.1f} x {ry:.1f}, {c.angle:.0f} deg"
    imgui.text_disabled(f"{cs.image}: centre ({c.cx:.1f}, {c.cy:.1f}) px, {shape}")
    w = imgui.get_font_size() * 10
    imgui.set_next_item_width(w)
    enter = imgui.InputTextFlags_.enter_returns_true  # a typed number is one change, not two
    changed, rings = imgui.input_int("Rings", cs.rings, 1, 4, enter)
    if changed:
        app.guard(app.actions.set_capture_density, rings, None, cs.prefix)
    imgui.set_next_item_width(w)
    changed, sectors = imgui.input_int("Sectors", cs.sectors, 1, 8, enter)
    if changed:
        app.guard(app.actions.set_capture_density, None, sectors, cs.prefix)
    if imgui.is_item_hovered():
        imgui.set_tooltip("Changing rings or sectors makes the set's triangles again "
                          "(edits to them are replaced; Ctrl+Z brings them back)")


def _planar(app) -> None:
    state = app.state
    planar = state.planar
    imgui.separator_text("Planar triangle" + (f" {planar.id!r}" if planar else ""))
    if planar is None:
        imgui.text_disabled("Select a triangle in Source art (or add one with T)")
        return
    names = list(state.project.images)
    if planar.image in names:
        imgui.set_next_item_width(imgui.get_font_size() * 10)
        changed, k = imgui.combo("Image", names.index(planar.image), names)
        if changed:
            state.set_planar_image(names[k])
    for i in range(3):
        changed, v = imgui.input_float2(f"P{i} (px)", [float(x) for x in planar.points[i]], "%.2f")
        if changed:  # refused unless finite and what a file accepts
            state.move_planar_vertex(i, np.round(np.asarray(v, dtype=np.float64), 4),
                                     commit=False)
        if imgui.is_item_deactivated_after_edit():
            state.commit("Edit point")
    for i, name in enumerate(("t01", "t12", "t20")):
        changed, t = imgui.slider_float(f"midpoint {name}", float(planar.midpoints[i]), 0.0, 1.0, "%.3f")
        if changed:
            state.set_midpoint(i, round(float(np.clip(t, 0.0, 1.0)), 6), commit=False)
        _slider_drag(state)
        if imgui.is_item_deactivated_after_edit():
            state.commit("Slide midpoint")
    problem = app.planar_problem(planar)
    if problem:
        imgui.text_colored(imgui.ImVec4(1.0, 0.4, 0.35, 1.0), problem)


def _spherical(app) -> None:
    state = app.state
    sph = state.spherical
    title = "Spherical triangle" + (f" #{state.selected_spherical}" if sph is not None else "")
    imgui.separator_text(title)
    if sph is None:
        imgui.text_disabled("Select a spherical triangle in the Hemisphere")
        return
    for i in range(3):
        changed, v = imgui.input_float3(f"S{i}", [float(x) for x in sph.normals[i]], "%.4f")
        if changed:  # made a unit normal with z >= 0; a zero or non-finite one is refused
            state.move_spherical_vertex(i, v, commit=False)
        if imgui.is_item_deactivated_after_edit():
            state.commit("Edit normal")
    problem = app.spherical_problem(sph)
    if problem:
        imgui.text_colored(imgui.ImVec4(1.0, 0.4, 0.35, 1.0), f"degenerate: {problem}")
    imgui.text_disabled("Later triangles cover earlier ones where they overlap.")


def _image(app) -> None:
    """The shown image: its size and file; for a swatch, its colours (palettes, paper Fig. 11)."""
    state = app.state
    name = state.image_name
    ref = state.project.images.get(name) if name else None
    imgui.separator_text(f"Image {name!r}" if ref is not None else "Image")
    if ref is None:
        imgui.text_disabled("No image")
        return
    image = app.images.get(name)
    if image is not None:
        w, h = image.size
        imgui.text_disabled(f"{w} x {h} px")
    if ref.swatch is None:
        imgui.text_wrapped(str(ref.path))
        return
    spec = ref.swatch
    imgui.text_disabled(f"swatch: {spec.get('swatch')}")
    edit = app.swatch_edit if app.swatch_edit and app.swatch_edit[0] == name else None
    colours = edit[1] if edit else [list(c) for c in spec.get("colors", [])]
    for i, c in enumerate(colours):
        changed, v = imgui.color_edit3(f"colour {i + 1}", [float(x) for x in c])
        if changed:
            colours[i] = [round(float(x), 4) for x in v]
            app.swatch_edit = (name, colours)
        if imgui.is_item_deactivated_after_edit() and app.swatch_edit:
            state.set_swatch_colours(name, app.swatch_edit[1])
            app.swatch_edit = None
