"""Progress of long work (bakes, turntables, the bench, loading scenes) as a tqdm bar on stderr.

The bar is for a person watching: it is drawn only when stderr is a terminal, and only once the
work has run for :data:`DELAY` seconds, so short commands, pipes, logs and tests stay clean.
``litsphere --progress ...`` (:func:`force`) draws it whatever stderr is. Standard output never
carries it. A step that takes long on its own (one big bake) keeps its elapsed time ticking.
"""

from __future__ import annotations

import sys
import threading
import time
import weakref
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

from tqdm import tqdm

#: Seconds of work before a bar appears (work under a second shows none).
DELAY = 1.0
#: Seconds between redraws while one step runs (the elapsed time keeps moving).
TICK = 0.5

_forced = False
_open: weakref.WeakSet[Steps] = weakref.WeakSet()


def force(on: bool = True) -> None:
    """Draw bars even when stderr is not a terminal (the CLI's ``--progress``)."""
    global _forced
    _forced = bool(on)


def forced() -> bool:
    return _forced


def close_all() -> None:
    """End every open bar (before an error line, so that it starts a line of its own)."""
    for steps in list(_open):
        steps.close()


class Steps:
    """A bar over ``total`` named steps.

    ``with steps.step("bake skin"): ...`` shows the label while the step runs and counts it when
    it ends; ``stream`` defaults to ``sys.stderr`` (looked up when the bar is made).
    """

    def __init__(self, total: int, desc: str, *, stream: TextIO | None = None,
                 unit: str = "step", delay: float = DELAY):
        stream = sys.stderr if stream is None else stream
        self.total = max(1, int(total))
        self.delay = delay
        self._start = time.monotonic()
        self.bar = tqdm(total=self.total, desc=desc, unit=unit, file=stream, leave=True,
                        disable=False if _forced else None, delay=delay if not _forced else 0.0,
                        dynamic_ncols=True, mininterval=0.2)
        _open.add(self)

    @property
    def shown(self) -> bool:
        """Whether the bar draws at all (a terminal, or forced)."""
        return not self.bar.disable

    @property
    def done(self) -> int:
        return int(self.bar.n)

    @contextmanager
    def step(self, label: str) -> Iterator[None]:
        """Run one step under ``label``; the bar redraws every TICK s until it ends."""
        if not self.shown:
            yield
            self.bar.update(1)
            return
        self.bar.set_postfix_str(label, refresh=False)
        stop = threading.Event()

        def tick() -> None:
            while not stop.wait(TICK):
                if _forced or time.monotonic() - self._start >= self.delay:
                    self.bar.refresh()

        ticker = threading.Thread(target=tick, name="progress", daemon=True)
        ticker.start()
        try:
            yield
        finally:
            stop.set()
            ticker.join()
        self.bar.update(1)

    def print(self, text: str, file: TextIO | None = None) -> None:
        """Print a line (default: to stdout) without breaking the bar in the terminal."""
        file = sys.stdout if file is None else file
        if self.shown:
            self.bar.write(text, file=file)
        else:
            print(text, file=file)

    def close(self) -> None:
        self.bar.close()
        _open.discard(self)

    def __enter__(self) -> Steps:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
