"""The parts of a scene: which lit sphere each wears, which parts' detail sticks to the
surface, and the ids the pick and re-shade passes number them by.

A part is named by (mesh index, name): ``name`` is a part's name, its material, or ``"*"`` (the
parts not named otherwise); a mesh index of None applies to every mesh. A part resolves to the
first entry found for its name, its material, its mesh's ``"*"``, then the global ``"*"``.
"""

from __future__ import annotations

from collections.abc import Container, Iterator

import numpy as np

PartKey = tuple[int | None, str]


def part_id(meshes, mesh_index: int, part_index: int) -> int:
    """The id (1, 2, ...) of part ``part_index`` of mesh ``mesh_index`` among all parts of
    ``meshes`` in order (0 is the background)."""
    return 1 + sum(len(m.parts) for m in meshes[:mesh_index]) + part_index


def part_of_id(meshes, pid: int) -> tuple[int, str] | None:
    """(mesh index, part name) of id ``pid`` (:func:`part_id`), None for 0 or an unknown id."""
    k = pid - 1
    for mi, m in enumerate(meshes):
        if 0 <= k < len(m.parts):
            return mi, m.parts[k].name
        k -= len(m.parts)
    return None


def check_colour(colour) -> tuple[float, float, float]:
    """A tint: 3 finite linear values >= 0 (ValueError naming ``colour`` otherwise)."""
    try:
        c = np.asarray(colour, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        c = np.zeros(0)
    if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0.0):
        raise ValueError(f"colour must be 3 finite linear values >= 0, got {colour!r}")
    return tuple(float(v) for v in c)


def lookup_keys(mesh_index: int, part) -> Iterator[PartKey]:
    """The keys a part (a ``render.meshes`` part: ``name``, ``material``) resolves through, in
    order: name, material, for its mesh then for every mesh, then the mesh's and every ``*``."""
    for key in ((mesh_index, part.name), (mesh_index, part.material), (None, part.name),
                (None, part.material), (mesh_index, "*"), (None, "*")):
        if key[1] is not None:
            yield key


class PartTable:
    """The scene's part -> lit sphere assignment and sticky parts (``SceneRenderer``'s)."""

    def __init__(self):
        self.spheres: dict[PartKey, str] = {}
        #: Sticky parts: the world-to-view rotation they were glued at, as 9 floats.
        self.sticks: dict[PartKey, tuple[float, ...]] = {}
        #: Tinted parts: their colour, 3 linear floats (render/tint.py).
        self.tints: dict[PartKey, tuple[float, float, float]] = {}

    def assign(self, mesh_index: int | None, part_name: str, sphere_name: str | None) -> None:
        """Give the part the lit sphere ``sphere_name`` (None: take it away)."""
        key = (mesh_index, str(part_name))
        if sphere_name is None:
            self.spheres.pop(key, None)
        else:
            self.spheres[key] = str(sphere_name)

    def stick(self, mesh_index: int | None, part_name: str, reference) -> None:
        """Make the part's detail stick at ``reference`` (3, 3), a finite world-to-view
        rotation (``core.stick.StickView.rotation()``), or not (None)."""
        key = (mesh_index, str(part_name))
        if reference is None:
            self.sticks.pop(key, None)
            return
        rot = np.asarray(reference, dtype=np.float64)
        if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
            raise ValueError(f"reference must be a finite (3, 3) rotation, got {rot.shape}")
        self.sticks[key] = tuple(float(v) for v in rot.ravel())

    def tint(self, mesh_index: int | None, part_name: str, colour) -> None:
        """Tint the part with ``colour`` (3 linear floats >= 0), or not (None)."""
        key = (mesh_index, str(part_name))
        if colour is None:
            self.tints.pop(key, None)
        else:
            self.tints[key] = check_colour(colour)

    def tint_of(self, mesh_index: int, part) -> tuple[float, float, float] | None:
        """The colour of a tinted part, or None."""
        return next((self.tints[k] for k in lookup_keys(mesh_index, part) if k in self.tints),
                    None)

    def sphere_of(self, mesh_index: int, part, loaded: Container[str]) -> str | None:
        """The first sphere assigned to the part that is among ``loaded``, or None."""
        for key in lookup_keys(mesh_index, part):
            name = self.spheres.get(key)
            if name is not None and name in loaded:
                return name
        return None

    def stick_of(self, mesh_index: int, part) -> tuple[float, ...] | None:
        """The reference rotation (9 floats) of a sticky part, or None."""
        return next((self.sticks[k] for k in lookup_keys(mesh_index, part) if k in self.sticks),
                    None)
