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

__all__ = [
    "campbell_image",
    "campbell_top_hz",
    "dispersion_image",
    "frf_image",
    "hub_spectrum",
    "hub_spectrum_image",
    "render",
    "text_image",
]

DIRECTION_COLOURS = {"forward": "#d62728", "backward": "#1f77b4", "standing": "#7f7f7f"}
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


def campbell_branch(result, speed_kmh: float, radius: float, frequency_hz: float) -> int:
    """The branch through (``speed_kmh``, ``frequency_hz``): the one whose frequency,
    interpolated linearly to that speed, is nearest."""
    from solver.rolling.speed import kmh_from_omega

    v = kmh_from_omega(np.asarray(result.speeds, dtype=float), radius_m=radius)
    order = np.argsort(v)
    f = result.frequencies_hz[order]
    at = np.array([np.interp(speed_kmh, v[order], f[:, b]) for b in range(f.shape[1])])
    return int(np.nanargmin(np.abs(at - frequency_hz)))


def campbell_top_hz(result, fmax_hz: float | None = None) -> float:
    """Top of a Campbell diagram's frequency axis (Hz): ``fmax_hz`` when set (> 0), else
    1.02 × the lower of the highest branch and 1.25 × the standing tyre's top frequency (the
    low branches matter)."""
    if fmax_hz is not None and fmax_hz > 0:
        return float(fmax_hz)
    f = result.frequencies_hz
    f0 = f[0][np.isfinite(f[0])]
    return float(min(np.nanmax(f), 1.25 * f0.max())) * 1.02 if f0.size else 1.0


def campbell_image(
    result,
    speed_kmh: float,
    radius: float,
    *,
    title: str = "",
    selected_hz: float | None = None,
    fmax_hz: float | None = None,
) -> np.ndarray:
    """Campbell diagram: branch frequency (Hz) over speed (km/h), coloured by travel direction,
    unstable points marked, the current speed as a vertical line. ``radius`` is the effective
    rolling radius R_e (m) of :func:`solver.rolling.speed.rolling_radius_of`: v = 3.6 Ω R_e.

    ``selected_hz`` (the animated mode's frequency at the current speed) highlights its branch
    (:func:`campbell_branch`) and marks the point; ``fmax_hz`` sets the top of the frequency
    axis (default: 1.25 × the standing tyre's top frequency). Every branch ending inside the
    axes is labelled with its order and direction ("2F", "3B", "0S") at the right."""
    from solver.rolling.speed import kmh_from_omega, omega_from_kmh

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
    top = campbell_top_hz(result, fmax_hz)
    ax.set_ylim(0, top)
    if selected_hz is not None:
        b = campbell_branch(result, speed_kmh, radius, selected_hz)
        ax.plot(v, f[:, b], color="#ffd400", lw=5.0, alpha=0.9, zorder=1)
        ax.plot([speed_kmh], [selected_hz], "o", color="k", ms=6, mfc="#ffd400", zorder=5)
    last = np.argmax(v)
    placed: list[float] = []
    for b in sorted(range(f.shape[1]), key=lambda b: f[last, b]):
        y = f[last, b]
        if not (np.isfinite(y) and 0 < y < top) or any(abs(y - q) < 0.028 * top for q in placed):
            continue
        placed.append(y)
        tag = f"{int(result.n[b])}{result.direction[b][0].upper()}"
        ax.annotate(
            tag,
            (v[last], y),
            xytext=(2, 0),
            textcoords="offset points",
            fontsize=6.5,
            va="center",
            color=DIRECTION_COLOURS.get(result.direction[b], "k"),
            annotation_clip=False,
        )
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


FRF_UNITS = {"receptance": "m/N", "mobility": "m/s/N", "accelerance": "m/s²/N"}
_FRF_UNITS = FRF_UNITS


def frf_image(result, markers: dict, *, title: str = "", where: str = "") -> np.ndarray:
    """|H| (log scale) and phase of an FRF with mechanism markers; ``where`` names the drive
    and response points and the direction (default: the point FRF at the contact patch)."""
    import matplotlib

    fig = _figure()
    with matplotlib.rc_context(_STYLE):
        ax, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(2.3, 1.0))
    for a in (ax, ax_p):
        a.grid(True, color="#dddddd", linewidth=0.6)
        for side in ("top", "right"):
            a.spines[side].set_visible(False)
    f = result.frequencies_hz
    h = np.abs(result.frf[0, 0])
    ax.semilogy(f, h, color="#1f3b73", lw=1.2)
    ax_p.plot(f, np.degrees(np.angle(result.frf[0, 0])), color="#1f3b73", lw=1.0)
    ax_p.set_ylim(-190, 190)
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_p.set_ylabel("phase (°)")
    ax.set_xlim(f[0], f[-1])
    ax_p.set_xlabel("frequency (Hz)")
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
    fig.legend(loc="outside lower center", ncols=2, frameon=False, fontsize=7.5)
    ax.set_title(
        (where or f"Point {result.kind}, contact patch (β = −90°, radial)")
        + (f", {title}" if title else ""),
        loc="left",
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
    fig = _figure()
    ax = _ax(fig)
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
