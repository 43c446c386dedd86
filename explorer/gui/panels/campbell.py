"""The Campbell tab: the complex modes' frequencies over speed, with the critical speed."""

from __future__ import annotations

import viser

from tyremodal.solver.presets import is_free_ring
from tyremodal.solver.rolling.speed import kmh_from_omega

from ...plots import gui_images as plots
from ..engine import prestress_text
from ..state import PARAM_FIELDS
from .campbell_plot import CampbellChart
from .figure import FigurePanel

__all__ = ["CampbellPanel"]

_FIELD = {f.name: f for f in PARAM_FIELDS}


class CampbellPanel(FigurePanel):
    """Branches tracked by MAC over 0 .. the top speed; the animated mode's branch highlighted."""

    title = "Campbell"
    icon = viser.Icon.CHART_LINE
    follows_selection = True  # the animated mode's branch is highlighted

    def build(self, app):
        self.chart = CampbellChart(app.server.gui)  # interactive: hover names the branch
        super().build(app)
        self.image.visible = False  # the static figure goes to the export (.zip) only
        gui = app.server.gui
        fs, ff = _FIELD["max_speed_kmh"], _FIELD["campbell_fmax_hz"]
        p = app.params
        self.top_speed = gui.add_slider(fs.label, fs.lo, fs.hi, 10.0, p.max_speed_kmh)
        self.top_freq = gui.add_number(
            ff.label,
            p.campbell_fmax_hz,
            min=ff.lo,
            max=ff.hi,
            step=1.0,
            hint="e.g. 30 Hz for the free ring's n = 2 pair; 0: 1.25 × the top standing mode",
        )
        app.bind_param(self.top_speed, "max_speed_kmh")
        app.bind_param(self.top_freq, "campbell_fmax_hz")

    def compute(self, app, fast, check):
        return app.engine.campbell(fast, check)

    def show(self, app, fast, data):
        m = fast.modes
        selected = float(m.frequencies_hz[min(app.view.mode_index, m.n.size - 1)])
        self.put(
            data,
            (fast.params.speed_kmh, selected, fast.params.campbell_fmax_hz),
            lambda: plots.campbell_image(
                data,
                fast.params.speed_kmh,
                fast.bundle.rolling_radius,
                title=fast.bundle.preset.name,
                selected_hz=selected,
                fmax_hz=fast.params.campbell_fmax_hz or None,
            ),
        )
        self.chart.show(data, fast, app.view.mode_index, title=fast.bundle.preset.name)
        crit = data.critical_speed
        self.note.content = (
            "Branches tracked by MAC over 0–"
            f"{fast.params.max_speed_kmh:.0f} km/h: red forward, blue backward, grey "
            "standing; green dashed line: current speed; yellow branch and dot: "
            "the animated mode. "
            + (
                f"**⚠ unstable from "
                f"{kmh_from_omega(crit, radius_m=fast.bundle.rolling_radius):.0f} km/h.**"
                if crit is not None
                else "Stable over the whole range."
            )
            + " "
            + prestress_note(fast, data)
        )


def prestress_note(fast, data) -> str:
    """Which prestress model the sweep used, and why the free ring keeps the linear one."""
    if not fast.params.centrifugal:
        return "No centrifugal prestress (the thesis's model)."
    if is_free_ring(fast.bundle.preset):
        return (
            "Prestress: the linear Ω²K_σ model at every speed, by design for the free ring: its "
            "backward n = 2 wave passes standstill, where 0.5 % of a near-zero frequency would "
            "need a consistent state every few rad/s, and the linear model reproduces thin-ring "
            "theory there (Bryan's factor)."
        )
    states = sorted({m for m in data.prestress if m.startswith("spinning state")})
    if states:
        return (
            f"Prestress: consistent, from {len(states) + 1} spinning states (each speed served by "
            "the nearest state at or below it, within 0.5 %)."
        )
    return prestress_text(fast).removeprefix("Prestress: ").join(("Prestress of the sweep: ", "."))
