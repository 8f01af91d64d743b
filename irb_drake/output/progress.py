"""A progress line for long sweeps: done/total, rate and time left.

On a terminal the line is rewritten in place (carriage return); otherwise
(a log file, a CI job) a plain line is printed at every further 5 % done,
so that a log shows progress without thousands of lines.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

PLAIN_STEP = 0.05          # a plain line per this fraction done


class ProgressLine:
    """``progress(done, total, _)`` callback for sweep.Sweeper.map and the maps."""

    def __init__(self, label: str, unit: str = "cells", stream: TextIO | None = None):
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stdout
        self.terminal = self.stream.isatty()
        self.start = time.perf_counter()
        self._next_plain = PLAIN_STEP

    def text(self, done: int, total: int, elapsed: float) -> str:
        """'<label>: 120/1681 cells (7 %), 14.2 cells/s, 1 min 50 s left'."""
        rate = done / elapsed if elapsed > 0 else 0.0
        left = (total - done) / rate if rate > 0 else float("nan")
        return (f"{self.label}: {done}/{total} {self.unit} ({100 * done / total:.0f} %), "
                f"{rate:.1f} {self.unit}/s, {_duration(left)} left")

    def __call__(self, done: int, total: int, _result=None) -> None:
        line = self.text(done, total, time.perf_counter() - self.start)
        if self.terminal:
            end = "\n" if done >= total else ""
            self.stream.write("\r" + line + "\033[K" + end)   # \033[K: clear the rest
        elif done / total + 1e-12 >= self._next_plain or done >= total:
            self.stream.write(line + "\n")
            while self._next_plain <= done / total + 1e-12:
                self._next_plain += PLAIN_STEP
        self.stream.flush()


def _duration(seconds: float) -> str:
    if seconds != seconds:          # nan: no rate yet
        return "? s"
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    return f"{seconds // 60} min {seconds % 60:02d} s"
