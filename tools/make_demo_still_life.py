"""Regenerate the bundled demo's still life, examples/demo/still_life.obj (+ still_life.mtl).

After the paper's Cézanne (Figures 9-10: "a coarse model of the scene", one lit sphere captured
from the art per scene element): fruit, a cup of coffee on its saucer and a wooden tray, built
around the Stanford bunny of examples/demo/bunny00.off (the demo's second mesh, a figurine on the
tray) and in its coordinates (+y up, the bunny about one unit tall, its base at y = -0.4934).
One OBJ group and one material per part (apple, orange, pear, lemon, cherries, stems, peach,
cup, coffee, tray), so that it loads with those part names whether a reader splits by group or
by material.

    python tools/make_demo_still_life.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from make_demo_figure import write_obj  # tools/ is on the path when run as a script

OUT = Path(__file__).resolve().parents[1] / "examples" / "demo"
FLOOR = -0.4934  # the bunny's base: the tray's top

COLOURS = {  # viewport colours only (Kd); litsphere shades each part with its lit sphere
    "apple": (0.80, 0.15, 0.08), "orange": (0.95, 0.55, 0.10), "pear": (0.35, 0.70, 0.20),
    "lemon": (0.98, 0.88, 0.15), "cherries": (0.70, 0.05, 0.08), "stems": (0.35, 0.25, 0.10),
    "peach": (0.95, 0.70, 0.55), "cup": (0.60, 0.12, 0.08), "coffee": (0.45, 0.28, 0.15),
    "tray": (0.55, 0.35, 0.20),
}


def revolve(profile, sections: int = 64) -> trimesh.Trimesh:
    """A surface of revolution about +y: profile (k, 2) of (radius, height) from bottom to top,
    its first and last radius 0 (a closed solid)."""
    p = np.asarray(profile, dtype=np.float64)
    mesh = trimesh.creation.revolve(p, sections=sections)  # about +z
    mesh.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    mesh.merge_vertices()
    mesh.fix_normals()
    return mesh


def _place(mesh: trimesh.Trimesh, x: float, z: float, y: float | None = None,
           tilt_deg=(0.0, 0.0), turn_deg: float = 0.0) -> trimesh.Trimesh:
    """Turn about y, tilt about x then z, and set on the tray at (x, z) (or at height y)."""
    m = mesh.copy()
    for angle, axis in ((turn_deg, [0, 1, 0]), (tilt_deg[0], [1, 0, 0]), (tilt_deg[1], [0, 0, 1])):
        if angle:
            m.apply_transform(trimesh.transformations.rotation_matrix(np.radians(angle), axis))
    m.apply_translation([x, (FLOOR - m.vertices[:, 1].min()) if y is None else y, z])
    return m


def _ball(profile_fn, n: int = 48) -> np.ndarray:
    """(n + 1, 2) profile of a round fruit: radius and height as functions of t in [0, pi]."""
    t = np.linspace(0.0, np.pi, n + 1)
    r, y = profile_fn(t)
    r[0] = r[-1] = 0.0
    return np.stack([r, y], axis=1)


def apple() -> trimesh.Trimesh:
    def prof(t):
        r = 0.27 * np.sin(t) * (1.0 + 0.07 * (1.0 - np.cos(t)))  # wider at the shoulders
        y = -0.24 * np.cos(t) - 0.06 * np.exp(-((t - np.pi) / 0.3) ** 2) \
            + 0.03 * np.exp(-(t / 0.3) ** 2)  # the dimples of the stem and the base
        return r, y
    return revolve(_ball(prof))


def orange() -> trimesh.Trimesh:
    return revolve(_ball(lambda t: (0.30 * np.sin(t), -0.28 * np.cos(t))))


def peach() -> trimesh.Trimesh:
    m = revolve(_ball(lambda t: (0.19 * np.sin(t) * (1 + 0.05 * np.sin(t)), -0.20 * np.cos(t))))
    v = m.vertices
    crease = np.exp(-(v[:, 0] / 0.035) ** 2) * (v[:, 2] > 0)  # the seam down its front
    v[:, 2] -= 0.025 * crease
    m.vertices = v
    return m


def pear() -> trimesh.Trimesh:
    def prof(t):
        s = t / np.pi  # 0 bottom .. 1 top
        bulb = 0.26 * np.sin(np.clip(t * 1.25, 0, np.pi))  # the wide bottom
        neck = 0.13 * np.sin(np.clip(t, 0, np.pi))  # the narrow top
        w = 1.0 / (1.0 + np.exp((s - 0.55) / 0.07))
        r = w * bulb + (1 - w) * neck
        y = -0.33 * np.cos(t) + 0.12 * s
        return r, y
    return revolve(_ball(prof, 64))


def lemon() -> trimesh.Trimesh:
    def prof(t):  # pointed at both ends, revolved about y then laid down
        return 0.19 * np.sin(t) ** 1.1, -0.30 * np.cos(t)
    return revolve(_ball(prof))


def cherry() -> trimesh.Trimesh:
    def prof(t):
        return 0.10 * np.sin(t), -0.085 * np.cos(t) - 0.015 * np.exp(-((t - np.pi) / 0.4) ** 2)
    return revolve(_ball(prof, 32), sections=32)


def stem(points, radius: float = 0.012) -> trimesh.Trimesh:
    """A thin tube along the polyline points (k, 3)."""
    pts = np.asarray(points, dtype=np.float64)
    pieces = []
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        seg = trimesh.creation.cylinder(radius=radius, segment=[a, b], sections=10)
        pieces.append(seg)
        pieces.append(trimesh.creation.icosphere(subdivisions=1, radius=radius).apply_translation(b))
    return trimesh.util.concatenate(pieces)


def cup() -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """(the cup with its saucer and handle, the coffee's surface inside it)."""
    wall = [(0.0, 0.0), (0.14, 0.0), (0.16, 0.02), (0.20, 0.09), (0.225, 0.20), (0.235, 0.29),
            (0.232, 0.305), (0.215, 0.305), (0.205, 0.22), (0.18, 0.11), (0.12, 0.05), (0.0, 0.05)]
    body = revolve(wall[::-1], 72)  # inner bottom first: normals face outwards
    body.fix_normals()
    saucer = revolve([(0.0, -0.035), (0.20, -0.035), (0.36, -0.01), (0.43, 0.025), (0.445, 0.035),
                      (0.43, 0.04), (0.35, 0.012), (0.20, 0.0), (0.0, 0.0)][::-1], 72)
    saucer.fix_normals()
    handle = trimesh.creation.torus(0.075, 0.022, major_sections=40, minor_sections=12)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.255, 0.19, 0.0])
    keep = handle.vertices[:, 0] > 0.20  # the half outside the wall
    handle.update_faces(keep[handle.faces].all(axis=1))
    handle.remove_unreferenced_vertices()
    coffee = trimesh.creation.cylinder(radius=0.205, height=0.004, sections=72)
    coffee.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    coffee.apply_translation([0, 0.25, 0])
    lift = [0.0, 0.035, 0.0]  # the saucer's underside on y = 0
    return (trimesh.util.concatenate([body, saucer, handle]).apply_translation(lift),
            coffee.apply_translation(lift))


def tray() -> trimesh.Trimesh:
    m = revolve([(0.0, -0.06), (1.28, -0.06), (1.32, -0.03), (1.32, 0.0), (0.0, 0.0)][::-1], 96)
    m.fix_normals()
    return m


def build_parts() -> dict[str, trimesh.Trimesh]:
    cup_mesh, coffee = cup()
    cup_mesh = _place(cup_mesh, 0.85, -0.25, y=FLOOR, turn_deg=-35.0)
    coffee = _place(coffee, 0.85, -0.25, y=FLOOR)
    cherries = [_place(cherry(), 0.12 + dx, 0.80 + dz) for dx, dz in ((0.0, 0.0), (0.17, -0.09))]
    tops = [c.vertices[c.vertices[:, 1].argmax()] for c in cherries]
    joint = (tops[0] + tops[1]) / 2 + np.array([-0.05, 0.30, -0.02])
    stems = [stem([t, t + (joint - t) * 0.5 + [0.0, 0.06, 0.0], joint]) for t in tops]
    apple_mesh = _place(apple(), -0.70, 0.40, turn_deg=20.0)
    top = apple_mesh.vertices[apple_mesh.vertices[:, 1].argmax()]
    stems.append(stem([top - [0, 0.05, 0], top + [0.02, 0.08, 0.0], top + [0.06, 0.13, 0.01]], 0.016))
    return {
        "apple": apple_mesh,
        "orange": _place(orange(), -0.72, -0.36),
        "pear": _place(pear(), 0.55, 0.48, tilt_deg=(0.0, -8.0)),
        "lemon": _place(lemon(), -0.30, 0.85, tilt_deg=(0.0, 90.0), turn_deg=0.0),
        "cherries": trimesh.util.concatenate(cherries),
        "stems": trimesh.util.concatenate(stems),
        "peach": _place(peach(), -1.06, 0.10, turn_deg=-30.0),
        "cup": cup_mesh,
        "coffee": coffee,
        "tray": _place(tray(), 0.0, 0.12, y=FLOOR),
    }


if __name__ == "__main__":
    parts = build_parts()
    write_obj(parts, OUT / "still_life.obj", COLOURS, "litsphere demo still life")
    total = sum(len(m.faces) for m in parts.values())
    print(f"wrote {OUT / 'still_life.obj'}: {len(parts)} parts, {total} faces")
