"""A results tab that shows one figure (an image) with a note above it: the base of the
Campbell, FRF and dispersion tabs."""

from __future__ import annotations

import numpy as np

from ...plots import gui_images as plots
from .base import Panel

__all__ = ["FigurePanel"]


class FigurePanel(Panel):
    """A tab with a note and a figure; :meth:`put` draws a figure once per data and options."""

    placeholder = "computing…"
    shown_image: np.ndarray | None = None  # the figure on screen (exported as PNG)
    _shown: tuple | None = None  # (data object, options) of the figure on screen
    drawn = 0  # figures drawn (a reused result is not drawn again)

    @property
    def shown_data(self):
        """The data object of the figure on screen, or None."""
        return None if self._shown is None else self._shown[0]

    def put(self, data, options: tuple, draw) -> None:
        """Show ``draw()`` unless the figure of this very ``data`` object with these
        ``options`` is on screen already (a result reused from the cache is not redrawn)."""
        if self._shown is not None and self._shown[0] is data and self._shown[1] == options:
            return
        image = draw()
        self.image.image = image
        self.shown_image = image
        self._shown = (data, options)
        self.drawn += 1

    def build(self, app):
        self.note = app.server.gui.add_markdown("")
        self.image = app.server.gui.add_image(plots.text_image(self.placeholder), format="png")

    def clear(self, app, message):
        self.note.content = message
