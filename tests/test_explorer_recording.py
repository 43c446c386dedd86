"""rerun recordings round trip: write an ``.rrd``, read it back with ``rerun.chunk.RrdReader``.

The values read back are compared with what was logged (and with the modal formula
u(t) = Re(a Φ z e^{iωt}) at the logged node); a long series logged in several ``send_columns``
calls spans several chunks and must come back whole and in order.
"""

from __future__ import annotations

import dataclasses
import re
import subprocess

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
pytest.importorskip("trimesh")

from rerun.chunk import RrdReader  # noqa: E402

from tyremodal.explorer.gui.engine import Engine  # noqa: E402
from tyremodal.explorer.gui.state import Check, Params, RequestSlot  # noqa: E402
from tyremodal.explorer.recording import (  # noqa: E402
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

    from tyremodal.explorer.recording import TRANSIENT_SERIES, record_transient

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


# ---------------------------------------------------------------------------------------------
# recordings a reviewer can use: coordinates, blueprint, properties, units, normals


def _store_chunks(path):
    return list(RrdReader(path).stream().to_chunks())


def _entities(path) -> set[str]:
    """Every entity the recording store holds data for (properties aside)."""
    return {
        c.entity_path for c in _store_chunks(path) if not c.entity_path.startswith("/__properties")
    }


def _static(path, entity: str) -> dict:
    """The static components logged at ``entity`` (column name -> first row's value)."""
    out = {}
    for c in _store_chunks(path):
        if c.entity_path == entity and c.is_static:
            rb = c.to_record_batch()
            for name in rb.schema.names:
                if not name.startswith("rerun.controls"):
                    out[name] = rb.column(name).to_pylist()[-1]
    return out


def _series_names(path) -> dict[str, list[str]]:
    out = {}
    for c in _store_chunks(path):
        if c.is_static and "SeriesLines:names" in c.to_record_batch().schema.names:
            out[c.entity_path] = c.to_record_batch().column("SeriesLines:names").to_pylist()[-1]
    return out


def assert_self_explanatory(path, *, kind: str, mesh: str = "/" + MESH_PATH) -> dict:
    """The checks every kind of recording must pass; returns its properties."""
    from tyremodal.explorer.recording import blueprint_views, read_properties

    # view coordinates: right-handed, Y up (Right, Up, Back) at the 3D view's origin
    vc = _static(path, "/tyre")["ViewCoordinates:xyz"]
    np.testing.assert_array_equal(vc, [[3, 1, 6]])  # analytic: rerun's RUB = RIGHT_HAND_Y_UP
    # the blueprint has a view over every logged entity, a 3D view with a camera, a text view
    views = blueprint_views(path)
    origins = [v["origin"] for v in views]
    for e in _entities(path):
        assert any(e == o or e.startswith(o.rstrip("/") + "/") for o in origins), e
    kinds = {v["kind"] for v in views}
    assert {"3D", "TextDocument", "TimeSeries"} <= kinds
    # no view stays empty: every view's origin holds data
    for o in origins:
        assert any(e == o or e.startswith(o + "/") for e in _entities(path)), o
    # every series view and every line carries a unit
    for v in views:
        if v["kind"] == "TimeSeries":
            assert "[" in v["name"] and v["name"].endswith("]"), v
    for entity, names in _series_names(path).items():
        assert names and all(re.search(r"\[[^\]]+\]", n) for n in names), (entity, names)
    # a lit mesh: unit vertex normals, one per vertex, static
    stat = _static(path, mesh)
    normals = np.asarray(stat["Mesh3D:vertex_normals"])
    _, pos = read_vertex_positions(path, mesh)
    assert normals.shape == (pos.shape[1], 3)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)  # analytic
    # and rerun itself reads the file without complaint
    from tyremodal.explorer.recording import rerun_executable

    verify = subprocess.run(
        [rerun_executable(), "rrd", "verify", str(path)], capture_output=True, text=True
    )
    assert verify.returncode == 0, verify.stderr[-2000:]
    props = read_properties(path)
    assert props["kind"] == kind and props["name"]
    assert props["solver_version"] == __import__("solver").__version__
    return props


def test_mode_recording_explains_itself(fast, tmp_path):
    from tyremodal.explorer.recording import APP_MODE, mode_blueprint

    f = float(fast.modes.frequencies_hz[4])
    path = save_rrd(
        tmp_path / "mode.rrd",
        lambda rec: record_mode(rec, fast, 4, cycles=2.0),
        blueprint=mode_blueprint(radius=fast.bundle.radius, frequency_hz=f),
        application_id=APP_MODE,
    )
    props = assert_self_explanatory(path, kind="mode animation")
    p = fast.params
    assert props["preset"] == "tyre-ring" and props["mode_index"] == 4
    np.testing.assert_allclose(props["speed_kmh"], p.speed_kmh, rtol=1e-12)
    np.testing.assert_allclose(props["speed_rad_s"], fast.speed, rtol=1e-12)
    np.testing.assert_allclose(props["mode_frequency_hz"], f, rtol=1e-12)
    np.testing.assert_allclose(props["damping_ratio"], p.damping_pct / 100, rtol=1e-12)
    assert props["n_modes"] == fast.bundle.basis.nmodes
    assert RrdReader(path).recordings()[0].application_id == APP_MODE
    assert "tread at -90°" in _series_names(path)["/" + NODE_PATH][1]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """``tyremodal simulate --rrd``: two runs with the same road seed and one with another."""
    from tyremodal.explorer.cli import main

    d = tmp_path_factory.mktemp("simulate")
    paths = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        paths[name] = d / f"{name}.rrd"
        argv = ["simulate", "tyre-ring", "--speed", "30", "--load", "3000", "--modes", "30"]
        argv += ["--road", f"iso8608:class=C,seed={seed}", "--duration", "0.1"]
        argv += ["--damping", "0.03", "--rrd", str(paths[name]), "--json"]
        assert main(argv) == 0
    return paths


def test_simulate_recording_explains_itself(simulated):
    from tyremodal.explorer.recording import APP_TRANSIENT, TRANSIENT_SERIES, read_properties

    path = simulated["a"]
    props = assert_self_explanatory(path, kind="transient")
    # the run's values (from the command line) come back as properties
    assert props["preset"] == "tyre-ring" and props["n_modes"] == 30
    assert props["road"] == "iso8608:class=C,seed=1" and props["road_seed"] == 1
    np.testing.assert_allclose(props["speed_rad_s"], 30.0, rtol=1e-12)
    np.testing.assert_allclose(
        props["speed_kmh"], 3.6 * 30.0 * props["rolling_radius_m"], rtol=1e-12
    )  # analytic: v = Ω R_e
    np.testing.assert_allclose(props["load_n"], 3000.0, rtol=1e-6)  # load control
    np.testing.assert_allclose(props["damping_ratio"], 0.03, rtol=1e-12)
    np.testing.assert_allclose(props["dt_s"], 1e-4, rtol=1e-12)  # the default step
    np.testing.assert_allclose(props["duration_s"], 0.1, rtol=1e-9)
    np.testing.assert_allclose(props["pressure_pa"], 2e5, rtol=1e-12)  # the preset's
    assert props["exaggeration"] > 1
    assert read_properties(simulated["c"])["road_seed"] == 2
    assert RrdReader(path).recordings()[0].application_id == APP_TRANSIENT
    # the hub force's dynamic part: the full series minus its mean
    _, hub = read_series(path, TRANSIENT_SERIES[0])
    _, dyn = read_series(path, TRANSIENT_SERIES[4])
    np.testing.assert_allclose(dyn, hub - hub.mean(axis=0), atol=1e-9 * np.abs(hub).max())
    # the road under the patch: the ISO 8608 profile at x = 0 (cross-method:
    # tyremodal.solver.transient.road_profiles)
    from tyremodal.solver.transient.road_profiles import heights, parse_road

    t, h = read_series(path, TRANSIENT_SERIES[5])
    prof = parse_road("iso8608:class=C,seed=1", speed_rad_s=30.0)
    v = props["belt_speed_m_s"]
    np.testing.assert_allclose(h[:, 0], heights(prof, np.zeros(1), t, v)[:, 0], atol=1e-12)
    assert np.std(h) > 1e-5  # a class C road is rough (mm): the series is not flat
    # frames: >= 4 per period of the fastest mode drawn on the mesh
    tv, _ = read_vertex_positions(path, MESH_PATH)
    assert tv.size == props["frames"]
    assert np.diff(tv).max() * 4 * props["mesh_max_frequency_hz"] <= 1 + 1e-9


def test_simulate_recordings_are_reproducible(simulated):
    """``rerun rrd verify`` passes; same seed -> ``rrd compare --unordered`` passes, not else."""
    from tyremodal.explorer.recording import rerun_executable

    exe = rerun_executable()
    a, b, c = (str(simulated[k]) for k in "abc")
    verify = subprocess.run([exe, "rrd", "verify", a], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    same = subprocess.run([exe, "rrd", "compare", "--unordered", a, b], capture_output=True)
    assert same.returncode == 0, same.stderr.decode()[-2000:]
    other = subprocess.run([exe, "rrd", "compare", "--unordered", a, c], capture_output=True)
    assert other.returncode != 0  # another seed, another road: the comparison can fail


def test_frame_rule():
    from tyremodal.explorer.recording import frame_indices

    t = np.arange(1001) * 1e-4  # 0.1 s
    idx, f_lim = frame_indices(t, np.array([20.0, 100.0]), max_frames=300)
    assert idx.size == 41  # analytic: ⌈4 · 100 Hz · 0.1 s⌉ + 1
    assert f_lim >= 100.0 * (1 - 1e-12)  # (round-off of the time grid)
    idx, f_lim = frame_indices(t, np.array([2000.0]), max_frames=300)
    assert idx.size == 300 and f_lim < 2000.0  # capped: the 2 kHz mode cannot be drawn
    np.testing.assert_allclose(f_lim, 1 / (4 * np.diff(t[idx]).max()), rtol=1e-12)
    assert frame_indices(t, np.array([1e5]), max_frames=5000)[0].size == t.size  # every step
    with pytest.raises(ValueError, match="frames_per_period"):
        frame_indices(t, np.array([1.0]), frames_per_period=1)


def test_turbo_table_matches_matplotlib():
    mpl = pytest.importorskip("matplotlib")
    from tyremodal.explorer.recording import turbo_colours

    # the same scalar -> colour mapping as tyremodal.explorer.gui.scene.vertex_colours (matplotlib),
    # at the centres of matplotlib's 256 colour bins (where its table is exact)
    t = (np.arange(256) + 0.5) / 256
    t = t[(t >= 0.08) & (t <= 0.95)]
    ours = turbo_colours((t - 0.08) / 0.87, 1.0).astype(float)
    ref = np.asarray(mpl.colormaps["turbo"](t))[:, :3] * 255  # peer code: matplotlib's turbo
    assert np.abs(ours - ref).max() <= 5  # 33 knots, linear, 8-bit rounding: ≤ 2 % per channel
    assert np.all(turbo_colours(np.array([-1.0, 2.0]), 1.0) == turbo_colours(np.array([0, 1]), 1))


def test_vertex_normals_of_an_octahedron():
    from tyremodal.explorer.recording import vertex_normals

    # analytic: on a regular octahedron each vertex ±e_i touches four equal faces placed
    # symmetrically about it, so its normal is ±e_i; faces oriented outward (x·n > 0)
    v = np.vstack([np.eye(3), -np.eye(3)])
    faces = []
    for sx in (0, 3):
        for sy in (1, 4):
            for sz in (2, 5):
                f = [sx, sy, sz]
                nrm = np.cross(v[f[1]] - v[f[0]], v[f[2]] - v[f[0]])
                faces.append(f if nrm @ v[f].mean(axis=0) > 0 else f[::-1])
    n = vertex_normals(v, np.array(faces))
    np.testing.assert_allclose(n, v, atol=1e-12)
    # an unused vertex gets the up direction instead of NaN
    n2 = vertex_normals(np.vstack([v, [[5.0, 5.0, 5.0]]]), np.array(faces))
    np.testing.assert_allclose(n2[-1], [0.0, 1.0, 0.0])


def test_live_recording_explains_itself(fast, tmp_path):
    """The live stream: named modal amplitudes, road and patch, a display timeline, and one
    topology per model (switching clears the old model instead of overwriting its frames)."""
    from tyremodal.explorer.recording import (
        APP_LIVE,
        DISPLAY_TIMELINE,
        live_blueprint,
        new_recording,
    )

    rec = new_recording(APP_LIVE)
    path = tmp_path / "live.rrd"
    rec.save(str(path), default_blueprint=live_blueprint(radius=fast.bundle.radius))
    live = LiveLogger(rec, period=10.0)
    b = fast.bundle
    m = b.basis.nmodes
    for k in range(4):
        live.push(
            0.01 * k,
            b.surface,
            b.surface.reference,
            None,
            {MODAL_PATH: np.full(m, float(k))},
            basis=b.basis,
            contact=b.contact,
        )
    other = dataclasses.replace(b.surface)  # another model's surface (a new object)
    live.push(0.04, other, other.reference, None, {MODAL_PATH: np.zeros(m)}, basis=b.basis)
    live.flush()
    rec.flush()
    rec.disconnect()
    props = assert_self_explanatory(path, kind="live", mesh="/tyre/model_1/surface")
    assert props["preset"] == "tyre-ring" and props["n_modes"] == b.basis.nmodes
    names = _series_names(path)["/" + MODAL_PATH]
    assert len(names) == m and names[0].startswith("η0 (")
    ents = _entities(path)
    assert {"/tyre/model_1/road", "/tyre/model_2/surface"} <= ents
    assert ("/tyre/model_1/contact_patch" in ents) == b.contact.loaded
    chunks = [c for c in _store_chunks(path) if c.entity_path == "/tyre/model_1/surface"]
    cols = {n for c in chunks if not c.is_static for n in c.to_record_batch().schema.names}
    assert DISPLAY_TIMELINE in cols and "time" in cols
    clears = [
        c
        for c in _store_chunks(path)
        if c.entity_path == "/tyre/model_1/surface"
        and "Clear:is_recursive" in c.to_record_batch().schema.names
    ]
    assert clears  # the first model leaves the view when the second arrives


def test_explorer_app_download_and_live_stream(tmp_path):
    """The explorer's own producers: the mode download (``app.recording_bytes``) and the live
    stream fed by the animation loop (with the loaded model's road and patch)."""
    from explorer_helpers import free_port, wait_for

    from tyremodal.explorer.gui.app import ExplorerApp
    from tyremodal.explorer.recording import APP_LIVE, APP_MODE, live_blueprint, new_recording

    app = ExplorerApp(
        "tyre-ring",
        port=free_port(),
        n_modes=24,
        light=True,
        speed_kmh=60.0,  # the old start (unloaded, 60 km/h): these tests build on it
        load_n=0.0,
    )
    try:
        assert wait_for(lambda: app.result is not None or app.error, 120), "no first result"
        app.load.value = 3000.0
        assert app.wait_idle(120) and app.error is None, app.error
        rec = new_recording(APP_LIVE)
        live_path = tmp_path / "live.rrd"
        rec.save(str(live_path), default_blueprint=live_blueprint())
        app.live = LiveLogger(rec, period=0.0)
        assert wait_for(lambda: app.live.frames_sent >= 3, 30, step=0.05)
        mode_path = tmp_path / "mode.rrd"
        mode_path.write_bytes(app.recording_bytes())
    finally:
        app.stop()
    rec.flush()
    rec.disconnect()
    props = assert_self_explanatory(mode_path, kind="mode animation")
    np.testing.assert_allclose(props["load_n"], 3000.0)
    assert RrdReader(mode_path).recordings()[0].application_id == APP_MODE
    assert "/tyre/contact_patch" in _entities(mode_path)  # loaded: the patch is drawn
    live = assert_self_explanatory(live_path, kind="live", mesh="/tyre/model_1/surface")
    assert live["preset"] == "tyre-ring"
    assert {"/tyre/model_1/road", "/tyre/model_1/contact_patch"} <= _entities(live_path)
    assert all(n.startswith("η") for n in _series_names(live_path)["/" + MODAL_PATH])
