"""`litsphere render`'s looks (issue 23): EXR MatCaps, tints and the turned light.

- A lit sphere file may be a PNG or an EXR (single-layer, or Blender's two-pass multilayer:
  :mod:`litsphere.core.files.exr`); an EXR's passes are what a tinted part uses.
- ``--colour COLOUR`` tints every part, ``--part-colour NAME=COLOUR`` one (COLOUR as
  ``--background``: R,G,B in 0-255 or #RRGGBB, sRGB; multiplied in linear light).
- ``--light YAW,PITCH`` turns the lighting relative to the camera (:mod:`litsphere.core.shading.light`):
  each sphere is split and turned once, before the render; the renderer draws the result as any
  lit sphere, so a render without ``--light`` runs none of this.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from litsphere.core.files.colour import srgb_to_linear
from litsphere.errors import InputError


class Looks:
    """The tints and light a render asks for; :meth:`put` sets a sphere into a renderer."""

    def __init__(self, light: tuple[float, float] | None = None):
        self.light = light

    def put(self, renderer, key: str, rgb: np.ndarray,
            passes: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Set sphere ``key`` (``rgb (R, R, 3)`` linear; ``passes``: its diffuse and specular,
        an EXR's) into ``renderer``, with the light turned when one is asked for."""
        if self.light is None:
            renderer.set_sphere(key, rgb)
            if passes is not None:
                renderer.set_passes(key, *passes)
            return
        from litsphere.core.shading.light import turn_light  # lazy: scipy, +200 ms to every command
        from litsphere.core.shading.specular import (  # lazy: +10 ms to every command
            DEFAULT_ORDER,
            DiffuseSpecular,
            fit_sphere,
            split_specular,
        )

        if passes is None:
            split = split_specular(rgb)
        else:  # an EXR's own passes: only the diffuse's fit is needed
            split = DiffuseSpecular(passes[0], passes[1], fit_sphere(passes[0], DEFAULT_ORDER),
                                    DEFAULT_ORDER)
        turned = turn_light(split, *self.light)
        renderer.set_sphere(key, np.clip(turned.combined(), 0.0, 1.0))
        renderer.set_passes(key, turned.diffuse, turned.specular)


def load_matcap(path: str | Path) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
    """A lit sphere file: (rgb (R, R, 3) linear, (diffuse, specular) or None). A PNG has no
    passes; an EXR's are its diffuse and specular (a single-layer EXR: all diffuse)."""
    from litsphere.core.files import exr  # lazy: OpenEXR, +30 ms to every command

    if exr.is_exr(path):
        diffuse, specular = exr.load_matcap_exr(path)
        if specular is None:
            specular = np.zeros_like(diffuse)
        rgb = np.clip(diffuse + specular, 0.0, 1.0).astype(np.float32)
        return rgb, (diffuse, specular)
    from litsphere.core.files.images import load_sphere_png  # lazy: Pillow, +20 ms to every command

    return load_sphere_png(path), None


def parse_light(text: str | None) -> tuple[float, float] | None:
    """``YAW,PITCH`` in degrees (each within +-180) -> floats; None stays None."""
    if text is None:
        return None
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*", text)
    try:
        yaw, pitch = (float(m.group(1)), float(m.group(2))) if m else (math.nan, math.nan)
    except ValueError:
        yaw = pitch = math.nan
    if not all(math.isfinite(v) and abs(v) <= 180.0 for v in (yaw, pitch)):
        raise InputError(f"--light must be YAW,PITCH in degrees, each from -180 to 180, got "
                         f"{text!r}")
    return yaw, pitch


def linear_colour(srgb: tuple[float, float, float]) -> tuple[float, float, float]:
    """sRGB-encoded floats in [0, 1] -> linear light."""
    return tuple(float(v) for v in srgb_to_linear(np.asarray(srgb, dtype=np.float64)))


def parse_part_colours(items: list[str], parse_colour) -> list[tuple[str, tuple]]:
    """``NAME=COLOUR`` each -> (name, linear colour)."""
    out = []
    for item in items:
        name, sep, colour = item.partition("=")
        if not sep or not name or not colour:
            raise InputError(f"--part-colour must be NAME=R,G,B or NAME=#RRGGBB, got {item!r}")
        out.append((name, linear_colour(parse_colour(colour, "--part-colour"))))
    return out
