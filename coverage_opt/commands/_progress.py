"""Progress of the long single commands (``simulate``, ``animate``) on stderr.

On a terminal the line is a bar redrawn in place; on anything else (a pipe, a log file, CI) at
most one line per quarter of the work is printed (and the last one), so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from coverage_opt.experiments.progress import format_duration

__all__ = ["StepProgress"]


class StepProgress:
    """``label [#####-----] 12/40 unit  extra  0:12 elapsed, eta 0:30``.

    Parameters
    ----------
    total : int
        Amount of work (waypoints, frames).
    label : str
        Shown first on the line.
    unit : str
        What is counted.
    stream : text stream, optional
        Default ``sys.stderr``.
    enabled : bool
        ``False``: print nothing.
    """

    def __init__(
        self,
        total: int,
        label: str,
        unit: str,
        stream: TextIO | None = None,
        enabled: bool = True,
        width: int = 30,
    ) -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._start = time.perf_counter()
        self._quarter = -1
        self._closed = False

    def line(self, done: int, extra: str = "") -> str:
        """The progress line for ``done`` of ``total``."""
        done = min(max(int(done), 0), self.total)
        filled = int(round(done / self.total * self.width))
        elapsed = time.perf_counter() - self._start
        eta = format_duration(elapsed / done * (self.total - done)) if done else "?"
        bar = "#" * filled + "-" * (self.width - filled)
        tail = f"  {extra}" if extra else ""
        return (
            f"{self.label} [{bar}] {done}/{self.total} {self.unit}{tail}  "
            f"{format_duration(elapsed)} elapsed, eta {eta}"
        )

    def update(self, done: int, extra: str = "") -> None:
        """Report ``done`` units finished (``extra``: a short note, e.g. simulated time)."""
        if not self.enabled or self._closed:
            return
        if self._tty:
            self.stream.write("\r" + self.line(done, extra) + "\033[K")
        else:
            quarter = min(4 * min(done, self.total) // self.total, 4)
            if quarter <= self._quarter:
                return
            self._quarter = quarter
            self.stream.write(self.line(done, extra) + "\n")
        self.stream.flush()

    def close(self, done: int | None = None, extra: str = "") -> None:
        """Draw the final state and end the line."""
        if not self.enabled or self._closed:
            return
        if self._tty:
            if done is not None:
                self.stream.write("\r" + self.line(done, extra) + "\033[K")
            self.stream.write("\n")
        elif done is not None and self._quarter < 4:
            self.stream.write(self.line(done, extra) + "\n")
        self.stream.flush()
        self._closed = True
