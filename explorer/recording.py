"""rerun recordings of the explorer: meshes and time series, saved as ``.rrd`` or streamed live.

The logging functions are generic (an entity path, a time axis, arrays) so that every producer
logs through them: the mode animation here, and the transient solver's contact-force and hub-force
series later (``log_series(rec, "transient/hub_force", time, f_hub, names=["x", "y"])``).

Conventions: one timeline ``time`` (a duration, seconds of physical time); the tyre mesh's
topology is logged once (static) and its vertex positions per frame with ``rr.send_columns``
(static vertex positions would shadow the temporal ones in rerun); series are ``rr.Scalars``
columns, several scalars per row giving several lines, named once with ``rr.SeriesLines``.
"""

from __future__ import annotations

import logging
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .scene import TyreSurface, vertex_colours

__all__ = [
    "TIMELINE",
    "LiveLogger",
    "default_blueprint",
    "log_mesh",
    "log_series",
    "log_static_scene",
    "log_vertex_positions",
    "mode_animation",
    "new_recording",
    "read_series",
    "read_vertex_positions",
    "record_mode",
    "record_transient",
    "rrd_bytes",
    "save_rrd",
    "start_live",
    "transient_blueprint",
]

log = logging.getLogger(__name__)

TIMELINE = "time"
APPLICATION_ID = "tyre-modal"
MESH_PATH = "tyre/surface"
MODAL_PATH = "series/modal_amplitudes"
NODE_PATH = "series/contact_node_displacement"


def new_recording(application_id: str = APPLICATION_ID, *, recording_id: str | None = None):
    """A fresh recording stream (not the global one: several may coexist)."""
    return rr.RecordingStream(application_id, recording_id=recording_id)


def default_blueprint(
    mesh_origin: str = "tyre", series: Sequence[str] = (MODAL_PATH, NODE_PATH)
) -> rrb.Blueprint:
    """3D view of the tyre beside one time-series view per series entity."""
    views = [
        rrb.TimeSeriesView(origin=f"/{s}", name=s.rsplit("/", 1)[-1].replace("_", " "))
        for s in series
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin=f"/{mesh_origin}", name="tyre"),
            rrb.Vertical(*views) if views else rrb.Spatial3DView(origin="/"),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _times(times) -> rr.TimeColumn:
    return rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float))


def log_mesh(rec, path: str, faces: np.ndarray, *, albedo=(180, 180, 190)) -> None:
    """The mesh's topology, once (static); vertex positions come per frame."""
    rec.log(
        path,
        rr.Mesh3D.from_fields(
            triangle_indices=np.asarray(faces, dtype=np.uint32), albedo_factor=albedo
        ),
        static=True,
    )


def log_vertex_positions(rec, path: str, times, positions, colors=None) -> None:
    """Vertex positions (nt, V, 3) (and optional colours (nt, V, 3|4)) at ``times`` (s)."""
    pos = np.asarray(positions, dtype=np.float32)
    nt, nv = pos.shape[0], pos.shape[1]
    fields = {"vertex_positions": pos.reshape(-1, 3)}
    if colors is not None:
        fields["vertex_colors"] = np.asarray(colors, dtype=np.uint8).reshape(nt * nv, -1)
    rec.send_columns(
        path,
        indexes=[_times(times)],
        columns=rr.Mesh3D.columns(**fields).partition(lengths=[nv] * nt),
    )


def log_series(rec, path: str, times, values, *, names: Sequence[str] | None = None) -> None:
    """A time series: ``values`` (nt,) or (nt, k) at ``times`` (s); k lines named ``names``."""
    v = np.asarray(values, dtype=float)
    if names is not None:
        rec.log(path, rr.SeriesLines(names=list(names)), static=True)
    rec.send_columns(path, indexes=[_times(times)], columns=rr.Scalars.columns(scalars=v))


def log_static_scene(rec, surface: TyreSurface, *, road_y=None, patch=None) -> None:
    """Rim, road plane and contact patch (static)."""
    if surface.rim_vertices.size:
        rec.log(
            "tyre/rim",
            rr.Mesh3D(
                vertex_positions=surface.rim_vertices,
                triangle_indices=surface.rim_faces,
                albedo_factor=(150, 155, 165),
            ),
            static=True,
        )
    if road_y is not None:
        r = surface.radius
        rec.log(
            "tyre/road",
            rr.Boxes3D(
                centers=[[0.0, road_y - 0.005, 0.0]],
                half_sizes=[[0.9 * r, 0.005, max(surface.width, 0.1)]],
                colors=[(70, 72, 80)],
                fill_mode="solid",
            ),
            static=True,
        )
    if patch is not None and len(patch):
        rec.log(
            "tyre/contact_patch",
            rr.Points3D(patch, colors=[(230, 40, 40)], radii=0.003),
            static=True,
        )


def mode_animation(
    surface: TyreSurface,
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
    surface nodes (ns, 3), scaled so that its largest magnitude is 1.
    """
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
    """Log one complex mode of a :class:`~explorer.engine.FastResult` as an animation.

    Logs the mesh (topology once, vertex positions and colours per frame), the modal amplitudes
    η_k(t) = Re(a z_k e^{iωt}) of the participating basis modes, and the displacement of one node
    (default: the tread node at the contact patch, β = -π/2). Returns what was logged.
    """
    from solver.frf import tread_node_at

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
    log_static_scene(
        rec,
        b.surface,
        road_y=b.contact.road_y,
        patch=b.contact.patch_points if b.contact.loaded else None,
    )
    log_mesh(rec, MESH_PATH, b.surface.faces)
    vmax = amplitude_fraction * b.radius
    colours = vertex_colours(mag.ravel(), vmax).reshape(*mag.shape, 3)
    log_vertex_positions(rec, MESH_PATH, times, positions, colours)
    z = modes.vectors[:, index]
    part = np.flatnonzero(np.abs(z) > 1e-3 * np.abs(z).max())[:16]
    eta = a * np.real(z[part][None, :] * phase[:, None])
    basis = b.basis
    names = [f"η{k} ({basis.frequencies_hz[k]:.1f} Hz, n={int(basis.n[k])})" for k in part]
    log_series(rec, MODAL_PATH, times, eta, names=names)
    nd = tread_node_at(basis, -np.pi / 2) if node is None else int(node)
    dim = basis.dim
    rows = basis.shapes[dim * nd : dim * nd + dim]  # (dim, m)
    u_node = a * np.real((rows @ z)[None, :] * phase[:, None])
    log_series(rec, NODE_PATH, times, u_node, names=["u_x", "u_y", "u_z"][:dim])
    return {
        "times": times,
        "modal_amplitudes": eta,
        "modal_indices": part,
        "node": nd,
        "node_displacement": u_node,
        "positions": positions,
        "frequency_hz": f_hz,
    }


TRANSIENT_SERIES = (
    "transient/hub_force",
    "transient/contact_force",
    "transient/patch_length",
    "transient/modal_coordinates",
)


def _surface_of(basis):
    """The display surface of a basis's preset (None when the preset cannot be found)."""
    try:
        from solver.mesh import ring_mesh, torus_mesh
        from solver.presets import load_preset

        from .scene import surface_for

        preset = load_preset(basis.model)
        mesh = ring_mesh(preset) if preset.kind == "ring" else torus_mesh(preset)
        if mesh.coords.shape != basis.coords.shape or not np.allclose(mesh.coords, basis.coords):
            return None
        return surface_for(preset, mesh)
    except Exception:  # a custom preset not on the search path: series only
        return None


def record_transient(
    res,
    basis,
    *,
    path=None,
    rec=None,
    surface: TyreSurface | None = None,
    exaggeration: float | None = None,
    max_frames: int = 300,
    max_modes: int = 12,
    static_u: np.ndarray | None = None,
    road_y: float | None = None,
):
    """Log a transient response (``solver.transient.TransientResult``) to rerun.

    Series (physical time): hub force, total contact force, contact-patch length, the largest
    modal coordinates and the displacement of each output node; and the tyre surface deforming
    with the dynamic displacement Φ η(t) about the static state (exaggerated, at most
    ``max_frames`` frames), with the contact patch (candidate nodes whose contact force is > 0)
    per frame. ``static_u`` (surface nodes, (ns, 3), m) draws the surface about the static
    deformed shape instead of the reference one; ``road_y`` is the static road level (m; default
    an estimate from the lowest reference vertex and the basis's deflection). Writes ``path``
    (.rrd, with :func:`transient_blueprint`) or logs into ``rec``. Returns the path (or None).
    """
    t = np.asarray(res.time, dtype=float)
    dim = res.hub_force.shape[0]
    comps = "xyz"[:dim]

    def build(r):
        log_series(
            r, TRANSIENT_SERIES[0], t, np.asarray(res.hub_force).T, names=[f"F_{c}" for c in comps]
        )
        log_series(r, TRANSIENT_SERIES[1], t, res.total_contact_force, names=["total"])
        log_series(r, TRANSIENT_SERIES[2], t, res.patch_length, names=["patch length"])
        modal = np.asarray(res.modal)
        top = np.argsort(-np.abs(modal).max(axis=1))[:max_modes]
        names = [f"η{k} ({basis.frequencies_hz[k]:.1f} Hz, n={int(basis.n[k])})" for k in top]
        log_series(r, TRANSIENT_SERIES[3], t, modal[top].T, names=names)
        for k, nd in enumerate(np.asarray(res.output_nodes)):
            log_series(
                r,
                f"transient/node_displacement/node_{int(nd)}",
                t,
                np.asarray(res.displacement[k]).T,
                names=[f"u_{c}" for c in comps],
            )
        surf = surface if surface is not None else _surface_of(basis)
        if surf is None:
            return
        idx = np.unique(np.linspace(0, t.size - 1, min(max_frames, t.size)).astype(int))
        shapes = basis.shapes.reshape(-1, basis.dim, basis.nmodes)[surf.nodes]
        u = np.einsum("ncm,mt->tnc", shapes, modal[:, idx])
        if basis.dim == 2:
            u = np.concatenate([u, np.zeros((*u.shape[:2], 1))], axis=2)
        peak = float(np.linalg.norm(u, axis=2).max()) or 1.0
        scale = exaggeration if exaggeration is not None else 0.03 * surf.radius / peak
        static = 0.0 if static_u is None else np.asarray(static_u, float)[None]
        u_shown = static + scale * u  # (nt, ns, 3)
        positions = surf.reference[None] + u_shown[:, surf.node_of_vertex]
        mag = scale * np.linalg.norm(u, axis=2)[:, surf.node_of_vertex]
        colours = vertex_colours(mag.ravel(), scale * peak).reshape(*mag.shape, 3)
        y_road = (
            float(road_y)
            if road_y is not None
            else float(surf.reference[:, 1].min() + basis.deflection)
        )
        log_static_scene(r, surf, road_y=y_road)
        log_mesh(r, MESH_PATH, surf.faces)
        log_vertex_positions(r, MESH_PATH, t[idx], positions, colours)
        nodes = np.asarray(getattr(res, "contact_nodes", np.zeros(0, dtype=int)), dtype=int)
        force = getattr(res, "contact_force", None)
        if nodes.size and force is not None:
            _log_contact_patch(
                r, t[idx], basis, surf, nodes, np.asarray(force)[:, idx], u_shown, y_road
            )
        r.log(
            "tyre/info",
            rr.TextDocument(
                f"Dynamic displacement about the static state, exaggerated × {scale:.3g} "
                f"(peak {peak * 1e3:.3g} mm); road: {getattr(res, 'road', '')}"
            ),
            static=True,
        )

    if rec is not None:
        build(rec)
        return None
    return save_rrd(path, build, blueprint=transient_blueprint())


PATCH_PATH = "tyre/contact_patch"


def transient_blueprint() -> rrb.Blueprint:
    """The tyre beside the transient's series (and the output nodes' displacements)."""
    return default_blueprint(series=(*TRANSIENT_SERIES[:3], "transient/node_displacement"))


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
    zs = np.linspace(-0.45, 0.45, 7) * surf.width if basis.dim == 2 else np.zeros(1)
    pts, counts = [], []
    for k in range(times.size):
        on = force[:, k] > 0
        p = c.copy()
        p[on_surface] += u_shown[k, idx_c[on_surface]]
        p = p[on]
        p[:, 1] = np.maximum(p[:, 1], road_y) + 1e-4
        if zs.size > 1:
            p = np.concatenate([p + np.array([0.0, 0.0, z]) for z in zs])
        pts.append(p)
        counts.append(p.shape[0])
    rec.send_columns(
        PATCH_PATH,
        indexes=[_times(times)],
        columns=rr.Points3D.columns(
            positions=np.concatenate(pts).astype(np.float32) if pts else np.zeros((0, 3))
        ).partition(lengths=counts),
    )
    rec.log(PATCH_PATH, rr.Points3D.from_fields(colors=[(230, 40, 40)], radii=0.003), static=True)


def save_rrd(path, build: Callable, *, blueprint: rrb.Blueprint | None = None) -> Path:
    """Make a recording with ``build(rec)`` and write it to ``path`` (.rrd)."""
    path = Path(path)
    rec = new_recording()
    rec.save(str(path), default_blueprint=blueprint or default_blueprint())
    try:
        build(rec)
        rec.flush()
    finally:
        rec.disconnect()
    return path


def rrd_bytes(build: Callable, *, blueprint: rrb.Blueprint | None = None) -> bytes:
    """The bytes of an ``.rrd`` recording made with ``build(rec)`` (for a download button)."""
    with tempfile.TemporaryDirectory(prefix="tyremodal-rrd-") as tmp:
        p = save_rrd(Path(tmp) / "recording.rrd", build, blueprint=blueprint)
        return p.read_bytes()


def _chunks(path, entity: str):
    from rerun.chunk import RrdReader

    want = entity if entity.startswith("/") else "/" + entity
    for c in RrdReader(str(path)).stream().to_chunks():
        if c.entity_path == want:
            yield c


def _seconds(col) -> np.ndarray:
    arr = col.to_numpy()
    if np.issubdtype(arr.dtype, np.timedelta64):
        return arr.astype("timedelta64[ns]").astype(np.int64) / 1e9
    return np.asarray(arr, dtype=float)


def read_series(path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and values (nt, k) of a scalar series in an ``.rrd`` file, over all its chunks."""
    ts, vs = [], []
    for c in _chunks(path, entity):
        rb = c.to_record_batch()
        names = rb.schema.names
        if c.is_static or TIMELINE not in names or "Scalars:scalars" not in names:
            continue
        ts.append(_seconds(rb.column(TIMELINE)))
        vs.extend(np.asarray(v, dtype=float) for v in rb.column("Scalars:scalars").to_pylist())
    if not ts:
        raise KeyError(f"no scalar series at {entity!r} in {path}")
    t = np.concatenate(ts)
    v = np.array(vs)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def read_vertex_positions(path, entity: str = MESH_PATH) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and vertex positions (nt, V, 3) of a mesh in an ``.rrd`` file."""
    ts, ps = [], []
    for c in _chunks(path, entity):
        rb = c.to_record_batch()
        names = rb.schema.names
        if c.is_static or "Mesh3D:vertex_positions" not in names:
            continue
        ts.append(_seconds(rb.column(TIMELINE)))
        ps.extend(
            np.asarray(p, dtype=float) for p in rb.column("Mesh3D:vertex_positions").to_pylist()
        )
    t = np.concatenate(ts)
    order = np.argsort(t, kind="stable")
    return t[order], np.array(ps)[order]


# ---------------------------------------------------------------------------------------------
# live streaming


def start_live(mode: str, *, blueprint: rrb.Blueprint | None = None, web_port: int | None = None):
    """A recording streaming live: ``"spawn"`` (native viewer) or ``"serve"`` (gRPC + web viewer).

    Returns (recording, message for the user).
    """
    rec = new_recording()
    bp = blueprint or default_blueprint()
    if mode == "spawn":
        rec.spawn(default_blueprint=bp)
        return rec, "rerun viewer spawned"
    if mode == "serve":
        url = rec.serve_grpc(default_blueprint=bp)
        try:
            rr.serve_web_viewer(connect_to=url, open_browser=False, web_port=web_port)
            return rec, f"rerun gRPC at {url}; web viewer on port {web_port or 9090}"
        except Exception as exc:  # pragma: no cover - depends on the packaged viewer
            return rec, f"rerun gRPC at {url} (web viewer unavailable: {exc})"
    raise ValueError(f"rerun mode {mode!r} must be 'spawn' or 'serve'")


class LiveLogger:
    """Buffers animation frames and sends them to a live recording in batches (send_columns).

    ``push`` is called by the explorer's animation loop; a batch goes out every ``period`` s.
    """

    def __init__(self, rec, *, period: float = 0.5):
        self.rec = rec
        self.period = period
        self._lock = threading.Lock()
        self._frames: list = []
        self._surface_id = None
        self._last = time.monotonic()
        self.frames_sent = 0

    def push(self, t: float, surface: TyreSurface, positions, colours, series: dict) -> None:
        with self._lock:
            if self._surface_id != id(surface):
                self._flush_locked()
                log_mesh(self.rec, MESH_PATH, surface.faces)
                log_static_scene(self.rec, surface)
                self._surface_id = id(surface)
            self._frames.append((t, np.asarray(positions, np.float32), colours, series))
            if time.monotonic() - self._last >= self.period:
                self._flush_locked()

    def flush(self) -> None:
        with self._lock:
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._last = time.monotonic()
        if not self._frames:
            return
        frames, self._frames = self._frames, []
        t = np.array([f[0] for f in frames])
        nv = {f[1].shape[0] for f in frames}
        if len(nv) == 1:
            colours = None
            if all(f[2] is not None for f in frames):
                colours = np.stack([f[2] for f in frames])
            log_vertex_positions(self.rec, MESH_PATH, t, np.stack([f[1] for f in frames]), colours)
        for key in frames[0][3]:
            vals = [f[3].get(key) for f in frames]
            if all(v is not None and np.shape(v) == np.shape(vals[0]) for v in vals):
                log_series(self.rec, key, t, np.array(vals))
        self.frames_sent += len(frames)
