"""The interactive Campbell diagram of the explorer (viser's uPlot chart).

Every tracked branch is a series labelled with its signed harmonic and travel direction
("n = +2 forward", "n = −3 backward", "n = 0 standing"). Hovering focuses the branch nearest the
cursor (uPlot's ``cursor.focus.prox``; the others fade) and the readout under the chart shows the
speed and that branch's label and frequency: a style sheet (CSS only, no script) hides the
legend rows of the faded branches. The animated mode's branch is drawn broad and yellow with a
dot at the current speed, the current speed as a green vertical line; the axes end at the
panel's top speed and frequency.

uPlot through viser takes options only (no functions), so there is no tooltip beside the cursor:
the nearest branch is named in the readout line under the chart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tyremodal.solver.rolling.speed import kmh_from_omega

from ...plots.diagrams import DIRECTION_COLOURS, campbell_branch, campbell_top_hz

__all__ = ["FOCUS_ALPHA", "CampbellChart", "CampbellSeries", "branch_label", "campbell_series"]

FOCUS_ALPHA = 0.2
"""Opacity of the branches away from the cursor (the style sheet keys on it)."""
FOCUS_PROX_PX = 30
"""A branch within this many pixels of the cursor (vertically) takes the focus."""
SELECTED_COLOUR = "#ffd400"
SPEED_COLOUR = "#2ca02c"

_CHART = ".uplot:has(.u-legend tr.u-series:nth-child(5))"
_FADED = f'tr.u-series[style*="opacity: {FOCUS_ALPHA}"]'
_STYLE = (
    "<style>"
    # the Campbell chart: the only uPlot of the explorer with five series or more
    f"{_CHART} .u-legend {_FADED},"
    f"{_CHART} .u-legend:not(:has({_FADED})) tr.u-series:not(:first-child)"
    " { display: none; }"
    f"{_CHART} .u-legend {{ font-size: 0.85rem; min-height: 1.6em; }}"
    "</style>"
)
"""Legend rows of faded branches hidden; no focus: only the speed row."""


def branch_label(n: int, direction: str) -> str:
    """A branch's name: its signed harmonic (+n forward, −n backward, n standing) and travel."""
    n = abs(int(n))
    if direction == "standing" or n == 0:
        return f"n = {n} {direction}"
    sign = "+" if direction == "forward" else "−"
    return f"n = {sign}{n} {direction}"


@dataclass(frozen=True)
class CampbellSeries:
    """What the chart is sent.

    Attributes
    ----------
    data : tuple of ndarray
        x = speed (km/h), then one array per series (Hz; NaN where a series has no point).
    series : tuple of dict
        uPlot series options (labels, colours), in the order of ``data``.
    selected_branch : int
        Index of the animated mode's branch in the Campbell result.
    top_hz, top_kmh : float
        Ends of the frequency and speed axes.
    first_branch : int
        Position in ``series`` of branch 0 (the branches follow in order).
    """

    data: tuple
    series: tuple
    selected_branch: int
    top_hz: float
    top_kmh: float
    first_branch: int = 4


def _marker_series(selected_label: str, speed_kmh: float) -> list[dict]:
    """The x axis and the three marker series before the branches: the animated mode's branch,
    the current speed's line and the animated mode's dot."""
    return [
        {"label": "v (km/h)"},
        {
            "label": f"animated mode's branch ({selected_label}), f (Hz)",
            "stroke": SELECTED_COLOUR,
            "width": 7,
            "points": {"show": False},
        },
        {
            "label": f"current speed {speed_kmh:.0f} km/h",
            "stroke": SPEED_COLOUR,
            "width": 1.5,
            "dash": [6, 4],
            "points": {"show": False},
        },
        {
            "label": f"animated mode ({selected_label}) at {speed_kmh:.0f} km/h, f (Hz)",
            "stroke": "#000000",
            "width": 1.5,
            "points": {"show": True, "size": 11, "fill": SELECTED_COLOUR, "stroke": "#000000"},
        },
    ]


def campbell_series(
    result,
    *,
    speed_kmh: float,
    radius: float,
    selected_hz: float,
    selected_label: str,
    fmax_hz: float | None = None,
) -> CampbellSeries:
    """The chart's data and series from a ``CampbellResult``.

    Parameters
    ----------
    result : tyremodal.solver.rolling.campbell.CampbellResult
    speed_kmh : float
        The current speed (km/h): the vertical line and the animated mode's dot.
    radius : float
        Effective rolling radius R_e (m): v = 3.6 Ω R_e.
    selected_hz : float
        The animated mode's frequency at the current speed (Hz), computed at that speed.
    selected_label : str
        Its name for the readout (:func:`branch_label` of its n and direction).
    fmax_hz : float, optional
        Top of the frequency axis (Hz; None or 0: :func:`campbell_top_hz`).

    Two points are inserted at the current speed (drawing its vertical line); the branches
    have no value there (NaN: uPlot draws through it), only the line and the dot.
    """
    v = kmh_from_omega(np.asarray(result.speeds, dtype=float), radius_m=radius)
    f = np.asarray(result.frequencies_hz, dtype=float)
    top_hz = campbell_top_hz(result, fmax_hz)
    top_kmh = float(v.max())
    at = int(np.searchsorted(v, speed_kmh, side="right"))
    x = np.insert(v, [at, at], [speed_kmh, speed_kmh])
    inserted = np.zeros(x.size, dtype=bool)
    inserted[[at, at + 1]] = True
    nan = np.full(x.size, np.nan)

    def on_grid(values: np.ndarray) -> np.ndarray:
        out = nan.copy()
        out[~inserted] = values
        return out

    sel = campbell_branch(result, speed_kmh, radius, selected_hz)
    line = nan.copy()
    line[at], line[at + 1] = 0.0, top_hz
    dot = nan.copy()
    dot[at] = selected_hz
    data = [x, on_grid(f[:, sel]), line, dot]
    series = _marker_series(selected_label, speed_kmh)
    for b in range(f.shape[1]):
        d = result.direction[b]
        data.append(on_grid(f[:, b]))
        series.append(
            {
                "label": f"{branch_label(int(result.n[b]), d)}, f (Hz)",
                "stroke": DIRECTION_COLOURS.get(d, "#000000"),
                "width": 1.4,
                "points": {"show": False},
            }
        )
    return CampbellSeries(
        data=tuple(data),
        series=tuple(series),
        selected_branch=sel,
        top_hz=top_hz,
        top_kmh=top_kmh,
    )


class CampbellChart:
    """The uPlot chart and its style sheet, built at the current place of the GUI.

    Parameters
    ----------
    gui : viser.GuiApi
    """

    def __init__(self, gui) -> None:
        self.style = gui.add_html(_STYLE)
        self.hint = gui.add_markdown(
            "**Interactive:** point at a branch: its n (+ forward, − backward) and frequency "
            "show under the chart; drag to zoom, double-click to reset."
        )
        x0 = np.array([0.0, 1.0])
        self.plot = gui.add_uplot(
            (x0, np.array([np.nan, np.nan])),
            ({"label": "v (km/h)"}, {"label": "computing…"}),
            title="Campbell diagram",
            scales={"x": {"time": False}, "y": {"range": [0.0, 1.0]}},
            axes=({"label": "speed v (km/h)"}, {"label": "frequency Im λ / 2π (Hz)"}),
            cursor={"focus": {"prox": FOCUS_PROX_PX}},
            focus={"alpha": FOCUS_ALPHA},
            legend={"live": True},
            aspect=1.15,
        )
        self.shown: CampbellSeries | None = None
        self._key: tuple | None = None

    def show(self, result, fast, mode_index: int, *, title: str) -> None:
        """Draw ``result`` for the result on screen ``fast`` with mode ``mode_index`` animated
        (sent only when something changed)."""
        m = fast.modes
        j = min(max(int(mode_index), 0), m.n.size - 1)
        p = fast.params
        key = (id(result), float(p.speed_kmh), j, id(m), float(p.campbell_fmax_hz), title)
        if key == self._key:
            return
        cs = campbell_series(
            result,
            speed_kmh=float(p.speed_kmh),
            radius=fast.bundle.rolling_radius,
            selected_hz=float(m.frequencies_hz[j]),
            selected_label=branch_label(int(m.n[j]), m.direction[j]),
            fmax_hz=p.campbell_fmax_hz or None,
        )
        plot = self.plot
        plot.series = cs.series
        plot.data = cs.data
        plot.scales = {
            "x": {"time": False, "range": [0.0, cs.top_kmh]},
            "y": {"range": [0.0, cs.top_hz]},
        }
        plot.title = f"Campbell diagram — {title}"
        self.shown = cs
        self._key = key
