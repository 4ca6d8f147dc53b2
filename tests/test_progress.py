"""Progress bars (litsphere/progress.py): on stderr, for terminals only unless forced, after a
second of work; never on stdout, never in a pipe or a log."""

from __future__ import annotations

import io
import time
from pathlib import Path

import pytest

from litsphere import progress
from litsphere.progress import Steps


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def _not_forced():
    progress.force(False)
    yield
    progress.force(False)


def _work(stream, delay: float, seconds: float) -> str:
    with Steps(3, "bake", stream=stream, delay=delay) as steps:
        for k in range(3):
            with steps.step(f"sphere {k}"):
                time.sleep(seconds)
    return stream.getvalue()


def test_a_terminal_sees_the_bar_with_the_step_and_the_count():
    text = _work(Terminal(), delay=0.1, seconds=0.2)
    assert "bake" in text and "3/3" in text and "sphere 2" in text and text.endswith("\n")


def test_a_long_single_step_keeps_redrawing():
    stream = Terminal()
    with Steps(1, "bake", stream=stream, delay=0.0) as steps, steps.step("one big sphere"):
        time.sleep(3 * progress.TICK + 0.3)
        ticks = stream.getvalue().count("\r")
    assert ticks >= 3  # elapsed time moves while the step runs


def test_short_work_shows_nothing_even_on_a_terminal():
    assert _work(Terminal(), delay=5.0, seconds=0.0) == ""


def test_a_pipe_or_a_log_gets_nothing_unless_forced():
    assert _work(io.StringIO(), delay=0.0, seconds=0.0) == ""
    progress.force(True)
    assert "3/3" in _work(io.StringIO(), delay=5.0, seconds=0.0)


def test_print_goes_around_the_bar():
    err, out = Terminal(), io.StringIO()
    with Steps(2, "bake", stream=err, delay=0.0) as steps:
        with steps.step("a"):
            pass
        steps.print("a: done", file=out)
    assert out.getvalue() == "a: done\n"


def test_bake_cli_is_quiet_off_a_terminal_and_draws_with_progress(tmp_path, capsys):
    from litsphere.cli import main

    apple = str(Path(__file__).resolve().parents[1] / "examples/apple/apple.litsphere.json")
    assert main(["bake", apple, "--resolution", "32", "-o", str(tmp_path / "a.png")]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("\n") == 1
    assert main(["--progress", "bake", apple, "--resolution", "32", "-o",
                 str(tmp_path / "b.png")]) == 0
    out, err = capsys.readouterr()
    assert "bake" in err and "2/2" in err and "%" in err and out.count("\n") == 1
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
