"""OpenEXR MatCaps (issue 23): Blender Workbench's two-pass lit spheres, written and read.

Blender reads a user MatCap that is a multilayer OpenEXR with passes named ``diffuse`` and
``specular`` as two: the diffuse is multiplied by the object's colour, the specular added
(Workbench, "Specular Lighting"); its own bundled MatCaps are single-layer EXRs (R, G, B).
Pixels are linear light, half float, ZIP-compressed, scanlines, row 0 at the top (as a PNG's):

- :func:`save_matcap_exr` writes channels ``diffuse.R/G/B`` and ``specular.R/G/B`` (the layer
  name empty, the pass name before the channel: what Blender's reader splits them into);
- :func:`load_matcap_exr` reads either kind: a multilayer file's ``diffuse`` and ``specular``
  passes (a multilayer file without them: its first layer as the diffuse), a single-layer one's
  R, G, B as the diffuse with no specular. Refused with an InputError naming the file: a
  missing, unreadable or damaged file, a file that is not square or is larger than a lit sphere
  may be (checked from its header, before its pixels are read), NaN or infinite pixels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from litsphere.core.files.atomic import atomic_write_bytes, ensure_folder, scratch_file
from litsphere.core.files.blender import newest_config
from litsphere.core.files.filenames import safe_stem
from litsphere.core.files.images import MAX_SPHERE_SIDE, check_size
from litsphere.core.files.sourceimage import SourceImage
from litsphere.core.shading.specular import DiffuseSpecular, split_specular
from litsphere.errors import InputError, require_file

PASSES = ("diffuse", "specular")
RGB = ("R", "G", "B")


def _openexr():
    try:
        import OpenEXR
    except ImportError as exc:  # a dependency; this only says so clearly if it went missing
        raise InputError(f"reading or writing EXR needs the OpenEXR package ({exc})") from exc
    return OpenEXR


def _plane(rgb: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(rgb, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] < 3 or a.shape[0] != a.shape[1]:
        raise ValueError(f"{name} must have shape (R, R, 3), got {a.shape}")
    if not np.all(np.isfinite(a[..., :3])):
        raise ValueError(f"{name} holds NaN or infinite values")
    return a[..., :3]


def exr_bytes(passes: dict[str, np.ndarray]) -> bytes:
    """A multilayer half-float EXR of ``{pass name: (R, R, 3) linear}``, as bytes."""
    exr = _openexr()
    channels = {}
    shape = None
    for name, rgb in passes.items():
        a = _plane(rgb, name)
        if shape is not None and a.shape != shape:
            raise ValueError(f"pass {name!r} is {a.shape[0]}² but the others {shape[0]}²")
        shape = a.shape
        for c, ch in enumerate(RGB):
            channels[f"{name}.{ch}" if name else ch] = np.ascontiguousarray(a[..., c], np.float16)
    header = {"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage}
    with scratch_file("out.exr") as path:  # OpenEXR writes to a file name only
        with exr.File(header, channels) as f:
            f.write(str(path))
        return path.read_bytes()


def save_matcap_exr(path: str | Path, split: DiffuseSpecular) -> Path:
    """Write ``split`` as Blender's two-pass MatCap EXR at ``path`` (atomically)."""
    data = exr_bytes({"diffuse": split.diffuse, "specular": split.specular})
    atomic_write_bytes(path, data)
    return Path(path)


def split_for_export(rgb: np.ndarray) -> DiffuseSpecular:
    """A baked lit sphere's passes as they are exported: the split (core/shading/specular.py) of
    ``rgb (R, R, 3)`` linear, clipped to [0, 1] first (what its PNG holds)."""
    return split_specular(np.clip(rgb, 0.0, 1.0))


def install_matcap_exr(split: DiffuseSpecular, name: str, **where):
    """Write ``split`` into the newest Blender's user MatCap folder as ``<name>.exr`` (name made
    safe, core/files/filenames.py), atomically. ``where``: ``system``, ``home``, ``env`` as in
    :func:`litsphere.core.files.blender.newest_config`. Returns (the config, the file written)."""
    config = newest_config(**where)
    target = ensure_folder(config.matcap_folder) / f"{safe_stem(name)}.exr"
    return config, save_matcap_exr(target, split)


def _open(path: Path, **kw):
    exr = _openexr()
    try:
        return exr.File(str(path), **kw)
    except (RuntimeError, OSError, ValueError) as exc:
        raise InputError("is not a readable OpenEXR file (damaged or not an EXR)", path) from exc


def load_exr_passes(path: str | Path, max_pixels: int = MAX_SPHERE_SIDE**2,
                    square: bool = True) -> dict[str, np.ndarray]:
    """Every RGB layer of an EXR's first part: ``{layer name ("" for plain R, G, B): (H, W, 3)
    float32 linear}``, bounded by ``max_pixels`` from the header (``square``: a lit sphere's)."""
    path = require_file(path, "an EXR image", "no such file")
    with _open(path, header_only=True) as f:
        lo, hi = f.header()["dataWindow"]
    w, h = int(hi[0]) - int(lo[0]) + 1, int(hi[1]) - int(lo[1]) + 1
    check_size(w, h, path, max_pixels=max_pixels)
    if square and w != h:
        raise InputError(f"a lit sphere image must be square, got {w}x{h}", path)
    with _open(path, separate_channels=True) as f:
        try:
            channels = {k: v.pixels for k, v in f.channels().items()}
        except (RuntimeError, OSError, ValueError) as exc:
            raise InputError("its pixels cannot be read (the file is damaged)", path) from exc
    layers: dict[str, dict[str, np.ndarray]] = {}
    for name, pixels in channels.items():
        layer, _, ch = name.rpartition(".")
        layers.setdefault(layer, {})[ch.upper()] = pixels
    out = {}
    for layer, chans in layers.items():
        if all(c in chans for c in RGB):
            planes = [np.asarray(chans[c], dtype=np.float32) for c in RGB]
        elif "Y" in chans:  # luminance only: grey
            planes = [np.asarray(chans["Y"], dtype=np.float32)] * 3
        else:
            continue
        if any(p.shape != (h, w) for p in planes):
            raise InputError(f"layer {layer or 'RGB'!r} is subsampled: not a MatCap", path)
        rgb = np.stack(planes, axis=-1)
        if not np.all(np.isfinite(rgb)):
            raise InputError(f"layer {layer or 'RGB'!r} holds NaN or infinite pixels", path)
        out[layer] = rgb
    if not out:
        raise InputError("has no R, G, B channels (not a colour image)", path)
    return out


def load_matcap_exr(path: str | Path, max_pixels: int = MAX_SPHERE_SIDE**2,
                    square: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """(diffuse (R, R, 3), specular (R, R, 3) or None) float32 linear, negatives clipped to 0
    (module doc: which layers are read)."""
    layers = load_exr_passes(path, max_pixels, square)
    if "diffuse" in layers:
        diffuse, specular = layers["diffuse"], layers.get("specular")
    else:
        diffuse, specular = layers.get("", next(iter(layers.values()))), None
    clip = lambda a: None if a is None else np.clip(a, 0.0, None).astype(np.float32)  # noqa: E731
    return clip(diffuse), clip(specular)


def load_exr_sphere(path: str | Path) -> np.ndarray:
    """An EXR MatCap as one lit sphere, diffuse + specular (what an untinted render shows):
    (R, R, 3) float32 linear, clipped to [0, 1] (what a lit-sphere texture holds)."""
    diffuse, specular = load_matcap_exr(path)
    rgb = diffuse if specular is None else diffuse + specular
    return np.clip(rgb, 0.0, 1.0).astype(np.float32)


def load_exr_source(path: Path, name: str, max_pixels: int):
    """An EXR as a source image (``core.images.load_image``; File > Import MatCap…): diffuse +
    specular clipped to [0, 1], opaque: a ``SourceImage``."""
    diffuse, specular = load_matcap_exr(path, max_pixels, square=False)
    rgb = diffuse if specular is None else diffuse + specular
    rgb = np.clip(rgb, 0.0, 1.0).astype(np.float32)
    return SourceImage(rgb, np.ones(rgb.shape[:2], np.float32), path=path, name=name)


def is_exr(path: str | Path) -> bool:
    """By suffix: ``.exr`` (any case)."""
    return Path(path).suffix.lower() == ".exr"
