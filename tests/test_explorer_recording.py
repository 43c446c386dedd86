"""rerun recordings round trip: write an ``.rrd``, read it back with ``rerun.chunk.RrdReader``.

The values read back are compared with what was logged (and with the modal formula
u(t) = Re(a Φ z e^{iωt}) at the logged node); a long series logged in several ``send_columns``
calls spans several chunks and must come back whole and in order.
"""

from __future__ import annotations

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
pytest.importorskip("trimesh")

from rerun.chunk import RrdReader  # noqa: E402

from explorer.engine import Engine  # noqa: E402
from explorer.recording import (  # noqa: E402
    MESH_PATH,
    MODAL_PATH,
    NODE_PATH,
    LiveLogger,
    default_blueprint,
    log_mesh,
    log_series,
    log_vertex_positions,
    read_series,
    read_vertex_positions,
    record_mode,
    save_rrd,
)
from explorer.state import Check, Params, RequestSlot  # noqa: E402


@pytest.fixture(scope="module")
def fast():
    slot = RequestSlot()
    gen = slot.submit(Params(n_modes=24, speed_kmh=80.0))
    slot.take()
    return Engine().fast(Params(n_modes=24, speed_kmh=80.0), gen, Check(slot, gen))


def test_mode_recording_round_trip(fast, tmp_path):
    index = 4
    logged = {}

    def build(rec):
        logged.update(record_mode(rec, fast, index, amplitude_fraction=0.05, cycles=2.0))

    path = save_rrd(tmp_path / "mode.rrd", build)
    reader = RrdReader(path)
    assert reader.recordings() and reader.blueprints()  # the default blueprint is stored

    t, eta = read_series(path, MODAL_PATH)
    np.testing.assert_allclose(t, logged["times"], atol=1e-9)
    np.testing.assert_allclose(eta, logged["modal_amplitudes"], rtol=1e-12, atol=1e-15)
    t2, u = read_series(path, NODE_PATH)
    np.testing.assert_allclose(t2, logged["times"], atol=1e-9)
    # cross-method: the node's displacement from the physical complex shape (ComplexModes.physical)
    b = fast.bundle.basis
    shape = fast.modes.physical(b)[:, index]
    nd = logged["node"]
    z = fast.modes.vectors[:, index]
    peak = np.abs(fast.bundle.mode_shape(fast.modes, index)).max()
    a = 0.05 * fast.bundle.radius / peak
    f = fast.modes.frequencies_hz[index]
    t_exact = logged["times"]  # the file keeps time to the nanosecond (checked above)
    expect = a * np.real(
        shape[2 * nd : 2 * nd + 2][None] * np.exp(2j * np.pi * f * t_exact)[:, None]
    )
    np.testing.assert_allclose(u, expect, rtol=1e-9, atol=1e-12)
    assert np.abs(z).max() > 0
    # one period apart, the motion repeats (it is a single complex mode)
    n_per = round(1 / (f * (t_exact[1] - t_exact[0])))
    np.testing.assert_allclose(u[n_per], u[0], atol=1e-9 * np.abs(u).max())

    _, pos = read_vertex_positions(path, MESH_PATH)
    assert pos.shape == logged["positions"].shape
    np.testing.assert_allclose(pos, logged["positions"], atol=1e-6)  # stored as float32


def test_series_spanning_several_chunks(tmp_path):
    t = np.arange(3000) * 1e-3
    f = np.column_stack([np.sin(2 * np.pi * 5 * t), np.cos(2 * np.pi * 3 * t)])

    def build(rec):
        # the transient's future use: contact and hub force series, logged in pieces
        for k in range(0, 3000, 1000):
            log_series(
                rec,
                "transient/hub_force",
                t[k : k + 1000],
                f[k : k + 1000],
                names=["F_x", "F_y"] if k == 0 else None,
            )
        log_series(rec, "transient/contact_force", t, 1000 + 0 * t)

    path = save_rrd(
        tmp_path / "series.rrd", build, blueprint=default_blueprint(series=("transient/hub_force",))
    )
    chunks = [
        c
        for c in RrdReader(path).stream().to_chunks()
        if c.entity_path == "/transient/hub_force" and not c.is_static
    ]
    assert len(chunks) >= 3
    tt, ff = read_series(path, "transient/hub_force")
    np.testing.assert_allclose(tt, t, atol=1e-9)
    np.testing.assert_allclose(ff, f, rtol=1e-15)
    tc, fc = read_series(path, "transient/contact_force")
    assert tc.size == 3000 and np.all(fc == 1000.0)


def test_static_topology_does_not_hide_the_frames(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    frames = np.stack([v + k for k in range(5)])

    def build(rec):
        log_mesh(rec, "m", np.array([[0, 1, 2]]))
        log_vertex_positions(rec, "m", np.arange(5) * 0.1, frames)

    path = save_rrd(tmp_path / "m.rrd", build)
    _, p = read_vertex_positions(path, "m")
    np.testing.assert_allclose(p, frames)
    static = [
        c for c in RrdReader(path).stream().to_chunks() if c.entity_path == "/m" and c.is_static
    ]
    names = static[0].to_record_batch().schema.names
    assert "Mesh3D:triangle_indices" in names and "Mesh3D:vertex_positions" not in names


def test_live_logger_batches_frames(fast, tmp_path):
    rec = rr.RecordingStream("tyre-modal-test")
    path = tmp_path / "live.rrd"
    rec.save(str(path))
    live = LiveLogger(rec, period=10.0)
    s = fast.bundle.surface
    for k in range(6):
        live.push(0.05 * k, s, s.reference + k * 1e-3, None, {MODAL_PATH: np.full(3, k)})
    live.flush()
    rec.flush()
    rec.disconnect()
    t, eta = read_series(path, MODAL_PATH)
    np.testing.assert_allclose(t, 0.05 * np.arange(6), atol=1e-9)
    np.testing.assert_allclose(eta[:, 0], np.arange(6))
    assert live.frames_sent == 6


def test_transient_recording_round_trip(fast, tmp_path):
    """``record_transient`` (used by ``tyremodal simulate --rrd``): the series come back."""
    from types import SimpleNamespace

    from explorer.recording import TRANSIENT_SERIES, record_transient

    b = fast.bundle.basis
    nt = 400
    t = np.arange(nt) * 1e-4
    modal = 1e-4 * np.sin(2 * np.pi * 50 * t)[None] * np.linspace(1, 0.1, b.nmodes)[:, None]
    res = SimpleNamespace(
        time=t,
        modal=modal,
        hub_force=np.vstack([10 * np.sin(300 * t), 3000 + 50 * np.cos(300 * t)]),
        total_contact_force=3000 + 50 * np.cos(300 * t),
        patch_length=0.1 + 0.001 * np.sin(300 * t),
        output_nodes=np.array([int(b.tread_nodes[0])]),
        displacement=1e-5 * np.ones((1, 2, nt)),
        road="flat",
        speed=22.0,
        belt_speed=6.6,
        rolling_radius=0.3,
        dt=1e-4,
    )
    path = record_transient(res, b, path=tmp_path / "transient.rrd", max_frames=50)
    tt, f_hub = read_series(path, TRANSIENT_SERIES[0])
    np.testing.assert_allclose(tt, t, atol=1e-9)
    np.testing.assert_allclose(f_hub, res.hub_force.T, rtol=1e-15)
    _, f_c = read_series(path, TRANSIENT_SERIES[1])
    np.testing.assert_allclose(f_c[:, 0], res.total_contact_force, rtol=1e-15)
    _, pos = read_vertex_positions(path, MESH_PATH)
    # the frame rule (4 per period of the fastest mode drawn), here capped at max_frames = 50
    f_max = b.frequencies_hz.max()
    assert 4 * f_max * t[-1] + 1 > 50
    assert pos.shape[0] == 50 and pos.shape[2] == 3
