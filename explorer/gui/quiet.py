"""A thread that calls a function once requests have been quiet for a while (a debouncer): the
explorer pushes the server's values to every client this way once input rests."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

__all__ = ["WhenQuiet"]

log = logging.getLogger(__name__)


class WhenQuiet(threading.Thread):
    """Calls ``action()`` once no :meth:`schedule` has come for ``quiet_s`` seconds.

    Parameters
    ----------
    action : callable
        What to do (an exception is logged; the next schedule retries).
    quiet_s : float
        The quiet time (s).
    name : str
        The thread's name.
    """

    def __init__(self, action: Callable[[], None], quiet_s: float, *, name: str) -> None:
        super().__init__(name=name, daemon=True)
        self.action = action
        self.quiet_s = float(quiet_s)
        self.due: float | None = None
        """When (``time.monotonic``) the action is due, None when none is scheduled."""
        self._cond = threading.Condition()
        self._stopping = False

    def schedule(self) -> None:
        """Run the action ``quiet_s`` from now (a later schedule postpones it)."""
        with self._cond:
            self.due = time.monotonic() + self.quiet_s
            self._cond.notify_all()

    def stop(self) -> None:
        """End the thread (a scheduled action is dropped)."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()

    def run(self) -> None:
        while True:
            with self._cond:
                while not self._stopping and (self.due is None or time.monotonic() < self.due):
                    wait = None if self.due is None else max(self.due - time.monotonic(), 0.0)
                    self._cond.wait(wait)
                if self._stopping:
                    return
                self.due = None
            try:
                self.action()
            except Exception:  # a failed push must not end the loop (the next one retries)
                log.exception("%s failed", self.name)
