"""Modal dialogs: the in-app path entry (works without zenity/kdialog), confirmations, errors.

A dialog is a plain object in ``app.dialog``; the frame draws it as an ImGui modal popup and
calls its continuation with the answer. Tests drive these popups through the Test Engine.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from imgui_bundle import imgui

PATH_POPUP = "Choose a file"
CONFIRM_POPUP = "Please confirm"
ERROR_POPUP = "Error"


@dataclass
class PathDialog:
    """Ask for a path: typed, or picked from a listing of the folder."""

    title: str
    on_ok: Callable[[Path], None]
    path: str = ""
    extensions: tuple[str, ...] = ()
    save: bool = False
    opened: bool = False
    _listing: tuple[str, list[str]] | None = None

    def folder(self) -> Path:
        p = Path(os.path.expanduser(self.path or "."))
        return p if p.is_dir() else (p.parent if str(p.parent) else Path("."))

    def entries(self) -> list[str]:
        folder = self.folder()
        key = str(folder)
        if self._listing is None or self._listing[0] != key:
            try:
                items = sorted(os.scandir(folder), key=lambda e: (not e.is_dir(), e.name.lower()))
                names = [e.name + "/" for e in items if e.is_dir() and not e.name.startswith(".")]
                names += [e.name for e in items if e.is_file() and (
                    not self.extensions or e.name.lower().endswith(self.extensions))]
            except OSError:
                names = []
            self._listing = (key, names[:500])
        return self._listing[1]


@dataclass
class ConfirmDialog:
    """A question with up to three buttons; each button runs its callback."""

    title: str
    text: str
    buttons: list[tuple[str, Callable[[], None] | None]] = field(default_factory=list)
    opened: bool = False


@dataclass
class ErrorDialog:
    text: str
    opened: bool = False


def show(app) -> None:
    """Draw the current dialog, if any (called once per frame)."""
    dialog = app.dialog
    if dialog is None:
        return
    name = {PathDialog: PATH_POPUP, ConfirmDialog: CONFIRM_POPUP, ErrorDialog: ERROR_POPUP}[type(dialog)]
    if not dialog.opened:
        imgui.open_popup(name)
        dialog.opened = True
    vp = imgui.get_main_viewport()
    imgui.set_next_window_pos(vp.get_center(), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5))
    if isinstance(dialog, PathDialog):
        imgui.set_next_window_size(imgui.ImVec2(imgui.get_font_size() * 40, 0), imgui.Cond_.appearing)
    visible, _ = imgui.begin_popup_modal(name, None, imgui.WindowFlags_.always_auto_resize
                                         if not isinstance(dialog, PathDialog) else 0)
    if not visible:
        return
    if isinstance(dialog, PathDialog):
        _path_dialog(app, dialog)
    elif isinstance(dialog, ConfirmDialog):
        _confirm(app, dialog)
    else:
        imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.4, 1.0), dialog.text)
        if imgui.button("OK", imgui.ImVec2(120, 0)) or imgui.is_key_pressed(imgui.Key.enter):
            _close(app)
    imgui.end_popup()


def _close(app) -> None:
    imgui.close_current_popup()
    app.dialog = None


def _path_dialog(app, d: PathDialog) -> None:
    imgui.text(d.title)
    if d.extensions:
        imgui.same_line()
        imgui.text_disabled("(" + " ".join(d.extensions) + ")")
    imgui.set_next_item_width(-1)
    if imgui.is_window_appearing():
        imgui.set_keyboard_focus_here()
    enter, d.path = imgui.input_text("##path", d.path, imgui.InputTextFlags_.enter_returns_true)
    imgui.text_disabled(str(d.folder().resolve()))
    if imgui.begin_child("listing", imgui.ImVec2(0, imgui.get_font_size() * 14),
                         imgui.ChildFlags_.borders):
        if imgui.selectable("../", False)[0]:
            d.path = str(d.folder().resolve().parent) + os.sep
        for name in d.entries():
            if imgui.selectable(name, False, imgui.SelectableFlags_.allow_double_click)[0]:
                target = d.folder() / name
                d.path = str(target) + (os.sep if name.endswith("/") else "")
                if not name.endswith("/") and imgui.is_mouse_double_clicked(0):
                    enter = True
    imgui.end_child()
    ok = imgui.button("OK", imgui.ImVec2(120, 0)) or enter
    imgui.same_line()
    if imgui.button("Cancel", imgui.ImVec2(120, 0)) or imgui.is_key_pressed(imgui.Key.escape):
        _close(app)
        return
    if ok and d.path.strip():
        path = Path(os.path.expanduser(d.path.strip()))
        _close(app)
        app.guard(d.on_ok, path)


def _confirm(app, d: ConfirmDialog) -> None:
    imgui.text(d.text)
    imgui.spacing()
    for i, (label, action) in enumerate(d.buttons):
        if i:
            imgui.same_line()
        if imgui.button(label, imgui.ImVec2(140, 0)):
            _close(app)
            if action is not None:
                app.guard(action)
            return
