"""The hello_imgui runner of an editor session: its window, menus, status bar, docked windows and
per-frame hooks, the window's multisampling, and the Test Engine's watchdog for scripted runs."""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from litsphere.core.files.atomic import ensure_folder
from litsphere.editor.state import userdirs
from litsphere.editor.windows import layout, menus, status_bar
from litsphere.errors import InputError

WINDOW_TITLE = "litsphere"


def runner_params(app, *, size=(1440, 900), ini: bool = True,
                  fit: bool = False) -> hello_imgui.RunnerParams:
    """The runner of the editor session ``app`` (an ``editor.app.App``): its window, menus,
    status bar, dock space and windows, and the per-frame hooks. With ``fit``, a window larger
    than the work area of the monitor it opens on is shrunk to fit it."""
    rp = hello_imgui.RunnerParams()
    rp.app_window_params.window_title = WINDOW_TITLE
    rp.app_window_params.window_geometry.size = size
    rp.imgui_window_params.default_imgui_window_type = (
        hello_imgui.DefaultImGuiWindowType.provide_full_screen_dock_space)
    rp.imgui_window_params.show_menu_bar = True
    rp.imgui_window_params.show_menu_app = False
    rp.imgui_window_params.show_menu_view = False
    rp.imgui_window_params.show_status_bar = True
    rp.imgui_window_params.show_status_fps = False
    rp.callbacks.show_menus = lambda: app.guard(menus.show, app)
    rp.callbacks.show_status = lambda: app.guard(status_bar.gui, app)
    rp.callbacks.show_gui = lambda: app.guard(app.main_gui)
    rp.fps_idling.enable_idling = False
    # hello_imgui asks for an 8x multisampled window by default: software GL then shades and
    # resolves every screen pixel 8 times (measured: idle frame 39 -> 18 ms, swap 8 -> 0.6
    # ms at 1280x800). ImGui antialiases its own lines and text, so nothing visible is lost.
    rp.renderer_backend_options.open_gl_options.anti_aliasing_samples = 0
    rp.callbacks.post_init = (lambda: (_post_init(), _fit_monitor())) if fit else _post_init
    rp.callbacks.before_imgui_render = app.gui_built
    rp.callbacks.register_tests = _patient_test_engine
    rp.docking_params = layout.docking(app)
    if ini:
        # beside recent files and the recovery file: $LITSPHERE_CONFIG_DIR when set
        rp.ini_folder_type = hello_imgui.IniFolderType.absolute_path
        rp.ini_filename = str(userdirs.layout_path())
        try:
            ensure_folder(userdirs.layout_path().parent)
        except InputError:  # then the layout is not kept, which is all
            pass
    else:
        rp.ini_disable = True
    return rp


def _post_init() -> None:
    io = imgui.get_io()
    io.config_error_recovery_enable_assert = False  # a broken window is recovered, not fatal
    # A key pressed and released between two frames (a quick Ctrl+Z, as xdotool sends it) is
    # spread over two frames instead of cancelling out: ImGui's default, relied on here.
    io.config_input_trickle_event_queue = True


def _fit_monitor() -> None:
    """Shrink the window to the work area of its monitor when it is larger (a 1440 x 900
    default on a 1366 x 768 laptop), and move it inside."""
    try:
        import glfw
        from imgui_bundle import glfw_utils

        win = glfw_utils.glfw_window_hello_imgui()
        monitor = glfw.get_window_monitor(win) or glfw.get_primary_monitor()
        if monitor is None:
            return
        x, y, w, h = glfw.get_monitor_workarea(monitor)
        ww, wh = glfw.get_window_size(win)
        if w > 0 and h > 0 and (ww > w or wh > h):
            glfw.set_window_size(win, min(ww, w), min(wh, h))
            glfw.set_window_pos(win, x, y)
    except Exception:  # noqa: BLE001 - a window that does not fit is still usable
        pass


def _patient_test_engine() -> None:
    """Scripted sessions (tests, the benchmark) on a slow machine may run past the Test
    Engine's 60 s watchdog; give them ten minutes."""
    engine = hello_imgui.get_imgui_test_engine()
    if engine is not None:
        io = imgui.test_engine.get_io(engine)
        io.config_watchdog_warning = 300.0
        io.config_watchdog_kill_test = 600.0
