"""The status bar: the file and its state, the latest message (what the last action did), and
for a few seconds after a bake how long the lit sphere took, in words an artist reads."""

from __future__ import annotations

import time

from imgui_bundle import imgui

COLOURS = {"info": (0.75, 0.85, 0.75, 1.0), "warning": (1.0, 0.75, 0.3, 1.0),
           "error": (1.0, 0.4, 0.35, 1.0)}
MESSAGE_SECONDS = 30.0  # a message shows this long, unless a later edit replaces it
BAKE_SECONDS = 6.0  # "updated in ..." shows this long after the bake it tells of
#: What baked the lit sphere, for a person (editor.baking's ``last_path``).
ENGINES = {"numpy": "on the CPU (slow path: the fast kernels are not ready)",
           "compiled": "on the CPU", "kernels": "on the CPU", "gpu": "on the GPU"}


def engine_words(path: str | None) -> str:
    return ENGINES.get(str(path).lower(), "") if path else ""


def bake_text(ms: float, path: str | None) -> str:
    took = f"{ms:.0f} ms" if ms < 1000.0 else f"{ms / 1000.0:.1f} s"
    where = engine_words(path)
    return f"Lit sphere updated in {took}{' ' + where if where else ''}"


def message_text(state, now: float) -> tuple[str, str] | None:
    """(level, text) of what the status line says now: the latest message while it is recent
    and no edit came after it, else the latest edit's name; None when neither is recent."""
    msg = state.last_message
    edit = state.history.last_commit
    if edit is not None and (msg is None or msg.time < edit[1]) and now - edit[1] < MESSAGE_SECONDS:
        return "info", edit[0]
    if msg is not None and now - msg.time < MESSAGE_SECONDS:
        return msg.level, msg.text
    return None


def gui(app) -> None:
    state = app.state
    now = time.time()
    name = str(state.path.name) if state.path else "untitled"
    imgui.text(f"{name}{' (unsaved changes)' if state.dirty else ''}")
    loading = app.loading()
    if loading:
        imgui.same_line()
        imgui.text_disabled("|")
        imgui.same_line()
        imgui.text(f"loading {', '.join(n for n, _ in loading)}...")
    said = message_text(state, now)
    if said is not None:
        imgui.same_line()
        imgui.text_disabled("|")
        imgui.same_line()
        imgui.text_colored(imgui.ImVec4(*COLOURS.get(said[0], COLOURS["info"])), said[1])
    seen = getattr(app, "_bake_seen", None)
    if seen is None or seen[0] != state.bake_ms:
        seen = app._bake_seen = (state.bake_ms, now)
    if state.bake_ms > 0.0 and now - seen[1] < BAKE_SECONDS:
        imgui.same_line()
        imgui.text_disabled(f"| {bake_text(state.bake_ms, app.baking.last_path)}")
