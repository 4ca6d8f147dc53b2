"""`litsphere capture IMAGE -o PROJECT [--circle CX,CY,R | --matcap] [--rings N] [--sectors M]
[--resolution R] [--name NAME]`: a project with one sphere captured from a round region of IMAGE.

The circle (pixels, origin top-left, y down) maps onto the hemisphere: its centre to the normal
(0, 0, 1), its top to (0, 1, 0) (conventions §5). ``--matcap``: the inscribed disk of the image,
baked by default at the image's own size. With neither, the round region is found
(``core.circle.find_circle``) and the circle used is printed, ready to pass back as ``--circle``.
Then ``litsphere bake PROJECT`` writes the lit sphere.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from litsphere.cli.numbers import integer
from litsphere.core.files.atomic import check_output_path
from litsphere.core.files.images import load_image
from litsphere.core.geometry.circle_density import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    RESOLUTION_RANGE,
    RINGS_RANGE,
    SECTORS_RANGE,
)
from litsphere.errors import InputError, short
from litsphere.progress import Steps

#: A sphere name becomes part of the PNG name ``litsphere bake`` writes: keep it a plain word.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
IMAGE_KEY = "art"


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "capture",
        help="capture a lit sphere from a round region of an image (one gesture)",
        description=(
            "Write a project whose one sphere maps a circle of IMAGE onto the hemisphere "
            "(rings x sectors of ordinary triangles, editable in `litsphere edit`). "
            "Then `litsphere bake PROJECT` writes the lit sphere."
        ),
    )
    p.add_argument("image", metavar="IMAGE", help="source image (PNG, JPEG, ...)")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="PROJECT",
        help="project file to write (.json, e.g. apple.litsphere.json)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--circle",
        metavar="CX,CY,R",
        help="the circle in image pixels (origin top-left, y down); "
        "CX,CY,RX,RY,ANGLE for an ellipse (degrees, counter-clockwise)",
    )
    where.add_argument(
        "--matcap", action="store_true", help="the disk inscribed in the image (an existing MatCap)"
    )
    p.add_argument(
        "--rings",
        type=integer,
        default=DEFAULT_RINGS,
        metavar="N",
        help=f"rings from the centre to the rim, {RINGS_RANGE[0]}..{RINGS_RANGE[1]} "
        f"(default {DEFAULT_RINGS})",
    )
    p.add_argument(
        "--sectors",
        type=integer,
        default=DEFAULT_SECTORS,
        metavar="M",
        help=f"sectors around, {SECTORS_RANGE[0]}..{SECTORS_RANGE[1]} (default {DEFAULT_SECTORS})",
    )
    p.add_argument(
        "--resolution",
        type=integer,
        metavar="R",
        help="texels on a side of the lit sphere, 16..8192 (default 512; "
        "with --matcap the image's own size)",
    )
    p.add_argument("--name", metavar="NAME", help="sphere name (default: the image's file stem)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace PROJECT even when it is not a litsphere project")
    return p


#: A project file starts with its format key (core/projectfile/project.py writes it first).
_PROJECT_START = re.compile(rb'\s*\{\s*"litsphere"\s*:')
#: Bytes read to tell (the format key is the first of a file we wrote).
PROBE_BYTES = 4096


def is_ours(path: Path) -> bool:
    """True if nothing is at ``path``, or an empty file, or a litsphere project (its first key
    ``"litsphere"``): what `capture -o` may replace without being asked."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(PROBE_BYTES)
    except FileNotFoundError:
        return True
    except OSError:
        return True  # unreadable: the save names the problem
    return not head.strip() or _PROJECT_START.match(head) is not None


def parse_circle(text: str) -> tuple[float, ...]:
    """``CX,CY,R`` or ``CX,CY,RX,RY,ANGLE`` -> the Circle's fields; InputError on anything else."""
    parts = [s.strip() for s in text.split(",")]
    if len(parts) not in (3, 5):
        raise InputError(f"--circle must be CX,CY,R (or CX,CY,RX,RY,ANGLE), got {short(text)}")
    try:
        values = [float(s) for s in parts]
    except ValueError:
        raise InputError(f"--circle must be numbers, got {short(text)}") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"--circle must be finite numbers, got {short(text)}")
    return tuple(values)


def _sphere_name(args: argparse.Namespace, image: Path) -> str:
    if args.name is not None:
        if not NAME_PATTERN.fullmatch(args.name):
            raise InputError(
                f"--name must be 1 to 64 letters, digits, '_', '-' or '.', starting with a "
                f"letter or digit, got {short(args.name)}"
            )
        return args.name
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", image.stem).strip("._-")
    return stem[:64] if stem and NAME_PATTERN.fullmatch(stem[:64]) else "sphere"


def _check_args(args: argparse.Namespace, output: Path) -> None:
    for flag, v, (lo, hi) in (
        ("--rings", args.rings, RINGS_RANGE),
        ("--sectors", args.sectors, SECTORS_RANGE),
    ):
        if not lo <= v <= hi:
            raise InputError(f"{flag} must be from {lo} to {hi}, got {v}")
    lo, hi = RESOLUTION_RANGE
    if args.resolution is not None and not lo <= args.resolution <= hi:
        raise InputError(f"--resolution must be from {lo} to {hi}, got {args.resolution}")
    if output.is_dir():
        raise InputError("is a folder; -o needs a project file name (.json)", output)
    if output.suffix.lower() != ".json":
        raise InputError("the project file must end in .json (e.g. art.litsphere.json)", output)
    check_output_path(output)  # a loop, a FIFO or device, no folder: named, before any work
    if not args.overwrite and not is_ours(output):
        raise InputError("exists and is not a litsphere project; not replaced "
                         "(another name, or --overwrite)", output)


def run(args: argparse.Namespace) -> int:
    from litsphere.core.geometry.circle import (  # lazy: scipy, +200 ms to every command
        Circle,
        circle_sphere,
        collinear_count,
        find_circle,
        matcap_circle,
    )
    from litsphere.core.geometry.circle_fit import NoCircle  # lazy: scipy, +200 ms to every command
    from litsphere.core.projectfile.model import ImageRef  # lazy: +10 ms to every command
    from litsphere.core.projectfile.project import Project  # lazy: scipy, +200 ms to every command

    image_path = Path(args.image)
    output = Path(args.output)
    _check_args(args, output)
    circle = Circle(*parse_circle(args.circle)) if args.circle is not None else None
    name = _sphere_name(args, image_path)
    source = load_image(image_path, IMAGE_KEY)  # InputError naming the file if unreadable
    w, h = source.size
    found = ""
    if args.matcap:
        if w != h:
            print(
                f"warning: {image_path}: a MatCap is square, this is {w}x{h}; "
                "capturing its inscribed disk"
            )
        circle = matcap_circle(w, h)
    elif circle is None:
        try:
            with Steps(1, "capture") as bar, bar.step(f"finding the circle in {image_path.name}"):
                circle = find_circle(source)  # seconds on a big photo
        except NoCircle as exc:
            raise InputError(
                f"no round region found ({exc}); give --circle CX,CY,R", image_path
            ) from None
        how = "alpha mask" if not source.opaque else "edges"
        found = f" (found from the {how})"
        print(f"circle: --circle {circle.cx:.2f},{circle.cy:.2f},{circle.r:.2f}{found}")
    why = circle.problem(w, h)
    if why is not None:
        raise InputError(why, image_path)
    thin = collinear_count(circle, args.rings, args.sectors)
    if thin:
        size = f"{circle.r:g}" + ("" if circle.ry is None else f" x {circle.radius_y:g}")
        raise InputError(
            f"circle radius {size} pixels is too small for {args.rings} rings x {args.sectors} "
            f"sectors: {thin} of the {args.sectors * (2 * args.rings - 1)} triangles would be "
            "collinear (a larger circle, or fewer rings and sectors)", image_path)
    if (
        circle.cx - circle.r < 0
        or circle.cy - circle.radius_y < 0
        or circle.cx + circle.r > w
        or circle.cy + circle.radius_y > h
    ):
        print(
            f"warning: {image_path}: the circle reaches outside the {w}x{h} image; "
            "what it misses is filled from around it"
        )
    default_res = (
        min(max(min(w, h), RESOLUTION_RANGE[0]), RESOLUTION_RANGE[1]) if args.matcap else 512
    )
    resolution = args.resolution or default_res
    sphere = circle_sphere(
        IMAGE_KEY, circle, args.rings, args.sectors, resolution=resolution, name=name
    )
    project = Project(
        images={IMAGE_KEY: ImageRef(path=image_path.resolve())}, spheres={name: sphere}
    )
    project.save(output)
    print(
        f"{output}: sphere {name!r}, {len(sphere.spherical)} triangles "
        f"({args.rings} rings x {args.sectors} sectors), {resolution}x{resolution}; "
        f"next: litsphere bake {output}"
    )
    return 0
