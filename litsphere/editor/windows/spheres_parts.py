"""The Spheres and parts window: the project's lit spheres, and which sphere each mesh part wears."""

from __future__ import annotations

from imgui_bundle import imgui

from litsphere.editor.state import files
from litsphere.editor.windows import part_colours, toolbar

TITLE = "Spheres and parts"


def gui(app) -> None:
    state = app.state
    imgui.separator_text("Lit spheres")
    thumb = imgui.get_font_size() * 2.2
    for name in list(state.project.spheres):
        imgui.push_id(name)
        tex = app.gpu.sphere_tex.get(name) if app.gpu else None
        if tex is not None:
            imgui.image(imgui.ImTextureRef(tex.glo), imgui.ImVec2(thumb, thumb))
            imgui.same_line()
        sphere = state.project.spheres[name]
        label = f"{name}  ({len(sphere.spherical)} triangles, {sphere.resolution}px)"
        if imgui.selectable(label, name == state.sphere_name, 0, imgui.ImVec2(0, thumb))[0]:
            state.select_sphere(name)
        imgui.pop_id()
    flow = toolbar.Flow()
    flow.place(toolbar.button_width("Add"))
    if imgui.button("Add"):
        app.actions.add_sphere()
    flow.place(toolbar.button_width("Duplicate"))
    if imgui.button("Duplicate"):
        state.duplicate_sphere()
    flow.place(toolbar.button_width("Delete"))
    if imgui.button("Delete"):
        state.delete_sphere(state.sphere_name)
    flow = toolbar.Flow()
    flow.place(imgui.get_font_size() * 9)
    imgui.set_next_item_width(imgui.get_font_size() * 9)
    enter, app.rename_text = imgui.input_text("##rename", app.rename_text,
                                              imgui.InputTextFlags_.enter_returns_true)
    flow.place(toolbar.button_width("Rename"))
    if (imgui.button("Rename") or enter) and app.rename_text.strip():
        if state.rename_sphere(state.sphere_name, app.rename_text):
            app.rename_text = ""
    imgui.separator_text("Meshes and parts")
    names = list(state.project.spheres)
    paths = app.mesh_paths()
    for mi, mesh_ref in enumerate(state.project.meshes):
        imgui.push_id(f"mesh{mi}")
        path = paths[mi]
        mesh = app.gpu.meshes.get(path) if app.gpu else None
        imgui.text(path.name)
        imgui.same_line()
        if imgui.small_button("Remove"):
            files.remove_mesh(app, mi)
            imgui.pop_id()
            break
        if mesh is None and path.name in dict(app.loading()):
            imgui.text_disabled("loading...")
        elif mesh is None:
            err = app.gpu.mesh_errors.get(path) if app.gpu else None
            imgui.text_colored(imgui.ImVec4(1, 0.4, 0.35, 1), err or "not loaded")
        parts = (["*"] + [p for p in mesh.part_names() if p != "*"]) if mesh else list(mesh_ref.parts)
        for part in parts:
            current = mesh_ref.parts.get(part, mesh_ref.parts.get("*", ""))
            idx = names.index(current) if current in names else 0
            imgui.set_next_item_width(imgui.get_font_size() * 9)
            label = "default (*)" if part == "*" else part
            changed, idx = imgui.combo(label, idx, names)
            if changed and names:
                state.assign_part(mi, part, names[idx])
            part_colours.picker(app, mi, part)
        imgui.pop_id()
    if imgui.button("Load mesh..."):
        files.ask_path(app, "Load mesh", lambda p: files.load_mesh(app, p), files.MESH_EXT)
    imgui.text_disabled("Click a part in the Preview to give it the edited sphere; tick a part's "
                        "box to tint it (diffuse x colour + specular).")
