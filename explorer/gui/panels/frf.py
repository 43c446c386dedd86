"""The FRF tab: point or transfer mobility (or receptance, accelerance) at two angles β, as a
figure and as interactive uPlot charts, with the tread-impact and cavity markers."""

from __future__ import annotations

import numpy as np
import viser

from tyremodal.solver.rolling.mechanisms import SPEED_OF_SOUND, mechanism_frequencies

from ...plots import gui_images as plots
from ..state import PARAM_FIELDS
from .figure import FigurePanel

__all__ = ["FRFPanel"]

_FIELD = {f.name: f for f in PARAM_FIELDS}


class FRFPanel(FigurePanel):
    """The frequency response between a drive and a response angle about the axle."""

    title = "FRF"
    icon = viser.Icon.WAVE_SINE

    def build(self, app):
        super().build(app)
        gui = app.server.gui
        p = app.params
        fd, fr, fx = (_FIELD[k] for k in ("frf_drive_deg", "frf_response_deg", "frf_direction"))
        self.drive = gui.add_slider(fd.label, fd.lo, fd.hi, 5.0, p.frf_drive_deg)
        self.response = gui.add_slider(fr.label, fr.lo, fr.hi, 5.0, p.frf_response_deg)
        self.direction = gui.add_dropdown(fx.label, fx.choices, initial_value=p.frf_direction)
        self.live_note = gui.add_markdown(
            "**Interactive:** hover for values, drag to zoom, double-click to reset."
        )
        x0 = np.array([1.0, 2.0])
        self.magnitude = gui.add_uplot(
            (x0, np.array([1.0, 1.0])),
            ({"label": "f (Hz)"}, {"label": "|H|", "stroke": "#1f3b73", "width": 1.5}),
            scales={"x": {"time": False}, "y": {"distr": 3}},
            aspect=1.9,
        )
        self.phase = gui.add_uplot(
            (x0, np.array([0.0, 0.0])),
            ({"label": "f (Hz)"}, {"label": "phase (°)", "stroke": "#8c4a00", "width": 1.2}),
            scales={"x": {"time": False}, "y": {"range": [-180.0, 180.0]}},
            aspect=3.2,
        )
        app.bind_param(self.drive, "frf_drive_deg")
        app.bind_param(self.response, "frf_response_deg")
        app.bind_param(self.direction, "frf_direction")

    def compute(self, app, fast, check):
        p = fast.params
        res = app.engine.point_frf(
            fast,
            drive_beta=float(np.radians(p.frf_drive_deg)),
            response_beta=float(np.radians(p.frf_response_deg)),
            direction=p.frf_direction,
        )
        markers = mechanism_frequencies(
            fast.speed_ms,
            block_length_m=float(p.block_length_m),
            cavity_radius_m=p.cavity_radius_m or fast.bundle.cavity_radius,
        )
        return res, markers

    def show(self, app, fast, data):
        res, markers = data
        p = fast.params
        title = f"{p.speed_kmh:.0f} km/h"
        kind = "Point" if p.frf_drive_deg == p.frf_response_deg else "Transfer"
        where = (
            f"{kind} {res.kind}, {p.frf_direction}, drive β = {p.frf_drive_deg:.0f}°"
            + (f" → β = {p.frf_response_deg:.0f}°" if kind == "Transfer" else "")
        ).replace("-", "−")

        def draw():
            f = np.asarray(res.frequencies_hz, dtype=float)
            h = res.frf[0, 0]
            unit = plots.FRF_UNITS.get(res.kind, "")
            mag = np.abs(h)
            self.magnitude.data = (f, np.where(mag > 0, mag, np.nan))
            self.magnitude.series = (
                {"label": "f (Hz)"},
                {"label": f"|H| ({unit})", "stroke": "#1f3b73", "width": 1.5},
            )
            self.magnitude.title = where
            self.phase.data = (f, np.degrees(np.angle(h)))
            return plots.frf_image(res, markers, title=title, where=where)

        self.put(res, (tuple(sorted(markers.items())), title, where), draw)
        self.note.content = (
            "β is the angle about the axle, −90° the contact patch. "
            f"Tread impact v/λ = **{markers['tread_impact_hz']:.0f} Hz**, "
            f"cavity resonance c/(2π r) = **{markers['cavity_hz']:.0f} Hz** "
            f"(c = {SPEED_OF_SOUND:.0f} m/s, r = {markers['cavity_radius_m'] * 1e3:.0f} mm)."
        )
