"""What the explorer says about a result, in words: the status lines, the 3D view's description,
the notes under the model and operating-point controls, the mode labels and the colour legend.

Pure functions of a :class:`~tyremodal.explorer.gui.engine.FastResult` (and the view state): the app
and its panels call them, none of them touches a GUI element.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from tyremodal.solver.presets import RingPreset, has_foundation, is_free_ring

from .engine import mode_rows, prestress_text, split_text
from .scenes import bryan_split_hz

if TYPE_CHECKING:  # pragma: no cover
    from .engine import FastResult

__all__ = [
    "colour_legend",
    "fmt_harmonic",
    "fmt_pct",
    "load_note",
    "mode_label",
    "model_text",
    "speed_note",
    "status_text",
    "view_text",
]


def fmt_pct(ratio: float) -> str:
    """A ratio as a percentage with two decimals, never "-0.00" (ζ = 0 of an undamped mode
    comes out of the eigen-solver as ±1e-17)."""
    text = f"{100 * ratio:.2f}"
    return "0.00" if text == "-0.00" else text


def fmt_harmonic(h: int, direction: str) -> str:
    """Signed harmonic of a mode row: +n forward, −n backward, n standing (by the dominant
    part's direction, also for a mode labelled "mixed")."""
    return f"{h:d}" if direction == "standing" or h == 0 else f"{h:+d}".replace("-", "−")


def mode_label(row: dict) -> str:
    """The Mode dropdown's entry of one mode row
    (:func:`~tyremodal.explorer.gui.engine.mode_rows`)."""
    flag = "" if row["stable"] else "  ⚠ unstable"
    return (
        f"#{row['index'] + 1}  {row['frequency_hz']:.2f} Hz  "
        f"n={fmt_harmonic(row['harmonic'], row['direction'])}  "
        f"{row['label']} {100 * row['purity']:.0f} %{flag}"
    )


def colour_legend(colours: np.ndarray, vmax_mm: float, colour_by: str) -> str:
    """HTML colour bar of the displacement-magnitude bands (0 .. the animation amplitude)."""
    stops = ", ".join(f"rgb({r},{g},{b})" for r, g, b in colours)
    what = "|u(t)|" if colour_by == "instantaneous" else "|shape| (amplitude)"
    return (
        '<div style="font-size:0.75rem;padding:0 0.75rem 0.25rem 0.75rem">'
        '<div style="height:0.6rem;border-radius:3px;'
        f'background:linear-gradient(to right, {stops})"></div>'
        '<div style="display:flex;justify-content:space-between;opacity:0.8">'
        f"<span>0</span><span>{what}, mm</span><span>{vmax_mm:.1f}</span></div></div>"
    )


def status_text(
    fast: FastResult, *, mode_index: int, playing: bool, owner_title: str | None, split: dict
) -> str:
    """The status lines at the top of the controls.

    Parameters
    ----------
    fast : FastResult
        The result on screen.
    mode_index : int
        The selected (animated) mode.
    playing : bool
        Whether the mode animation plays.
    owner_title : str or None
        The title of the panel drawing the 3D view, or None (the mode animation).
    split : dict
        :func:`~tyremodal.explorer.gui.engine.split_summary` of ``fast`` for n = 2.
    """
    b = fast.bundle
    rows = mode_rows(fast.modes)
    unstable = sum(not r["stable"] for r in rows)
    sel = rows[min(mode_index, len(rows) - 1)]
    p = fast.params
    lines = [
        f"**{b.preset.name}** · {b.preset.kind} · {b.info.get('dof', 0)} DOF · "
        f"{b.basis.nmodes} modes",
        f"v = **{p.speed_kmh:.0f} km/h** · "
        + (f"F = **{p.load_n:.0f} N** ({b.deflection_mm:.1f} mm)" if p.load_n > 0 else "unloaded")
        + f" · ζ = {p.damping_pct:.1f} %",
        (
            f"3D view: **{owner_title.lower()} playback**; the mode animation waits "
            f"(selected #{sel['index'] + 1}): "
            if owner_title is not None
            else f"Animating #{sel['index'] + 1}" + ("" if playing else " (paused)") + ": "
        )
        + f"**{sel['frequency_hz']:.2f} Hz**, "
        f"n = {fmt_harmonic(sel['harmonic'], sel['direction'])}, "
        f"{sel['label']} ({100 * sel['purity']:.0f} %), ζ = {fmt_pct(sel['damping_ratio'])} %"
        + ("" if sel["stable"] else " **⚠ unstable**"),
    ]
    lines.append(split_text(split))
    lines.append(prestress_text(fast))
    if split["tracked"] and is_free_ring(b.preset):
        lines.append(
            f"Bryan (thin ring, first order in Ω): Δ = 2nΩ(n²−1)/((n²+1)2π) = "
            f"{bryan_split_hz(2, fast.speed):.2f} Hz"
        )
    lines.append(f"**⚠ {unstable} unstable mode(s)**" if unstable else "all modes stable")
    return "  \n".join(lines)


def view_text(fast: FastResult, *, mode_index: int, owner_title: str | None) -> str:
    """What the 3D view shows, in words (``owner_title``: the panel drawing it, or None)."""
    if owner_title is not None:
        return (
            f"**The 3D view shows the {owner_title.lower()} playback** (see its "
            "tab; untick *Show in 3D* there to return to the mode animation)."
        )
    m = fast.modes
    j = min(mode_index, m.n.size - 1)
    d = m.direction[j]
    travel = {
        "forward": "travels **with** the rotation (forward wave)",
        "backward": "travels **against** the rotation (backward wave)",
    }.get(d, "does not travel (standing wave)")
    b = fast.bundle
    parts = [
        "**What am I looking at.** The axle-fixed (Eulerian) frame: the axle stays put, the "
        "material flows round at Ω (grey arrow: direction of rotation)"
        + (", the road stays still under it" if b.contact.loaded else "")
        + f". The animated mode (n = {int(m.n[j])}) {travel}"
        + ("; black arrow: its travel." if d != "standing" else ".")
        + " Colours: displacement magnitude of the mode, blue = 0 to red = the largest "
        "(scale below); the shape is exaggerated to the *Amplitude* slider.",
    ]
    if b.contact.loaded:
        parts.append("Magenta dots and outline: the contact patch on the road.")
    if has_foundation(b.preset):
        parts.append("Grey spokes: the ring's elastic foundation (sidewall springs).")
    elif isinstance(b.preset, RingPreset):
        parts.append("A free ring: no foundation, no road; inflated only.")
    return " ".join(parts)


def model_text(fast: FastResult) -> str:
    """The note under the Preset control: the model's description and where its basis came from."""
    b = fast.bundle
    src = "read from the cache" if b.info.get("cache_hit") else "computed for this model"
    pr = b.preset
    text = f"{pr.description or pr.name}  \nmodal basis {src}"
    if b.has_pressure:
        text += f", p = {pr.pressure / 1e3:.0f} kPa"
    return text


def speed_note(fast: FastResult) -> str:
    """The note under the speed slider: Ω = v/R_e and the rolling radius."""
    b = fast.bundle
    return (
        f"Ω = v/R_e = **{fast.speed:.2f} rad/s** (R_e = R − δ/3 = "
        f"{b.rolling_radius * 1e3:.1f} mm, v = {fast.speed_ms:.2f} m/s)"
    )


def load_note(fast: FastResult) -> str:
    """The note under the load slider: deflection and contact nodes, or why there is no load."""
    b = fast.bundle
    if fast.params.load_n > 0:
        npatch = int((b.basis.road.springs > 0).sum()) if b.basis.road is not None else 0
        return (
            f"deflection **{b.deflection_mm:.2f} mm** at {b.basis.load:.0f} N, "
            f"{npatch} contact nodes"
            + ("" if b.static_exact else " (static shape drawn approximately)")
        )
    free = "a free ring: no road, no foundation"
    inflated = ", inflated" if b.has_pressure else ", not inflated"
    return (free if is_free_ring(b.preset) else "unloaded: no road contact") + inflated
