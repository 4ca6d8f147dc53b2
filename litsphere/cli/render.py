"""`litsphere render` (placeholder until its issue lands)."""

from __future__ import annotations

import argparse

from litsphere.errors import LitsphereError


def add_parser(subparsers) -> argparse.ArgumentParser:
    return subparsers.add_parser("render", help="(not implemented yet)")


def run(args: argparse.Namespace) -> int:
    raise LitsphereError("litsphere render is not implemented yet")
