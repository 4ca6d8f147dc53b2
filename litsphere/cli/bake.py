"""`litsphere bake PROJECT [--sphere NAME] [-o PATH]`: write lit-sphere PNGs from a project.

One sphere -> one file (``-o sphere.png``, default ``<project>_<sphere>.png`` next to the
project); several -> a folder (``-o DIR``, default the project's folder), one ``<sphere>.png``
each. ``--blender`` also installs each as ``<project>_<sphere>.png`` into the newest Blender's
user MatCap folder (``core.blender``) and prints where; a size that is not a power of two gets a
note (MatCap tools expect 256, 512, 1024...). ``--exr`` also writes ``<out>.exr`` beside each PNG:
Blender's two-pass MatCap (passes ``diffuse`` and ``specular``, half float; ``core.exr``), which
``--blender`` then installs too.
"""

from __future__ import annotations

import argparse
import functools
import sys
import warnings
from pathlib import Path

import numpy as np

from litsphere.cli.numbers import integer
from litsphere.core.files.atomic import check_output_path, ensure_folder, is_folder
from litsphere.core.files.filenames import derived_paths, output_paths, safe_stem
from litsphere.core.files.images import save_png
from litsphere.errors import DegenerateWarning, InputError, link_problem, shown
from litsphere.progress import Steps


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bake",
        help="bake the lit spheres of a project to PNG files",
        description="Bake the lit spheres of a project file to sRGB PNG files.",
    )
    p.add_argument("project", help="project file (.litsphere.json)")
    p.add_argument(
        "--sphere", action="append", metavar="NAME", help="bake only this sphere (repeatable)"
    )
    p.add_argument(
        "-o", "--output", metavar="PATH", help="PNG file (one sphere) or folder (several)"
    )
    p.add_argument(
        "--bits", type=integer, choices=(8, 16), default=8, help="bits per channel (default 8)"
    )
    p.add_argument(
        "--supersample",
        type=integer,
        default=1,
        metavar="K",
        help="K x K samples per texel (default 1)",
    )
    p.add_argument("--resolution", type=integer, metavar="R",
                   help="override every sphere's resolution (its blur scaled to match)")
    p.add_argument("--split", action="store_true",
                   help="also write each sphere's lighting and detail (<out>_lighting.png, "
                        "8-bit; <out>_detail.png, 16-bit: 0.5 + 0.5 x detail; docs/detail.md)")
    p.add_argument("--exr", action="store_true",
                   help="also write <out>.exr: a multilayer half-float OpenEXR with passes "
                        "diffuse and specular, as Blender's Workbench reads them (an object's "
                        "colour tints the diffuse; docs/export.md)")
    p.add_argument(
        "--blender",
        action="store_true",
        help="also install each PNG (and with --exr, each EXR) into the newest Blender's user "
             "MatCap folder",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    return p


def _stem(project: Path) -> str:
    name = project.name
    for suffix in (".litsphere.json", ".json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return project.stem


def choose_bake(predicted_ms: float):
    """(bake function (sphere, images, settings) -> BakeResult, label) on the backend that
    ``core.bake_policy.choose`` gives, the GPU offered (``render.gpu_bake.GPU``): a one-shot
    bake of a small project loads a built library (about 1 ms), reads one file and opens no GL
    context."""
    from litsphere.core.baking import bake_policy  # lazy: scipy, +200 ms to every command
    from litsphere.core.baking.bake import bake_sphere  # lazy: scipy, +200 ms to every command

    choice = bake_policy.choose(predicted_ms, gpu=_gpu)
    return functools.partial(bake_sphere, backend=choice.backend), choice.label


def _gpu():
    """The GPU for the policy, imported only when it wants a GL context."""
    from litsphere.render.gpu_bake import GPU  # lazy: scipy and the GL glue, +200 ms

    return GPU


def _targets(
    output: str | None, project_path: Path, every: list[str], names: list[str], single: bool
) -> dict[str, Path]:
    """Sphere name -> PNG path: ``-o FILE`` for one sphere, else one safe name per sphere in the
    folder (``-o DIR`` or the project's), made from the project's sphere names
    (core/files/filenames.py: nothing a name says can leave the folder)."""
    if output is None:
        prefix = f"{_stem(project_path)}_" if single else ""
        paths = output_paths(project_path.parent, every, prefix=prefix)
    elif single and not is_folder(Path(output)) and link_problem(output) is None:
        out = Path(output)
        if out.suffix.lower() != ".png":
            raise InputError(
                "output for one sphere must be a .png file (or an existing folder)", out
            )
        check_output_path(out)  # a loop, a FIFO or device, no folder: named, before any work
        return {names[0]: out}
    else:
        folder = Path(output)
        if folder.suffix.lower() == ".png" and not is_folder(folder) and not link_problem(folder):
            raise InputError(f"{len(names)} spheres need an output folder, not a .png file", folder)
        paths = output_paths(ensure_folder(folder), every)
    return {n: paths[n] for n in names}


def _say_renamed(project_path: Path, name: str, target: Path, chosen: bool) -> None:
    """A warning when a sphere's file is not simply ``<name>.png`` (its name is no safe file name,
    or another sphere's would give the same file)."""
    if chosen or (target.name.endswith(f"{name}.png") and safe_stem(name) == name):
        return
    why = ("its name is not a safe file name" if safe_stem(name) != name
           else "another sphere's name gives the same file")
    print(f"warning: {project_path}: sphere {name!r} is written as {target.name!r} ({why})",
          file=sys.stderr)


def _split_paths(project_path: Path, targets: dict[str, Path], every: list[str],
                 args: argparse.Namespace) -> dict[str, tuple[Path, Path]]:
    """Sphere name -> (lighting PNG, detail PNG) beside its output, distinct from every sphere's
    output in that folder (``a_lighting``'s too, baked now or not) and from each other; a
    warning for each renamed."""
    taken = []
    if args.output is None or is_folder(Path(args.output)) or len(targets) > 1:
        folders = {p.parent for p in targets.values()}
        taken = [p for f in folders for p in output_paths(f, every).values()]
    paths, renamed = derived_paths(targets, ("_lighting", "_detail"), taken)
    for name, plain, chosen in renamed:
        print(f"warning: {project_path}: sphere {name!r}: {plain.name!r} is another sphere's "
              f"file; written as {chosen.name!r}", file=sys.stderr)
    return paths


def run(args: argparse.Namespace) -> int:
    from litsphere.core.baking import bake_policy  # lazy: bake_policy: scipy, +200 ms
    from litsphere.core.baking.bake import MAX_SUBSAMPLE_GRID, BakeSettings  # lazy: scipy: +200 ms
    from litsphere.core.files import blender  # lazy: bake_policy: scipy, +200 ms
    from litsphere.core.projectfile import schema  # lazy: bake_policy: scipy, +200 ms
    from litsphere.core.projectfile.project import Project  # lazy: scipy, +200 ms to every command

    if not 1 <= args.supersample <= 16:
        raise InputError(f"--supersample must be from 1 to 16, got {args.supersample}")
    if args.resolution is not None:
        try:
            schema.check_resolution(args.resolution, "--resolution")
        except ValueError as exc:
            raise InputError(str(exc)) from None
    project_path = Path(args.project)
    project = Project.load(project_path)
    names = list(dict.fromkeys(args.sphere)) if args.sphere else list(project.spheres)
    if not names:
        raise InputError("the project has no spheres to bake", project_path)
    single = len(names) == 1  # decided by what was asked for, before empty spheres drop out
    for n in names:
        project.sphere(n)  # InputError naming the sphere when it does not exist
    empty = [n for n in names if not project.spheres[n].spherical]
    if empty and (args.sphere or len(empty) == len(names)):
        raise InputError(
            f"sphere {empty[0]!r} has no spherical triangles, nothing to bake", project_path
        )
    for n in empty:  # baking every sphere: leave out the empty ones, say so
        print(
            f"warning: {project_path}: sphere {n!r} has no spherical triangles; not baked",
            file=sys.stderr,
        )
    names = [n for n in names if n not in empty]
    targets = _targets(args.output, project_path, list(project.spheres), names, single)
    for n in names:  # chosen: the -o FILE typed, not a file made in -o DIR from the name
        _say_renamed(project_path, n, targets[n],
                     args.output is not None and targets[n] == Path(args.output))
    split_paths = _split_paths(project_path, targets, list(project.spheres), args) if args.split else {}
    config = blender.newest_config() if args.blender else None  # no Blender: fail before baking
    bar = Steps(1 + len(names), "bake")
    with bar.step("reading images"):
        images = project.source_images({p.image for n in names for p in project.spheres[n].planar})
    jobs = [
        (args.resolution or project.spheres[n].resolution, args.supersample, project.spheres[n].blur)
        for n in names
    ]  # (the blur only says whether there is one)
    bake, path = choose_bake(bake_policy.predicted_numpy_ms(jobs))
    for n in names:
        sphere = project.spheres[n]
        label = shown(n)  # a newline or escape in a name: one line
        res = args.resolution or sphere.resolution
        if args.supersample > 1 and res * args.supersample > MAX_SUBSAMPLE_GRID:
            raise InputError(
                f"--supersample {args.supersample} is too much for sphere {n!r} at {res}²: "
                f"resolution × supersample must be at most {MAX_SUBSAMPLE_GRID}"
            )
        # --resolution: the same sphere at another size, its blur (texels) scaled with it, as
        # the editor's drag preview does: the look is kept, and the blur stays within R
        blur = schema.blur_at(sphere.blur, sphere.resolution, res)
        settings = BakeSettings(
            resolution=res, blur=blur, fill=sphere.fill, supersample=args.supersample
        )
        with warnings.catch_warnings(), bar.step(f"{n} {res}²"):
            warnings.simplefilter("ignore", DegenerateWarning)
            try:
                result = bake(sphere, images, settings)
            except InputError as exc:  # e.g. more memory than the machine has: name the file
                raise exc.about(project_path, f"sphere {n!r}") from None
        for msg in result.warnings:
            bar.print(f"warning: {project_path}: {msg}", file=sys.stderr)
        alpha = result.coverage if sphere.fill == "none" else None
        rgb = result.rgb
        if alpha is not None:  # straight colour for a PNG with alpha
            rgb = rgb / np.where(alpha > 0, alpha, 1.0)[..., None]
        save_png(targets[n], rgb, bits=args.bits, alpha=alpha)
        if args.split:
            from litsphere.core.shading.detail import (  # lazy: +10 ms to all
                save_split,
                split_sphere,
            )

            written = save_split(targets[n], split_sphere(result.rgb), split_paths[n])
            if not args.quiet:
                print(f"{label}: lighting -> {written[0]}, detail -> {written[1]}")
        if args.exr:
            from litsphere.core.files import exr  # lazy: OpenEXR, +30 ms to every command

            passes = exr.split_for_export(result.rgb)
            exr_path = exr.save_matcap_exr(targets[n].with_suffix(".exr"), passes)
            if not args.quiet:
                bar.print(f"{label}: diffuse + specular -> {exr_path}")
        if config is not None:
            try:
                _, installed = blender.install_matcap(rgb, targets[n].stem, bits=args.bits)
            except InputError as exc:  # the PNG is written: say both
                raise InputError(f"installing into {config.label}'s MatCaps failed: {exc.reason} "
                                 f"(sphere {n!r} itself was written to {shown(targets[n])})",
                                 exc.path) from None
            if not args.quiet:
                bar.print(f"{label}: installed into {config.label}'s MatCaps -> {installed}")
            if args.exr:
                _, installed = exr.install_matcap_exr(passes, targets[n].stem)
                if not args.quiet:
                    bar.print(f"{label}: installed into {config.label}'s MatCaps -> {installed}")
        if res & (res - 1) and not args.quiet:
            bar.print(
                f"note: {label}: {res}x{res} is not a power of two; MatCap tools (Blender, ZBrush, "
                "three.js) expect 256, 512, 1024... (--resolution)",
                file=sys.stderr,
            )
        if not args.quiet:
            cov = float((result.coverage > 0).mean())
            bar.print(
                f"{label}: {settings.resolution}x{settings.resolution}, "
                f"{len(sphere.spherical) - len(result.skipped)} triangles, "
                f"{cov:.0%} of the square covered -> {targets[n]} (bake: {path})"
            )
    bar.close()
    return 0
