"""No lost input (issue 21, item 3): a key tapped within one frame is a keystroke, and Esc closes
the innermost thing only. Driven through the ImGui Test Engine under Xvfb."""

from __future__ import annotations

import pytest
from editor_helpers import copy_demo, frames, run_editor
from imgui_bundle import imgui

from litsphere.core.projectfile.project import Project

pytestmark = pytest.mark.gui
K = imgui.Key


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))


MODS = {K.left_ctrl: K.mod_ctrl, K.left_shift: K.mod_shift}


def _tap_in_one_frame(*keys) -> None:
    """Press ``keys`` in order and release them in reverse, all queued before one frame, as
    imgui_impl_glfw queues them (a modifier's ImGuiMod_ key first, then the key itself)."""
    io = imgui.get_io()
    for k in keys:
        if k in MODS:
            io.add_key_event(MODS[k], True)
        io.add_key_event(k, True)
    for k in reversed(keys):
        if k in MODS:
            io.add_key_event(MODS[k], False)
        io.add_key_event(k, False)


def _scripted(project, script):
    """Run the editor without the Test Engine (which drops events it did not queue itself),
    calling ``next(script)`` once a frame, at its start, until the script ends."""
    from imgui_bundle import hello_imgui, immapp

    from litsphere.editor.app import App

    app = App(project, recover=False, autosave=False)
    steps = script(app)

    def step(a):
        try:
            next(steps)
        except StopIteration:
            hello_imgui.get_runner_params().app_shall_exit = True

    app.on_frame = step
    immapp.run(app.runner_params(size=(900, 600), ini=False), immapp.AddOnsParams())
    return app


@pytest.mark.parametrize("trickle", [True, False])
def test_a_tap_within_one_frame_is_a_keystroke(display, tmp_path, trickle):
    """Ctrl+Z, Ctrl+Shift+Z, Ctrl+Z and Ctrl+Y, each pressed and released before one frame
    (queued between two frames, as a quick tap arrives): each is one undo or redo. Without
    ImGui's trickling input queue (``trickle=False``) the same taps cancel out and are lost,
    which is what the editor's setting (``runner._post_init``) is for."""
    seen = []

    def script(app):
        for _ in range(3):
            yield
        imgui.get_io().config_input_trickle_event_queue = trickle
        st = app.state
        before = st.project.to_dict()
        st.add_planar([[10.0, 10.0], [90.0, 15.0], [40.0, 80.0]])
        after = st.project.to_dict()
        yield
        for keys, want in (((K.left_ctrl, K.z), before), ((K.left_ctrl, K.left_shift, K.z), after),
                           ((K.left_ctrl, K.z), before), ((K.left_ctrl, K.y), after)):
            _tap_in_one_frame(*keys)
            for _ in range(4):
                yield
            seen.append(st.project.to_dict() == want)
        imgui.get_io().config_input_trickle_event_queue = True

    _scripted(Project.load(copy_demo(tmp_path, resolution=64)), script)
    assert seen == ([True] * 4 if trickle else [False, True, False, True])


def test_escape_closes_the_menu_only_then_the_tool_then_the_selection(display, tmp_path):
    out = {}

    def body(ctx, app):
        frames(ctx, 3)
        st = app.state
        first = st.sphere.planar[0].id
        st.select_planar(first)
        frames(ctx, 2)
        out["popup_before"] = app.popup_was_open
        ctx.set_ref("##MainMenuBar")
        ctx.menu_click("Edit")  # the Edit menu opens
        frames(ctx, 2)
        out["menu_open"] = imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id)
        ctx.key_press(K.escape)
        frames(ctx, 3)
        out["after_menu_esc"] = (st.selected_planar, app.popup_was_open)
        app.actions.toggle_add_tool()
        frames(ctx, 2)
        ctx.key_press(K.escape)
        frames(ctx, 2)
        out["after_tool_esc"] = (st.tool.name, st.selected_planar)
        ctx.key_press(K.escape)
        frames(ctx, 2)
        out["after_last_esc"] = st.selected_planar
        out["first"] = first

    run_editor(Project.load(copy_demo(tmp_path, resolution=64)), body)
    assert not out["popup_before"] and out["menu_open"]
    assert out["after_menu_esc"] == (out["first"], False)  # the menu closed, the selection stayed
    assert out["after_tool_esc"] == ("SELECT", out["first"])
    assert out["after_last_esc"] is None
