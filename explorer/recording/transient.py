"""A transient response on the road as a recording: its series in physical time, and the tyre
surface deforming with the dynamic displacement, in frames that do not alias the modes drawn
(:func:`frame_indices`, :func:`record_transient`).
"""

from __future__ import annotations

import math
import re

import numpy as np
import rerun as rr

from tyremodal.solver.rolling.speed import KMH_PER_M_S
from tyremodal.solver.static.road_contact import patch_points

from .blueprints import transient_blueprint
from .conventions import (
    APP_TRANSIENT,
    DESCRIPTION_PATH,
    FRAMES_PER_PERIOD,
    MESH_PATH,
    PATCH_PATH,
    TRANSIENT_SERIES,
    solver_version,
)
from .files import save_rrd
from .primitives import (
    log_mesh,
    log_run_properties,
    log_series,
    log_static_scene,
    log_vertex_positions,
    log_view_coordinates,
    modal_name,
    node_label,
    time_column,
    turbo_colours,
    vertex_normals,
)


def frame_indices(
    times: np.ndarray,
    frequencies_hz: np.ndarray,
    *,
    max_frames: int = 300,
    frames_per_period: int = FRAMES_PER_PERIOD,
) -> tuple[np.ndarray, float]:
    """Indices of the animation frames in ``times`` and the highest frequency they resolve.

    The rule: n = ⌈p f_max T⌉ + 1 frames over the run's length T (s), p = ``frames_per_period``
    per period of the highest frequency f_max (Hz) to be drawn, capped at ``max_frames`` and
    at the number of samples. Returns the (evenly spread) sample indices and the highest
    frequency f_lim = (n − 1) / (p T) sampled at least p times per period (Hz); modes above it
    must not be drawn from these frames (they would alias).
    """
    t = np.asarray(times, dtype=float)
    if frames_per_period < 2:
        raise ValueError(f"frames_per_period must be >= 2 (got {frames_per_period})")
    if max_frames < 2:
        raise ValueError(f"max_frames must be >= 2 (got {max_frames})")
    if t.size < 2:
        return np.arange(t.size), math.inf
    span = float(t[-1] - t[0])
    f = np.abs(np.asarray(frequencies_hz, dtype=float))
    f_max = float(f.max()) if f.size else 0.0
    n = math.ceil(frames_per_period * f_max * span - 1e-9) + 1
    n = int(min(max(n, 2), max_frames, t.size))
    idx = np.unique(np.rint(np.linspace(0, t.size - 1, n)).astype(int))
    # the largest gap between frames decides what they resolve
    gap = float(np.max(np.diff(t[idx]))) if idx.size > 1 else span
    return idx, 1.0 / (frames_per_period * gap) if gap > 0 else math.inf


# ---------------------------------------------------------------------------------------------
# the transient's recording


def _surface_of(basis, preset=None):
    """The display surface of a basis's preset (``preset``, or the shipped or search-path preset
    the basis names; None when it cannot be found or its nodes are not the basis's)."""
    from tyremodal.solver.presets import PresetError, load_preset

    from ..gui.scene import preset_mesh, surface_for

    if preset is None:
        try:
            preset = load_preset(basis.model)
        except (PresetError, OSError):  # a custom preset not on the search path: series only
            return None
    mesh = preset_mesh(preset)
    if mesh.coords.shape != basis.coords.shape or not np.allclose(mesh.coords, basis.coords):
        return None
    return surface_for(preset, mesh)


def _road_profile(res, road):
    """The road profile of a run: ``road`` if given, else re-parsed from ``res.road``."""
    if road is not None:
        return road
    spec = str(getattr(res, "road", "") or "")
    if not spec or spec == "none":
        return None
    from tyremodal.solver.transient.road_profiles import parse_road

    try:
        return parse_road(spec, speed_rad_s=float(res.speed))
    except (ValueError, OSError):  # a description that is not a spec (e.g. a custom profile)
        return None


def _damping_ratio(damping) -> float | None:
    if damping is None:
        return None
    if isinstance(damping, int | float):
        return float(damping)
    zeta = getattr(damping, "zeta", None)
    if zeta is None:
        return None
    z = np.atleast_1d(np.asarray(zeta, dtype=float))
    return float(z[0]) if np.all(z == z[0]) else None


def transient_properties(res, basis, *, exaggeration: float, damping=None) -> dict:
    """The run properties of a transient (numbers in SI units; the speed also in km/h)."""
    props = {
        "kind": "transient",
        "preset": str(basis.model),
        "speed_rad_s": float(res.speed),
        "speed_kmh": float(res.belt_speed) * KMH_PER_M_S,
        "belt_speed_m_s": float(res.belt_speed),
        "rolling_radius_m": float(res.rolling_radius),
        "load_n": float(basis.load),
        "deflection_m": float(basis.deflection),
        "pressure_pa": float(basis.pressure),
        "road": str(res.road),
        "dt_s": float(res.dt),
        "duration_s": float(res.time[-1] - res.time[0]) if len(res.time) else 0.0,
        "n_modes": int(basis.nmodes),
        "exaggeration": float(exaggeration),
        "solver_version": solver_version(),
    }
    m = re.search(r"seed=(\d+)", props["road"])
    if m:
        props["road_seed"] = int(m.group(1))
    zeta = _damping_ratio(damping)
    if zeta is not None:
        props["damping_ratio"] = zeta
    return props


def record_transient(
    res,
    basis,
    *,
    path=None,
    rec=None,
    surface=None,
    preset=None,
    exaggeration: float | None = None,
    max_frames: int = 300,
    max_modes: int = 12,
    static_u: np.ndarray | None = None,
    road_y: float | None = None,
    road=None,
    damping=None,
):
    """Log a transient response (``tyremodal.solver.transient.result.TransientResult``) to rerun.

    Series (physical time): hub force and its dynamic part (mean removed), total contact force,
    contact-patch length, the road height under the patch centre h(x = 0, t), the largest
    ``max_modes`` modal coordinates and the displacement of each output node (named by where it
    is); the tyre surface deforming with the dynamic displacement Φ η(t) about the static state
    (exaggerated), with the contact patch (candidate nodes whose contact force is > 0) per frame.
    Frames follow :func:`frame_indices` (≥ 4 per period of the fastest significant mode, at most
    ``max_frames``). ``static_u`` (surface nodes, (ns, 3), m) draws the surface about the static
    deformed shape instead of the reference one; ``road_y`` is the static road level (m; default
    an estimate from the lowest reference vertex and the basis's deflection); ``road`` the road
    profile (default: re-parsed from ``res.road``); ``damping`` (ζ or a ``Damping``) goes into
    the properties; ``preset`` is the basis's preset (default: found by the basis's name; an
    imported mesh's preset must be given) and gives the surface when ``surface`` is None.
    Writes ``path`` (.rrd, with :func:`transient_blueprint`) or logs into
    ``rec``. Returns the path (or None).
    """
    t = np.asarray(res.time, dtype=float)
    dim = res.hub_force.shape[0]
    comps = "xyz"[:dim]
    profile = _road_profile(res, road)
    surf = surface if surface is not None else _surface_of(basis, preset)
    modal = np.asarray(res.modal)
    freqs = np.asarray(basis.frequencies_hz, dtype=float)

    # what the mesh draws: the modes that visibly move it (peak displacement max|φ_k| max|η_k|
    # at least 1 % of the largest mode's) set the frame rate; modes the capped frames cannot
    # resolve are left out of the mesh (they would alias), all stay in the modal series
    peaks = np.abs(modal).max(axis=1) if modal.size else np.zeros(basis.nmodes)
    reach = np.abs(basis.shapes).max(axis=0) * peaks
    visible = (reach > 0) & (reach >= 1e-2 * (reach.max() if reach.size else 0.0))
    idx, f_lim = frame_indices(t, freqs[visible], max_frames=max_frames)
    drawn = freqs <= f_lim * (1 + 1e-12)
    dropped = np.flatnonzero(~drawn & visible)

    u = None
    if surf is not None:
        shapes = basis.shapes.reshape(-1, basis.dim, basis.nmodes)[surf.nodes]
        ns = shapes.shape[0]
        rows = shapes.reshape(ns * basis.dim, -1)
        u2 = (rows[:, drawn] @ modal[drawn][:, idx]).T  # (nt, ns·dim): the modes drawn
        full = float(np.linalg.norm(rows @ modal[:, idx]))
        shown = float(np.linalg.norm(u2)) / full if full > 0 else 1.0
        u = u2.reshape(idx.size, ns, basis.dim)
        if basis.dim == 2:
            u = np.concatenate([u, np.zeros((*u.shape[:2], 1))], axis=2)
        peak = float(np.sqrt((u * u).sum(axis=2).max())) or 1.0
        scale = exaggeration if exaggeration is not None else 0.03 * surf.radius / peak
    else:
        peak = 0.0
        scale = float(exaggeration) if exaggeration is not None else 1.0
    props = transient_properties(res, basis, exaggeration=scale, damping=damping)
    props["frames"] = int(idx.size)
    props["mesh_max_frequency_hz"] = float(min(f_lim, freqs[drawn].max() if drawn.any() else 0))
    props["mesh_dropped_modes"] = int(dropped.size)
    if surf is not None:
        props["mesh_shown_fraction"] = shown  # ‖Φ_drawn η_drawn‖ / ‖Φ η‖ over the frames
    zeta = props.get("damping_ratio")
    name = (
        f"{basis.model} transient: {props['speed_kmh']:.0f} km/h, {basis.load:.0f} N, "
        f"road {res.road}"
    )

    def build(r):
        log_run_properties(r, name, props)
        log_view_coordinates(r)
        hub = np.asarray(res.hub_force, dtype=float)
        log_series(r, TRANSIENT_SERIES[0], t, hub.T, names=[f"F_{c} [N]" for c in comps])
        log_series(
            r,
            TRANSIENT_SERIES[4],
            t,
            (hub - hub.mean(axis=1, keepdims=True)).T,
            names=[f"F_{c} − mean [N]" for c in comps],
        )
        log_series(r, TRANSIENT_SERIES[1], t, res.total_contact_force, names=["F_contact [N]"])
        log_series(r, TRANSIENT_SERIES[2], t, res.patch_length, names=["patch length [m]"])
        if profile is not None:
            from tyremodal.solver.transient.road_profiles import heights

            h = heights(profile, np.zeros(1), t, float(res.belt_speed))[:, 0]
            log_series(r, TRANSIENT_SERIES[5], t, h, names=["h(x = 0) [m]"])
        top = np.argsort(-peaks, kind="stable")[:max_modes]
        log_series(
            r, TRANSIENT_SERIES[3], t, modal[top].T, names=[modal_name(basis, k) for k in top]
        )
        for k, nd in enumerate(np.asarray(res.output_nodes)):
            where = node_label(basis.coords, int(nd))
            log_series(
                r,
                f"{TRANSIENT_SERIES[6]}/node_{int(nd)}",
                t,
                np.asarray(res.displacement[k]).T,
                names=[f"u_{c} [m] ({where})" for c in comps],
            )
        text = [
            f"# {basis.model}: transient on road `{res.road}`",
            "",
            f"Ω = {res.speed:.4g} rad/s ({props['speed_kmh']:.1f} km/h, belt "
            f"{res.belt_speed:.3g} m/s, rolling radius {res.rolling_radius * 1e3:.1f} mm), "
            f"load {basis.load:.0f} N (deflection {basis.deflection * 1e3:.2f} mm), pressure "
            f"{basis.pressure / 1e3:.0f} kPa, "
            + (f"modal damping ζ = {zeta:.3g}, " if zeta is not None else "")
            + f"{basis.nmodes} modes, time step {res.dt * 1e6:.0f} µs over "
            f"{props['duration_s']:.3g} s. Solver {props['solver_version']}.",
            "",
            "Axes: x along the road, y up, z along the axle; the patch centre is at x = 0.",
        ]
        if surf is not None:
            text += [
                "",
                f"Mesh: static state + dynamic displacement Φη × {scale:.3g} (peak "
                f"{peak * 1e3:.3g} mm), colour |Φη|; {idx.size} frames, at least "
                f"{FRAMES_PER_PERIOD} per period of every mode drawn (up to "
                f"{props['mesh_max_frequency_hz']:.0f} Hz)."
                + (
                    f" {dropped.size} faster modes that move it by ≥ 1 % of the largest are "
                    f"left out of the mesh (the frames would alias them; up to "
                    f"{freqs[dropped].max():.0f} Hz; the mesh shows {100 * shown:.0f} % of "
                    "the dynamic displacement's norm); they are in the modal series."
                    if dropped.size
                    else ""
                ),
            ]
        else:
            text += ["", "No display surface for this preset: series only."]
        r.log(
            DESCRIPTION_PATH,
            rr.TextDocument("\n".join(text), media_type="text/markdown"),
            static=True,
        )
        if surf is None:
            return
        static = 0.0 if static_u is None else np.asarray(static_u, float)[None]
        u_shown = static + scale * u  # (nt, ns, 3)
        positions = surf.reference[None] + u_shown[:, surf.node_of_vertex]
        mag = scale * np.sqrt((u * u).sum(axis=2))[:, surf.node_of_vertex]
        y_road = (
            float(road_y)
            if road_y is not None
            else float(surf.reference[:, 1].min() + basis.deflection)
        )
        log_static_scene(r, surf, road_y=y_road)
        log_mesh(r, MESH_PATH, surf.faces, normals=vertex_normals(positions[0], surf.faces))
        log_vertex_positions(r, MESH_PATH, t[idx], positions, turbo_colours(mag, scale * peak))
        nodes = np.asarray(getattr(res, "contact_nodes", np.zeros(0, dtype=int)), dtype=int)
        force = getattr(res, "contact_force", None)
        if nodes.size and force is not None:
            _log_contact_patch(
                r, t[idx], basis, surf, nodes, np.asarray(force)[:, idx], u_shown, y_road
            )

    if rec is not None:
        build(rec)
        return None
    return save_rrd(
        path,
        build,
        blueprint=transient_blueprint(
            radius=surf.radius if surf is not None else 0.3,
            duration=props["duration_s"],
            road=profile is not None,
        ),
        application_id=APP_TRANSIENT,
    )


def _log_contact_patch(rec, times, basis, surf, nodes, force, u_shown, road_y) -> None:
    """Contact patch per frame: the candidate nodes with contact force > 0, on the road plane.

    ``u_shown`` (nt, ns, 3) is the displayed displacement of the surface nodes; candidate nodes
    off the display surface are drawn at their reference position. A 2D ring's line contact is
    spread across its width.
    """
    c = np.zeros((nodes.size, 3))
    c[:, : basis.dim] = basis.coords[nodes]
    idx = np.searchsorted(surf.nodes, nodes)
    idx_c = np.minimum(idx, surf.nodes.size - 1)
    on_surface = surf.nodes[idx_c] == nodes
    pts, counts = [], []
    for k in range(times.size):
        on = force[:, k] > 0
        p = c.copy()
        p[on_surface] += u_shown[k, idx_c[on_surface]]
        p = patch_points(p[on], road_height=road_y, width=surf.width, dim=basis.dim)
        pts.append(p)
        counts.append(p.shape[0])
    rec.send_columns(
        PATCH_PATH,
        indexes=[time_column(times)],
        columns=rr.Points3D.columns(
            positions=np.concatenate(pts).astype(np.float32) if pts else np.zeros((0, 3))
        ).partition(lengths=counts),
    )
    rec.log(PATCH_PATH, rr.Points3D.from_fields(colors=[(230, 40, 40)], radii=0.003), static=True)
