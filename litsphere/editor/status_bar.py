"""The status bar: bake time, frame time, the file and its state, the latest message."""

from __future__ import annotations

import time

from imgui_bundle import imgui

COLOURS = {"info": (0.75, 0.85, 0.75, 1.0), "warning": (1.0, 0.75, 0.3, 1.0),
           "error": (1.0, 0.4, 0.35, 1.0)}


def gui(app) -> None:
    state = app.state
    imgui.text(f"bake {state.bake_ms:6.1f} ms ({app.baking.last_path}) | frame {state.frame_ms:5.1f} ms")
    imgui.same_line()
    name = str(state.path.name) if state.path else "untitled"
    imgui.text_disabled(f"| {name}{' *' if state.dirty else ''} |")
    msg = state.last_message
    if msg is not None and time.time() - msg.time < 30.0:
        imgui.same_line()
        imgui.text_colored(imgui.ImVec4(*COLOURS.get(msg.level, COLOURS["info"])), msg.text)
