"""The Operating point folder of the controls: speed, load, pressure, damping, number of modes
and the centrifugal prestress, with the notes under speed and load.

:func:`build` adds ``speed``, ``speed_note``, ``load``, ``load_note``, ``pressure``, ``damping``,
``n_modes`` and ``centrifugal_box`` to the host; :func:`wire` connects them;
:func:`sync_model_controls` sets the controls that depend on the model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tyremodal.solver.presets import is_free_ring

from ..state import PARAM_FIELDS
from .base import as_number, on_input
from .reduced import ReducedView

if TYPE_CHECKING:  # pragma: no cover
    from ..engine import FastResult
    from .base import PanelHost

__all__ = ["build", "sync_model_controls", "wire"]

_FIELD = {f.name: f for f in PARAM_FIELDS}


def build(app: PanelHost) -> None:
    """Add the Operating point folder's controls to ``app`` (inside the current GUI container)."""
    gui = app.server.gui
    p = app.params

    def slider(name, step, initial):
        f = _FIELD[name]
        return gui.add_slider(f.label, f.lo, f.hi, step, initial)

    with gui.add_folder("Operating point"):
        app.speed = slider("speed_kmh", 1.0, float(p.speed_kmh))
        app.speed_note = gui.add_markdown("")
        app.load = slider("load_n", 100.0, float(p.load_n))
        app.load_note = gui.add_markdown("")
        app.reduced_view = ReducedView(app)  # reduced-model indicators, exact solve (tori)
        app.pressure = slider("pressure_kpa", 5.0, 200.0)
        app.damping = slider("damping_pct", 0.1, 2.0)
        app.n_modes = slider("n_modes", 2, int(p.n_modes))
        app.centrifugal_box = gui.add_checkbox(
            _FIELD["centrifugal"].label,
            bool(p.centrifugal),
            hint="the hoop stress of a spinning tyre (centrifugal prestress stiffness); "
            "off = the thesis's spin-softening model, which makes the free ring unstable "
            "near 45 km/h",
        )


def wire(app: PanelHost) -> None:
    """Connect the Operating point folder's controls."""
    on_input(app, app.speed, lambda v: app.set_params(speed_kmh=as_number(v)))
    on_input(app, app.load, lambda v: app.set_params(load_n=as_number(v)))
    on_input(app, app.pressure, lambda v: app.set_params(pressure_kpa=as_number(v)))
    on_input(app, app.damping, lambda v: app.set_params(damping_pct=as_number(v)))
    on_input(app, app.n_modes, lambda v: app.set_params(n_modes=v))
    on_input(app, app.centrifugal_box, lambda v: app.set_params(centrifugal=v))


def sync_model_controls(app: PanelHost, fast: FastResult) -> None:
    """Controls that depend on the model (call muted, when the basis changes): the Preset list,
    the pressure control (only for a model inflated by its own preset), the load (disabled for a
    free ring) and the cavity radius."""
    b = fast.bundle
    pr = b.preset
    names = app.catalogue.model_names()
    if list(app.model_dd.options) != names:
        app.model_dd.options = names
    app.model_dd.value = fast.params.model
    # the model's own preset decides: a pressure set to 0 keeps its control
    app.pressure.visible = b.inflatable
    if b.inflatable:
        app.pressure.value = pr.pressure / 1e3
    free_ring = is_free_ring(pr)
    app.load.disabled = free_ring
    app.load.hint = "a free ring cannot carry a road load" if free_ring else None
    if fast.params.cavity_radius_m is None:
        app.cavity.value = round(b.cavity_radius, 4)
