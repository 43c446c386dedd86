"""rerun recordings of the explorer: meshes and time series, saved as ``.rrd`` or streamed live.

A recording explains itself to a reviewer who opens it in rerun's own viewer: it states its up
axis, carries a blueprint that shows every logged entity (with units in the view and series
names), a text view with the run's description, and recording properties (preset, speed, load,
pressure, damping, road, time step, modes, exaggeration, solver version) that a script reads back
with :func:`read_properties`.

Conventions
-----------
* **Coordinates**: the model's own frame, logged as ``ViewCoordinates.RIGHT_HAND_Y_UP`` (static)
  at the 3D view's origin ``/tyre``: x along the road (the patch centre is at x = 0), y up
  (the road normal; the contact patch is at β = −90°, below the axle), z along the axle. Nothing
  is rotated for display.
* **Timelines**: ``time`` is physical time (a duration, s). The live stream adds
  ``display_time`` (wall-clock seconds since the stream started), distinct from physical time.
* **Application ids**, one per kind of recording so that the viewer keeps one blueprint each:
  ``tyre-modal-transient`` (``simulate --rrd``, the transient panel), ``tyre-modal-mode`` (one
  mode's animation), ``tyre-modal-live`` (``explore --rerun``).
* **Mesh**: topology and vertex normals are logged once (static, normals of the first frame);
  vertex positions and colours per frame with ``rr.send_columns`` (static vertex positions would
  shadow the temporal ones).
* **Frames** (:func:`frame_indices`): at least :data:`FRAMES_PER_PERIOD` frames per period of
  the highest mode drawn on the mesh, never more than ``max_frames``. When the cap binds, the
  modes faster than (frame rate / 4) are left out of the mesh (they would alias) and the
  description says so; every mode stays in the modal series at the full time step.
* **Series**: ``rr.Scalars`` columns, several scalars per row giving several lines, named once
  with ``rr.SeriesLines`` (names carry units, e.g. ``F_y [N]``).
"""

from __future__ import annotations

import atexit
import math
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from tyremodal.solver.rolling.speed import KMH_PER_M_S
from tyremodal.solver.static.road_contact import patch_points

__all__ = [
    "APP_LIVE",
    "APP_MODE",
    "APP_TRANSIENT",
    "DISPLAY_TIMELINE",
    "FRAMES_PER_PERIOD",
    "TIMELINE",
    "LiveLogger",
    "blueprint_views",
    "default_blueprint",
    "frame_indices",
    "live_blueprint",
    "log_mesh",
    "log_run_properties",
    "log_series",
    "log_static_scene",
    "log_vertex_positions",
    "mode_animation",
    "mode_blueprint",
    "new_recording",
    "read_properties",
    "read_series",
    "read_vertex_positions",
    "record_mode",
    "record_transient",
    "rerun_executable",
    "rrd_bytes",
    "save_rrd",
    "start_live",
    "stop_viewers",
    "transient_blueprint",
    "turbo_colours",
    "vertex_normals",
]

TIMELINE = "time"
DISPLAY_TIMELINE = "display_time"
APP_TRANSIENT = "tyre-modal-transient"
APP_MODE = "tyre-modal-mode"
APP_LIVE = "tyre-modal-live"
APPLICATION_ID = APP_MODE  # the default of new_recording / save_rrd
FRAMES_PER_PERIOD = 4
PROPERTIES = "run"  # recording properties live at /__properties/run

WORLD = "tyre"
MESH_PATH = "tyre/surface"
PATCH_PATH = "tyre/contact_patch"
DESCRIPTION_PATH = "description"
MODAL_PATH = "series/modal_amplitudes"
NODE_PATH = "series/contact_node_displacement"

TRANSIENT_SERIES = (
    "transient/hub_force",
    "transient/contact_force",
    "transient/patch_length",
    "transient/modal_coordinates",
    "transient/hub_force_dynamic",
    "transient/road_under_patch",
    "transient/node_displacement",
)
_TRANSIENT_VIEW_NAMES = (
    "hub force [N]",
    "contact force [N]",
    "patch length [m]",
    "modal coordinates η [√kg·m]",
    "hub force − mean [N]",
    "road height under the patch [m]",
    "node displacement u [m]",
)


def solver_version() -> str:
    """The installed solver's version string."""
    from tyremodal import solver

    return str(solver.__version__)


def new_recording(application_id: str = APPLICATION_ID, *, recording_id: str | None = None):
    """A fresh recording stream (not the global one: several may coexist)."""
    return rr.RecordingStream(application_id, recording_id=recording_id)


# ---------------------------------------------------------------------------------------------
# blueprints


def _eye(radius: float) -> rrb.EyeControls3D:
    """A camera beside and slightly above the tyre, looking at the lower half (patch in view).

    The tyre (radius R, axle along z, y up) is seen from the +z side at 30° off the axle, from
    0.35 R above the axle, looking at a point 0.35 R below it.
    """
    r = float(radius)
    return rrb.EyeControls3D(
        kind="Orbital",
        position=(1.3 * r, 0.35 * r, 2.6 * r),
        look_target=(0.0, -0.35 * r, 0.0),
        eye_up=(0.0, 1.0, 0.0),
    )


def _layout(
    *,
    radius: float,
    series: Sequence[tuple[str, str]],
    text: bool,
    playback_speed: float,
    title: str,
    timeline: str = TIMELINE,
) -> rrb.Blueprint:
    views = [rrb.TimeSeriesView(origin=f"/{path}", name=name) for path, name in series]
    left = [rrb.Spatial3DView(origin=f"/{WORLD}", name=title, eye_controls=_eye(radius))]
    if text:
        left.append(rrb.TextDocumentView(origin=f"/{DESCRIPTION_PATH}", name="run description"))
    main = rrb.Vertical(*left, row_shares=[4, 1]) if len(left) > 1 else left[0]
    parts = [main]
    if views:
        parts.append(rrb.Vertical(*views))
    return rrb.Blueprint(
        rrb.Horizontal(*parts, column_shares=[3, 2]) if len(parts) > 1 else main,
        rrb.TimePanel(
            state="collapsed", timeline=timeline, playback_speed=playback_speed, loop_mode="all"
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def default_blueprint(
    mesh_origin: str = WORLD,
    series: Sequence[str] = (MODAL_PATH, NODE_PATH),
    *,
    radius: float = 0.3,
) -> rrb.Blueprint:
    """3D view of the tyre beside one time-series view per series entity (named by its path)."""
    return _layout(
        radius=radius,
        series=[(s, s.rsplit("/", 1)[-1].replace("_", " ")) for s in series],
        text=False,
        playback_speed=1.0,
        title="tyre",
    )


def mode_blueprint(*, radius: float = 0.3, frequency_hz: float = 100.0) -> rrb.Blueprint:
    """The mode animation: the tyre, its modal amplitudes and the node's displacement.

    Played back looping, slowed so that one period of the mode takes about 2 s.
    """
    speed = 1.0 / (2.0 * max(abs(float(frequency_hz)), 1.0))
    return _layout(
        radius=radius,
        series=[(MODAL_PATH, "modal amplitudes η [√kg·m]"), (NODE_PATH, "node displacement [m]")],
        text=True,
        playback_speed=speed,
        title="tyre (mode shape, exaggerated)",
    )


def transient_blueprint(
    *, radius: float = 0.3, duration: float = 0.5, road: bool = True
) -> rrb.Blueprint:
    """The tyre and its description beside every transient series (units in the view names).

    Played back looping so that the run (``duration`` s) takes about 20 s.
    """
    named = dict(zip(TRANSIENT_SERIES, _TRANSIENT_VIEW_NAMES, strict=True))
    order = [0, 4, 1, 2, 5, 6, 3]  # forces first, then the patch, the road, nodes, modes
    series = [
        (TRANSIENT_SERIES[k], named[TRANSIENT_SERIES[k]])
        for k in order
        if road or TRANSIENT_SERIES[k] != "transient/road_under_patch"
    ]
    return _layout(
        radius=radius,
        series=series,
        text=True,
        playback_speed=max(float(duration), 1e-3) / 20.0,
        title="tyre (dynamic displacement exaggerated)",
    )


def live_blueprint(*, radius: float = 0.3) -> rrb.Blueprint:
    """The live explorer stream: the tyre and the named modal amplitudes, on the display time."""
    return _layout(
        radius=radius,
        series=[(MODAL_PATH, "modal amplitudes η [√kg·m]")],
        text=True,
        playback_speed=1.0,
        title="tyre (live)",
        timeline=DISPLAY_TIMELINE,
    )


def blueprint_views(path) -> list[dict]:
    """The views of an ``.rrd``'s stored blueprint(s): ``{"kind", "name", "origin"}`` each.

    ``kind`` is rerun's view class (``"3D"``, ``"TimeSeries"``, ``"TextDocument"``), ``origin``
    the entity path the view shows (with everything under it: ``$origin/**``).
    """
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    keys = {"class_identifier": "kind", "display_name": "name", "space_origin": "origin"}
    views: dict[str, dict] = {}
    for store in reader.blueprints():
        for c in reader.stream(store=store).to_chunks():
            parts = c.entity_path.strip("/").split("/")
            if len(parts) != 2 or parts[0] != "view":
                continue
            rb = c.to_record_batch()
            v = views.setdefault(c.entity_path, {"kind": None, "name": None, "origin": None})
            for col in rb.schema.names:
                field = col.rsplit(":", 1)[-1]
                if col.startswith("ViewBlueprint:") and field in keys:
                    vals = [x for x in rb.column(col).to_pylist() if x]
                    if vals:
                        v[keys[field]] = vals[-1][0]
    return list(views.values())


# ---------------------------------------------------------------------------------------------
# logging primitives


def _times(times, timeline: str = TIMELINE) -> rr.TimeColumn:
    return rr.TimeColumn(timeline, duration=np.asarray(times, dtype=float))


def log_view_coordinates(rec) -> None:
    """The 3D space's convention: right-handed, Y up (static, at the view origin)."""
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)


def vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals (V, 3): the area-weighted sum of the adjacent faces' normals.

    n_v = Σ_f∋v (p1 − p0) × (p2 − p0), normalised; a vertex on no face gets (0, 1, 0).
    """
    p = np.asarray(positions, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    t = p[f]
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])  # (F, 3), length 2 × area
    n = np.zeros_like(p)
    for k in range(3):
        n += np.stack(
            [np.bincount(f[:, k], weights=fn[:, c], minlength=p.shape[0]) for c in range(3)],
            axis=1,
        )
    norm = np.linalg.norm(n, axis=1)
    out = np.tile([0.0, 1.0, 0.0], (p.shape[0], 1))
    ok = norm > 0
    out[ok] = n[ok] / norm[ok, None]
    return out


# Google's Turbo colour map (A. Mikhailov, Apache-2.0) at 33 evenly spaced knots, as tabulated in
# matplotlib's ``turbo`` (0-255); linear in between: within 3.3/255 of the 256-entry table.
_TURBO_KNOTS = np.array(
    [
        (48, 18, 59),
        (57, 42, 115),
        (64, 64, 162),
        (68, 86, 199),
        (70, 107, 227),
        (70, 128, 246),
        (66, 148, 255),
        (55, 168, 250),
        (40, 188, 235),
        (28, 205, 216),
        (24, 221, 194),
        (31, 233, 175),
        (50, 242, 152),
        (78, 249, 125),
        (109, 254, 98),
        (139, 255, 75),
        (164, 252, 60),
        (185, 246, 53),
        (205, 236, 52),
        (223, 223, 55),
        (238, 207, 58),
        (248, 190, 57),
        (253, 172, 52),
        (254, 150, 43),
        (251, 126, 33),
        (244, 102, 23),
        (235, 80, 14),
        (223, 63, 8),
        (208, 47, 5),
        (190, 33, 2),
        (169, 22, 1),
        (146, 11, 1),
        (122, 4, 3),
    ],
    dtype=float,
)
_LUT_SIZE = 256
_lut: np.ndarray | None = None


def _turbo_lut() -> np.ndarray:
    global _lut
    if _lut is None:
        x = np.linspace(0.0, 1.0, _LUT_SIZE)
        knots = np.linspace(0.0, 1.0, _TURBO_KNOTS.shape[0])
        rgb = np.stack([np.interp(x, knots, _TURBO_KNOTS[:, c]) for c in range(3)], axis=1)
        _lut = np.rint(rgb).astype(np.uint8)
    return _lut


def turbo_colours(scalar: np.ndarray, vmax: float) -> np.ndarray:
    """RGB (…, 3) uint8 of the Turbo map at 0.08 + 0.87 · clip(scalar / vmax, 0, 1).

    The same mapping as ``tyremodal.explorer.gui.scene.vertex_colours`` (matplotlib's ``turbo``)
    from a 256-entry table, without importing matplotlib.
    """
    s = np.asarray(scalar, dtype=float)
    t = 0.08 + 0.87 * np.clip(s / max(float(vmax), 1e-300), 0.0, 1.0)
    return _turbo_lut()[np.rint(t * (_LUT_SIZE - 1)).astype(np.intp)]


def log_mesh(rec, path: str, faces: np.ndarray, *, normals=None, albedo=(180, 180, 190)) -> None:
    """The mesh's topology (and vertex normals), once (static); vertex positions come per frame."""
    fields = {
        "triangle_indices": np.asarray(faces, dtype=np.uint32),
        "albedo_factor": albedo,
    }
    if normals is not None:
        fields["vertex_normals"] = np.asarray(normals, dtype=np.float32)
    rec.log(path, rr.Mesh3D.from_fields(**fields), static=True)


def log_vertex_positions(
    rec, path: str, times, positions, colors=None, *, extra_times: Sequence = ()
) -> None:
    """Vertex positions (nt, V, 3) (and optional colours (nt, V, 3|4)) at ``times`` (s).

    ``extra_times`` are further time columns (e.g. the live display time), one value per frame.
    """
    pos = np.asarray(positions, dtype=np.float32)
    nt, nv = pos.shape[0], pos.shape[1]
    fields = {"vertex_positions": pos.reshape(-1, 3)}
    if colors is not None:
        fields["vertex_colors"] = np.asarray(colors, dtype=np.uint8).reshape(nt * nv, -1)
    rec.send_columns(
        path,
        indexes=[_times(times), *extra_times],
        columns=rr.Mesh3D.columns(**fields).partition(lengths=[nv] * nt),
    )


def log_series(
    rec, path: str, times, values, *, names: Sequence[str] | None = None, extra_times=()
) -> None:
    """A time series: ``values`` (nt,) or (nt, k) at ``times`` (s); k lines named ``names``."""
    v = np.asarray(values, dtype=float)
    if names is not None:
        rec.log(path, rr.SeriesLines(names=list(names)), static=True)
    rec.send_columns(
        path, indexes=[_times(times), *extra_times], columns=rr.Scalars.columns(scalars=v)
    )


def log_static_scene(rec, surface, *, road_y=None, patch=None, root: str = WORLD) -> list[str]:
    """Rim, road plane (a thin slab under y = road_y, along x and z) and contact patch (static).

    Logged under ``root`` (default ``tyre``: ``tyre/rim``, ``tyre/road``, ``tyre/contact_patch``).
    Returns the entity paths logged.
    """
    logged = []
    if surface.rim_vertices.size:
        logged.append(f"{root}/rim")
        rec.log(
            f"{root}/rim",
            rr.Mesh3D(
                vertex_positions=surface.rim_vertices,
                triangle_indices=surface.rim_faces,
                vertex_normals=vertex_normals(surface.rim_vertices, surface.rim_faces),
                albedo_factor=(150, 155, 165),
            ),
            static=True,
        )
    if road_y is not None:
        r = surface.radius
        logged.append(f"{root}/road")
        rec.log(
            f"{root}/road",
            rr.Boxes3D(
                centers=[[0.0, road_y - 0.005, 0.0]],
                half_sizes=[[1.2 * r, 0.005, max(surface.width, 0.1)]],
                colors=[(150, 150, 140)],
                fill_mode="solid",
            ),
            static=True,
        )
    if patch is not None and len(patch):
        logged.append(f"{root}/contact_patch")
        rec.log(
            f"{root}/contact_patch",
            rr.Points3D(patch, colors=[(230, 40, 40)], radii=0.003),
            static=True,
        )
    return logged


def log_run_properties(rec, name: str, properties: dict) -> None:
    """Recording name and properties (``/__properties/run``): numbers and strings only."""
    rec.send_recording_name(name)
    rec.send_property(PROPERTIES, rr.AnyValues(**properties))


def read_properties(path) -> dict:
    """The run properties of an ``.rrd`` (see :func:`log_run_properties`), plus its ``name``."""
    out: dict = {}
    for c in _chunks(path, f"/__properties/{PROPERTIES}"):
        for row in c.to_record_batch().to_pylist():
            for k, v in row.items():
                if k.startswith("rerun.controls") or v is None:
                    continue
                out[k] = v[0] if isinstance(v, list) and len(v) == 1 else v
    for c in _chunks(path, "/__properties"):
        for row in c.to_record_batch().to_pylist():
            if row.get("RecordingInfo:name"):
                out["name"] = row["RecordingInfo:name"][0]
    return out


# ---------------------------------------------------------------------------------------------
# frame sampling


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
# mode animation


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


def _node_label(coords: np.ndarray, node: int) -> str:
    """Where a node is: its angle β from +x (deg, −90° at the patch) and, in 3D, its z."""
    c = np.asarray(coords[node], dtype=float)
    beta = math.degrees(math.atan2(c[1], c[0]))
    where = f"tread at {beta:+.0f}°"
    if c.size > 2 and abs(c[2]) > 1e-9:
        where += f", z = {c[2] * 1e3:+.0f} mm"
    return where


def _modal_name(basis, k: int) -> str:
    return f"η{int(k)} ({basis.frequencies_hz[k]:.1f} Hz, n={int(basis.n[k])}) [√kg·m]"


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
    names = [_modal_name(basis, k) for k in part]
    log_series(rec, MODAL_PATH, times, eta, names=names)
    nd = tread_node_at(basis, -np.pi / 2) if node is None else int(node)
    dim = basis.dim
    rows = basis.shapes[dim * nd : dim * nd + dim]  # (dim, m)
    u_node = a * np.real((rows @ z)[None, :] * phase[:, None])
    where = _node_label(basis.coords, nd)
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


# ---------------------------------------------------------------------------------------------
# transient


def _surface_of(basis):
    """The display surface of a basis's preset (None when the preset cannot be found)."""
    from tyremodal.solver.fe.mesh import ring_mesh, torus_mesh
    from tyremodal.solver.presets import PresetError, load_preset

    from .gui.scene import surface_for

    try:
        preset = load_preset(basis.model)
    except (PresetError, OSError):  # a custom preset not on the search path: series only
        return None
    mesh = ring_mesh(preset) if preset.kind == "ring" else torus_mesh(preset)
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
    exaggeration: float | None = None,
    max_frames: int = 300,
    max_modes: int = 12,
    static_u: np.ndarray | None = None,
    road_y: float | None = None,
    road=None,
    damping=None,
):
    """Log a transient response (``tyremodal.solver.transient.stepping.TransientResult``) to rerun.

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
    the properties. Writes ``path`` (.rrd, with :func:`transient_blueprint`) or logs into
    ``rec``. Returns the path (or None).
    """
    t = np.asarray(res.time, dtype=float)
    dim = res.hub_force.shape[0]
    comps = "xyz"[:dim]
    profile = _road_profile(res, road)
    surf = surface if surface is not None else _surface_of(basis)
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
            r, TRANSIENT_SERIES[3], t, modal[top].T, names=[_modal_name(basis, k) for k in top]
        )
        for k, nd in enumerate(np.asarray(res.output_nodes)):
            where = _node_label(basis.coords, int(nd))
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
        indexes=[_times(times)],
        columns=rr.Points3D.columns(
            positions=np.concatenate(pts).astype(np.float32) if pts else np.zeros((0, 3))
        ).partition(lengths=counts),
    )
    rec.log(PATCH_PATH, rr.Points3D.from_fields(colors=[(230, 40, 40)], radii=0.003), static=True)


# ---------------------------------------------------------------------------------------------
# files


def save_rrd(
    path,
    build: Callable,
    *,
    blueprint: rrb.Blueprint | None = None,
    application_id: str = APPLICATION_ID,
    recording_id: str | None = None,
) -> Path:
    """Make a recording with ``build(rec)`` and write it to ``path`` (.rrd)."""
    path = Path(path)
    rec = new_recording(application_id, recording_id=recording_id)
    rec.save(str(path), default_blueprint=blueprint or default_blueprint())
    try:
        build(rec)
        rec.flush()
    finally:
        rec.disconnect()
    return path


def rrd_bytes(
    build: Callable,
    *,
    blueprint: rrb.Blueprint | None = None,
    application_id: str = APPLICATION_ID,
) -> bytes:
    """The bytes of an ``.rrd`` recording made with ``build(rec)`` (for a download button)."""
    with tempfile.TemporaryDirectory(prefix="tyremodal-rrd-") as tmp:
        p = save_rrd(
            Path(tmp) / "recording.rrd", build, blueprint=blueprint, application_id=application_id
        )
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

_viewers: list[subprocess.Popen] = []


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False


def rerun_executable() -> str:
    """Path of the ``rerun`` binary that comes with rerun-sdk (the one ``rerun_cli`` runs).

    Started directly, not through ``python -m rerun_cli`` (a wrapper whose child would outlive
    a terminated wrapper and keep listening).
    """
    import os

    import rerun_cli

    if "RERUN_CLI_PATH" in os.environ:
        return os.environ["RERUN_CLI_PATH"]
    here = Path(rerun_cli.__file__).parent
    bundled = here / "Rerun.app" / "Contents" / "MacOS" / "Rerun"
    exe = bundled if sys.platform == "darwin" and bundled.exists() else here / "rerun"
    exe = exe.with_suffix(".exe") if sys.platform.startswith("win") else exe
    if not exe.exists():
        raise RuntimeError(f"the rerun viewer binary is missing at {exe} (reinstall rerun-sdk)")
    return str(exe)


def stop_viewers() -> None:
    """Stop the viewer processes :func:`start_live` started (also run at interpreter exit)."""
    while _viewers:
        proc = _viewers.pop()
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)


atexit.register(stop_viewers)


def start_live(
    mode: str,
    *,
    host: str = "127.0.0.1",
    grpc_port: int | None = None,
    web_port: int | None = None,
    blueprint: rrb.Blueprint | None = None,
    timeout: float = 20.0,
):
    """A recording streaming live: ``"spawn"`` (native viewer) or ``"serve"`` (web viewer).

    The SDK's own ``spawn``/``serve_grpc`` listen on every interface (0.0.0.0) and take no bind
    address, so the viewer process (:func:`rerun_executable`) is started here with ``--bind HOST``
    (``--serve-web`` for ``"serve"``: its gRPC proxy and web viewer both listen on ``host``
    only) and the recording connects to it. ``grpc_port`` defaults to rerun's 9876 (where the
    transient panel's recordings go too; ``"spawn"`` reuses a viewer already listening there),
    ``web_port`` to 9090. Returns (recording, message for the user); the viewer process ends
    with :func:`stop_viewers` or at exit.
    """
    if mode not in ("spawn", "serve"):
        raise ValueError(f"rerun mode {mode!r} must be 'spawn' or 'serve'")
    rec = new_recording(APP_LIVE)
    bp = blueprint or live_blueprint()
    grpc_port = 9876 if grpc_port is None else int(grpc_port)
    url = f"rerun+http://{host}:{grpc_port}/proxy"
    reuse = mode == "spawn" and _listening(host, grpc_port)
    if mode == "serve" and _listening(host, grpc_port):
        raise RuntimeError(f"port {grpc_port} on {host} is in use: cannot serve rerun there")
    if not reuse:
        cmd = [rerun_executable(), "--bind", host, "--port", str(grpc_port)]
        if mode == "serve":
            cmd += ["--serve-web", "--web-viewer-port", str(web_port or 9090)]
        else:
            cmd += ["--expect-data-soon"]
        proc = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        _viewers.append(proc)
        deadline = time.monotonic() + timeout
        while not _listening(host, grpc_port):
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace").strip() if proc.stderr else ""
                last = err.splitlines()[-1] if err else f"exit status {proc.returncode}"
                hint = " (no display? try --rerun serve)" if mode == "spawn" else ""
                raise RuntimeError(f"the rerun viewer ({' '.join(cmd[1:])}) exited{hint}: {last}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"the rerun viewer did not listen on {host}:{grpc_port}")
            time.sleep(0.1)
    rec.connect_grpc(url, default_blueprint=bp)
    if mode == "spawn":
        return rec, f"rerun viewer at {url}" + (" (already running)" if reuse else "")
    web = f"http://{host}:{web_port or 9090}/?url={url.replace('+', '%2B')}"
    return rec, f"rerun web viewer: {web} (gRPC {url})"


class LiveLogger:
    """Buffers animation frames and sends them to a live recording in batches (send_columns).

    ``push`` is called by the explorer's animation loop; a batch goes out every ``period`` s.
    Every frame carries two times: physical ``time`` (as given) and ``display_time`` (s since
    the logger started). Each model (surface) gets its own entity ``tyre/model_<k>`` with its
    topology, normals, rim, road and patch logged once; switching models clears the previous
    one at that moment instead of overwriting the topology under its earlier frames.
    """

    def __init__(self, rec, *, period: float = 0.5):
        self.rec = rec
        self.period = period
        self._lock = threading.Lock()
        self._frames: list = []
        self._surface_id = None
        self._root: str | None = None
        self._paths: list[str] = []
        self._models = 0
        self._t0 = time.monotonic()
        self._last = self._t0
        self._last_times = (0.0, 0.0)
        self.frames_sent = 0

    @property
    def mesh_path(self) -> str | None:
        """Entity path of the current model's surface mesh."""
        return None if self._root is None else f"{self._root}/surface"

    def push(
        self,
        t: float,
        surface,
        positions,
        colours,
        series: dict,
        *,
        basis=None,
        contact=None,
        description: str | None = None,
    ) -> None:
        """Queue one frame at physical time ``t`` (s).

        ``series`` maps entity paths to values (one row per frame); the modal amplitudes at
        :data:`MODAL_PATH` are named from ``basis`` (η_k, frequency, n). ``contact``
        (``scene.ContactGeometry``) adds the road and the static patch of a new model.
        """
        display = time.monotonic() - self._t0
        with self._lock:
            if self._surface_id != id(surface):
                self._flush_locked()
                self._new_model_locked(surface, positions, basis, contact, description)
            self._frames.append((t, display, np.asarray(positions, np.float32), colours, series))
            if time.monotonic() - self._last >= self.period:
                self._flush_locked()

    def _new_model_locked(self, surface, positions, basis, contact, description) -> None:
        rec = self.rec
        if self._root is not None:  # the previous model disappears now, its frames stay
            rec.set_time(TIMELINE, duration=self._last_times[0])
            rec.set_time(DISPLAY_TIMELINE, duration=self._last_times[1])
            for entity in self._paths:
                rec.log(entity, rr.Clear(recursive=False))
            rec.reset_time()
        else:
            log_view_coordinates(rec)
        self._models += 1
        self._root = f"{WORLD}/model_{self._models}"
        log_mesh(
            rec, self.mesh_path, surface.faces, normals=vertex_normals(positions, surface.faces)
        )
        self._paths = [self.mesh_path]
        self._paths += log_static_scene(
            rec,
            surface,
            root=self._root,
            road_y=None if contact is None else contact.road_y,
            patch=contact.patch_points if contact is not None and contact.loaded else None,
        )
        if basis is not None:
            names = [_modal_name(basis, k) for k in range(basis.nmodes)]
            rec.log(MODAL_PATH, rr.SeriesLines(names=names), static=True)
            log_run_properties(
                rec,
                f"live explorer: {basis.model}",
                {
                    "kind": "live",
                    "preset": str(basis.model),
                    "load_n": float(basis.load),
                    "pressure_pa": float(basis.pressure),
                    "n_modes": int(basis.nmodes),
                    "model_number": int(self._models),
                    "solver_version": solver_version(),
                },
            )
        rec.log(
            DESCRIPTION_PATH,
            rr.TextDocument(
                description
                or "Live animation of the explorer's selected mode. Timelines: display_time "
                "(s since the stream started) and time (physical s). Axes: x along the road, "
                "y up, z along the axle.",
                media_type="text/markdown",
            ),
            static=True,
        )
        self._surface_id = id(surface)

    def flush(self) -> None:
        with self._lock:
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._last = time.monotonic()
        if not self._frames:
            return
        frames, self._frames = self._frames, []
        t = np.array([f[0] for f in frames])
        display = rr.TimeColumn(DISPLAY_TIMELINE, duration=np.array([f[1] for f in frames]))
        self._last_times = (float(t[-1]), float(frames[-1][1]))
        nv = {f[2].shape[0] for f in frames}
        if len(nv) == 1:
            colours = None
            if all(f[3] is not None for f in frames):
                colours = np.stack([f[3] for f in frames])
            log_vertex_positions(
                self.rec,
                self.mesh_path,
                t,
                np.stack([f[2] for f in frames]),
                colours,
                extra_times=[display],
            )
        for key in frames[0][4]:
            vals = [f[4].get(key) for f in frames]
            if all(v is not None and np.shape(v) == np.shape(vals[0]) for v in vals):
                log_series(self.rec, key, t, np.array(vals), extra_times=[display])
        self.frames_sent += len(frames)
