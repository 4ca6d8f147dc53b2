"""`litsphere render`: offscreen renders of a project or a mesh with lit spheres (conventions §5)."""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np

from litsphere.cli.looks import Looks, linear_colour, load_matcap, parse_light, parse_part_colours
from litsphere.cli.numbers import integer, number
from litsphere.core.files.atomic import atomic_write_bytes, check_output_path
from litsphere.core.files.images import save_pixels
from litsphere.core.projectfile import part_colour
from litsphere.core.projectfile.options import LOOKUPS
from litsphere.core.projectfile.part_colour import read_colours
from litsphere.core.projectfile.stick import StickView, read_stick
from litsphere.errors import InputError, one_line, require_file, short, shown
from litsphere.progress import Steps
from litsphere.render import context

DEFAULT_SIZE = (1024, 1024)
DEFAULT_BACKGROUND = "48,48,54"
#: Largest side accepted by --size (a 4-sample 8192² target already needs ~1 GB).
MAX_SIZE = 8192
#: Largest --msaa (GPUs offer 4 to 16 samples; the renderer rounds down to what it has).
MAX_MSAA = 16
#: Largest |--yaw| and |--pitch| in degrees (beyond, a float no longer holds a fraction of a degree).
MAX_ANGLE = 1e6
#: --fov from MIN_FOV to MAX_FOV degrees: a narrower view puts the camera so far away (1 / sin of
#: half the angle) that the distance, its clip planes and depth overflow or divide by zero.
MIN_FOV, MAX_FOV = 0.01, 179.0
#: --frame-ms from 1 ms to one minute (GIF and APNG store frame times in 16 bits).
MAX_FRAME_MS = 60_000
#: --turntable: at most this many frames, and frames x width x height x 3 bytes (the frames are
#: kept until the animation is written) at most MAX_TURNTABLE_BYTES.
MAX_TURNTABLE = 3600
MAX_TURNTABLE_BYTES = 2 * 1024**3
PROJECT_SUFFIXES = (".json",)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "render",
        help="render a project or a mesh with lit spheres, offscreen, to PNG / GIF / APNG",
        description=(
            "Render PROJECT (meshes, parts and spheres baked from it) or MESH with --sphere PNG "
            "(and --part NAME=PNG per part). Runs with no display (EGL)."
        ),
    )
    p.add_argument("input", metavar="PROJECT|MESH", help="a .json project, or a mesh file "
                   "(.obj .ply .stl .off .gltf .glb)")
    p.add_argument("--sphere", metavar="PNG", help="lit sphere for every part not given by --part "
                   "(with a PROJECT: for parts the project leaves without one); .png or .exr "
                   "(single-layer, or Blender's two-pass diffuse + specular)")
    p.add_argument("--part", metavar="NAME=PNG", action="append", default=[],
                   help="lit sphere of one part (OBJ group or material, glTF node); repeatable; "
                        "overrides the project's choice; .png or .exr")
    p.add_argument("--colour", metavar="COLOUR",
                   help="tint every part as Blender's Workbench does: diffuse x colour + "
                        "specular, in linear light (R,G,B in 0-255 or #RRGGBB)")
    p.add_argument("--part-colour", metavar="NAME=COLOUR", action="append", default=[],
                   help="tint one part (overrides --colour); repeatable")
    p.add_argument("--light", metavar="YAW,PITCH",
                   help="turn the lighting relative to the camera, in degrees (0,0: as "
                        "captured; yaw + to the right, pitch + upwards; docs/export.md)")
    p.add_argument("-o", "--output", required=True, metavar="PNG",
                   help="output .png (or .gif / .png animation with --turntable)")
    p.add_argument("--size", default=f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}", metavar="WxH",
                   help="image size in pixels (default %(default)s)")
    p.add_argument("--yaw", type=number, default=0.0, metavar="DEG", help="orbit yaw (default 0: +z side)")
    p.add_argument("--pitch", type=number, default=0.0, metavar="DEG", help="orbit pitch (90: above)")
    p.add_argument("--fov", type=number, default=30.0, metavar="DEG",
                   help="perspective field of view across the shorter side (default 30)")
    p.add_argument("--ortho", action="store_true", help="orthographic camera")
    p.add_argument("--lookup", choices=LOOKUPS, default=LOOKUPS[0],
                   help="plain: uv from n.xy (the paper); perspective: corrected so that "
                        "silhouettes meet the rim of the map (default %(default)s)")
    p.add_argument("--background", default=DEFAULT_BACKGROUND, metavar="COLOUR",
                   help="R,G,B in 0-255 or #RRGGBB (default %(default)s)")
    p.add_argument("--msaa", type=integer, default=4, metavar="N", help="samples per pixel (default 4)")
    p.add_argument("--flat", action="store_true", help="facet normals instead of smooth ones")
    p.add_argument("--turntable", type=integer, default=None, metavar="N",
                   help=f"write an animation of N frames (1 to {MAX_TURNTABLE}) turning once "
                        "around (GIF or APNG)")
    p.add_argument("--stick-detail", action="store_true",
                   help="texture that sticks: every part's detail stays on the surface as at "
                        "the first frame's view while its lighting follows the camera "
                        "(docs/detail.md); a project's parts may also set it themselves")
    p.add_argument("--frame-ms", type=integer, default=40, metavar="MS",
                   help=f"turntable frame duration, 1 to {MAX_FRAME_MS} (default 40)")
    return p


# -- argument parsing ----------------------------------------------------------------------------
def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*([0-9]{1,9})\s*[xX]\s*([0-9]{1,9})\s*", text)
    if not m:
        raise InputError(f"--size must look like 1024x768, got {short(text)}")
    w, h = int(m.group(1)), int(m.group(2))
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise InputError(f"--size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {short(text)}")
    return w, h


def check_flags(args: argparse.Namespace, size: tuple[int, int]) -> None:
    """Refuse a camera or animation flag out of its range, naming the flag (InputError)."""
    for flag, value in (("--yaw", args.yaw), ("--pitch", args.pitch)):
        if not math.isfinite(value) or abs(value) > MAX_ANGLE:
            raise InputError(f"{flag} must be a finite angle in degrees (|{flag}| <= {MAX_ANGLE:g}), "
                             f"got {value}")
    if not (math.isfinite(args.fov) and MIN_FOV <= args.fov <= MAX_FOV):
        raise InputError(f"--fov must be from {MIN_FOV:g} to {MAX_FOV:g} degrees, got {args.fov:g}")
    if not 1 <= args.msaa <= MAX_MSAA:
        raise InputError(f"--msaa must be from 1 to {MAX_MSAA}, got {args.msaa}")
    if not 1 <= args.frame_ms <= MAX_FRAME_MS:
        raise InputError(f"--frame-ms must be from 1 to {MAX_FRAME_MS}, got {args.frame_ms}")
    n = args.turntable
    if n is None:
        return
    if not 1 <= n <= MAX_TURNTABLE:
        raise InputError(f"--turntable must be a frame count from 1 to {MAX_TURNTABLE}, got {n}")
    need = n * size[0] * size[1] * 3
    if need > MAX_TURNTABLE_BYTES:
        raise InputError(
            f"--turntable {n} at --size {size[0]}x{size[1]} would hold {need / 2**30:.1f} GiB of "
            f"frames (at most {MAX_TURNTABLE_BYTES / 2**30:.0f} GiB): fewer frames or a smaller size"
        )


def parse_colour(text: str, flag: str = "--background") -> tuple[float, float, float]:
    """``R,G,B`` (0-255) or ``#RRGGBB`` -> sRGB-encoded floats in [0, 1] (``flag`` names the
    option in the message)."""
    s = text.strip()
    m = re.fullmatch(r"#?([0-9a-fA-F]{6})", s) if s.startswith("#") else None
    if m:
        v = [int(m.group(1)[i : i + 2], 16) for i in (0, 2, 4)]
    else:
        parts = s.split(",")
        try:
            v = [int(p) for p in parts]
        except ValueError:
            v = []
        if len(v) != 3 or any(not 0 <= c <= 255 for c in v):
            raise InputError(f"{flag} must be R,G,B in 0-255 or #RRGGBB, got {short(text)}")
    return (v[0] / 255.0, v[1] / 255.0, v[2] / 255.0)


def parse_parts(items: list[str]) -> list[tuple[str, str]]:
    out = []
    for item in items:
        name, sep, png = item.partition("=")
        if not sep or not name or not png:
            raise InputError(f"--part must be NAME=PNG, got {short(item)}")
        out.append((name, png))
    return out


# -- scene set-up ----------------------------------------------------------------------------------
def build_scene(args: argparse.Namespace, renderer) -> None:
    """Load meshes and spheres into ``renderer`` from a project or from MESH + --sphere/--part,
    with the tints and light asked for (cli/looks.py)."""
    from litsphere.render.meshio.meshes import load_mesh  # lazy: +10 ms to every command

    looks = Looks(parse_light(args.light))
    colours = parse_part_colours(args.part_colour, parse_colour)
    src = Path(args.input)
    parts = parse_parts(args.part)
    if src.suffix.lower() in PROJECT_SUFFIXES:
        from litsphere.core.projectfile.project import (
            Project,  # lazy: scipy, +200 ms to every command
        )

        project = Project.load(src)
        if not project.meshes:
            raise InputError("the project has no meshes to render", src)
        base = src.resolve().parent
        meshes, needed = [], []
        for ref in project.meshes:
            mpath = Path(ref.path)
            meshes.append(load_mesh(mpath if mpath.is_absolute() else base / mpath, flat=args.flat))
            needed.extend(ref.parts.values())
        renderer.set_meshes(meshes)
        for name in dict.fromkeys(needed):
            if name not in project.spheres:
                raise InputError(f"a mesh part refers to sphere {name!r}, which the project lacks", src)
            looks.put(renderer, name, project.bake(name))
        every = set().union(*({p.name for p in m.parts} | {p.material for p in m.parts if p.material}
                              for m in meshes))
        for name, _ in parts:  # as with a mesh: an unknown --part is refused, not ignored
            if name not in every:
                raise InputError(f"--part {name}: no mesh of the project has such a part "
                                 f"(parts: {', '.join(sorted(n for n in every if n))})", src)
        for mi, ref in enumerate(project.meshes):
            names = {p.name for p in meshes[mi].parts} | {p.material for p in meshes[mi].parts}
            for part, view in read_stick(ref.extra).items():  # checked when loaded
                renderer.stick_detail(mi, part, view.rotation())
            if args.colour is None:  # --colour replaces the project's colours
                for part, colour in read_colours(ref.extra).items():
                    renderer.tint(mi, part, part_colour.linear(colour))
            for part, sphere in ref.parts.items():
                renderer.assign(mi, part, sphere)
                if part != "*" and part not in names:
                    known = ", ".join(sorted(n for n in names if n))
                    print(f"warning: {shown(ref.path)}: no part named {part!r} (parts: {known})",
                          file=sys.stderr)
    else:
        if args.sphere is None and not parts:
            raise InputError("rendering a mesh needs --sphere PNG (or --part NAME=PNG)", src)
        mesh = load_mesh(src, flat=args.flat)
        renderer.set_meshes([mesh])
        known = {p.name for p in mesh.parts} | {p.material for p in mesh.parts if p.material}
        for name, _ in parts:
            if name not in known:
                raise InputError(
                    f"--part {name}: no such part (parts: {', '.join(sorted(known))})", src
                )
    if args.sphere is not None:
        looks.put(renderer, "--sphere", *load_matcap(args.sphere))
        renderer.assign(None, "*", "--sphere")
    for name, png in parts:
        key = f"--part {name}"
        looks.put(renderer, key, *load_matcap(png))
        for mi in range(len(renderer.meshes)):  # per mesh: wins over a project's assignment
            renderer.assign(mi, name, key)
    if args.colour is not None:
        renderer.tint(None, "*", linear_colour(parse_colour(args.colour, "--colour")))
    known = {n for m in renderer.meshes for p in m.parts for n in (p.name, p.material) if n}
    for name, colour in colours:
        if name not in known:
            raise InputError(f"--part-colour {name}: no such part (parts: "
                             f"{', '.join(sorted(known))})", src)
        for mi in range(len(renderer.meshes)):  # per mesh: wins over a project's colour
            renderer.tint(mi, name, colour)


def save_animation(path: Path, frames: list[np.ndarray], frame_ms: int) -> None:
    """Frames ``(H, W, 3) uint8`` -> animated GIF or APNG (by suffix), looping forever."""
    import io

    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    if path.suffix.lower() == ".gif":
        images = [im.quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
                  for im in images]
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                       duration=frame_ms, loop=0, disposal=1)
    else:
        images[0].save(buf, format="PNG", save_all=True, append_images=images[1:],
                       duration=frame_ms, loop=0)
    atomic_write_bytes(path, buf.getvalue())


def run(args: argparse.Namespace) -> int:
    from litsphere.render.camera import OrbitCamera  # lazy: +2 ms to every command
    from litsphere.render.renderer import SceneRenderer  # lazy: +35 ms to every command

    size = parse_size(args.size)
    background = parse_colour(args.background)
    out = check_output_path(args.output)  # a loop, a FIFO or device, no folder: named, now
    suffix = out.suffix.lower()
    check_flags(args, size)
    if suffix not in ((".png", ".gif") if args.turntable else (".png",)):
        raise InputError("output must be .png (or .gif / .png with --turntable)", out)
    require_file(args.input, "a mesh or project file", "no such file")

    ctx = context.create_headless_context()
    renderer = SceneRenderer(ctx)
    import warnings

    with warnings.catch_warnings(record=True) as caught, Steps(1, "render") as loading:
        warnings.simplefilter("always")
        with loading.step(f"loading {Path(args.input).name}"):
            build_scene(args, renderer)
    for w in caught:  # one line each (e.g. zero-area faces skipped), not Python's format
        if not issubclass(w.category, RuntimeWarning):  # numpy's float noise is not the user's
            print(f"warning: {one_line(str(w.message))}", file=sys.stderr)
    if args.stick_detail:
        renderer.stick_detail(None, "*", StickView(args.yaw, args.pitch).rotation())
    camera = OrbitCamera(yaw=args.yaw, pitch=args.pitch, fov=args.fov, ortho=args.ortho)
    camera.fit(*renderer.bounds())

    def frame(yaw: float) -> np.ndarray:
        camera.yaw = yaw
        renderer.render(camera, size, lookup=args.lookup, msaa=args.msaa, background=background)
        return renderer.read()

    if args.turntable:
        frames = []
        with Steps(args.turntable + 1, "turntable", unit="frame") as bar:
            for k in range(args.turntable):
                with bar.step(f"frame {k + 1}"):
                    frames.append(frame(args.yaw + 360.0 * k / args.turntable))
            with bar.step(f"writing {out.name}"):
                save_animation(out, frames, args.frame_ms)
    else:
        save_pixels(out, frame(args.yaw))
    print(f"wrote {out}")
    return 0
