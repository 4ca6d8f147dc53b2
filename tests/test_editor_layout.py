"""A layout for every screen (issue 21, item 1): at 1024 x 700 Source art keeps a usable share of
the width and every toolbar button shows whole; a resized window keeps the windows' shares; the
layout file follows LITSPHERE_CONFIG_DIR."""

from __future__ import annotations

import pytest
from editor_helpers import copy_demo, frames, run_editor
from imgui_bundle import imgui

from litsphere.core.projectfile.project import Project

pytestmark = pytest.mark.gui


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))


def _inside(inner, outer) -> bool:
    return (inner.min.x >= outer.min.x - 0.5 and inner.min.y >= outer.min.y - 0.5
            and inner.max.x <= outer.max.x + 0.5 and inner.max.y <= outer.max.y + 0.5)


@pytest.mark.parametrize("size", [(1024, 700), (1366, 768)])
def test_small_screens_keep_source_art_usable_and_every_button_whole(display, tmp_path, size):
    from litsphere.editor.windows import preview, source_art

    out = {}

    def body(ctx, app):
        frames(ctx, 4)
        app.state.select_planar(app.state.sphere.planar[0].id)  # Instance and Delete enabled
        frames(ctx, 3)
        for title, labels in ((source_art.TITLE, source_art.BUTTONS),
                              (preview.TITLE, ("Reset view", "Orthographic"))):
            win = imgui.internal.find_window_by_name(title)
            out[title] = win.size.x
            visible = win.inner_clip_rect
            for label in labels:
                ctx.set_ref(title)
                info = ctx.item_info(f"**/{label}")
                out[(title, label)] = info.id_ != 0 and _inside(info.rect_full, visible)

    run_editor(Project.load(copy_demo(tmp_path, resolution=64)), body, size=size)
    assert out[source_art.TITLE] >= 0.3 * size[0]  # usable: a third of the width, near enough
    missing = [k for k, v in out.items() if isinstance(k, tuple) and not v]
    assert not missing


def test_a_resized_window_keeps_the_windows_shares(display, tmp_path):
    """1440 x 900 -> 1024 x 700: each docked window keeps its share of the width (ImGui alone
    gave the whole loss to Source art)."""
    import glfw
    from imgui_bundle import hello_imgui, immapp

    from litsphere.editor.app import App
    from litsphere.editor.windows import layout

    app = App(Project.load(copy_demo(tmp_path, resolution=64)), recover=False, autosave=False)
    shares = {}

    def widths():
        vp = imgui.get_main_viewport().size.x
        return {t: imgui.internal.find_window_by_name(t).size.x / vp for t in layout.TITLES}

    def step(a):
        if a.frame_count == 5:
            shares["before"] = widths()
            glfw.set_window_size(a.window, 1024, 700)
        if a.frame_count == 12:
            shares["after"] = widths()
            shares["viewport"] = tuple(imgui.get_main_viewport().size)
            hello_imgui.get_runner_params().app_shall_exit = True

    app.on_frame = step
    immapp.run(app.runner_params(size=(1440, 900), ini=False), immapp.AddOnsParams())
    assert shares["viewport"] == (1024, 700)
    for title, before in shares["before"].items():
        assert shares["after"][title] == pytest.approx(before, abs=0.02), title


def test_the_layout_file_follows_the_config_folder(tmp_path):
    from litsphere.editor.state import userdirs

    assert userdirs.layout_path() == tmp_path / "config" / "editor_layout.ini"
