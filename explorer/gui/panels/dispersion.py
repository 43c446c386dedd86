"""The Dispersion tab: the spatial Fourier transform of the tread's radial FRFs."""

from __future__ import annotations

import viser

from ...plots import gui_images as plots
from .figure import FigurePanel

__all__ = ["DispersionPanel"]


class DispersionPanel(FigurePanel):
    """Wavenumber-frequency map of the tread response, with the pure-transport reference."""

    title = "Dispersion"
    icon = viser.Icon.GRID_DOTS

    def compute(self, app, fast, check):
        return app.engine.dispersion(fast)

    def show(self, app, fast, data):
        title = f"{fast.params.speed_kmh:.0f} km/h"
        self.put(data, (title,), lambda: plots.dispersion_image(data, title=title))
        self.note.content = (
            "Spatial Fourier transform of the tread's radial FRFs; circles: the Kim–Bolton "
            "pure-transport reference f_s + nΩ/2π (not the model)."
        )
