"""The explorer's plots as images: the diagrams of :mod:`tyremodal.explorer.plots.diagrams` (the
same as the command line's ``--plot`` figures) rendered to RGB ``uint8`` arrays at the results
panel's size and style, for ``viser``'s ``add_image``; plus the transient panel's hub-force
spectrum. Nothing here computes physics.
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .diagrams import (
    DIRECTION_COLOURS,
    campbell_branch,
    plot_campbell,
    plot_dispersion,
    plot_frf,
    render,
)

__all__ = [
    "DIRECTION_COLOURS",
    "campbell_branch",
    "campbell_image",
    "dispersion_image",
    "frf_image",
    "hub_spectrum",
    "hub_spectrum_image",
    "render",
    "text_image",
]

FIGSIZE = (5.6, 3.9)
DPI = 170
"""952 × 663 px: sharp at the results panel's 600 px on a high-density screen."""

_STYLE = {
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
}


def _figure() -> Figure:
    with matplotlib.rc_context(_STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _image(draw, *, rows: int = 1, **subplots) -> np.ndarray:
    """RGB array of a panel-sized figure with ``rows`` axes drawn by ``draw(axes)``."""
    with matplotlib.rc_context(_STYLE):
        fig = _figure()
        axes = fig.subplots(rows, 1, squeeze=False, **subplots)[:, 0]
        draw(list(axes))
        return render(fig)


def text_image(text: str) -> np.ndarray:
    """A placeholder image with a line of text (plots not computed yet, or failed)."""
    fig = _figure()
    fig.text(0.5, 0.5, text, ha="center", va="center", color="#555555", wrap=True)
    return render(fig)


def campbell_image(
    result,
    speed_kmh: float,
    radius: float,
    *,
    title: str = "",
    selected_hz: float | None = None,
    fmax_hz: float | None = None,
) -> np.ndarray:
    """Campbell diagram over speed (km/h) (:func:`tyremodal.explorer.plots.diagrams.plot_campbell`),
    the current speed as a vertical line. ``radius`` is the effective rolling radius R_e (m) of
    :func:`tyremodal.solver.rolling.speed.rolling_radius_of`: v = 3.6 Ω R_e.

    ``selected_hz`` (the animated mode's frequency at the current speed) highlights its branch
    (:func:`campbell_branch`) and marks the point; ``fmax_hz`` sets the top of the frequency
    axis (default: 1.25 × the standing tyre's top frequency)."""
    return _image(
        lambda axes: plot_campbell(
            result,
            axes[0],
            speed_axis="km/h",
            radius=radius,
            current_kmh=speed_kmh,
            selected_hz=selected_hz,
            fmax=fmax_hz,
            title=title or None,
        )
    )


FRF_UNITS = {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s²/N"}


def frf_image(result, markers: dict, *, title: str = "", where: str = "") -> np.ndarray:
    """|H| (log scale) and phase of an FRF with mechanism markers; ``where`` names the drive
    and response points and the direction (default: the point FRF at the contact patch)."""
    head = (where or f"Point {result.kind}, contact patch (β = −90°, radial)") + (
        f", {title}" if title else ""
    )
    return _image(
        lambda axes: plot_frf(result, axes[0], phase_ax=axes[1], markers=markers, title=head),
        rows=2,
        sharex=True,
        height_ratios=(2.3, 1.0),
    )


def dispersion_image(result, *, title: str = "") -> np.ndarray:
    """|Ĥ(n, f)| (dB) over signed order n and frequency, with the Kim–Bolton reference
    (:func:`tyremodal.explorer.plots.diagrams.plot_dispersion`)."""
    return _image(
        lambda axes: plot_dispersion(
            result, axes[0], x="order", title="drive at β = −90°" + (f", {title}" if title else "")
        )
    )


def hub_spectrum(time_s: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of a force history (Hann window, mean removed).

    |F(f_k)| = 2 |Σ_j w_j (F_j − F̄) e^{−2πi k j / N}| / Σ_j w_j, at f_k = k / (N Δt) (Hz, N).
    """
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(force, dtype=float)
    if t.size < 4:
        raise ValueError("a spectrum needs at least 4 samples")
    w = np.hanning(t.size)
    spec = 2.0 * np.abs(np.fft.rfft((y - y.mean()) * w)) / w.sum()
    return np.fft.rfftfreq(t.size, d=float(t[1] - t[0])), spec


def spectrum_peaks(freq: np.ndarray, amp: np.ndarray, count: int = 4) -> list[int]:
    """Indices of the ``count`` largest local maxima of a spectrum (f > 0), largest first."""
    inner = np.flatnonzero((amp[1:-1] > amp[:-2]) & (amp[1:-1] >= amp[2:])) + 1
    inner = inner[freq[inner] > 0]
    return [int(i) for i in inner[np.argsort(amp[inner])[::-1][:count]]]


def hub_spectrum_image(
    freq: np.ndarray, amp: np.ndarray, peaks: list[tuple[float, str]], *, fmax: float
) -> np.ndarray:
    """The hub force's spectrum with its peaks labelled by the nearest complex mode."""
    with matplotlib.rc_context(_STYLE):
        fig = _figure()
        ax = fig.add_subplot()
    ax.grid(True, color="#dddddd", linewidth=0.6)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    keep = freq <= fmax
    ax.semilogy(freq[keep], np.maximum(amp[keep], 1e-12), color="#2b7a3d", lw=1.1)
    for f_peak, label in peaks:
        ax.axvline(f_peak, color="#888888", lw=0.8, ls=":")
        ax.annotate(
            label,
            (f_peak, float(np.interp(f_peak, freq, amp))),
            xytext=(3, 4),
            textcoords="offset points",
            fontsize=7,
        )
    ax.set_xlim(0, fmax)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|F_y| (N)")
    ax.set_title("Hub force F_y spectrum (Hann window): the modes the road excites", loc="left")
    return render(fig)
