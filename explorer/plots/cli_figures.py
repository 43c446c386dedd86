"""Matplotlib figures of rolling-tyre results for the command line: Campbell diagram, FRF,
dispersion map.

Each function takes solver results (:class:`solver.rolling.campbell.CampbellResult`,
:class:`solver.rolling.frf.FRFResult`, :class:`solver.rolling.frf.DispersionResult`) and returns a
``matplotlib.figure.Figure`` on an Agg canvas (no pyplot, no display needed); save it with
``fig.savefig("file.png")``. matplotlib is imported inside the functions, so importing this module
is free. The Kim–Bolton lines f_s ± nΩ/2π (pure transport of the standing tyre's frequencies) are
drawn as thin dashed references, never as the model (docs/design.md).
"""

from __future__ import annotations

import numpy as np

from solver.rolling.speed import kmh_from_omega, omega_from_kmh

__all__ = ["campbell_figure", "dispersion_figure", "frf_figure"]

DIRECTION_STYLE = {
    "forward": {"color": "#1f77b4", "code": "F"},
    "backward": {"color": "#ff7f0e", "code": "B"},
    "standing": {"color": "#555555", "code": "S"},
}
UNSTABLE_COLOUR = "#d62728"
REFERENCE_COLOUR = "#8c8c8c"

_UNITS = {
    "receptance": "m/N",
    "mobility": "m/s/N",
    "accelerance": "m/s²/N",
    "hub force": "N/N",
}


def _new_figure(size: tuple[float, float], dpi: int = 120):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _style(ax) -> None:
    ax.grid(True, color="#e3e3e3", linewidth=0.6)
    ax.set_axisbelow(True)


def _distinct_standing(n: np.ndarray, f: np.ndarray) -> list[tuple[int, float]]:
    """(n, f_s) pairs with degenerate pairs (cos/sin of one n) merged."""
    out: list[tuple[int, float]] = []
    for k, fs in sorted(zip(np.asarray(n).tolist(), np.asarray(f).tolist(), strict=True)):
        if out and out[-1][0] == k and abs(out[-1][1] - fs) <= 1e-6 * max(abs(fs), 1.0):
            continue
        out.append((int(k), float(fs)))
    return out


def _spread_labels(ys: np.ndarray, gap: float, limit: float) -> list[tuple[int, float]]:
    """Label positions for values ``ys``: in order, at least ``gap`` apart, each moved by at most
    ``limit`` (labels that would move more are left out). Returns (index, y) pairs."""
    placed: list[tuple[int, float]] = []
    last = -np.inf
    for i in np.argsort(ys, kind="stable"):
        y = max(float(ys[i]), last + gap)
        if y - ys[i] > limit:
            continue
        placed.append((int(i), y))
        last = y
    return placed


def campbell_figure(
    result,
    *,
    kim_bolton: bool = True,
    standing=None,
    radius: float | None = None,
    title: str | None = None,
    fmax: float | None = None,
):
    """Campbell diagram: frequency Im λ / 2π of every tracked branch over the speed Ω.

    Parameters
    ----------
    result : CampbellResult
    kim_bolton : bool
        Draw the reference lines |f_s ± nΩ/2π| (thin, dashed) of the standing tyre.
    standing : (n, f_s) arrays, optional
        Wave numbers and standing-tyre frequencies (Hz) for the reference lines, e.g.
        ``(basis.n, basis.frequencies_hz)``. Default: the branches' values at Ω = 0 when the
        speed grid contains 0 (otherwise no reference lines).
    radius : float, optional
        Effective rolling radius R_e (m, :func:`solver.rolling.speed.rolling_radius_of`); adds a top
        axis with the vehicle speed v = 3.6 Ω R_e (km/h).
    title : str, optional
    fmax : float, optional
        Upper frequency limit (Hz); default the largest branch frequency.

    Branches are coloured by travel direction (forward / backward / standing) and labelled
    "n F" / "n B" / "n S" at the right; points where a branch is unstable (Re λ > 0) are red.
    """
    fig = _new_figure((8.6, 6.0))
    ax = fig.add_subplot()
    _style(ax)
    w = np.asarray(result.speeds, dtype=float)
    f = result.frequencies_hz
    order = np.argsort(w, kind="stable")
    ws, fsorted = w[order], f[order]
    top = float(fmax) if fmax is not None else float(np.nanmax(f)) * 1.04
    top = top if top > 0 else 1.0

    if kim_bolton:
        pairs = None
        if standing is not None:
            pairs = _distinct_standing(*standing)
        elif np.any(w == 0.0):
            i0 = int(np.flatnonzero(w == 0.0)[0])
            pairs = _distinct_standing(result.n, f[i0])
        if pairs:
            grid = np.linspace(ws.min(), ws.max(), 200) if ws.size > 1 else ws
            for k, fs in pairs:
                if fs > top:
                    continue
                for sign in (1.0,) if k == 0 else (1.0, -1.0):
                    line = np.abs(fs + sign * k * grid / (2 * np.pi))
                    ax.plot(grid, line, ls=(0, (4, 3)), lw=0.6, color=REFERENCE_COLOUR, zorder=1)

    style_of = [DIRECTION_STYLE.get(d, DIRECTION_STYLE["standing"]) for d in result.direction]
    marker = "o" if ws.size <= 40 else None
    for b in range(f.shape[1]):
        ax.plot(
            ws, fsorted[:, b], color=style_of[b]["color"], lw=1.2, marker=marker, ms=2.5, zorder=2
        )
    unstable = ~np.asarray(result.stable)[order]
    if unstable.any():
        i, b = np.nonzero(unstable)
        ax.plot(ws[i], fsorted[i, b], "o", color=UNSTABLE_COLOUR, ms=4.5, zorder=3)
    crit = result.critical_speed
    if crit is not None:
        ax.axvline(crit, color=UNSTABLE_COLOUR, lw=0.9, ls=":", zorder=1)

    if ws.size > 1:
        ax.set_xlim(ws[0], ws[-1])
    else:
        ax.set_xlim(ws[0] - 1, ws[0] + 1)
    ax.set_ylim(0, top)
    ax.set_xlabel("spin speed Ω (rad/s)")
    ax.set_ylabel("frequency Im λ / 2π (Hz)")

    # branch labels in the right margin, at each branch's last value, spread to stay readable
    last = fsorted[-1]
    inside = np.flatnonzero(np.isfinite(last) & (last <= top))
    gap = 0.021 * top
    trans = ax.get_yaxis_transform()
    for j, y in _spread_labels(last[inside], gap, 2.5 * gap):
        b = int(inside[j])
        if y > top:
            break
        ax.text(
            1.008,
            y,
            f"{int(result.n[b])}{style_of[b]['code']}",
            transform=trans,
            fontsize=6.5,
            va="center",
            ha="left",
            color=style_of[b]["color"],
            clip_on=False,
        )

    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=s["color"], lw=1.5, label=f"{name} ({s['code']})")
        for name, s in DIRECTION_STYLE.items()
        if name in result.direction
    ]
    if kim_bolton:
        handles.append(
            Line2D(
                [],
                [],
                color=REFERENCE_COLOUR,
                lw=0.8,
                ls=(0, (4, 3)),
                label="Kim–Bolton |f_s ± nΩ/2π| (pure transport)",
            )
        )
    if unstable.any():
        handles.append(
            Line2D([], [], color=UNSTABLE_COLOUR, marker="o", ls="", label="unstable (Re λ > 0)")
        )
    ax.legend(handles=handles, loc="upper left", fontsize=7.5, framealpha=0.9)
    head = "Campbell diagram" + (f" — {title}" if title else "")
    if crit is not None:
        head += f"\nunstable from Ω = {crit:.4g} rad/s"
        if radius:
            head += f" ({kmh_from_omega(crit, radius_m=radius):.4g} km/h)"
    ax.set_title(head, loc="left", fontsize=10)
    if radius:
        sec = ax.secondary_xaxis(
            "top",
            functions=(
                lambda x: kmh_from_omega(x, radius_m=radius),
                lambda v: omega_from_kmh(v, radius_m=radius),
            ),
        )
        sec.set_xlabel("vehicle speed v = 3.6 Ω R_e (km/h)", fontsize=8)
    return fig


def frf_figure(result, *, labels: list[str] | None = None, title: str | None = None):
    """Magnitude (log scale) and phase of FRFs over frequency.

    Parameters
    ----------
    result : FRFResult
        Every (output, input) pair is drawn.
    labels : list of str, optional
        One label per output (e.g. ["F_x", "F_y"] for a hub FRF).
    title : str, optional
    """
    fig = _new_figure((8.0, 5.6))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    for a in (ax_m, ax_p):
        _style(a)
    f = result.frequencies_hz
    h = result.frf
    nout, nin = h.shape[:2]
    for o in range(nout):
        for i in range(nin):
            name = labels[o] if labels is not None else (f"out {o}" if nout > 1 else "")
            if nin > 1:
                name = f"{name} / in {i}".strip(" /")
            mag = np.abs(h[o, i])
            line = ax_m.semilogy(f, np.where(mag > 0, mag, np.nan), lw=1.1, label=name or None)[0]
            ax_p.plot(f, np.degrees(np.angle(h[o, i])), lw=0.9, color=line.get_color())
    ax_m.set_ylabel(f"|H| ({_UNITS.get(result.kind, '')})")
    ax_p.set_ylabel("phase (°)")
    ax_p.set_ylim(-190, 190)
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_p.set_xlabel("frequency (Hz)")
    ax_p.set_xlim(f[0], f[-1])
    if nout * nin > 1 or labels is not None:
        ax_m.legend(loc="best", fontsize=8)
    head = f"FRF ({result.kind}) at Ω = {result.speed:.4g} rad/s"
    ax_m.set_title(head + (f" — {title}" if title else ""), loc="left", fontsize=10)
    return fig


def _kim_bolton_families(lines: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Reference curves over the orders: the j-th lowest distinct f_s + nΩ/2π at every n.

    ``lines`` is DispersionResult.kim_bolton (one row per basis mode, finite only at ±n of that
    mode); returns (nfamilies, nk) with NaN where a family has no mode."""
    cols = []
    for j in range(n.size):
        v = np.sort(lines[np.isfinite(lines[:, j]), j])
        if v.size:
            keep = np.concatenate([[True], np.diff(v) > 1e-6 * np.maximum(np.abs(v[1:]), 1.0)])
            v = v[keep]
        cols.append(v)
    depth = max((c.size for c in cols), default=0)
    fam = np.full((depth, n.size), np.nan)
    for j, c in enumerate(cols):
        fam[: c.size, j] = c
    return fam


def dispersion_figure(result, modes=None, *, title: str | None = None, floor_db: float = 60.0):
    """Dispersion map: |Ĥ(n, f)| in dB over wavenumber k = n/a and frequency.

    Parameters
    ----------
    result : DispersionResult
    modes : ComplexModes, optional
        Eigenvalues of the rotating model at the same speed (``rot.modes()``), marked at
        (+n/a, f) for forward waves, (−n/a, f) for backward ones and both for standing ones.
    title : str, optional
    floor_db : float
        Dynamic range of the colour scale below the peak (dB).

    The Kim–Bolton reference f_s + nΩ/2π (DispersionResult.kim_bolton) is drawn as dashed
    curves through the orders.
    """
    fig = _new_figure((8.6, 6.0))
    ax = fig.add_subplot()
    n = np.asarray(result.n)
    k = np.asarray(result.wavenumber)
    f = result.frequencies_hz
    mag = np.asarray(result.magnitude)
    peak = float(np.nanmax(mag)) if mag.size else 1.0
    peak = peak if peak > 0 else 1.0
    db = 20 * np.log10(np.maximum(mag / peak, 10 ** (-floor_db / 20)))
    im = ax.pcolormesh(
        k, f, db.T, shading="nearest", cmap="viridis", vmin=-floor_db, vmax=0.0, rasterized=True
    )
    cb = fig.colorbar(im, ax=ax, pad=0.01)
    cb.set_label(f"|Ĥ(n, f)| (dB re {peak:.3g} m/N)")
    nz = n != 0
    radius = float(np.median(n[nz] / k[nz])) if nz.any() else 1.0

    fam = _kim_bolton_families(np.asarray(result.kim_bolton), n)
    for j in range(fam.shape[0]):
        ax.plot(
            k,
            fam[j],
            ls=(0, (5, 3)),
            lw=1.0,
            color="white",
            label="Kim–Bolton (pure transport)" if j == 0 else None,
            zorder=3,
        )

    if modes is not None:
        mk, mf = [], []
        for nn, d, fz in zip(modes.n, modes.direction, modes.frequencies_hz, strict=True):
            if not (f[0] <= fz <= f[-1]):
                continue
            signs = {"forward": (1,), "backward": (-1,)}.get(d, (1, -1) if nn else (1,))
            for s in signs:
                mk.append(s * nn / radius)
                mf.append(fz)
        if mk:
            ax.plot(
                mk,
                mf,
                "o",
                mfc="none",
                mec="#ff3b30",
                mew=1.1,
                ms=5.5,
                zorder=4,
                label="rotating eigenvalues (+n forward, −n backward)",
            )
    ax.set_xlim(k[0], k[-1])
    ax.set_ylim(f[0], f[-1])
    ax.set_xlabel("wavenumber k = n / a (rad/m);  + : travelling with the rotation")
    ax.set_ylabel("frequency (Hz)")
    sec = ax.secondary_xaxis("top", functions=(lambda x: x * radius, lambda m: m / radius))
    sec.set_xlabel("circumferential order n", fontsize=8)
    leg = ax.legend(loc="lower right", fontsize=7.5, framealpha=0.85)
    leg.get_frame().set_facecolor("#333333")
    for t in leg.get_texts():
        t.set_color("white")
    head = f"Dispersion map of the tread (radial) at Ω = {result.speed:.4g} rad/s"
    ax.set_title(head + (f"\n{title}" if title else ""), loc="left", fontsize=10)
    return fig
