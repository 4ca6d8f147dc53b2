"""Texture that sticks: which mesh parts look their lit sphere's detail up in a frame fixed to
the object (conventions §4, an optional key of version 1; docs/detail.md).

In a project file a mesh entry may carry::

    "stick_detail": {"skin": {"yaw": 25.0, "pitch": 10.0}, "*": {"yaw": 0.0, "pitch": 0.0}}

part name (or ``"*"``) -> the reference view (conventions §2 yaw and pitch, degrees) at which
the detail was "glued on": the part's lighting is looked up by the view-space normal as always,
its detail (:mod:`litsphere.core.shading.detail`) by the normal as seen from that reference view, so
strokes stay on the surface while the light follows the viewer. The key lives in
``MeshRef.extra`` (kept verbatim, written only when some part uses it); this module reads,
checks and edits it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from litsphere.core.projectfile import schema
from litsphere.core.projectfile.schema import number_problem
from litsphere.errors import InputError

KEY = "stick_detail"
_VIEW_KEYS = tuple(f.key for f in schema.fields("stick"))


@dataclass(frozen=True)
class StickView:
    """A reference view: yaw and pitch in degrees (conventions §2)."""

    yaw: float = 0.0
    pitch: float = 0.0

    def rotation(self) -> np.ndarray:
        """World-to-view rotation ``(3, 3) float64`` of a camera at this yaw and pitch (rows:
        right, up, back; the same as ``OrbitCamera.view()[:3, :3]``)."""
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        back = np.array([math.sin(y) * math.cos(p), math.sin(p), math.cos(y) * math.cos(p)])
        right = np.array([math.cos(y), 0.0, -math.sin(y)])
        return np.stack([right, np.cross(back, right), back])

    def to_json(self) -> dict[str, float]:
        return {"yaw": round(float(self.yaw), 4), "pitch": round(float(self.pitch), 4)}


def read_stick(extra: dict[str, Any], where: str = "", source=None) -> dict[str, StickView]:
    """The ``stick_detail`` of a mesh entry's extra keys: part -> StickView ({} when absent).

    Raises InputError naming ``source`` and ``where`` when the key is malformed.
    """
    data = extra.get(KEY)
    if data is None:
        return {}
    at = f"{where}, field '{KEY}'" if where else f"field '{KEY}'"
    if not isinstance(data, dict):
        raise InputError(f"{at}: must be an object of part -> {{yaw, pitch}}", source)
    out = {}
    for part, view in data.items():
        if not isinstance(view, dict) or set(view) - set(_VIEW_KEYS):
            raise InputError(f"{at}, part {part!r}: must be {{\"yaw\": DEG, \"pitch\": DEG}}",
                             source)
        vals = []
        for f in schema.fields("stick"):
            v = view.get(f.key, f.default)
            problem = number_problem(v, f.lo, f.hi, f.unit)
            if problem is not None:
                raise InputError(f"{at}, part {part!r}, {f.key}: {problem}", source)
            vals.append(float(v))
        out[str(part)] = StickView(*vals)
    return out


def set_stick(extra: dict[str, Any], part: str, view: StickView | None) -> None:
    """Stick (``view``) or unstick (None) the detail of ``part`` in a mesh entry's extra keys;
    the key disappears when no part uses it (files stay as older versions wrote them)."""
    table = dict(extra.get(KEY) or {})
    if view is None:
        table.pop(part, None)
    else:
        table[part] = view.to_json()
    if table:
        extra[KEY] = table
    else:
        extra.pop(KEY, None)
