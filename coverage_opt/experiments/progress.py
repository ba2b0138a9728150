"""A dependency-free progress bar for the runner, drawn on a text stream (stderr)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar", "format_duration"]


def format_duration(seconds: float) -> str:
    """``h:mm:ss`` or ``m:ss`` for a duration [s].

    Examples
    --------
    >>> format_duration(75.4), format_duration(3725.0)
    ('1:15', '1:02:05')
    """
    s = int(round(max(seconds, 0.0)))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class ProgressBar:
    """``[#####-----]  12/40 done (3 resumed, 1 failed)  0:12 elapsed, eta 0:30``.

    On a terminal the line is redrawn in place; on anything else (a log file, CI) a full line is
    printed at most every ``min_interval`` seconds and at the end.

    Parameters
    ----------
    total : int
        Number of runs in the experiment.
    resumed : int
        Runs already recorded before this invocation (counted as done, not in the ETA).
    stream : text stream, optional
        Where to draw (default ``sys.stderr``).
    width : int
        Bar width in characters.
    min_interval : float
        Least time between two non-terminal lines [s].
    """

    def __init__(
        self,
        total: int,
        resumed: int = 0,
        stream: TextIO | None = None,
        width: int = 30,
        min_interval: float = 2.0,
        label: str = "",
    ) -> None:
        self.total = int(total)
        self.resumed = int(resumed)
        self.done = int(resumed)
        self.failed = 0
        self.stream = stream if stream is not None else sys.stderr
        self.width = int(width)
        self.min_interval = float(min_interval)
        self.label = label
        self._start = time.perf_counter()
        self._last = -float("inf")
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def line(self) -> str:
        """The current progress line (without line ending)."""
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        elapsed = time.perf_counter() - self._start
        fresh = self.done - self.resumed
        remaining = self.total - self.done
        eta = (elapsed / fresh * remaining) if fresh > 0 else float("nan")
        extra = []
        if self.resumed:
            extra.append(f"{self.resumed} resumed")
        if self.failed:
            extra.append(f"{self.failed} failed")
        extra_s = f" ({', '.join(extra)})" if extra else ""
        eta_s = format_duration(eta) if eta == eta else "?"
        head = f"{self.label} " if self.label else ""
        bar = "#" * filled + "-" * (self.width - filled)
        count = f"{self.done:>{len(str(self.total))}}/{self.total}"
        return (
            f"{head}[{bar}] {count} done{extra_s}  {format_duration(elapsed)} elapsed, eta {eta_s}"
        )

    def update(
        self, done: int | None = None, failed: int | None = None, force: bool = False
    ) -> None:
        """Advance to ``done`` finished runs (default: one more) and redraw."""
        self.done = self.done + 1 if done is None else int(done)
        if failed is not None:
            self.failed = int(failed)
        now = time.perf_counter()
        final = self.done >= self.total
        if self._tty:
            self.stream.write("\r" + self.line())
            if final:
                self.stream.write("\n")
        elif force or final or now - self._last >= self.min_interval:
            self.stream.write(self.line() + "\n")
            self._last = now
        self.stream.flush()

    def start(self) -> None:
        """Draw the initial state."""
        self.update(done=self.done, force=True)
