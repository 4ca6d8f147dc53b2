"""Toolbars that wrap: each item goes on the current line when it fits the window's width, on
the next one otherwise, so that a narrow window never cuts a button off (issue 21, item 1)."""

from __future__ import annotations

from imgui_bundle import imgui


class Flow:
    """Lay out a row of items left to right, wrapping before one that would not fit.

    Call ``place(width)`` before each item with the item's width in pixels (``button_width``
    and ``text_width`` measure them); the first item of a window starts where the cursor is.
    """

    def __init__(self):
        self.right = imgui.get_cursor_screen_pos().x + imgui.get_content_region_avail().x
        self.first = True

    def place(self, width: float) -> None:
        if not self.first:
            imgui.same_line()
            if imgui.get_cursor_screen_pos().x + width > self.right:
                imgui.new_line()
        self.first = False


def button_width(label: str) -> float:
    """The width (pixels) of ``imgui.button(label)``: its text (less any ``##id``) and padding."""
    text = label.split("##")[0]
    return imgui.calc_text_size(text).x + 2.0 * imgui.get_style().frame_padding.x


def text_width(text: str) -> float:
    return imgui.calc_text_size(text).x


def checkbox_width(label: str) -> float:
    style = imgui.get_style()
    return imgui.get_frame_height() + style.item_inner_spacing.x + imgui.calc_text_size(label).x


def hint_line(variants: list[str], colour) -> str:
    """One line of hint under a toolbar, always there (so the canvas below never moves when a
    tool is picked): the first of ``variants`` (longest first) that fits the width whole, or
    the last one wrapped when none does. Returns the text shown."""
    avail = imgui.get_content_region_avail().x
    text = next((v for v in variants if imgui.calc_text_size(v).x <= avail), None)
    imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(*colour))
    if text is None:
        text = variants[-1]
        imgui.text_wrapped(text)
    else:
        imgui.text(text)
    imgui.pop_style_color()
    return text
