"""The bundled demo project that `litsphere edit` opens with no argument, and the bundled bunny."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def demo_path() -> Path:
    """The demo's project file (inside the installed package)."""
    return Path(str(files(__name__) / "demo.litsphere.json"))


def bunny_path() -> Path:
    """The Stanford bunny (75,408 faces, OFF) that ships with the package: the bench's real mesh."""
    return Path(str(files(__name__) / "bunny00.off"))
