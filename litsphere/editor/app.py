"""The editor application: one session's state, GL objects and windows, and its frame: drops,
the drag's mouse, the bake and upload, the preview, autosave (the runner: ``editor.runner``)."""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path

import numpy as np
from imgui_bundle import hello_imgui, imgui  # imported before glfw (stack notes)

from litsphere.core.geometry.capture import planar_problem, spherical_problem
from litsphere.editor import runner
from litsphere.editor.baking import Baking
from litsphere.editor.frame_stats import FrameStats, FrameWork
from litsphere.editor.gpu import Gpu, prefetch_meshes
from litsphere.editor.state import files, geometry, userdirs
from litsphere.editor.state.actions import Actions
from litsphere.editor.state.imagecache import ImageCache
from litsphere.editor.state.state import EditorState
from litsphere.editor.windows import (
    detail_panel,
    dialogs,
    hemisphere,
    layout,
    menus,
    part_colours,
    preview,
    shapes,
    source_art,
)
from litsphere.editor.windows.outlines import OutlineLayer


class App:
    """Owns the state, the GL objects and the windows of one editor session."""

    def __init__(self, project, *, recover: bool = True, autosave: bool = True):
        self.state = EditorState(project)
        self.actions = Actions(self)
        self.baking = Baking()
        self.gpu = None
        self.art_view = geometry.ImageView()
        self.disk_view = geometry.DiskView()
        self.dialog = None
        self.native_dialog = None
        self.recent = userdirs.recent_files()
        self.rename_text = ""
        self.swatch_edit = None  # (image name, colours) while a swatch colour is being edited
        self.show_help = False
        self.hover_normal = None
        self.preview_rect = (0.0, 0.0, 1.0, 1.0)
        self.frame_count = 0
        self.work = FrameWork()  # what the frame being built has done (editor.frame_stats)
        #: A per-frame log (tools/bench_editor.py and tests set one); None: no history kept.
        self.frame_stats: FrameStats | None = None
        self.msaa = 4
        self.orbiting = False
        self.interactive_scale = 0.5
        self._preview_key = None
        self._preview_tex = None
        self.preview_uploads = -1
        self.on_frame = None  # optional hook(app) run at the start of every frame (bench, tests)
        self.on_frame_end = None  # optional hook(app) run once the frame's GUI is built
        self._frame_seen = -1
        self._last_frame: float | None = None  # perf_counter() at the start of the last frame
        self._synced_at: float | None = None  # ... when its bake, uploads and drops were done
        self._built_at: float | None = None  # ... when its windows were built (gui_built)
        self._outline_layers: dict = {}  # canvas -> editor.outlines.OutlineLayer
        self.proportions = layout.Proportions()  # the docked windows' shares on a resize
        self.popup_was_open = False  # a menu or popup was open when the last frame was built
        self.image_cache = ImageCache()
        self._assigned: dict = {}
        self._resolved: dict[tuple, Path] = {}  # (base folder, mesh path) -> resolved (mesh_paths)
        self._stick_key: tuple = ()
        self._tint_key: tuple = ()
        #: The tinted parts given to the renderer: {(mesh index, part): (R, G, B)} (part_colours).
        self.tinted: dict = {}
        #: The Preview's light control: (yaw, pitch) degrees, or None (as captured; issue 23).
        self.light: tuple[float, float] | None = None
        #: The sticky parts given to the renderer: {(mesh index, part): StickView} (detail_panel).
        self.stuck: dict = {}
        self._problems: dict = {}
        self.last_autosave = 0.0  # time.time() of the last recovery write (files.autosave)
        self.autosaved = None
        self.autosave_enabled = autosave
        self.drops: list[list[str]] = []
        self.matcap_drops: list[list[str]] = []  # images dropped on the Hemisphere
        self.hemisphere_rect: tuple[float, float, float, float] | None = None  # x, y, w, h
        self.window = None
        self._title: str | None = None  # the window title last set
        if recover:
            files.offer_recovery(self)

    # ------------------------------------------------------------------ helpers
    def guard(self, fn, *args):
        """Run a callback; any exception becomes a status-bar error, never a crash."""
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001
            self.fail(f"{type(exc).__name__}: {exc}")
            if os.environ.get("LITSPHERE_DEBUG"):
                traceback.print_exc()
            return None

    def fail(self, text: str) -> None:
        self.state.error(text)
        self.dialog = dialogs.ErrorDialog(text) if self.dialog is None else self.dialog

    def request_close(self) -> None:
        files.unsaved_then(self, self._exit, "quit")

    def _exit(self) -> None:
        self.state.exit_now = True
        userdirs.clear_recovery()
        hello_imgui.get_runner_params().app_shall_exit = True

    def outline_layer(self, canvas: str):
        """The :class:`editor.outlines.OutlineLayer` of ``canvas`` ('hemisphere', 'art')."""
        layer = self._outline_layers.get(canvas)
        if layer is None:
            layer = self._outline_layers[canvas] = OutlineLayer()
        return layer

    def reset_views(self) -> None:
        self.art_view.fitted_for = None
        self._problems.clear()

    def loading(self) -> list[tuple[str, float]]:
        """Files loading in the background: (name, seconds so far); empty when none."""
        return self.gpu.loading() if self.gpu is not None else []

    def mesh_paths(self) -> list[Path]:
        """The project's mesh files, absolute and resolved (each resolved once: a frame asks
        three times, and resolving costs a file-system call per folder)."""
        project = self.state.project
        out = []
        for m in project.meshes:
            key = (project.base_dir, m.path)
            path = self._resolved.get(key)
            if path is None:
                if len(self._resolved) > 256:
                    self._resolved.clear()
                path = self._resolved[key] = project.resolve(m.path).resolve()
            out.append(path)
        return out

    def preview_scene(self) -> tuple[list[Path], list[dict[str, str]]]:
        """The meshes the Preview draws (paths) and their parts' spheres: the project's, or
        with none the default shape wearing the edited sphere."""
        project = self.state.project
        if project.meshes:
            return self.mesh_paths(), [m.parts for m in project.meshes]
        name = self.state.view.default_shape
        path = shapes.shape_path(name)
        if self.gpu is not None and path not in self.gpu.meshes:
            self.gpu.meshes[path] = shapes.load_shape(name)
        return [path], [{"*": self.state.sphere_name}]

    def planar_problem(self, planar) -> str | None:
        return planar_problem(planar.points)

    def spherical_problem(self, spherical) -> str | None:
        key = spherical.normals.tobytes()
        if key not in self._problems:
            if len(self._problems) > 512:
                self._problems.clear()
            self._problems[key] = spherical_problem(spherical.normals)
        return self._problems[key]

    # ------------------------------------------------------------------ images
    @property
    def images(self) -> dict:
        """The project's source images by name, loaded once (a new dict when they change)."""
        return self.image_cache.get(self.state.project, self.state.error)

    def images_cache_put(self, name: str, image) -> None:
        self.image_cache.put(self.state.project, name, image, self.state.error)

    # ------------------------------------------------------------------ per frame
    def begin_frame(self) -> None:
        """Once per frame, before any window: GL setup, drops, bake, uploads, autosave."""
        frame = imgui.get_frame_count()
        if frame == self._frame_seen:
            return
        self._frame_seen = frame
        now = time.perf_counter()
        work, wall_ms = self.work, None
        if self._built_at is not None:  # the last frame's ImGui draw and swap, till now
            work.draw_ms = (now - self._built_at) * 1000.0
            self._built_at = None
        if self._last_frame is not None:
            wall_ms = (now - self._last_frame) * 1000.0
            ms = self.state.frame_ms  # the status bar's smoothed frame time
            self.state.frame_ms = 0.9 * ms + 0.1 * wall_ms if ms else wall_ms
            self.baking.note_frame(wall_ms, self.baking.baked_ms, work.dragged)
        if self.frame_stats is not None:
            self.frame_stats.frame(wall_ms, work)
        self.work = FrameWork()
        self._last_frame = now
        self.frame_count += 1
        if self.on_frame is not None:
            self.guard(self.on_frame, self)
        if self.gpu is None:
            prefetch_meshes(self.mesh_paths())  # parsed while the first spheres bake
            self.gpu = Gpu()
            self._install_glfw_callbacks()
        self.guard(self.baking.choose_bake, self.gpu.ctx)  # once: CPU or GPU bake
        while self.drops:
            self.guard(files.handle_drop, self, self.drops.pop(0))
        while self.matcap_drops:
            self.guard(files.handle_drop, self, self.matcap_drops.pop(0), True)
        self.hemisphere_rect = None  # the Hemisphere window sets it again if it is shown
        files.poll_native(self)
        self.guard(self._track_drag)
        self.guard(self._sync_scene)
        self._update_title()
        layout.clear_window_backgrounds()
        self.guard(self.proportions.update, layout.TITLES)
        if self.state.close_requested:
            self.state.close_requested = False
            self.request_close()
        if self.autosave_enabled:
            files.autosave(self)
        self._synced_at = time.perf_counter()

    def gui_built(self) -> None:
        """The frame's windows are built, ImGui's draw comes next (the runner's hook): times the
        GUI (:class:`FrameWork`), then runs ``on_frame_end``."""
        now = time.perf_counter()
        if self._synced_at is not None:
            self.work.gui_ms = (now - self._synced_at) * 1000.0
            self._synced_at = None
        self._built_at = now
        self.popup_was_open = menus.any_popup_open()
        if self.on_frame_end is not None:
            self.guard(self.on_frame_end, self)

    def _track_drag(self) -> None:
        """While a handle is held, move it to this frame's mouse before the bake, so that the
        frame shows the sphere and the preview of where the handle is (the window that owns the
        drag applies the same mouse again later, which changes nothing)."""
        drag = self.state.drag
        if drag is None or not imgui.is_mouse_down(0):
            return
        mouse = np.array(imgui.get_mouse_pos())
        if drag.kind.startswith("spherical"):
            hemisphere.drag_to(self, mouse)
        elif drag.kind.startswith("planar"):
            source_art.drag_to(self, self.art_view.to_image(mouse))

    def _sync_scene(self) -> None:
        state, gpu = self.state, self.gpu
        images = self.images
        t0 = time.perf_counter()
        self.work.dragged = state.drag is not None
        changed = self.baking.update(state, images)
        self.work.rebaked = len(changed)
        self.work.worker_ms = self.baking.worker_ms
        for name in changed:
            rgb = self.baking.rgb(name)
            if rgb is not None:
                gpu.upload_sphere(name, rgb, draft=state.drag is not None)
        self.work.bake_ms = (time.perf_counter() - t0) * 1000.0
        paths, parts = self.preview_scene()
        for err in gpu.sync_meshes(paths):
            state.error(err)
        r = gpu.renderer
        wanted = {}
        for mesh_parts, loaded in zip(parts, gpu.loaded_index(paths), strict=True):
            if loaded is not None:
                wanted.update({(loaded, part): sphere for part, sphere in mesh_parts.items()})
        for key in self._assigned.keys() - wanted.keys():
            r.assign(key[0], key[1], None)
        for key, sphere in wanted.items():
            if self._assigned.get(key) != sphere:
                r.assign(key[0], key[1], sphere)
        self._assigned = wanted
        # issue 13; the project's meshes only (not the default shape shown without one)
        self._stick_key = detail_panel.sync(self, gpu.loaded_index(self.mesh_paths()))
        self._tint_key = part_colours.sync(self, gpu.loaded_index(self.mesh_paths()))  # issue 23

    def render_preview(self, w: int, h: int, *, cached: bool = False):
        """Render the scene at w x h; with ``cached``, reuse the last frame when nothing changed.

        A steady camera keeps the frame's lookup buffer (``reuse_geometry``): a sphere edit,
        a drag included, then re-shades the preview at full size without drawing the meshes
        again (while a handle is held, one sample per pixel: ``draft``). While the camera
        orbits, every frame draws the meshes, so it renders without MSAA and at
        ``interactive_scale`` of its size (software GL pays per fragment), and at full quality
        again once the orbit ends.
        """
        gpu = self.gpu
        if gpu is None or not gpu.renderer.meshes:
            return None
        v = self.state.view
        interactive = cached and self.orbiting
        msaa = 1 if interactive else self.msaa
        if interactive and self.interactive_scale < 1.0:  # fewer fragments while orbiting
            w = max(16, int(w * self.interactive_scale))
            h = max(16, int(h * self.interactive_scale))
        draft = self.state.drag is not None  # one sample a pixel while a handle is held
        gpu.renderer.passes.poll()  # tints' and the light's splits done in the background
        key = (w, h, v.yaw, v.pitch, v.ortho, v.distance_scale, v.pan, v.lookup, v.background,
               msaa, draft, gpu.uploads, gpu.renderer.passes.generation,
               tuple(id(m) for m in gpu.renderer.meshes),
               tuple(sorted(self._assigned.items())), self._stick_key, self._tint_key,
               self.light)
        gpu.renderer.set_light(self.light)
        if cached and key == self._preview_key and self._preview_tex is not None:
            return self._preview_tex
        t0 = time.perf_counter()
        cam = preview.camera(self)
        tex = gpu.renderer.render(cam, size=(w, h), lookup=v.lookup, msaa=msaa,
                                  background=v.background, reuse_geometry=not interactive,
                                  draft=draft)
        gpu.ctx.screen.use()
        self.preview_uploads = gpu.uploads  # which sphere uploads the preview shows
        self.work.preview_ms = (time.perf_counter() - t0) * 1000.0
        self._preview_key, self._preview_tex = (key if cached else None), tex
        return tex

    def pick_part(self, x: float, y: float, pick_sphere: bool = False) -> None:
        """A click on the preview at (x, y) pixels: give the part the edited sphere, or with
        ``pick_sphere`` (Alt+click) start editing the sphere the part wears."""
        gpu = self.gpu
        if gpu is None or not gpu.renderer.meshes:
            return
        tex, (_, _, w, h) = self._preview_tex, self.preview_rect
        if tex is not None and w > 0:  # the last frame may have been rendered smaller
            x, y = x * tex.size[0] / w, y * tex.size[1] / h
        hit = gpu.renderer.pick(x, y)
        gpu.ctx.screen.use()
        if hit is None:
            return
        loaded = gpu.loaded_index(self.mesh_paths())
        mesh_index = loaded.index(hit[0]) if hit[0] in loaded else None
        if mesh_index is not None and pick_sphere:  # Alt+click: edit what the part wears
            parts = self.state.project.meshes[mesh_index].parts
            worn = parts.get(hit[1], parts.get("*"))
            if worn in self.state.project.spheres:
                self.state.select_sphere(worn)
                self.state.info(f"Editing {worn!r}, the lit sphere of part {hit[1]!r}")
            return
        if mesh_index is not None and self.state.assign_part(mesh_index, hit[1]):
            self.state.info(f"Part {hit[1]!r} now wears the lit sphere {self.state.sphere_name!r}")

    def _update_title(self) -> None:
        st = self.state
        title = f"{st.path.name if st.path else 'untitled'}{' *' if st.dirty else ''} - litsphere"
        if title != self._title and self.window is not None:
            import glfw

            glfw.set_window_title(self.window, title)
            self._title = title

    def drop_files(self, paths: list[str], pos: tuple[float, float] | None = None) -> None:
        """Files dropped on the window at ``pos`` (window pixels): handled next frame; on the
        Hemisphere window an image is imported as a MatCap."""
        rect = self.hemisphere_rect
        on_hemisphere = (pos is not None and rect is not None
                         and rect[0] <= pos[0] < rect[0] + rect[2]
                         and rect[1] <= pos[1] < rect[1] + rect[3])
        (self.matcap_drops if on_hemisphere else self.drops).append(list(paths))

    def _install_glfw_callbacks(self) -> None:
        try:
            import glfw
            from imgui_bundle import glfw_utils

            win = glfw_utils.glfw_window_hello_imgui()

            def on_drop(w, paths):
                self.drop_files([str(p) for p in paths], glfw.get_cursor_pos(w))

            def on_close(w):
                if self.state.exit_now or not self.state.dirty:
                    return
                glfw.set_window_should_close(w, False)
                self.state.close_requested = True

            self._glfw_callbacks = (on_drop, on_close)  # keep them alive
            glfw.set_drop_callback(win, on_drop)
            glfw.set_window_close_callback(win, on_close)
            self.window = win
        except Exception as exc:  # noqa: BLE001 - drag-and-drop is a nicety
            self.state.warn(f"drag-and-drop unavailable: {exc}")

    # ------------------------------------------------------------------ windows
    def window_gui(self, module):
        def gui():
            self.begin_frame()
            saved = imgui.internal.ErrorRecoveryState()
            imgui.internal.error_recovery_store_state(saved)
            try:
                module.gui(self)
            except Exception as exc:  # noqa: BLE001 - never crash in a window
                imgui.internal.error_recovery_try_to_recover_window_state(saved)
                self.state.error(f"{module.TITLE}: {type(exc).__name__}: {exc}")
                if os.environ.get("LITSPHERE_DEBUG"):
                    traceback.print_exc()
        return gui

    def main_gui(self) -> None:
        """The GUI outside the docked windows: shortcuts, the walkthrough, dialogs."""
        self.begin_frame()
        menus.shortcuts(self)
        if self.show_help:
            layout.walkthrough(self)
        dialogs.show(self)

    def runner_params(self, *, size=(1440, 900), ini: bool = True,
                      fit: bool = False) -> hello_imgui.RunnerParams:
        """The hello_imgui runner of this session (``editor.runner``)."""
        return runner.runner_params(self, size=size, ini=ini, fit=fit)
