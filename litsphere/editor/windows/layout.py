"""The docking layout of the editor's windows, and the in-app walkthrough (paper, Figure 5)."""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from litsphere.editor.windows import hemisphere, inspector, preview, source_art, spheres_parts

WALKTHROUGH_TITLE = "Walkthrough"
WALKTHROUGH = [
    "The paper's Figure 5, in this editor:",
    "",
    "1. Start a lit sphere: File > New for an empty project, or in Spheres and parts press Add",
    "   (a new, empty lit sphere, edited from now on; its name is in the Hemisphere's title).",
    "2. File > Load image... (or drop a picture on the window). It shows in Source art,",
    "   and stays shown when you add another lit sphere (the combo at its top lists them all).",
    "3. Press T (Add triangle) and click three points around a shaded, roughly spherical patch.",
    "   A spherical triangle appears on the Hemisphere, over normals not yet covered.",
    "   Or press C (Circle) and drag from the centre of a round, shaded region to its rim:",
    "   one gesture captures the whole region (its Rings and Sectors are in the Inspector).",
    "4. Drag its vertices (or its inside) into place on the Hemisphere.",
    "5. Press I (Instance) to make another spherical triangle from the same planar one,",
    "   and drag it into place too: two planar triangles can build a whole hemisphere.",
    "6. Add more planar triangles (T, three clicks) and instance them as needed, until the",
    "   hemisphere is covered. Gaps are filled (pull-push).",
    "7. Slide the orange edge midpoints in Source art to even out the seams;",
    "   raise Blur in the Inspector if they still show.",
    "8. In Preview, click a part of the model to give it the edited lit sphere (or choose",
    "   per part in Spheres and parts). Drag: orbit, right-drag: pan, wheel: zoom.",
    "9. File > Export lit sphere PNG... writes <sphere>.png, a MatCap for other programs.",
    "",
    "Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y) undo and redo every edit, a drag is one step. Ctrl+S saves.",
    "Esc closes an open menu, then puts the tool down, then drops the selection.",
]


TITLES = (source_art.TITLE, hemisphere.TITLE, preview.TITLE, spheres_parts.TITLE, inspector.TITLE)


def docking(app) -> hello_imgui.DockingParams:
    """Source art on the left, Hemisphere over Inspector in the middle, Preview over Spheres
    and parts on the right."""
    splits = []
    for initial, new, direction, ratio in (
        ("MainDockSpace", "Right", imgui.Dir.right, 0.30),
        ("MainDockSpace", "Middle", imgui.Dir.right, 0.44),
        ("Right", "RightBottom", imgui.Dir.down, 0.5),
        ("Middle", "MiddleBottom", imgui.Dir.down, 0.45),
    ):
        s = hello_imgui.DockingSplit()
        s.initial_dock, s.new_dock, s.direction, s.ratio = initial, new, direction, ratio
        splits.append(s)
    windows = []
    for module, space in ((source_art, "MainDockSpace"), (hemisphere, "Middle"),
                          (preview, "Right"), (spheres_parts, "RightBottom"),
                          (inspector, "MiddleBottom")):
        w = hello_imgui.DockableWindow()
        w.label = module.TITLE
        w.dock_space_name = space
        w.gui_function = _begin_end(app.window_gui(module), module.TITLE)
        w.call_begin_end = False  # we call Begin: floating windows ask for a background
        w.can_be_closed = True
        windows.append(w)
    params = hello_imgui.DockingParams()
    # no background behind the docked windows: software GL pays for every covered pixel
    params.main_dock_space_node_flags |= imgui.DockNodeFlags_.passthru_central_node.value
    params.docking_splits = splits
    params.dockable_windows = windows
    return params


_DOCKED: dict[str, bool] = {}


def _begin_end(gui, title: str):
    """Begin/End around a window's GUI. A docked window draws no background of its own (the
    runner clears the screen with the same colour, see ``clear_window_backgrounds``); a
    floating one asks for an opaque background."""

    def window() -> None:
        dw = hello_imgui.get_runner_params().docking_params.dockable_window_of_name(title)
        if not _DOCKED.get(title, True):
            imgui.set_next_window_bg_alpha(1.0)  # the style's window background is clear
        visible, still_open = imgui.begin(title, True)
        _DOCKED[title] = imgui.is_window_docked()
        if visible:
            gui()
        imgui.end()
        if still_open is False and dw is not None:
            dw.is_visible = False

    return window


class Proportions:
    """Keep the docked windows' shares of the window when it is resized.

    ImGui gives every pixel a resize adds or takes to the dock space's central node (Source
    art), and lets the other windows keep their widths: at 1024 px wide Source art was a strip.
    When the window's size changes, this scales the remembered size of every node that does not
    hold the central node by the same factor (ImGui then lays them out next frame), so every
    window gives up width and height in proportion.
    """

    def __init__(self):
        self.size: tuple[float, float] | None = None

    def update(self, titles) -> int:
        """Once a frame; ``titles`` are the docked windows'. Returns the nodes rescaled."""
        vp = imgui.get_main_viewport().size
        size, old = (float(vp.x), float(vp.y)), self.size
        self.size = size
        if old is None or old == size or min(old) <= 0 or min(size) <= 0:
            return 0
        sx, sy = size[0] / old[0], size[1] / old[1]
        nodes = {}
        for title in titles:
            win = imgui.internal.find_window_by_name(title)
            node = win.dock_node if win is not None else None
            while node is not None and node.parent_node is not None:  # up to the root
                nodes[node.id_] = node
                node = node.parent_node
        if not nodes:
            return 0
        root = next(iter(nodes.values()))
        while root.parent_node is not None:
            root = root.parent_node
        central = set()
        node = root.central_node
        while node is not None:
            central.add(node.id_)
            node = node.parent_node
        count = 0
        for node in nodes.values():
            if node.id_ in central:
                continue  # it gets what is left, as ImGui lays it out
            ref = node.size_ref
            w, h = max(ref.x * sx, 1.0), max(ref.y * sy, 1.0)
            imgui.internal.dock_builder_set_node_size(node.id_, imgui.ImVec2(w, h))
            count += 1
        return count


def clear_window_backgrounds() -> None:
    """Make the style's window and empty-dock backgrounds transparent, and have the runner clear
    the screen with the window background instead; once per frame (cheap), so that a theme the
    runner applies later is handled too.

    The full-screen dock space paints the empty-node colour over the whole dock area and the
    window background over every dock node: two screens of blended pixels under the docked
    windows, which cost software GL several ms a frame at 1280x800 and are invisible (the clear
    gives the same colour). Floating windows ask for an opaque background themselves
    (``_begin_end``); popups, menus and modals use the popup background, which stays.
    """
    style = imgui.get_style()
    c = style.color_(imgui.Col_.window_bg.value)
    if c.w == 0.0:
        return
    hello_imgui.get_runner_params().imgui_window_params.background_color = imgui.ImVec4(
        c.x, c.y, c.z, 1.0)
    for col in (imgui.Col_.window_bg, imgui.Col_.docking_empty_bg):
        k = style.color_(col.value)
        style.set_color_(col.value, imgui.ImVec4(k.x, k.y, k.z, 0.0))


def walkthrough(app) -> None:
    """Help > Walkthrough: the steps of Figure 5, in a window over the others."""
    vp = imgui.get_main_viewport()
    imgui.set_next_window_pos(vp.get_center(), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5))
    imgui.set_next_window_bg_alpha(0.97)
    visible, app.show_help = imgui.begin(WALKTHROUGH_TITLE, app.show_help,
                                         imgui.WindowFlags_.always_auto_resize)
    if visible:
        for line in WALKTHROUGH:
            imgui.text(line) if line else imgui.spacing()
    imgui.end()
