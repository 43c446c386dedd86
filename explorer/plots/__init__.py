"""matplotlib diagrams of the solver's results, one set for the command line and the GUI.

``plot(result, ax=None, **options)`` draws any result on ``ax`` (a new figure when None) by its
type (:func:`functools.singledispatch`): a ``CampbellResult``, ``FRFResult``,
``DispersionResult``, ``ComplexModes`` or ``TransientResult``; ``figure(result, **options)``
returns the matplotlib figure of that diagram (what ``--plot FILE.png`` saves). The drawing
functions live in :mod:`tyremodal.explorer.plots.diagrams`;
:mod:`tyremodal.explorer.plots.gui_images` renders the same figures to RGB arrays at the GUI panel's
size. The results have no ``plot`` method: the solver does not import matplotlib or the explorer
(docs/design.md, "Results and their output").
"""

from __future__ import annotations

import functools

from tyremodal.solver.rolling.campbell import CampbellResult
from tyremodal.solver.rolling.frf import DispersionResult, FRFResult
from tyremodal.solver.rolling.rotating import ComplexModes
from tyremodal.solver.transient.result import TransientResult

from .diagrams import (
    BACKWARD_COLOUR,
    DIRECTION_COLOURS,
    FORWARD_COLOUR,
    plot_campbell,
    plot_dispersion,
    plot_frf,
    plot_modes,
    plot_transient,
)

__all__ = [
    "BACKWARD_COLOUR",
    "DIRECTION_COLOURS",
    "FORWARD_COLOUR",
    "figure",
    "plot",
    "plot_campbell",
    "plot_dispersion",
    "plot_frf",
    "plot_modes",
    "plot_transient",
]


@functools.singledispatch
def plot(result, ax=None, **options):
    """Draw ``result`` on ``ax`` (a new figure when None) and return the axes drawn on.

    Raises
    ------
    TypeError
        For a type without a diagram (e.g. an ``Equilibrium``: its table and file are its
        output, ``to_csv`` / ``save``).
    """
    raise TypeError(f"no diagram for a {type(result).__name__}")


plot.register(CampbellResult, plot_campbell)
plot.register(FRFResult, plot_frf)
plot.register(DispersionResult, plot_dispersion)
plot.register(ComplexModes, plot_modes)
plot.register(TransientResult, plot_transient)


def figure(result, **options):
    """The matplotlib figure (Agg canvas) of ``result``'s diagram (:func:`plot`)."""
    drawn = plot(result, None, **options)
    first = drawn[0] if isinstance(drawn, list | tuple) else drawn
    return first.figure
