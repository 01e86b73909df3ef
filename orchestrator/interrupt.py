"""Ctrl-C during a run: a flag set by SIGINT, checked by the loops at each output instant."""

from __future__ import annotations

import signal
import threading


class Interrupted(Exception):
    """The run was stopped by SIGINT at simulated time ``time`` [s]; nothing was written."""

    def __init__(self, time: float):
        super().__init__(f"interrupted at t = {time:.4f} s")
        self.time = time


class StopOnSigint:
    """While active, SIGINT only sets ``requested``; a second SIGINT raises KeyboardInterrupt.

    A flag instead of an exception, because the exception would be raised in whatever Python
    code runs when the signal arrives, which may be an FMU's own code inside a doStep; the
    loops check ``requested`` between FMU calls and stop cleanly. Outside the main thread (no
    signal handlers there) it does nothing.
    """

    def __init__(self):
        self.requested = False
        self._previous = None

    def __call__(self) -> bool:
        """Whether Ctrl-C was pressed since the run began."""
        return self.requested

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> "StopOnSigint":
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
