"""``.rrd`` files: written from a build function (:func:`save_rrd`, :func:`rrd_bytes`) and
read back (series, vertex positions, run properties) with ``rerun.chunk.RrdReader``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rerun.blueprint as rrb

from .blueprints import default_blueprint
from .conventions import APPLICATION_ID, MESH_PATH, PROPERTIES, TIMELINE, new_recording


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
