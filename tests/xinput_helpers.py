"""Real X input for the editor's real-input test: xdotool (XTest) clicks, drags and key taps, and
grabs of what the window shows (Pillow's ImageGrab on the X display). No hook into the editor:
what it does is read from its pixels and its saved files, as a person would."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import numpy as np

SELECTED = np.array([255, 200, 40])  # editor.draw.SELECTED: the selected triangle's outline


def xdotool(*args: str | int | float) -> str:
    out = subprocess.run(["xdotool", *map(str, args)], capture_output=True, text=True, timeout=20)
    if out.returncode != 0:
        raise RuntimeError(f"xdotool {' '.join(map(str, args))}: {out.stderr.strip()}")
    return out.stdout


def available() -> str | None:
    """None when real input can run here, otherwise why not."""
    if not os.environ.get("DISPLAY"):
        return "DISPLAY is not set (run under xvfb-run)"
    if shutil.which("xdotool") is None:
        return "xdotool is not installed (apt-get install xdotool)"
    return None


class Window:
    """The editor's top-level X window: its geometry, real input into it, and its pixels."""

    def __init__(self, title: str, timeout: float = 60.0):
        t0 = time.monotonic()
        while True:
            try:
                ids = xdotool("search", "--onlyvisible", "--name", title).split()
            except RuntimeError:
                ids = []
            if ids:
                self.id = ids[-1]
                break
            if time.monotonic() - t0 > timeout:
                raise TimeoutError(f"no window named {title!r} after {timeout:.0f} s")
            time.sleep(0.2)
        geo = dict(line.split("=") for line in
                   xdotool("getwindowgeometry", "--shell", self.id).split())
        self.x, self.y = int(geo["X"]), int(geo["Y"])
        self.w, self.h = int(geo["WIDTH"]), int(geo["HEIGHT"])

    def grab(self) -> np.ndarray:
        """(H, W, 3) uint8: what the window shows now."""
        from PIL import ImageGrab

        im = ImageGrab.grab(bbox=(self.x, self.y, self.x + self.w, self.y + self.h),
                            xdisplay=os.environ["DISPLAY"])
        return np.asarray(im.convert("RGB"))

    def settle(self, after: np.ndarray | None = None, timeout: float = 20.0,
               status_bar: int = 34) -> np.ndarray:
        """The window's pixels (less its status bar, whose text changes by itself) once they
        have stopped changing: the same in three grabs 0.3 s apart. With ``after`` (pixels from
        before an action), first wait until they differ from those: a slow frame must not pass
        for a settled one."""
        t0 = time.monotonic()

        def now() -> np.ndarray:
            return self.grab()[: self.h - status_bar]

        if after is not None:
            while np.array_equal(now(), after) and time.monotonic() - t0 < timeout:
                time.sleep(0.1)
        same, last = 0, None
        while same < 2 and time.monotonic() - t0 < timeout:
            pixels = now()
            same = same + 1 if last is not None and np.array_equal(pixels, last) else 0
            last = pixels
            time.sleep(0.3)
        return last

    def move(self, x: float, y: float) -> None:
        xdotool("mousemove", "--sync", int(round(self.x + x)), int(round(self.y + y)))

    def click(self, x: float, y: float) -> None:
        self.move(x, y)
        time.sleep(0.1)
        xdotool("click", 1)
        time.sleep(0.15)

    def drag(self, a, b, steps: int = 8) -> None:
        """Press at window point a, move to b in ``steps`` moves, release."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        self.move(*a)
        time.sleep(0.1)
        xdotool("mousedown", 1)
        time.sleep(0.15)
        for k in range(1, steps + 1):
            self.move(*(a + (b - a) * k / steps))
            time.sleep(0.06)
        time.sleep(0.15)
        xdotool("mouseup", 1)
        time.sleep(0.2)

    def tap(self, keys: str) -> None:
        """A quick key tap (xdotool sends press and release at once: one frame holds both)."""
        xdotool("key", "--delay", 0, keys)
        time.sleep(0.2)


def coloured(pixels: np.ndarray, colour, tol: int = 30) -> np.ndarray:
    """(k, 2) x, y of the pixels within ``tol`` of ``colour`` on every channel."""
    near = np.all(np.abs(pixels.astype(int) - np.asarray(colour)) <= tol, axis=-1)
    ys, xs = np.nonzero(near)
    return np.stack([xs, ys], axis=1)
