"""The explorer's plots as images (matplotlib, Agg canvas, no pyplot): Campbell diagram, point
FRF with mechanism markers, dispersion map with the Kim–Bolton reference lines.

Each function takes solver results (``CampbellResult``, ``FRFResult``, ``DispersionResult``) and
returns an RGB ``uint8`` array for ``viser``'s ``add_image``; nothing here computes physics.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

__all__ = ["campbell_image", "dispersion_image", "frf_image", "render", "text_image"]

DIRECTION_COLOURS = {"forward": "#d62728", "backward": "#1f77b4", "standing": "#7f7f7f"}
FIGSIZE = (5.6, 3.9)
DPI = 120

_STYLE = {
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
}


def _figure() -> Figure:
    import matplotlib

    with matplotlib.rc_context(_STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def render(fig: Figure) -> np.ndarray:
    """RGB array of a figure."""
    canvas = fig.canvas
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def _ax(fig):
    import matplotlib

    with matplotlib.rc_context(_STYLE):
        ax = fig.add_subplot()
    ax.grid(True, color="#dddddd", linewidth=0.6)
    for s in ("top", "right"):
        ax.spines[s].set_visible(False)
    return ax


def text_image(text: str) -> np.ndarray:
    """A placeholder image with a line of text (plots not computed yet, or failed)."""
    fig = _figure()
    fig.text(0.5, 0.5, text, ha="center", va="center", color="#555555", wrap=True)
    return render(fig)


def campbell_image(result, speed_kmh: float, radius: float, *, title: str = "") -> np.ndarray:
    """Campbell diagram: branch frequency (Hz) over speed (km/h), coloured by travel direction,
    unstable points marked, the current speed as a vertical line. ``radius`` is the effective
    rolling radius R_e (m) of :func:`solver.speed.rolling_radius_of`: v = 3.6 Ω R_e."""
    from solver.speed import kmh_from_omega, omega_from_kmh

    fig = _figure()
    ax = _ax(fig)
    v = kmh_from_omega(np.asarray(result.speeds, dtype=float), radius_m=radius)
    f = result.frequencies_hz
    for b in range(f.shape[1]):
        ax.plot(v, f[:, b], color=DIRECTION_COLOURS.get(result.direction[b], "k"), lw=1.1)
    unstable = ~result.stable
    if unstable.any():
        i, b = np.nonzero(unstable)
        ax.plot(v[i], f[i, b], "x", color="k", ms=4, label="unstable")
    ax.axvline(speed_kmh, color="#2ca02c", lw=1.4, ls="--")
    # the low branches matter: show up to 1.25 × the standing tyre's top frequency
    f0 = f[0][np.isfinite(f[0])]
    top = float(min(np.nanmax(f), 1.25 * f0.max())) * 1.02 if f0.size else 1.0
    ax.set_ylim(0, top)
    ax.set_xlim(v[0], v[-1])
    ax.text(speed_kmh, top * 0.985, f" {speed_kmh:.0f} km/h", color="#2ca02c", va="top", fontsize=8)
    ax.set_xlabel("speed v (km/h)")
    ax.set_ylabel("frequency Im λ / 2π (Hz)")
    handles = [Line2D([], [], color=c, lw=1.5, label=k) for k, c in DIRECTION_COLOURS.items()]
    if unstable.any():
        handles.append(Line2D([], [], color="k", marker="x", ls="", label="unstable"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
    crit = result.critical_speed
    head = "Campbell diagram" + (f" — {title}" if title else "")
    if crit is not None:
        head += f"; unstable from {kmh_from_omega(crit, radius_m=radius):.0f} km/h"
    ax.set_title(head, loc="left")
    sec = ax.secondary_xaxis(
        "top",
        functions=(
            lambda x: omega_from_kmh(x, radius_m=radius),
            lambda w: kmh_from_omega(w, radius_m=radius),
        ),
    )
    sec.set_xlabel("Ω (rad/s)", fontsize=8)
    return render(fig)


_FRF_UNITS = {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s²/N"}


def frf_image(result, markers: dict, *, title: str = "") -> np.ndarray:
    """|H| (log scale) of the point FRF at the contact patch with mechanism markers."""
    fig = _figure()
    ax = _ax(fig)
    f = result.frequencies_hz
    h = np.abs(result.frf[0, 0])
    ax.semilogy(f, h, color="#1f3b73", lw=1.2)
    ax.set_xlim(f[0], f[-1])
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"|H| ({_FRF_UNITS.get(result.kind, '')})")
    notes = []
    for key, colour, name in (
        (
            "tread_impact_hz",
            "#d62728",
            f"tread impact v/λ (λ = {markers['block_length_m'] * 1e3:.0f} mm)",
        ),
        ("cavity_hz", "#9467bd", f"cavity c/l (r = {markers['cavity_radius_m'] * 1e3:.0f} mm)"),
    ):
        fm = markers[key]
        label = f"{name}: {fm:.0f} Hz"
        if f[0] <= fm <= f[-1]:
            ax.axvline(fm, color=colour, lw=1.3, ls="--", label=label)
        else:
            notes.append(label + " (off scale)")
            ax.plot([], [], color=colour, ls=":", label=label + " (off scale)")
    ax.legend(loc="lower right", framealpha=0.85)
    ax.set_title(
        f"Point {result.kind}, contact patch (β = −90°, radial)" + (f", {title}" if title else ""),
        loc="left",
    )
    stab = getattr(result, "stability", None)
    if stab is not None and not stab.stable:  # a formal response: say so on the picture
        ax.text(
            0.5,
            0.5,
            f"UNSTABLE at this speed (Re λ = {stab.growth_rate:.3g} 1/s):\n"
            "no steady response exists; shown for reference only",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="#b00020",
            fontsize=11,
            bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "#b00020"},
        )
    return render(fig)


def dispersion_image(result, *, title: str = "") -> np.ndarray:
    """|Ĥ(n, f)| (dB) over signed order n and frequency, Kim–Bolton points f_s + nΩ/2π."""
    fig = _figure()
    ax = fig.add_subplot()
    f = result.frequencies_hz
    n = result.n
    mag = result.magnitude
    peak = float(mag.max()) or 1.0
    db = 20 * np.log10(np.maximum(mag / peak, 1e-6))
    im = ax.pcolormesh(n, f, db.T, shading="nearest", cmap="magma", vmin=-60.0, vmax=0.0)
    kb = result.kim_bolton
    ok = np.isfinite(kb)
    if ok.any():
        nn = np.broadcast_to(n, kb.shape)[ok]
        ax.plot(
            nn,
            kb[ok],
            "o",
            mfc="none",
            mec="#7fffd4",
            ms=4.5,
            mew=1.0,
            label="Kim–Bolton f_s + nΩ/2π (reference)",
        )
        ax.legend(loc="upper center", framealpha=0.85, fontsize=7.5)
    ax.set_ylim(f[0], f[-1])
    ax.set_xlabel("circumferential order n  (+: travelling with the rotation)")
    ax.set_ylabel("frequency (Hz)")
    cb = fig.colorbar(im, ax=ax, pad=0.01)
    cb.set_label(f"|Ĥ| (dB re {peak:.2g} m/N)")
    ax.set_title(
        "Dispersion map, tread radial (drive at β = −90°)" + (f", {title}" if title else ""),
        loc="left",
    )
    return render(fig)
