"""Logging primitives of the recordings: view coordinates, meshes (topology once, vertex
positions and colours per frame), time series, the static scene, run properties, and the
names of modal and node series.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import rerun as rr

from .conventions import PROPERTIES, TIMELINE, WORLD


def time_column(times, timeline: str = TIMELINE) -> rr.TimeColumn:
    """``times`` (s) as a duration column of ``timeline`` (for ``rr.send_columns``)."""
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
        indexes=[time_column(times), *extra_times],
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
        path, indexes=[time_column(times), *extra_times], columns=rr.Scalars.columns(scalars=v)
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


# ---------------------------------------------------------------------------------------------
# series names


def node_label(coords: np.ndarray, node: int) -> str:
    """Where a node is: its angle β from +x (deg, −90° at the patch) and, in 3D, its z."""
    c = np.asarray(coords[node], dtype=float)
    beta = math.degrees(math.atan2(c[1], c[0]))
    where = f"tread at {beta:+.0f}°"
    if c.size > 2 and abs(c[2]) > 1e-9:
        where += f", z = {c[2] * 1e3:+.0f} mm"
    return where


def modal_name(basis, k: int) -> str:
    """The series name of basis mode ``k``: η_k, its frequency (Hz), n and the unit."""
    return f"η{int(k)} ({basis.frequencies_hz[k]:.1f} Hz, n={int(basis.n[k])}) [√kg·m]"
