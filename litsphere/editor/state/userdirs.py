"""Per-user files of the editor: recent files, the window layout and the crash-recovery autosave
(not the work folder).

``$LITSPHERE_CONFIG_DIR`` overrides the folder (tests point it at a temporary one); otherwise
``$XDG_CONFIG_HOME/litsphere`` or ``~/.config/litsphere``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from litsphere.core.files import cache_files
from litsphere.core.files.atomic import atomic_write_bytes, ensure_folder
from litsphere.core.projectfile.project_read import parse_json, read_bytes
from litsphere.errors import LitsphereError

RECENT_MAX = 10
#: The recent-files list we write is a few kB; a larger file is not ours.
RECENT_BYTES = 64 * 1024


def config_dir() -> Path:
    env = os.environ.get("LITSPHERE_CONFIG_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "litsphere"


def _write_json(path: Path, data: Any) -> None:
    """Atomically, replacing whatever is there (a planted FIFO too: the file is ours by name);
    a WriteError (core/files/atomic.py) naming the file when it cannot be written."""
    ensure_folder(path.parent)
    atomic_write_bytes(path, json.dumps(data, indent=1).encode("utf-8"), own=True)


def recent_files() -> list[Path]:
    """The recent files, newest first; [] when the file is missing or not what we wrote
    (read by ``core.cache_files``: a FIFO, /dev/zero, 100,000 nested brackets... are ignored)."""
    data = cache_files.read_json(config_dir() / "recent.json", RECENT_BYTES, max_nesting=2)
    if not isinstance(data, list):
        return []
    return [Path(p) for p in data if isinstance(p, str) and p and "\x00" not in p][:RECENT_MAX]


def add_recent(path: Path) -> list[Path]:
    path = Path(path).resolve()
    items = [path] + [p for p in recent_files() if p != path]
    items = items[:RECENT_MAX]
    try:
        _write_json(config_dir() / "recent.json", [str(p) for p in items])
    except (LitsphereError, OSError):  # the list of recent files is a convenience
        pass
    return items


def layout_path() -> Path:
    """The docked windows' layout (hello_imgui's ini file)."""
    return config_dir() / "editor_layout.ini"


def recovery_path() -> Path:
    return config_dir() / "recovery.litsphere.json"


def write_recovery(project_dict: dict, project_path: Path | None, base_dir: Path) -> Path:
    """Autosave: the project's JSON, where it came from and the folder its paths are relative to."""
    data = {"saved_at": time.time(), "project_path": str(project_path) if project_path else None,
            "base_dir": str(base_dir), "project": project_dict}
    path = recovery_path()
    _write_json(path, data)
    return path


def read_recovery() -> dict | None:
    """The autosave left by a session that did not end cleanly, or None."""
    try:  # read as a project file is (it holds one): regular, bounded, nesting bounded
        data = parse_json(read_bytes(recovery_path()), recovery_path())
    except LitsphereError:  # missing, a FIFO, /dev/zero, too big, too deep, not JSON
        return None
    if not isinstance(data, dict) or not isinstance(data.get("project"), dict):
        return None
    return data


def clear_recovery() -> None:
    try:
        recovery_path().unlink()
    except OSError:
        pass
