"""The renderer: a thread that draws the slower panels' figures off the worker (presentation
only; the newest data wins)."""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from .engine import FastResult
    from .panels.base import Panel, PanelHost

__all__ = ["Renderer"]

log = logging.getLogger(__name__)


class Renderer(threading.Thread):
    """Draws the slower panels' figures off the worker (presentation only, latest data wins).

    The worker hands over ``(panel, fast, data)``; a job whose result is older than the one on
    screen is dropped, so a fast slider drag never queues figures.
    """

    def __init__(self, app: PanelHost):
        super().__init__(name="tyremodal-explorer-renderer", daemon=True)
        self.app = app
        self._cond = threading.Condition()
        self._jobs: dict[int, tuple] = {}
        self._order: list[int] = []
        self._closed = False
        self._busy = False
        self.rendered = 0
        self.dropped = 0

    def submit(self, panel: Panel, fast: FastResult, data) -> None:
        with self._cond:
            key = id(panel)
            if key not in self._jobs:
                self._order.append(key)
            self._jobs[key] = (panel, fast, data)
            self._cond.notify_all()

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def idle(self) -> bool:
        with self._cond:
            return not self._jobs and not self._busy

    def run(self) -> None:
        while True:
            with self._cond:
                while not self._jobs and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                key = self._order.pop(0)
                panel, fast, data = self._jobs.pop(key)
                self._busy = True
            try:
                shown = self.app.result
                if shown is not None and fast.generation < shown.generation:
                    self.dropped += 1
                else:
                    panel.show(self.app, fast, data)
                    self.rendered += 1
            except Exception:
                log.exception("panel %s failed to draw", panel.title)
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()
