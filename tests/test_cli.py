"""The command line contract (conventions §5): exit codes, one-line errors, no tracebacks."""

from __future__ import annotations

import subprocess
import sys

from litsphere.cli import main


def test_version_and_help_exit_zero(capsys):
    assert main(["--version"]) == 0
    assert "litsphere" in capsys.readouterr().out
    assert main(["--help"]) == 0


def test_no_command_is_bad_usage(capsys):
    assert main([]) == 2


def test_unknown_command_is_bad_usage(capsys):
    assert main(["frobnicate"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_missing_project_is_one_line_error_exit_2(tmp_path):
    missing = tmp_path / "nope.litsphere.json"
    proc = subprocess.run(
        [sys.executable, "-m", "litsphere.cli", "bake", str(missing), "-o", str(tmp_path / "x.png")],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert "nope.litsphere.json" in lines[0]
    assert "Traceback" not in proc.stderr
