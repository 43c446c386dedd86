"""The diagrams of the solver's results, drawn once for every front end: Campbell diagram, FRF,
dispersion map, complex-mode chart, transient time series.

Each ``plot_*`` function takes a result object and an optional matplotlib ``Axes`` (a new figure
on an Agg canvas when None: no pyplot, no display) and returns the axes it drew on. The command
line saves these figures (``--plot``); the GUI renders the same figures to RGB arrays at its
panel's size (:mod:`tyremodal.explorer.plots.gui_images`). matplotlib is imported only by the
functions that draw.

One colour convention everywhere (docs/design.md, "Conventions"): waves travelling **forward**
(with the rotation, +n) are :data:`FORWARD_COLOUR` (red), **backward** (−n) are
:data:`BACKWARD_COLOUR` (blue), standing waves grey; unstable points are black crosses. The
Kim–Bolton lines f_s ± nΩ/2π (pure transport of the standing tyre's frequencies) are thin dashed
references, never the model.
"""

from __future__ import annotations

import numpy as np

from tyremodal.solver.rolling.speed import kmh_from_omega, omega_from_kmh

__all__ = [
    "BACKWARD_COLOUR",
    "DIRECTION_CODES",
    "DIRECTION_COLOURS",
    "FORWARD_COLOUR",
    "REFERENCE_COLOUR",
    "UNSTABLE_COLOUR",
    "campbell_branch",
    "campbell_top_hz",
    "new_figure",
    "plot_campbell",
    "plot_dispersion",
    "plot_frf",
    "plot_modes",
    "plot_transient",
    "render",
]

FORWARD_COLOUR = "#d62728"
"""Waves travelling with the rotation (+n), in every diagram."""
BACKWARD_COLOUR = "#1f77b4"
"""Waves travelling against the rotation (−n), in every diagram."""
STANDING_COLOUR = "#7f7f7f"
DIRECTION_COLOURS = {
    "forward": FORWARD_COLOUR,
    "backward": BACKWARD_COLOUR,
    "standing": STANDING_COLOUR,
}
DIRECTION_CODES = {"forward": "F", "backward": "B", "standing": "S"}
UNSTABLE_COLOUR = "#000000"
"""Unstable points (Re λ > 0): black crosses."""
REFERENCE_COLOUR = "#8c8c8c"
SPEED_COLOUR = "#2ca02c"
SELECTED_COLOUR = "#ffd400"
FRF_COLOUR = "#1f3b73"
MARKER_COLOURS = {"tread_impact_hz": "#9467bd", "cavity_hz": "#8c564b"}

CAMPBELL_SIZE = (8.6, 6.0)
FRF_SIZE = (8.0, 5.6)
DISPERSION_SIZE = (8.6, 6.0)
MODES_SIZE = (7.0, 5.0)
TRANSIENT_SIZE = (8.0, 6.4)
"""Default figure sizes (inches) when a ``plot_*`` function makes its own figure."""


def new_figure(size: tuple[float, float], dpi: int = 120):
    """A ``matplotlib.figure.Figure`` on an Agg canvas (constrained layout)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def render(fig) -> np.ndarray:
    """RGB ``uint8`` array (height, width, 3) of a figure."""
    canvas = fig.canvas
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def _style(ax) -> None:
    ax.grid(True, color="#e0e0e0", linewidth=0.6)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _axes(ax, size):
    if ax is None:
        ax = new_figure(size).add_subplot()
    _style(ax)
    return ax


def _colour(direction: str) -> str:
    return DIRECTION_COLOURS.get(direction, STANDING_COLOUR)


def _tag(n, direction: str) -> str:
    return f"{int(n)}{DIRECTION_CODES.get(direction, 'S')}"


# --------------------------------------------------------------------------- Campbell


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


def campbell_branch(result, speed_kmh: float, radius: float, frequency_hz: float) -> int:
    """The branch through (``speed_kmh``, ``frequency_hz``): the one whose frequency,
    interpolated linearly to that speed, is nearest."""
    v = kmh_from_omega(np.asarray(result.speeds, dtype=float), radius_m=radius)
    order = np.argsort(v)
    f = result.frequencies_hz[order]
    at = np.array([np.interp(speed_kmh, v[order], f[:, b]) for b in range(f.shape[1])])
    return int(np.nanargmin(np.abs(at - frequency_hz)))


def _campbell_top(f: np.ndarray, fmax: float | None, tight: bool) -> float:
    if fmax is not None and fmax > 0:
        return float(fmax)
    f0 = f[0][np.isfinite(f[0])]
    if tight and f0.size:  # the low branches matter: up to 1.25 × the standing top
        top = float(min(np.nanmax(f), 1.25 * f0.max())) * 1.02
    else:
        top = float(np.nanmax(f)) * 1.04
    return top if top > 0 else 1.0


def campbell_top_hz(result, fmax_hz: float | None = None) -> float:
    """Top of the GUI's Campbell frequency axis (Hz): ``fmax_hz`` when set (> 0), else
    1.02 × the lower of the highest branch and 1.25 × the standing tyre's top frequency."""
    return _campbell_top(np.asarray(result.frequencies_hz, dtype=float), fmax_hz, True)


def plot_campbell(
    result,
    ax=None,
    *,
    speed_axis: str = "rad/s",
    radius: float | None = None,
    standing=None,
    kim_bolton: bool = True,
    current_kmh: float | None = None,
    selected_hz: float | None = None,
    fmax: float | None = None,
    title: str | None = None,
):
    """Campbell diagram: frequency Im λ / 2π (Hz) of every tracked branch over the speed.

    Parameters
    ----------
    result : CampbellResult
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when None.
    speed_axis : {"rad/s", "km/h"}
        The main speed axis: Ω (rad/s) or v = 3.6 Ω R_e (km/h); the other is the top axis
        when a rolling radius is known.
    radius : float, optional
        Effective rolling radius R_e (m); default ``result.context["rolling_radius_m"]``.
        Required for ``speed_axis="km/h"``.
    standing : (n, f_s) arrays, optional
        Wave numbers and standing-tyre frequencies (Hz) of the Kim–Bolton reference lines;
        default the branches at Ω = 0 when the speed grid has it.
    kim_bolton : bool
        Draw the reference lines |f_s ± nΩ/2π| (thin, dashed, grey).
    current_kmh : float, optional
        The current speed (km/h), drawn as a green vertical line (needs a radius).
    selected_hz : float, optional
        The frequency (Hz) of the selected mode at ``current_kmh``: its branch
        (:func:`campbell_branch`) is highlighted and the point marked.
    fmax : float, optional
        Top of the frequency axis (Hz); default the largest branch frequency (rad/s axis) or
        1.25 × the standing tyre's top frequency (km/h axis).
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    Branches are coloured by travel direction (:data:`DIRECTION_COLOURS`) and labelled
    "n F" / "n B" / "n S" at the right; unstable points are black crosses.
    """
    from matplotlib.lines import Line2D

    ax = _axes(ax, CAMPBELL_SIZE)
    if radius is None:
        radius = result.context.get("rolling_radius_m")
    kmh = speed_axis == "km/h"
    if kmh and not radius:
        raise ValueError("a Campbell diagram over km/h needs the rolling radius (m)")
    w = np.asarray(result.speeds, dtype=float)
    x = kmh_from_omega(w, radius_m=radius) if kmh else w
    f = result.frequencies_hz
    order = np.argsort(x, kind="stable")
    xs, fs_ = x[order], f[order]
    top = _campbell_top(f, fmax, tight=kmh)

    if kim_bolton:
        pairs = None
        if standing is not None:
            pairs = _distinct_standing(*standing)
        elif np.any(w == 0.0):
            pairs = _distinct_standing(result.n, f[int(np.flatnonzero(w == 0.0)[0])])
        if pairs:
            grid = np.linspace(w.min(), w.max(), 200) if w.size > 1 else w
            gx = kmh_from_omega(grid, radius_m=radius) if kmh else grid
            for k, fs in pairs:
                if fs > top:
                    continue
                for sign in (1.0,) if k == 0 else (1.0, -1.0):
                    line = np.abs(fs + sign * k * grid / (2 * np.pi))
                    ax.plot(gx, line, ls=(0, (4, 3)), lw=0.6, color=REFERENCE_COLOUR, zorder=1)

    marker = "o" if xs.size <= 40 else None
    for b in range(f.shape[1]):
        ax.plot(
            xs,
            fs_[:, b],
            color=_colour(result.direction[b]),
            lw=1.2,
            marker=marker,
            ms=2.5,
            zorder=2,
            gid=f"branch {b}",
        )
    unstable = ~np.asarray(result.stable)[order]
    if unstable.any():
        i, b = np.nonzero(unstable)
        ax.plot(xs[i], fs_[i, b], "x", color=UNSTABLE_COLOUR, ms=4.5, zorder=4)
    crit = result.critical_speed
    if crit is not None:
        cx = kmh_from_omega(crit, radius_m=radius) if kmh else crit
        ax.axvline(cx, color=UNSTABLE_COLOUR, lw=0.9, ls=":", zorder=1)
    if current_kmh is not None and radius:
        cx = current_kmh if kmh else omega_from_kmh(current_kmh, radius_m=radius)
        ax.axvline(cx, color=SPEED_COLOUR, lw=1.4, ls="--", zorder=3)
        ax.text(cx, top * 0.985, f" {current_kmh:.0f} km/h", color=SPEED_COLOUR, va="top")
        if selected_hz is not None:
            b = campbell_branch(result, current_kmh, radius, selected_hz)
            ax.plot(xs, fs_[:, b], color=SELECTED_COLOUR, lw=5.0, alpha=0.9, zorder=1)
            ax.plot([cx], [selected_hz], "o", color="k", ms=6, mfc=SELECTED_COLOUR, zorder=5)

    ax.set_xlim(xs[0], xs[-1]) if xs.size > 1 else ax.set_xlim(xs[0] - 1, xs[0] + 1)
    ax.set_ylim(0, top)
    ax.set_xlabel("speed v (km/h)" if kmh else "spin speed Ω (rad/s)")
    ax.set_ylabel("frequency Im λ / 2π (Hz)")

    # branch labels in the right margin, at each branch's last value, spread to stay readable
    last = fs_[-1]
    inside = np.flatnonzero(np.isfinite(last) & (last > 0) & (last <= top))
    gap = 0.021 * top
    trans = ax.get_yaxis_transform()
    for j, y in _spread_labels(last[inside], gap, 2.5 * gap):
        b = int(inside[j])
        if y > top:
            break
        ax.text(
            1.008,
            y,
            _tag(result.n[b], result.direction[b]),
            transform=trans,
            fontsize=6.5,
            va="center",
            ha="left",
            color=_colour(result.direction[b]),
            clip_on=False,
        )

    handles = [
        Line2D([], [], color=c, lw=1.5, label=f"{name} ({DIRECTION_CODES[name]})")
        for name, c in DIRECTION_COLOURS.items()
        if name in result.direction
    ]
    if kim_bolton:
        handles.append(
            Line2D([], [], color=REFERENCE_COLOUR, lw=0.8, ls=(0, (4, 3)), label="Kim–Bolton")
        )
    if unstable.any():
        handles.append(
            Line2D([], [], color=UNSTABLE_COLOUR, marker="x", ls="", label="unstable (Re λ > 0)")
        )
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.9)
    head = "Campbell diagram" + (f" — {title}" if title else "")
    if crit is not None:
        head += f"; unstable from Ω = {crit:.4g} rad/s"
        if radius:
            head += f" ({kmh_from_omega(crit, radius_m=radius):.4g} km/h)"
    ax.set_title(head, loc="left")
    if radius:

        def kmh_of(o):
            return kmh_from_omega(o, radius_m=radius)

        def omega_of(v):
            return omega_from_kmh(v, radius_m=radius)

        to_top = (omega_of, kmh_of) if kmh else (kmh_of, omega_of)
        sec = ax.secondary_xaxis("top", functions=to_top)
        sec.set_xlabel("Ω (rad/s)" if kmh else "vehicle speed v = 3.6 Ω R_e (km/h)", fontsize=8)
    return ax


# --------------------------------------------------------------------------- FRF


def plot_frf(
    result,
    ax=None,
    *,
    phase_ax=None,
    labels: list[str] | None = None,
    markers: dict | None = None,
    title: str | None = None,
):
    """Magnitude (log scale) and phase of FRFs over frequency.

    Parameters
    ----------
    result : FRFResult
        Every (output, input) pair is drawn.
    ax : matplotlib.axes.Axes, optional
        Axes of the magnitude; with ``ax=None`` a new figure with magnitude and phase axes.
    phase_ax : matplotlib.axes.Axes, optional
        Axes of the phase (degrees) when ``ax`` is given; no phase without it.
    labels : list of str, optional
        One label per output (e.g. ["F_x", "F_y"] for a hub FRF); default
        ``result.context["outputs"]`` when there are several.
    markers : dict, optional
        Mechanism frequencies as vertical dashed lines: ``tread_impact_hz`` (with
        ``block_length_m``) and ``cavity_hz`` (with ``cavity_radius_m``); off-scale ones are
        named in the legend.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        The magnitude axes.
    """
    if ax is None:
        fig = new_figure(FRF_SIZE)
        ax, phase_ax = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    for a in (ax, phase_ax):
        if a is not None:
            _style(a)
    f = result.frequencies_hz
    h = result.frf
    nout, nin = h.shape[:2]
    if labels is None and nout > 1:
        labels = list(result.context.get("outputs") or [f"out {o}" for o in range(nout)])
    single = nout * nin == 1
    for o in range(nout):
        for i in range(nin):
            name = labels[o] if labels is not None else ""
            if nin > 1:
                name = f"{name} / in {i}".strip(" /")
            mag = np.abs(h[o, i])
            colour = FRF_COLOUR if single else None
            line = ax.semilogy(
                f, np.where(mag > 0, mag, np.nan), lw=1.1, color=colour, label=name or None
            )[0]
            if phase_ax is not None:
                phase_ax.plot(f, np.degrees(np.angle(h[o, i])), lw=0.9, color=line.get_color())
    ax.set_ylabel(f"|H| ({result.units})")
    ax.set_xlim(f[0], f[-1])
    if phase_ax is not None:
        phase_ax.set_ylabel("phase (°)")
        phase_ax.set_ylim(-190, 190)
        phase_ax.set_yticks([-180, -90, 0, 90, 180])
        phase_ax.set_xlabel("frequency (Hz)")
    else:
        ax.set_xlabel("frequency (Hz)")
    if markers:
        _frf_markers(ax, markers, f)
    if not single or labels is not None or markers:
        ax.legend(loc="best", fontsize=7.5)
    head = title or f"FRF ({result.kind}) at Ω = {result.speed:.4g} rad/s"
    ax.set_title(head, loc="left")
    return ax


def _frf_markers(ax, markers: dict, f: np.ndarray) -> None:
    names = {
        "tread_impact_hz": lambda m: f"tread impact v/λ (λ = {m['block_length_m'] * 1e3:.0f} mm)",
        "cavity_hz": lambda m: f"cavity c/l (r = {m['cavity_radius_m'] * 1e3:.0f} mm)",
    }
    for key, name in names.items():
        if key not in markers:
            continue
        fm = markers[key]
        label = f"{name(markers)}: {fm:.0f} Hz"
        colour = MARKER_COLOURS[key]
        if f[0] <= fm <= f[-1]:
            ax.axvline(fm, color=colour, lw=1.3, ls="--", label=label)
        else:
            ax.plot([], [], color=colour, ls=":", label=label + " (off scale)")


# --------------------------------------------------------------------------- dispersion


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


def plot_dispersion(
    result,
    ax=None,
    *,
    x: str = "wavenumber",
    modes=None,
    floor_db: float = 60.0,
    colorbar: bool = True,
    title: str | None = None,
):
    """Dispersion map: |Ĥ(n, f)| in dB over wavenumber k = n/a (or order n) and frequency.

    Parameters
    ----------
    result : DispersionResult
    ax : matplotlib.axes.Axes, optional
    x : {"wavenumber", "order"}
        The horizontal axis: k = n/a (rad/m, with n on the top axis) or the signed order n.
    modes : ComplexModes, optional
        Eigenvalues of the rotating model at the same speed, marked at +n for forward waves
        (red), −n for backward ones (blue) and both for standing ones; default
        ``result.modes``.
    floor_db : float
        Dynamic range of the colour scale below the peak (dB).
    colorbar : bool
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    The Kim–Bolton reference f_s + nΩ/2π is drawn as dashed white curves through the orders.
    """
    ax = ax if ax is not None else new_figure(DISPERSION_SIZE).add_subplot()
    n = np.asarray(result.n)
    k = np.asarray(result.wavenumber)
    nz = n != 0
    radius = float(np.median(n[nz] / k[nz])) if nz.any() else 1.0
    xs = k if x == "wavenumber" else n.astype(float)
    scale = 1.0 / radius if x == "wavenumber" else 1.0  # order -> x
    f = result.frequencies_hz
    mag = np.asarray(result.magnitude)
    peak = float(np.nanmax(mag)) if mag.size else 1.0
    peak = peak if peak > 0 else 1.0
    db = 20 * np.log10(np.maximum(mag / peak, 10 ** (-floor_db / 20)))
    im = ax.pcolormesh(
        xs, f, db.T, shading="nearest", cmap="viridis", vmin=-floor_db, vmax=0.0, rasterized=True
    )
    if colorbar:
        cb = ax.figure.colorbar(im, ax=ax, pad=0.01)
        cb.set_label(f"|Ĥ(n, f)| (dB re {peak:.3g} m/N)")
    fam = _kim_bolton_families(np.asarray(result.kim_bolton), n)
    for j in range(fam.shape[0]):
        ax.plot(
            xs,
            fam[j],
            ls=(0, (5, 3)),
            lw=1.0,
            color="white",
            label="Kim–Bolton f_s + nΩ/2π (pure transport)" if j == 0 else None,
            zorder=3,
        )
    modes = modes if modes is not None else result.modes
    if modes is not None:
        for direction, signs in (("forward", (1,)), ("backward", (-1,)), ("standing", (1, -1))):
            sel = [
                j
                for j, d in enumerate(modes.direction)
                if d == direction and f[0] <= modes.frequencies_hz[j] <= f[-1]
            ]
            if not sel:
                continue
            mx = [s * modes.n[j] * scale for j in sel for s in signs]
            mf = [modes.frequencies_hz[j] for j in sel for _ in signs]
            ax.plot(
                mx,
                mf,
                "o",
                mfc="none",
                mec=_colour(direction),
                mew=1.4,
                ms=5.5,
                zorder=4,
                label=f"rotating eigenvalues, {direction}",
            )
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(f[0], f[-1])
    if x == "wavenumber":
        ax.set_xlabel("wavenumber k = n / a (rad/m);  + : travelling with the rotation")
        sec = ax.secondary_xaxis("top", functions=(lambda v: v * radius, lambda m: m / radius))
        sec.set_xlabel("circumferential order n", fontsize=8)
    else:
        ax.set_xlabel("circumferential order n  (+: travelling with the rotation)")
    ax.set_ylabel("frequency (Hz)")
    leg = ax.legend(loc="lower right", fontsize=7, framealpha=0.85)
    leg.get_frame().set_facecolor("#333333")
    for t in leg.get_texts():
        t.set_color("white")
    head = f"Dispersion map of the tread (radial) at Ω = {result.speed:.4g} rad/s"
    ax.set_title(head + (f"\n{title}" if title else ""), loc="left")
    return ax


# --------------------------------------------------------------------------- complex modes


def plot_modes(modes, ax=None, *, title: str | None = None):
    """Complex modes at one speed: frequency (Hz) over the signed harmonic (+n forward, −n
    backward), coloured by travel direction; hollow markers are "mixed" modes (purity below
    the threshold) and unstable modes are black crosses.

    Parameters
    ----------
    modes : ComplexModes
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, MODES_SIZE)
    f = modes.frequencies_hz
    h = np.asarray(modes.harmonic)
    mixed = np.asarray(modes.mixed)
    for direction, colour in DIRECTION_COLOURS.items():
        sel = np.array([d == direction for d in modes.direction], dtype=bool)
        if not sel.any():
            continue
        for hollow in (False, True):
            s = sel & (mixed == hollow)
            if s.any():
                ax.plot(
                    h[s],
                    f[s],
                    "o",
                    color=colour,
                    mfc="none" if hollow else colour,
                    ms=5,
                    ls="",
                    label=direction + (" (mixed)" if hollow else ""),
                )
    unstable = ~np.asarray(modes.stable)
    if unstable.any():
        ax.plot(h[unstable], f[unstable], "x", color=UNSTABLE_COLOUR, ms=7, label="unstable")
    ax.axvline(0, color=REFERENCE_COLOUR, lw=0.6)
    ax.set_xlabel("signed harmonic (+n forward, −n backward)")
    ax.set_ylabel("frequency Im λ / 2π (Hz)")
    ax.legend(loc="upper left", fontsize=7.5)
    ax.set_title(
        f"Complex modes at Ω = {modes.speed:.4g} rad/s" + (f" — {title}" if title else ""),
        loc="left",
    )
    return ax


# --------------------------------------------------------------------------- transient


def plot_transient(result, ax=None, *, load: float | None = None, title: str | None = None):
    """Time series of a transient: total contact force, hub force F_y and the vertical
    displacement of the contact-patch centre node.

    Parameters
    ----------
    result : TransientResult
    ax : sequence of three matplotlib.axes.Axes, optional
        One per series; a new figure with three rows when None.
    load : float, optional
        Static load (N), drawn as a dashed reference on the two force rows (none when not
        given; the result does not hold the load).
    title : str, optional

    Returns
    -------
    list of matplotlib.axes.Axes
    """
    if ax is None:
        axes = list(new_figure(TRANSIENT_SIZE).subplots(3, 1, sharex=True))
    else:
        axes = list(ax)
        if len(axes) != 3:
            raise ValueError(f"plot_transient draws three series: give 3 axes, got {len(axes)}")
    t_ms = np.asarray(result.time) * 1e3
    centre = result.info.get("centre_node")
    nodes = np.asarray(result.output_nodes).tolist()
    row = nodes.index(centre) if centre in nodes else 0
    rows = (
        (result.total_contact_force, "contact force (N)", "#1f3b73", load),
        (result.hub_force[1], "hub force F_y (N)", "#2b7a3d", load),
        (result.displacement[row, 1] * 1e3, "centre u_y (mm)", "#8c4a00", 0.0),
    )
    for a, (y, label, colour, ref) in zip(axes, rows, strict=True):
        _style(a)
        a.plot(t_ms, y, color=colour, lw=1.0)
        if ref is not None:
            a.axhline(ref, color=REFERENCE_COLOUR, lw=0.8, ls="--")
        a.set_ylabel(label)
    axes[-1].set_xlabel("time (ms)")
    axes[0].set_xlim(t_ms[0], t_ms[-1] if t_ms[-1] > t_ms[0] else t_ms[0] + 1.0)
    head = f"Transient on {result.road} at Ω = {result.speed:.4g} rad/s"
    axes[0].set_title(head + (f" — {title}" if title else ""), loc="left")
    return axes
