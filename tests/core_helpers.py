"""Small builders for the core tests: images, spheres, brute-force reference bakes."""

from __future__ import annotations

import numpy as np

from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.projectfile.model import Sphere


def flat_image(colour=(0.2, 0.5, 0.8), size=(64, 64), alpha=1.0, name="art") -> SourceImage:
    """An image of one linear colour; size is (width, height)."""
    w, h = size
    rgb = np.empty((h, w, 3), np.float32)
    rgb[:] = colour
    return SourceImage(rgb, np.full((h, w), alpha, np.float32), None, name)


def ramp_image(size=64, name="art") -> SourceImage:
    """A smooth opaque image: r = x / W, g = y / H, b = 0.5 (linear)."""
    yy, xx = np.mgrid[0:size, 0:size]
    rgb = np.stack([(xx + 0.5) / size, (yy + 0.5) / size, np.full(xx.shape, 0.5)], axis=2)
    return SourceImage(rgb.astype(np.float32), np.ones((size, size), np.float32), None, name)


def sphere_of(
    triangles,
    points=((8, 8), (56, 8), (32, 56)),
    midpoints=(0.5, 0.5, 0.5),
    resolution=64,
    fill="pull-push",
    blur=0.0,
    image="art",
    name="s",
) -> Sphere:
    """A sphere whose spherical triangles (each (3, 3)) all instance one planar triangle."""
    planar = [PlanarTriangle("p", image, np.array(points, float), np.array(midpoints, float))]
    spherical = [SphericalTriangle("p", np.asarray(t, float)) for t in triangles]
    return Sphere(resolution, blur, fill, planar, spherical, name=name)


OCTANT = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def set_at(data, keys, value, *, delete: bool = False):
    """``data`` (nested dicts and lists) with the entry at ``keys`` set to ``value``, or removed
    when ``delete``; changed in place and returned."""
    node = data
    for k in keys[:-1]:
        node = node[k]
    if delete:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data
