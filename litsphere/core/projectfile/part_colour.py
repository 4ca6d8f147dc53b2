"""Part colours: the tint of mesh parts (issue 23; an optional key of version 1, docs/files.md).

In a project file a mesh entry may carry::

    "colour": {"apple": [200, 40, 30], "*": "#8090a0"}

part name (or ``"*"``) -> an sRGB colour, ``[R, G, B]`` integers 0-255 or ``"#RRGGBB"``. A
coloured part is shaded as Blender's Workbench shades a two-pass MatCap, ``diffuse · colour +
specular`` in linear light (:mod:`litsphere.render.tint`). The key lives in ``MeshRef.extra``
(kept verbatim, written only when some part uses it, as a list of three integers); this module
reads, checks and edits it.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from litsphere.core.files.colour import srgb_to_linear
from litsphere.errors import InputError

KEY = "colour"
_HEX = re.compile(r"#([0-9a-fA-F]{6})")

Colour = tuple[int, int, int]


def parse(value: Any) -> Colour | None:
    """``[R, G, B]`` 0-255 or ``"#RRGGBB"`` -> (R, G, B) ints; None when it is neither."""
    if isinstance(value, str):
        m = _HEX.fullmatch(value)
        return tuple(int(m.group(1)[i:i + 2], 16) for i in (0, 2, 4)) if m else None
    if isinstance(value, list) and len(value) == 3 and all(
            isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 255 for v in value):
        return tuple(value)
    return None


def read_colours(extra: dict[str, Any], where: str = "", source=None) -> dict[str, Colour]:
    """The ``colour`` key of a mesh entry's extra keys: part -> (R, G, B) sRGB 0-255 ({} when
    absent). Raises InputError naming ``source`` and ``where`` when it is malformed."""
    data = extra.get(KEY)
    if data is None:
        return {}
    at = f"{where}, field '{KEY}'" if where else f"field '{KEY}'"
    if not isinstance(data, dict):
        raise InputError(f"{at}: must be an object of part -> [R, G, B] or \"#RRGGBB\"", source)
    out = {}
    for part, value in data.items():
        c = parse(value)
        if c is None:
            shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:40] + "..."
            raise InputError(f"{at}, part {part!r}: must be [R, G, B] (integers 0-255) or "
                             f"\"#RRGGBB\", got {shown}", source)
        out[str(part)] = c
    return out


def set_colour(extra: dict[str, Any], part: str, colour: Colour | None) -> None:
    """Colour ``part`` (``colour``: (R, G, B) 0-255) or take its colour away (None); the key
    disappears when no part has one (files stay as older versions wrote them)."""
    table = dict(extra.get(KEY) or {})
    if colour is None:
        table.pop(part, None)
    else:
        c = parse([int(v) for v in colour])
        if c is None:
            raise ValueError(f"colour must be 3 integers 0-255, got {colour!r}")
        table[part] = list(c)
    if table:
        extra[KEY] = table
    else:
        extra.pop(KEY, None)


def linear(colour: Colour) -> tuple[float, float, float]:
    """(R, G, B) sRGB 0-255 -> linear light floats (what the renderer multiplies by)."""
    return tuple(float(v) for v in srgb_to_linear(np.asarray(colour, np.float64) / 255.0))
