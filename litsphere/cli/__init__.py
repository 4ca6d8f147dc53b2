"""The `litsphere` command: one entry point, thin subcommands over the core (conventions §5).

Each subcommand lives in its own module with ``add_parser(subparsers)`` and ``run(args) -> int``.
Exit status: 0 success, 2 bad input (``InputError``), 1 internal error.

Every command builds the whole parser, so it imports every subcommand's module: what those import
at their top, every command pays for. They import at the top only what the parser loads anyway;
the rest is imported in ``run`` with a ``# lazy:`` comment giving what it would add to every
command (measured by ``tools/bench_startup.py --lazy``).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys
import traceback
import warnings

from litsphere import __version__, progress
from litsphere.cli import streams
from litsphere.core.baking import heap
from litsphere.errors import InputError, SetupError, one_line

SUBCOMMANDS = ("edit", "bake", "render", "bench", "capture")

#: A value that starts like a negative number (``-5``, ``-.5``, ``-10,20,30``, ``-1e3``, ``-5x5``)
#: is a flag's value, not an unknown flag (no flag of ours starts with a dash and a digit).
_NEGATIVE = re.compile(r"^-\.?\d")
#: Longest argparse message printed (characters); a longer one is cut.
MAX_MESSAGE = 200


class Parser(argparse.ArgumentParser):
    """argparse with the project's error format: a value argparse refuses (``--rings 1e9``,
    ``--bits 7``, an unknown flag) is one ``error: <what>`` line naming the flag, exit 2, no usage
    block; a value that looks like a negative number is taken as a value (``--circle -10,20,30``).
    Subparsers are made of this class too (argparse uses the parent's class)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str):
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        where = f"litsphere {command}: " if command else ""
        text = one_line(message)
        if len(text) > MAX_MESSAGE:  # a 5000-digit value: the start of it names it
            text = text[: MAX_MESSAGE - 3] + "..."
        print(f"error: {where}{text} (--help for usage)", file=sys.stderr)
        raise SystemExit(2)


class _Version(argparse.Action):
    """``--version``: the version and which code bakes (the compiled kernels, or numpy and why:
    e.g. no C compiler when litsphere was installed), then exit 0."""

    def __init__(self, option_strings, dest, **kwargs) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="show the version and which code bakes, then exit")

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        from litsphere.core.native import kernels  # lazy: only --version asks (loads the kernels)

        print(f"litsphere {__version__}\nbake code: {kernels.status()}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="litsphere",
        description="Capture artistic shading from 2D art as a lit sphere and shade meshes with it.",
    )
    parser.add_argument("--version", action=_Version)
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    parser.add_argument("--progress", action="store_true",
                        help="draw progress bars on stderr even when it is not a terminal")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"litsphere.cli.{name}")
        sub = module.add_parser(subparsers)
        sub.set_defaults(_run=module.run)
    return parser


#: numpy's floating-point RuntimeWarnings: a sign of our bug, not news for the user (--debug shows).
_NUMPY_FP = r"(overflow|underflow|invalid value|divide by zero) encountered"


def route_warnings(debug: bool = False) -> None:
    """Every warning reaches the user as one line ``warning: <message>`` (not Python's two-line
    format with a file and source line); numpy's floating-point RuntimeWarnings are silenced
    unless ``debug``, and trimesh's log lines are kept out of the terminal."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = one_line(str(message))
        if debug:
            text += f" ({category.__name__} at {filename}:{lineno})"
        print(f"warning: {text}", file=sys.stderr if file is None else file)

    warnings.showwarning = show
    if not debug:
        warnings.filterwarnings("ignore", message=_NUMPY_FP, category=RuntimeWarning)
    trimesh_log = logging.getLogger("trimesh")
    trimesh_log.addHandler(logging.NullHandler())
    trimesh_log.propagate = debug


def main(argv: list[str] | None = None) -> int:
    """Run one command; its exit status (0, 2 bad input, 1 internal error). stdout and stderr
    are written through :mod:`litsphere.cli.streams`: what they cannot encode is escaped, and a
    stream that cannot be written is reported (where one can be) without changing the status."""
    guard = streams.install()
    try:
        status = _main(argv)
    except BaseException:
        guard.finish(1)
        raise
    return guard.finish(status)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help / --version exit 0, bad arguments exit 2
        return int(exc.code or 0)
    if args.command is None:
        parser.print_help()
        return 2
    progress.force(args.progress)
    route_warnings(args.debug)
    heap.keep_freed_memory()  # bakes reuse freed pages instead of faulting in fresh ones
    try:
        return int(args._run(args) or 0)
    except (InputError, SetupError) as exc:  # bad input, or what the machine lacks (no GL)
        progress.close_all()
        if args.debug:
            traceback.print_exc()
        print(f"error: {one_line(str(exc))}", file=sys.stderr)  # names from files: one line
        return 2
    except KeyboardInterrupt:
        progress.close_all()
        print("error: interrupted", file=sys.stderr)
        return 1
    except BrokenPipeError:  # stdout closed early (`litsphere ... | head`): stop quietly, like Unix tools
        _silence_stdout()
        return 1
    except Exception as exc:  # noqa: BLE001 - last line of defence: one line, exit 1
        progress.close_all()
        if args.debug:
            traceback.print_exc()
        print(f"error: internal error: {type(exc).__name__}: {exc} (run with --debug for details)", file=sys.stderr)
        return 1
    finally:
        progress.force(False)  # main() may run again in this process (tests, scripts)


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that Python's flush at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real stdout (tests capture it)
        pass


if __name__ == "__main__":
    sys.exit(main())
