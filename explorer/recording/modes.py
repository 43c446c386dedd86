"""One complex mode as an animation: u(t) = static + a · Re(φ e^{iωt}) on the tyre surface,
with its modal amplitudes and one node's displacement (:func:`record_mode`).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from .conventions import (
    DESCRIPTION_PATH,
    FRAMES_PER_PERIOD,
    MESH_PATH,
    MODAL_PATH,
    NODE_PATH,
    solver_version,
)
from .primitives import (
    log_mesh,
    log_run_properties,
    log_series,
    log_static_scene,
    log_vertex_positions,
    log_view_coordinates,
    modal_name,
    node_label,
    turbo_colours,
    vertex_normals,
)


def mode_animation(
    surface,
    static_u: np.ndarray,
    shape: np.ndarray,
    frequency_hz: float,
    *,
    amplitude: float,
    cycles: float = 3.0,
    samples_per_cycle: int = 24,
    min_frequency_hz: float = 1.0,
):
    """Frames of u(t) = static + a · Re(shape e^{iωt}) in physical time.

    Returns ``times`` (nt,), ``phase`` factors e^{iωt} (nt,), vertex ``positions`` (nt, V, 3)
    and the displacement magnitude per vertex (nt, V). ``shape`` is the complex shape at the
    surface nodes (ns, 3), scaled so that its largest magnitude is 1. ``samples_per_cycle``
    must be at least :data:`FRAMES_PER_PERIOD` (fewer would alias the mode).
    """
    if samples_per_cycle < FRAMES_PER_PERIOD:
        raise ValueError(
            f"samples_per_cycle must be >= {FRAMES_PER_PERIOD} (got {samples_per_cycle}): "
            "fewer frames per period alias the mode"
        )
    f = max(abs(float(frequency_hz)), min_frequency_hz)
    nt = round(cycles * samples_per_cycle) + 1
    times = np.arange(nt) / (f * samples_per_cycle)
    phase = np.exp(2j * np.pi * f * times)
    u_t = amplitude * np.real(shape[None, :, :] * phase[:, None, None])  # (nt, ns, 3)
    positions = surface.reference[None] + (static_u[None] + u_t)[:, surface.node_of_vertex]
    mag = np.linalg.norm(u_t, axis=2)[:, surface.node_of_vertex]
    return times, phase, positions, mag


def record_mode(
    rec,
    fast,
    index: int,
    *,
    amplitude_fraction: float = 0.04,
    cycles: float = 3.0,
    samples_per_cycle: int = 24,
    node: int | None = None,
) -> dict:
    """Log one complex mode of a :class:`~tyremodal.explorer.gui.engine.FastResult` as an animation.

    Logs the view coordinates, the run's properties and description, the mesh (topology and
    normals once, vertex positions and colours per frame), the modal amplitudes
    η_k(t) = Re(a z_k e^{iωt}) of the participating basis modes, and the displacement of one node
    (default: the tread node at the contact patch, β = −90°). Returns what was logged.
    """
    from tyremodal.solver.rolling.frf import tread_node_at

    b = fast.bundle
    modes = fast.modes
    shape = b.mode_shape(modes, index)
    peak = float(np.abs(shape).max()) or 1.0
    a = amplitude_fraction * b.radius / peak  # modal scale so that max |u| = fraction · R
    f_hz = float(modes.frequencies_hz[index])
    times, phase, positions, mag = mode_animation(
        b.surface,
        b.static_u,
        shape / peak,
        f_hz,
        amplitude=amplitude_fraction * b.radius,
        cycles=cycles,
        samples_per_cycle=samples_per_cycle,
    )
    basis = b.basis
    p = fast.params
    label = f"{f_hz:.1f} Hz, n = {int(modes.n[index])}, {modes.direction[index]}"
    props = {
        "kind": "mode animation",
        "preset": str(b.preset.name),
        "speed_rad_s": float(fast.speed),
        "speed_kmh": float(p.speed_kmh),
        "load_n": float(p.load_n),
        "pressure_pa": float(b.preset.pressure),
        "damping_ratio": float(p.damping_pct) / 100.0,
        "n_modes": int(basis.nmodes),
        "mode_index": int(index),
        "mode_frequency_hz": f_hz,
        "mode_n": int(modes.n[index]),
        "mode_direction": str(modes.direction[index]),
        "amplitude_fraction_of_radius": float(amplitude_fraction),
        "exaggeration": float(a),
        "frames_per_period": int(samples_per_cycle),
        "solver_version": solver_version(),
    }
    log_run_properties(
        rec, f"{b.preset.name} mode {index} ({label}) at {p.speed_kmh:.0f} km/h", props
    )
    log_view_coordinates(rec)
    log_static_scene(
        rec,
        b.surface,
        road_y=b.contact.road_y,
        patch=b.contact.patch_points if b.contact.loaded else None,
    )
    log_mesh(rec, MESH_PATH, b.surface.faces, normals=vertex_normals(positions[0], b.surface.faces))
    vmax = amplitude_fraction * b.radius
    log_vertex_positions(rec, MESH_PATH, times, positions, turbo_colours(mag, vmax))
    z = modes.vectors[:, index]
    part = np.flatnonzero(np.abs(z) > 1e-3 * np.abs(z).max())[:16]
    eta = a * np.real(z[part][None, :] * phase[:, None])
    names = [modal_name(basis, k) for k in part]
    log_series(rec, MODAL_PATH, times, eta, names=names)
    nd = tread_node_at(basis, -np.pi / 2) if node is None else int(node)
    dim = basis.dim
    rows = basis.shapes[dim * nd : dim * nd + dim]  # (dim, m)
    u_node = a * np.real((rows @ z)[None, :] * phase[:, None])
    where = node_label(basis.coords, nd)
    log_series(rec, NODE_PATH, times, u_node, names=[f"u_{c} [m] ({where})" for c in "xyz"[:dim]])
    rec.log(
        DESCRIPTION_PATH,
        rr.TextDocument(
            f"# {b.preset.name}: mode {index}, {label}\n\n"
            f"Speed {fast.speed:.3g} rad/s ({p.speed_kmh:.0f} km/h), load {p.load_n:.0f} N, "
            f"pressure {b.preset.pressure / 1e3:.0f} kPa, modal damping ζ = "
            f"{p.damping_pct:.2g} %, {basis.nmodes} basis modes.\n\n"
            f"u(t) = static + a · Re(φ e^{{iωt}}), shown with max |u| = "
            f"{amplitude_fraction * 100:.3g} % of the radius; {samples_per_cycle} frames per "
            f"period, {cycles:g} periods, looping. Colour: |u| (turbo). Node series at "
            f"node {nd} ({where}). Axes: x along the road, y up, z along the axle. "
            f"Solver {solver_version()}.",
            media_type="text/markdown",
        ),
        static=True,
    )
    return {
        "times": times,
        "modal_amplitudes": eta,
        "modal_indices": part,
        "node": nd,
        "node_displacement": u_node,
        "positions": positions,
        "frequency_hz": f_hz,
        "properties": props,
    }
