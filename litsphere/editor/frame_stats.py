"""What one editor frame did (:class:`FrameWork`), and the per-frame log a benchmark attaches.

The editor keeps only the current frame's :class:`FrameWork` (its drag-resolution logic, in
``editor.baking``, learns from each frame's bake time and whether a handle was held). A
:class:`FrameStats` set as ``App.frame_stats`` (``tools/bench_editor.py``, tests) is handed each
finished frame and keeps a bounded log of them; without one the editor keeps no history.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

#: Frames a FrameStats keeps (the oldest go first).
KEEP = 4000


@dataclass
class FrameWork:
    """What the frame being built has done so far, in milliseconds on the GUI thread."""

    bake_ms: float = 0.0  # bakes and sphere uploads
    preview_ms: float = 0.0  # the preview's draw calls
    rebaked: int = 0  # spheres whose image changed
    worker_ms: float = 0.0  # worker-thread bake time of the results taken in
    dragged: bool = False  # a handle was held while it baked
    gui_ms: float = 0.0  # from the bake and uploads done to the GUI built (the windows' Python)
    draw_ms: float = 0.0  # from the GUI built to the next frame: ImGui's draw and the swap


class FrameRecord(NamedTuple):
    """One finished frame: wall time from its start to the next frame's, its work, and the CPU
    time of the whole process (all threads, llvmpipe's too) over the same span. The wall time is
    about bake_ms + gui_ms + draw_ms (plus the frame's drops, drag tracking and autosave)."""

    wall_ms: float
    bake_ms: float
    preview_ms: float
    rebaked: int
    cpu_ms: float
    worker_ms: float
    gui_ms: float = 0.0
    draw_ms: float = 0.0


class FrameStats:
    """A log of the editor's frames, oldest first (at most :data:`KEEP`)."""

    def __init__(self, keep: int = KEEP):
        self.keep = keep
        self.log: list[FrameRecord] = []
        self._cpu: float | None = None

    def frame(self, wall_ms: float | None, work: FrameWork) -> None:
        """A frame begins; ``wall_ms`` and ``work`` are the previous frame's (None: none)."""
        cpu = time.process_time()
        if wall_ms is not None and self._cpu is not None:
            self.log.append(FrameRecord(wall_ms, work.bake_ms, work.preview_ms,
                                        work.rebaked, (cpu - self._cpu) * 1000.0,
                                        work.worker_ms, work.gui_ms, work.draw_ms))
            del self.log[: -self.keep]
        self._cpu = cpu
