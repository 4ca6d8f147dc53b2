"""Every enumerated setting, defined once: the file format, the bake, the editor and the CLI
all take their values from here (issue 9, item 9).

A value that the project file accepts (conventions §4) is in ``FILE_FILLS``; the bake also knows
``"nearest"``, the hole fill that the bench measures as a mistake, which no file, editor or CLI
offers (a project with it could not be saved).
"""

from __future__ import annotations

#: Hole fills a project file (and so the editor's Inspector) may name (conventions §4).
FILE_FILLS: tuple[str, ...] = ("pull-push", "none")
#: Every fill the bake implements: the file's, plus the bench's nearest-colour fill.
BAKE_FILLS: tuple[str, ...] = FILE_FILLS + ("nearest",)
DEFAULT_FILL = "pull-push"

#: Source sampling filters of the bake (``core.sampling``).
FILTERS: tuple[str, ...] = ("bilinear", "nearest")
#: Colour spaces the bake may work in: linear light (right) or sRGB (the bench's mistake).
COLOURS: tuple[str, ...] = ("linear", "srgb")
#: How the renderer looks a normal up in a lit sphere (``render.features``; CLI ``--lookup``).
LOOKUPS: tuple[str, ...] = ("plain", "perspective")

#: The editor's supersampling choices (k for k x k sub-samples per texel).
SUPERSAMPLES: tuple[int, ...] = (1, 2, 3, 4)
#: The editor's bake resolutions while dragging: -1 auto (keep frames under 33 ms), 0 full,
#: else that many texels, then full on release.
DRAG_RESOLUTIONS: tuple[int, ...] = (-1, 0, 256, 128)
DRAG_LABELS: dict[int, str] = {
    -1: "auto (33 ms frames)",
    0: "full resolution",
    256: "256 px, then full",
    128: "128 px, then full",
}

#: Sphere resolution bounds (texels on a side, conventions §4).
MIN_RESOLUTION = 16
MAX_RESOLUTION = 8192
DEFAULT_RESOLUTION = 512


def choice_text(values: tuple) -> str:
    """``'a', 'b' or 'c'`` for a message."""
    quoted = [repr(v) for v in values]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
