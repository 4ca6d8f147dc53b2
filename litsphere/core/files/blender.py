"""Install a lit sphere into Blender's user MatCap folder (issue 10, "Install into Blender").

Blender keeps user MatCaps in ``<config>/datafiles/studiolights/matcap/`` of its per-version user
configuration folder (what Preferences › Lights › MatCaps › Install… copies into):

- Linux: ``$XDG_CONFIG_HOME/blender/<version>`` (default ``~/.config/blender/<version>``),
- macOS: ``~/Library/Application Support/Blender/<version>``,
- Windows: ``%APPDATA%\\Blender Foundation\\Blender\\<version>``.

We take the newest ``<version>`` found (by number: 4.10 is newer than 4.2). The system, the
home folder and the environment are parameters, so that tests fake all three systems.
"""

from __future__ import annotations

import os
import platform
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from litsphere.core.files.atomic import ensure_folder
from litsphere.core.files.filenames import safe_stem
from litsphere.core.files.images import save_png
from litsphere.errors import InputError

SYSTEMS = ("Linux", "Darwin", "Windows")
MATCAP_SUBFOLDER = ("datafiles", "studiolights", "matcap")
#: A version folder as Blender names it: ``4.2``, ``4.10``, ``2.79``; ASCII digits, no leading
#: zero (``04.02``, ``٤.٢``, ``9999999999999999999.1`` are someone else's folders).
_VERSION = re.compile(r"([1-9][0-9]?)\.(0|[1-9][0-9]?)", re.ASCII)


class BlenderNotFound(InputError):
    """No Blender user configuration folder exists where Blender would keep one."""


@dataclass(frozen=True)
class BlenderConfig:
    """A Blender user configuration: its version (major, minor) and its folder."""

    version: tuple[int, int]
    folder: Path

    @property
    def matcap_folder(self) -> Path:
        return self.folder.joinpath(*MATCAP_SUBFOLDER)

    @property
    def label(self) -> str:
        return f"Blender {self.version[0]}.{self.version[1]}"


def config_root(
    system: str | None = None, home: str | Path | None = None, env: Mapping[str, str] | None = None
) -> Path:
    """The folder holding Blender's per-version user configurations on ``system`` ("Linux",
    "Darwin" or "Windows"; default: this one). Other systems are treated like Linux."""
    system = system or platform.system()
    env = os.environ if env is None else env
    home_path = Path(home) if home is not None else Path.home()
    if system == "Windows":
        appdata = env.get("APPDATA") or str(home_path / "AppData" / "Roaming")
        return Path(appdata) / "Blender Foundation" / "Blender"
    if system == "Darwin":
        return home_path / "Library" / "Application Support" / "Blender"
    xdg = env.get("XDG_CONFIG_HOME")
    return (Path(xdg) if xdg else home_path / ".config") / "blender"


def find_configs(
    system: str | None = None, home: str | Path | None = None, env: Mapping[str, str] | None = None
) -> list[BlenderConfig]:
    """Every Blender user configuration found, newest first (folders named like ``4.2``: see
    ``_VERSION``; a symlink to a folder counts, a file or a broken link does not)."""
    root = config_root(system, home, env)
    found = []
    try:
        entries = list(root.iterdir())
    except OSError:
        return []
    for entry in entries:
        m = _VERSION.fullmatch(entry.name)
        if m and entry.is_dir():
            found.append(BlenderConfig((int(m.group(1)), int(m.group(2))), entry))
    return sorted(found, key=lambda c: c.version, reverse=True)


def newest_config(
    system: str | None = None, home: str | Path | None = None, env: Mapping[str, str] | None = None
) -> BlenderConfig:
    """The newest Blender user configuration; BlenderNotFound (naming where we looked) if none."""
    configs = find_configs(system, home, env)
    if not configs:
        root = config_root(system, home, env)
        raise BlenderNotFound(
            "no Blender user configuration found (looked for a version folder such as 4.2 in it); "
            "run Blender once, or install the PNG by hand: Preferences › Lights › MatCaps › Install…",
            root,
        )
    return configs[0]


def matcap_file_name(name: str) -> str:
    """``<name>.png`` made safe (core/files/filenames.py): whatever the name holds -- it may come from
    project data, which never decides where we write -- one plain file name in the folder."""
    return f"{safe_stem(name)}.png"


def install_matcap(
    rgb: np.ndarray,
    name: str,
    *,
    bits: int = 8,
    system: str | None = None,
    home: str | Path | None = None,
    env: Mapping[str, str] | None = None,
) -> tuple[BlenderConfig, Path]:
    """Write a lit sphere (R, R, 3) linear float into the newest Blender's user MatCap folder
    (created when missing) as ``<name>.png``, atomically, replacing an earlier install of the same
    name. Returns (the config, the file written). Raises BlenderNotFound."""
    config = newest_config(system, home, env)
    target = ensure_folder(config.matcap_folder) / matcap_file_name(name)
    save_png(target, rgb, bits=bits)
    return config, target
