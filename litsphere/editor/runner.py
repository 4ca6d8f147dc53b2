"""The hello_imgui runner of an editor session: its window, menus, status bar, docked windows and
per-frame hooks, the window's multisampling, and the Test Engine's watchdog for scripted runs."""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from litsphere.editor import layout, menus, status_bar

WINDOW_TITLE = "litsphere"


def runner_params(app, *, size=(1440, 900), ini: bool = True) -> hello_imgui.RunnerParams:
    """The runner of the editor session ``app`` (an ``editor.app.App``): its window, menus,
    status bar, dock space and windows, and the per-frame hooks."""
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
    rp.callbacks.post_init = _post_init
    rp.callbacks.before_imgui_render = app.gui_built
    rp.callbacks.register_tests = _patient_test_engine
    rp.docking_params = layout.docking(app)
    if ini:
        rp.ini_folder_type = hello_imgui.IniFolderType.app_user_config_folder
        rp.ini_filename = "litsphere/editor_layout.ini"
    else:
        rp.ini_disable = True
    return rp


def _post_init() -> None:
    io = imgui.get_io()
    io.config_error_recovery_enable_assert = False  # a broken window is recovered, not fatal
    # A key pressed and released between two frames (a quick Ctrl+Z, as xdotool sends it) is
    # spread over two frames instead of cancelling out: ImGui's default, relied on here.
    io.config_input_trickle_event_queue = True


def _patient_test_engine() -> None:
    """Scripted sessions (tests, the benchmark) on a slow machine may run past the Test
    Engine's 60 s watchdog; give them ten minutes."""
    engine = hello_imgui.get_imgui_test_engine()
    if engine is not None:
        io = imgui.test_engine.get_io(engine)
        io.config_watchdog_warning = 300.0
        io.config_watchdog_kill_test = 600.0
