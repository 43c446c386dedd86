"""The FRF markers folder of the controls: tread block length, cavity radius and the FRF kind.

:func:`build` adds ``block``, ``cavity`` and ``frf_kind`` to the host; :func:`wire` connects them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..state import FRF_KINDS, PARAM_FIELDS
from .base import as_number, on_input

if TYPE_CHECKING:  # pragma: no cover
    from .base import PanelHost

__all__ = ["build", "wire"]

_FIELD = {f.name: f for f in PARAM_FIELDS}


def build(app: PanelHost) -> None:
    """Add the FRF markers folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    with gui.add_folder("FRF markers", expand_by_default=False):
        fb, fc = _FIELD["block_length_m"], _FIELD["cavity_radius_m"]
        app.block = gui.add_number(fb.label, 0.03, min=fb.lo, max=fb.hi, step=0.001)
        app.cavity = gui.add_number(
            fc.label,
            0.24,
            min=fc.lo,
            max=fc.hi,
            step=0.005,
            hint="l_cav = 2π r; a ring preset has no cavity: 0.8 R by default",
        )
        app.frf_kind = gui.add_dropdown(
            _FIELD["frf_kind"].label, FRF_KINDS, initial_value="mobility"
        )


def wire(app: PanelHost) -> None:
    """Connect the FRF markers folder's controls."""
    on_input(app, app.block, lambda v: app.set_params(block_length_m=as_number(v)))
    on_input(app, app.cavity, lambda v: app.set_params(cavity_radius_m=as_number(v)))
    on_input(app, app.frf_kind, lambda v: app.set_params(frf_kind=v))
