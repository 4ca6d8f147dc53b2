"""File actions: new, open, save, load image/mesh, swatches, exports, drops, recent, recovery."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

from litsphere.core.files.atomic import ensure_folder
from litsphere.core.files.filenames import output_paths, safe_stem
from litsphere.core.files.images import load_image as core_load
from litsphere.core.files.images import save_pixels, save_png
from litsphere.core.geometry.matcap import import_matcap as core_import
from litsphere.core.projectfile.model import ImageRef, MeshRef
from litsphere.core.projectfile.options import DEFAULT_FILL, DEFAULT_RESOLUTION
from litsphere.core.projectfile.project import Project
from litsphere.demo import demo_path
from litsphere.editor.state import captures, userdirs
from litsphere.editor.windows.dialogs import ConfirmDialog, PathDialog
from litsphere.errors import LitsphereError
from litsphere.render.meshio.meshes import load_mesh as render_load

PROJECT_EXT = (".json",)
IMAGE_EXT = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp", ".exr")
MESH_EXT = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
AUTOSAVE_SECONDS = 2.0  # the most work a crash can lose (issue 21)
#: What a file action reports to the user (a message, the project intact) instead of raising.
FILE_ERRORS = (LitsphereError, OSError, ValueError)
SWATCHES = {
    "Gradient (light to dark)": {"swatch": "gradient", "colors": [[1.0, 0.95, 0.85], [0.15, 0.1, 0.2]],
                                 "size": [256, 256]},
    "Radial (warm)": {"swatch": "radial", "colors": [[1.0, 0.9, 0.7], [0.5, 0.15, 0.1]],
                      "size": [256, 256]},
    "Noise (stone)": {"swatch": "noise", "colors": [[0.75, 0.72, 0.68], [0.35, 0.33, 0.3]],
                      "size": [256, 256], "seed": 1, "scale": 24},
    "Flat (mid grey)": {"swatch": "flat", "colors": [[0.5, 0.5, 0.5]], "size": [64, 64]},
}


def empty_project():
    """A new project: one empty lit sphere, no images, no meshes."""
    data = {"litsphere": 1, "images": {},
            "spheres": {"sphere": {"resolution": DEFAULT_RESOLUTION, "blur": 0.0, "fill": DEFAULT_FILL,
                                   "planar": [], "spherical": []}},
            "meshes": []}
    return Project.from_dict(data, Path.cwd())


def native_dialogs() -> bool:
    """Whether portable-file-dialogs has a helper to run (zenity, kdialog) and is wanted."""
    if os.environ.get("LITSPHERE_FILE_DIALOG", "") == "builtin":
        return False
    return any(shutil.which(t) for t in ("zenity", "kdialog", "matedialog", "qarma"))


def ask_path(app, title: str, on_ok, extensions=(), save: bool = False, default: str = "") -> None:
    """Ask for a path with the desktop's dialog when there is one, else the in-app dialog."""
    start = default or (str(app.state.path.parent) + os.sep if app.state.path else "")
    if native_dialogs():
        try:
            from imgui_bundle import portable_file_dialogs as pfd

            filt = ["Files", " ".join("*" + e for e in extensions), "All files", "*"] if extensions else None
            handle = pfd.save_file(title, start, filt) if save else pfd.open_file(title, start, filt)
            app.native_dialog = (handle, on_ok, save)
            return
        except Exception:  # noqa: BLE001 - fall back to the in-app dialog
            pass
    app.dialog = PathDialog(title, on_ok, start, tuple(extensions), save)


def proposed_path(app, stem: str, suffix: str = ".png") -> str:
    """What an export dialog proposes: ``<stem><suffix>`` (made safe) in the project's folder
    (the working folder for an unsaved project)."""
    folder = app.state.path.parent if app.state.path else Path.cwd()
    return str(folder / f"{safe_stem(stem)}{suffix}")


def poll_native(app) -> None:
    if app.native_dialog is None:
        return
    handle, on_ok, save = app.native_dialog
    if not handle.ready(0):
        return
    app.native_dialog = None
    result = handle.result()
    path = result if save else (result[0] if result else "")
    if path:
        app.guard(on_ok, Path(path))


def unsaved_then(app, action, what: str) -> None:
    """Run ``action`` now, or after asking what to do with unsaved changes."""
    if not app.state.dirty:
        action()
        return

    def save_then():
        if save(app):
            action()

    app.dialog = ConfirmDialog(
        "Unsaved changes",
        f"The project has unsaved changes. Save them before you {what}?",
        [("Save", save_then), ("Discard", action), ("Cancel", None)],
    )


# ---------------------------------------------------------------------- project
def new(app) -> None:
    unsaved_then(app, lambda: _set(app, empty_project(), "New project"), "start a new project")


def _set(app, project, message: str) -> None:
    app.state.set_project(project)
    app.reset_views()
    app.state.info(message)


def open_path(app, path: Path) -> bool:
    """Open the project at ``path``; on failure the current project stays as it was."""
    try:
        project = Project.load(path)
    except FILE_ERRORS as exc:
        app.fail(f"Could not open the project: {exc}")
        return False
    _set(app, project, f"Opened {path}")
    app.recent = userdirs.add_recent(path)
    return True


def open_dialog(app) -> None:
    unsaved_then(app, lambda: ask_path(app, "Open project", lambda p: open_path(app, p), PROJECT_EXT),
                 "open another project")


def open_recent(app, path: Path) -> None:
    unsaved_then(app, lambda: open_path(app, path), "open another project")


def save(app, path: Path | None = None) -> bool:
    """Save (atomically, through Project.save); with no path yet, ask for one."""
    state = app.state
    target = path or state.path
    if target is None or (path is None and is_bundled_demo(target)):
        save_as(app)  # a new project, or the demo shipped in the package: ask where to save
        return False
    old_base = state.project.base_dir
    try:
        state.project.save(target)
    except FILE_ERRORS as exc:  # the project and its undo stay as they are
        app.fail(f"Could not save {target}: {problem(exc, target)}")
        return False
    state.project.path = Path(target)
    new_base = state.project.base_dir
    if new_base != old_base:  # relative paths in the undo snapshots now start elsewhere
        state.history.rebase(lambda d: Project.from_dict(d, old_base).to_dict(new_base))
    state.history.current = state.project.to_dict()
    state.mark_saved()
    app.recent = userdirs.add_recent(Path(target))
    userdirs.clear_recovery()
    state.info(f"Saved {target}")
    return True


def is_bundled_demo(path: Path) -> bool:
    try:
        return Path(path).resolve() == demo_path().resolve()
    except OSError:
        return False


def save_as(app) -> None:
    ask_path(app, "Save project as", lambda p: save(app, _with_ext(p, ".litsphere.json")),
             PROJECT_EXT, save=True)


def _with_ext(path: Path, ext: str) -> Path:
    return path if path.suffix.lower() in (".json",) else path.with_name(path.name + ext)


# ---------------------------------------------------------------------- images, meshes
def load_image(app, path: Path) -> str | None:
    """Add the image at ``path`` to the project and show it; a bad file is reported, not added."""
    state = app.state
    try:
        image = core_load(path)
    except FILE_ERRORS as exc:
        app.fail(f"Could not load image: {exc}")
        return None
    name = _unique(Path(path).stem or "image", state.project.images)
    state.project.images[name] = ImageRef(path=Path(path).resolve())
    app.images_cache_put(name, image)
    state.image_name = name
    state.commit(f"Load image {name}")
    state.info(f"Loaded image {path} as {name!r}")
    return name


def import_matcap(app, path: Path) -> str | None:
    """Open the MatCap at ``path`` as a source image and a new lit sphere at its size, with the
    circle capture inscribed in it already fitted: one undo step. Returns the sphere's name."""
    state = app.state
    key = _unique(Path(path).stem or "matcap", state.project.images)
    try:
        imp = core_import(path, key=key)
    except FILE_ERRORS as exc:
        app.fail(f"Could not import the MatCap: {exc}")
        return None
    app.images_cache_put(key, imp.source)
    sphere = captures.add_matcap(state, imp)
    state.commit(f"Import MatCap {sphere}")
    w, h = imp.source.size
    state.info(f"Imported the MatCap {path} as the lit sphere {sphere!r} ({w} x {h} px)")
    return sphere


def add_swatch(app, label: str) -> str:
    state = app.state
    spec = dict(SWATCHES[label])
    name = _unique(spec["swatch"], state.project.images)
    state.project.images[name] = ImageRef(path=None, swatch=spec)
    state.image_name = name
    state.commit(f"Add swatch {name}")
    return name


def load_mesh(app, path: Path) -> bool:
    """Add the mesh at ``path``, all its parts wearing the edited lit sphere."""
    state = app.state
    path = Path(path).resolve()
    try:
        mesh = render_load(path)
    except FILE_ERRORS as exc:
        app.fail(f"Could not load mesh: {exc}")
        return False
    if app.gpu is not None:
        app.gpu.meshes[path] = mesh
        app.gpu.mesh_errors.pop(path, None)
    state.project.meshes.append(MeshRef(path=path, parts={"*": state.sphere_name}))
    state.commit(f"Load mesh {path.name}")
    state.info(f"Loaded mesh {path} ({mesh.face_count} faces, parts: {', '.join(mesh.part_names())})")
    return True


def remove_mesh(app, index: int) -> None:
    if 0 <= index < len(app.state.project.meshes):
        del app.state.project.meshes[index]
        app.state.commit("Remove mesh")


def _unique(base: str, taken) -> str:
    name, k = base, 2
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    return name


# ---------------------------------------------------------------------- exports
def export_sphere(app, path: Path, name: str | None = None) -> bool:
    name = name or app.state.sphere_name
    rgb = app.baking.exact_rgb(app.state, app.images, name)  # not a drag's preview
    if rgb is None:
        app.fail(f"Lit sphere {name!r} is not baked")
        return False
    path = _png(path)
    return _written(app, path, lambda: save_png(path, rgb), f"Exported lit sphere {name!r} to {path}")


def export_all(app, folder: Path) -> int:
    """One PNG per lit sphere in ``folder``, named safely from the sphere names (core/filenames)."""
    folder = Path(folder)
    try:
        targets = output_paths(ensure_folder(folder), app.state.project.spheres)
    except LitsphereError as exc:
        app.fail(f"Could not export to {folder}: {problem(exc, folder)}")
        return 0
    n = sum(export_sphere(app, path, name) for name, path in targets.items())
    app.state.info(f"Exported {n} lit spheres to {folder}")
    return n


def export_render(app, path: Path, size: tuple[int, int] = (1200, 900)) -> bool:
    """Render the preview's view at ``size`` and write it as a PNG (on the GUI thread)."""
    if app.gpu is None or not app.gpu.meshes:
        app.fail("Nothing to render: load a mesh first")
        return False
    path = _png(path)
    for name in app.state.project.spheres:  # the exact spheres, not a drag's preview
        app.baking.exact_rgb(app.state, app.images, name)
    app.guard(app._sync_scene)  # uploads them

    def write() -> None:
        app.render_preview(*size)
        pixels = app.gpu.renderer.read()
        app.gpu.ctx.screen.use()
        ensure_folder(path.parent)
        save_pixels(path, pixels)

    return _written(app, path, write, f"Exported render to {path}")


def _written(app, path: Path, write, done: str) -> bool:
    """Run ``write()``, which writes ``path``: True and ``done`` in the status bar, or False and
    "Could not write <path>: <what went wrong>" (the project stays as it was)."""
    try:
        write()
    except FILE_ERRORS as exc:
        app.fail(f"Could not write {path}: {problem(exc, path)}")
        return False
    app.state.info(done)
    return True


def problem(exc: Exception, path: Path) -> str:
    """What went wrong, without the path again when the message already starts with it."""
    if isinstance(exc, LitsphereError) and getattr(exc, "path", None) == Path(path):
        return exc.reason
    return str(exc)


def _png(path: Path) -> Path:
    path = Path(path)
    return path if path.suffix.lower() == ".png" else path.with_name(path.name + ".png")


# ---------------------------------------------------------------------- drops, autosave
def handle_drop(app, paths: list[str], on_hemisphere: bool = False) -> None:
    """Files dropped on the window: projects open, images and meshes are added; an image
    dropped on the Hemisphere window is imported as a MatCap."""
    for raw in paths:
        p = Path(raw)
        low = p.name.lower()
        if low.endswith(PROJECT_EXT):
            open_recent(app, p)
        elif low.endswith(IMAGE_EXT) and on_hemisphere:
            import_matcap(app, p)
        elif low.endswith(IMAGE_EXT):
            load_image(app, p)
        elif low.endswith(MESH_EXT):
            load_mesh(app, p)
        else:
            app.fail(f"{p}: not a project (.json), image ({', '.join(IMAGE_EXT)}) or mesh "
                     f"({', '.join(MESH_EXT)})")


def autosave(app, now: float | None = None) -> None:
    """After each committed edit, write the recovery file (debounced: at most one write every
    AUTOSAVE_SECONDS, so a burst of edits costs one write and a crash loses at most that)."""
    now = time.time() if now is None else now
    state = app.state
    if not state.dirty or state.history.packed == app.autosaved:
        return
    if now - app.last_autosave < AUTOSAVE_SECONDS:
        return
    app.last_autosave = now
    try:
        base = state.path.parent if state.path else Path.cwd()
        userdirs.write_recovery(state.history.current, state.path, base)
        app.autosaved = state.history.packed
    except (LitsphereError, OSError) as exc:  # tried again at the next interval
        state.warn(f"Autosave failed: {exc}")


def offer_recovery(app) -> None:
    data = userdirs.read_recovery()
    if data is None:
        return
    when = time.strftime("%Y-%m-%d %H:%M", time.localtime(data.get("saved_at", 0)))
    origin = data.get("project_path") or "an unsaved project"

    def recover():
        try:
            project = Project.from_dict(
                data["project"], Path(data.get("base_dir") or Path.cwd()),
                source=userdirs.recovery_path())
        except FILE_ERRORS as exc:
            app.fail(f"The recovery file is damaged: {exc}")
            return
        project.path = Path(data["project_path"]) if data.get("project_path") else None
        app.state.set_project(project)
        app.state.saved = None  # recovered work is unsaved until saved
        app.reset_views()
        app.state.info(f"Recovered unsaved work of {origin} from {when}")

    app.dialog = ConfirmDialog(
        "Recover unsaved work",
        f"The editor did not close cleanly. Recover the unsaved work of {origin} ({when})?",
        [("Recover", recover), ("Discard", userdirs.clear_recovery)],
    )
