"""The explorer's inputs are untrusted (issue 10.8): range checks, whole-request revert, no
server paths, uploads in memory, ``--user-dir`` confinement, every client converging.

A real viser server on a free local port; clients are either the GUI handles (``handle.value =
x`` runs the callbacks, as viser does for a page's input) or raw websocket clients
(:class:`explorer_helpers.WsClient`) that send what a browser page sends, NaN included.
"""

from __future__ import annotations

import builtins
import math
import os
import pathlib
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("trimesh")

from explorer_helpers import WsClient, free_port, running_explorer, settle, wait_for

from tyremodal.explorer.gui.app import SYNC_QUIET_SECONDS, ExplorerApp
from tyremodal.explorer.gui.panels.transient import TransientPanel
from tyremodal.explorer.gui.state import PARAM_FIELDS, InputError, validate
from tyremodal.explorer.gui.userfiles import MAX_UPLOAD_BYTES, Catalogue, UserDir, UserFileError

N_MODES = 24
ROOT = Path(__file__).resolve().parent.parent
RING_TOML = (ROOT / "assets" / "models" / "tyre-ring.toml").read_bytes()


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=N_MODES) as a:
        yield a


def quiet(app):
    """Until the worker is idle and the server has pushed its values after the last input."""
    handles = [h for h, _ in app.control_values()]
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        settle(app)
        time.sleep(SYNC_QUIET_SECONDS + 0.2)
        last_input = max(h.update_timestamp for h in handles)
        if app._sync_due is None and app.worker.wait_idle(0.01) and time.time() - last_input > 0.5:
            break
    else:
        raise AssertionError("the server did not come to rest")
    time.sleep(0.3)  # the pushed messages reach the websocket clients


@pytest.mark.parametrize(
    ("control", "value", "label"),
    [
        ("speed", float("nan"), "Speed (km/h)"),
        ("speed", -1e6, "Speed (km/h)"),
        ("n_modes", 1, "Modes"),
        ("load", float("nan"), "Load (N)"),
        ("load", -50.0, "Load (N)"),
        ("damping", 50.0, "Damping ζ (%)"),
        ("cavity", float("nan"), "Cavity mean radius (m)"),
        ("pressure", float("inf"), "Pressure (kPa)"),
        ("rate", float("nan"), "Rate (cycles/s)"),
        ("amplitude", 1e9, "Amplitude (% of R)"),
    ],
)
def test_bad_values_are_refused_and_nothing_changes(app, control, value, label):
    settle(app)
    params, view, result = app.params, app.view.snapshot(), app.result
    generation = app.slot.generation
    handle = getattr(app, control)
    handle.value = value
    settle(app)
    assert app.params == params and app.result is result
    assert app.slot.generation == generation  # no request was queued
    assert (app.view.rate_hz, app.view.amplitude_pct) == (view.rate_hz, view.amplitude_pct)
    # the widget is back at the server's value; one message names the control and its range
    expected = next(v for h, v in app.control_values() if h is handle)
    assert handle.value == pytest.approx(expected)
    assert label in app.error and "refused" in app.error and "[" in app.error
    assert label in app.model_note.content
    # the server keeps serving, and the animation phase stays a number
    app.speed.value = params.speed_kmh + 1.0
    settle(app)
    assert app.result.params.speed_kmh == params.speed_kmh + 1.0 and app.error is None
    assert math.isfinite(app.animation.phase)
    app.speed.value = params.speed_kmh
    settle(app)


def test_the_field_table_names_control_and_range():
    with pytest.raises(
        InputError, match=r"Modes = 1 refused: must be a whole number in \[12, 120\]"
    ):
        validate({"n_modes": 1}, PARAM_FIELDS)
    with pytest.raises(InputError, match=r"Speed \(km/h\) = nan refused"):
        validate({"speed_kmh": float("nan")}, PARAM_FIELDS)
    assert validate({"speed_kmh": 200, "cavity_radius_m": None}, PARAM_FIELDS) == {
        "speed_kmh": 200.0,
        "cavity_radius_m": None,
    }


def test_nan_over_the_websocket_is_refused_and_the_page_reset(app):
    settle(app)
    page = WsClient(app.url)
    try:
        assert wait_for(lambda: page.shows(app.rate) is not None, 10)
        assert wait_for(lambda: len(app.server.get_clients()) >= 1, 10)
        params = app.params
        page.send(app.rate, float("nan"))
        page.send(app.damping, 55.0)
        page.send(app.n_modes, 1)
        quiet(app)
        assert app.params == params and math.isfinite(app.view.rate_hz)
        assert math.isfinite(app.animation.phase)
        # the page that sent the bad values shows the server's values again
        assert page.shows(app.rate) == pytest.approx(app.view.rate_hz)
        assert page.shows(app.damping) == pytest.approx(params.damping_pct)
        assert page.shows(app.n_modes) == params.n_modes
    finally:
        page.close()


def test_two_clients_converge_on_the_server_values(app):
    """Two pages, one on a slow link (0.2 s): its own input crosses the echo of the other's, so
    without the server's push it would keep showing the other page's older value."""
    settle(app)
    fast, slow = WsClient(app.url), WsClient(app.url, latency=0.2)
    pages = (fast, slow)
    try:
        assert wait_for(lambda: all(p.shows(app.speed) is not None for p in pages), 10)
        assert wait_for(lambda: len(app.server.get_clients()) >= 2, 10)
        for k in range(4):  # crossing pairs: the slow page answers before the echo arrives
            fast.send(app.speed, 100.0 + k)
            fast.send(app.damping, 1.0 + k)
            time.sleep(0.05)
            slow.send(app.speed, 150.0 + k)
            slow.send(app.damping, 5.0 + k)
            time.sleep(0.02)
        barrier = threading.Barrier(2)

        def burst(page, k):  # and a burst of conflicting values from both at once
            barrier.wait()
            for i in range(100):
                page.send(app.speed, float(100 + (7 * i + 3 * k) % 40))
                page.send(app.damping, round(0.5 + ((5 * i + k) % 9) * 0.7, 1))
            time.sleep(0.05 * k)
            page.send(app.speed, 120.0 + 10 * k)

        threads = [threading.Thread(target=burst, args=(p, k)) for k, p in enumerate(pages)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        quiet(app)
        time.sleep(slow.latency)
        p = app.params
        assert app.result.params == p  # the server computed what it holds
        for page in pages:
            assert page.shows(app.speed) == pytest.approx(p.speed_kmh)
            assert page.shows(app.damping) == pytest.approx(p.damping_pct)
        assert app.speed.value == p.speed_kmh and app.damping.value == p.damping_pct
    finally:
        for page in pages:
            page.close()
    app.speed.value = 60.0
    app.damping.value = 2.0
    settle(app)


def test_a_solver_refusal_reverts_the_whole_request(app, monkeypatch):
    """A loaded state (or any request) the solver refuses with a ValueError: the message is
    shown, the result on screen stays, and *every* input returns to it (not only the basis's)."""
    settle(app)
    real = app.engine.fast

    def refusing(params, generation, check, progress=None):
        if params.load_n == 5000.0:
            raise ValueError("load 5000 N: the contact patch leaves the modelled tread")
        if params.damping_pct == 3.3:
            raise ValueError("damping 3.3 %: refused by the solver")
        return real(params, generation, check, progress=progress or (lambda f, t: None))

    monkeypatch.setattr(app.engine, "fast", refusing)
    app.damping.value = 3.0  # accepted and computed
    settle(app)
    shown = app.result
    app.set_params(speed_kmh=77.0, load_n=5000.0)  # one request, refused as a whole
    settle(app)
    assert "contact patch leaves" in app.error
    assert app.result is shown and app.worker.is_alive()
    assert app.params == shown.params  # speed too, not only the basis inputs
    assert app.load.value == shown.params.load_n and app.speed.value == shown.params.speed_kmh
    app.damping.value = 3.3  # a non-basis input the solver refuses ...
    settle(app)
    assert "damping 3.3" in app.error and app.params == shown.params
    assert app.damping.value == 3.0
    app.speed.value = 81.0  # ... does not stay in the parameters to fail the next request
    settle(app)
    assert app.error is None and app.result.params.speed_kmh == 81.0
    assert app.result.params.damping_pct == 3.0
    monkeypatch.undo()
    app.damping.value = 2.0
    app.speed.value = 60.0
    settle(app)
    assert app.error is None


def test_pressure_control_stays_at_zero(app):
    settle(app)
    app.pressure.value = 0.0
    settle(app)
    assert app.result.params.pressure_kpa == 0.0 and app.pressure.visible
    app.pressure.value = 200.0
    settle(app)
    assert app.result.params.pressure_kpa == 200.0 and app.pressure.visible


def test_instability_is_explained_and_the_transient_refused(app):
    """The free seed-ring without centrifugal prestress at 60 km/h: spin softening wins
    (cross-method: Re λ of the engine's complex modes > 0); with it, the ring is stable."""
    settle(app)
    panel = next(p for p in app.panels if isinstance(p, TransientPanel))
    app.model_dd.value = "seed-ring"
    app.centrifugal_box.value = False
    app.speed.value = 60.0
    settle(app)
    res = app.result
    assert res.bundle.preset.name == "seed-ring" and not res.params.centrifugal
    assert res.modes.eigenvalues.real.max() > 0
    head = app.panels[0].head.content
    assert "Unstable at 60 km/h" in head and "spin softening" in head and "Re λ" in head
    assert "Centrifugal prestress" in head
    done = panel.completed
    assert panel.request_run() is not None
    settle(app)
    assert panel.completed == done
    assert "refused at 60 km/h" in panel.error and "unstable mode" in panel.error
    app.centrifugal_box.value = True
    settle(app)
    assert app.result.modes.eigenvalues.real.max() < 0
    assert "Unstable" not in app.panels[0].head.content
    app.model_dd.value = "tyre-ring"
    settle(app)
    assert app.result.bundle.preset.name == "tyre-ring"


# ------------------------------------------------------------------ no server paths


def test_a_model_cannot_name_a_server_path(app):
    settle(app)
    params = app.params
    for name in ("/etc/passwd", "../assets/models/tyre-ring.toml", "tyre-ring.toml"):
        app.model_dd.value = name
        settle(app)
        assert app.params == params and "Preset" in app.error and "refused" in app.error
        assert "passwd" not in app.model_note.content.replace(name, "")
    assert app.model_dd.value == "tyre-ring"


def test_a_custom_road_cannot_read_a_server_file(app, monkeypatch):
    import tyremodal.solver.transient.road_profiles

    def must_not_read(*a, **k):  # pragma: no cover - the assertion is that it is not called
        raise AssertionError("the GUI read a server file")

    monkeypatch.setattr(tyremodal.solver.transient.road_profiles, "profile_from_csv", must_not_read)
    monkeypatch.setattr(pathlib.Path, "open", must_not_read)
    panel = next(p for p in app.panels if isinstance(p, TransientPanel))
    panel.road_dd.value = "custom spec"
    panel.custom.value = "csv:/etc/passwd"
    assert panel.request_run() is None
    assert "csv:PATH" in panel.error and "root" not in panel.error
    panel.custom.value = "CSV:/etc/passwd"
    assert panel.request_run() is None and "upload the CSV" in panel.error
    panel.road_dd.value = "sine"


def test_uploads_parse_in_memory_with_a_size_limit(monkeypatch):
    cat = Catalogue()

    def no_files(*a, **k):
        raise AssertionError("an upload touched the file system")

    monkeypatch.setattr(builtins, "open", no_files)
    monkeypatch.setattr(os, "open", no_files)
    monkeypatch.setattr(pathlib.Path, "read_text", no_files)
    name = cat.add_preset_upload("mine.toml", RING_TOML)
    road = cat.add_road_upload("bump.csv", b"x_m,h_m\n0,0\n0.5,0.002\n1.0,0\n")
    monkeypatch.undo()
    assert name == "upload: mine.toml" and cat.preset(name).kind == "ring"
    assert name in cat.model_names()
    np.testing.assert_array_equal(cat.road(road).h, [0.0, 0.002, 0.0])  # golden: the file's rows
    with pytest.raises(UserFileError, match="limit is 1,000,000 bytes"):
        cat.add_preset_upload("big.toml", b"#" * (MAX_UPLOAD_BYTES + 1))
    with pytest.raises(UserFileError, match="bare file name"):
        cat.add_preset_upload("../x.toml", RING_TOML)
    with pytest.raises(UserFileError, match=r"\.csv file is required"):
        cat.add_road_upload("x.txt", b"0,0\n1,0\n")
    with pytest.raises(ValueError, match="line 3"):
        cat.add_road_upload("bad.csv", b"0,0\n1,0\nfoo,bar\n")


def test_uploads_over_the_websocket(app):
    """A page uploads a preset; a too-big upload is dropped while it arrives, also when the
    page lies about its size (viser would otherwise buffer every part in memory)."""
    settle(app)
    page = WsClient(app.url)
    try:
        assert wait_for(lambda: len(app.server.get_clients()) >= 1, 10)
        states = app.server.gui._current_file_upload_states
        refused = app.refused
        page.upload(app.upload_preset, "big.toml", b"#" * 3_000_000)
        assert wait_for(lambda: app.refused == refused + 1, 10)
        assert "upload refused: 3,000,000 bytes" in app.error and not states
        page.upload(app.upload_preset, "liar.toml", b"#" * 2_000_000, declared=100)
        assert wait_for(lambda: app.refused == refused + 2, 10)
        assert "upload refused" in app.error and not states
        settle(app)
        assert app.params.model == "tyre-ring"
        text = RING_TOML.replace(b'name = "tyre-ring"', b'name = "ws-ring"')
        page.upload(app.upload_preset, "ws-ring.toml", text)
        assert wait_for(lambda: app.params.model == "upload: ws-ring.toml", 10)
        settle(app)
        assert app.result.bundle.preset.name == "ws-ring" and app.error is None
    finally:
        page.close()
    app.model_dd.value = "tyre-ring"
    settle(app)


def test_an_uploaded_preset_is_chosen_and_computed(app):
    settle(app)
    text = RING_TOML.replace(b'name = "tyre-ring"', b'name = "my-ring"')
    assert app.user_input(app.upload_preset, app.add_preset_upload, ("my-ring.toml", text))
    settle(app)
    assert app.result.params.model == "upload: my-ring.toml" and app.error is None
    assert "upload: my-ring.toml" in app.model_dd.options
    app.model_dd.value = "tyre-ring"
    settle(app)
    assert app.result.params.model == "tyre-ring"


def test_a_huge_model_is_refused_before_it_is_built(app, monkeypatch):
    """An uploaded torus with the finest mesh the preset ranges allow (~24 GiB by
    ``tyremodal.solver.memory``'s estimate): refused with the memory it would need, nothing
    allocated."""
    import tyremodal.explorer.gui.engine

    def must_not_build(*a, **k):  # pragma: no cover - the assertion is that it is not called
        raise AssertionError("the explorer started building a model that does not fit")

    for name in ("modal_basis", "build_model", "preset_mesh"):
        monkeypatch.setattr(tyremodal.explorer.gui.engine, name, must_not_build)
    settle(app)
    shown = app.result
    text = (ROOT / "assets" / "models" / "seed-torus.toml").read_text()
    for key, value in (
        ("circumferential_elements", 2000),
        ("section_elements", 400),
        ("wall_elements", 8),
    ):
        text, n = re.subn(rf"(?m)^{key}\s*=\s*\d+", f"{key} = {value}", text)
        assert n == 1, key
    t0 = time.perf_counter()
    assert app.user_input(app.upload_preset, app.add_preset_upload, ("huge.toml", text.encode()))
    settle(app)
    assert time.perf_counter() - t0 < 5.0
    assert app.error is not None and "would need about" in app.error and "GiB" in app.error
    assert "mesh.circumferential_elements = 2000" in app.error
    assert app.result is shown and app.params == shown.params
    assert app.model_dd.value == shown.params.model


def test_user_dir_cannot_escape(tmp_path):
    (tmp_path / "ring.toml").write_bytes(RING_TOML)
    (tmp_path / "road.csv").write_text("0,0\n1,0.001\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "inner.toml").write_bytes(RING_TOML)
    (tmp_path / "evil.toml").symlink_to("/etc/passwd")
    (tmp_path / "big.toml").write_bytes(b"#" * (MAX_UPLOAD_BYTES + 1))
    (tmp_path / ".hidden.toml").write_bytes(RING_TOML)
    d = UserDir(tmp_path)
    assert d.names(".toml") == ["big.toml", "ring.toml"]
    cat = Catalogue(user_dir=d)
    assert cat.preset("dir: ring.toml").kind == "ring"
    assert cat.road("dir: road.csv").h[1] == 0.001
    for bad in ("evil.toml", "../ring.toml", "sub/inner.toml", "/etc/passwd", ".hidden.toml"):
        with pytest.raises(UserFileError):
            d.read_text(bad, suffix=".toml")
        with pytest.raises(UserFileError):
            cat.preset("dir: " + bad)
    with pytest.raises(UserFileError, match="limit"):
        d.read_text("big.toml", suffix=".toml")
    with pytest.raises(UserFileError, match="not a directory"):
        UserDir(tmp_path / "ring.toml")


def test_the_user_dir_is_offered_by_name(tmp_path):
    (tmp_path / "ring.toml").write_bytes(RING_TOML)
    a = ExplorerApp(
        "dir: ring.toml",
        port=free_port(),
        n_modes=N_MODES,
        light=True,
        user_dir=tmp_path,
        speed_kmh=60.0,
        load_n=0.0,
    )
    try:
        assert wait_for(lambda: a.result is not None or a.error, 120) and a.wait_idle(120)
        assert a.error is None, a.error
        assert a.result.bundle.preset.source == "dir: ring.toml"
        assert "dir: ring.toml" in a.model_dd.options and "tyre-ring" in a.model_dd.options
        assert str(tmp_path) not in " ".join(a.model_dd.options)
    finally:
        a.stop()


# ------------------------------------------------------------------ the command line


@pytest.mark.parametrize(
    "args",
    [["--port", "99999"], ["--port", "-1"], ["--host", "256.1.1.1"], ["/etc/passwd"]],
)
def test_explore_refuses_bad_host_and_port_fast(args):
    proc = subprocess.run(
        [sys.executable, "-m", "tyremodal.explorer.cli", "explore", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,  # it answers at once; the bound is for a loaded machine
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in proc.stderr, lines


def test_a_box_being_typed_into_is_not_overwritten_by_the_sync(app):
    """Typing 2300 into the load box: a push of the server's values between two keys (a result
    arriving) must not overwrite the digits being typed (the trial ended at 200 N); the push
    comes once the box rests, with the accepted value."""
    from tyremodal.explorer.gui.app import TYPING_REST_SECONDS

    quiet(app)
    before = float(app.load.value)
    app.load.value = 2300.0  # a client's input: accepted
    assert app.params.load_n == 2300.0
    with app.muted():
        app.load.value = 230.0  # stands in for the client's box, still being typed into
    app.sync_clients()  # a result arriving schedules this push
    assert app.load.value == 230.0  # left alone while the box is being edited
    time.sleep(TYPING_REST_SECONDS + SYNC_QUIET_SECONDS + 0.5)
    deadline = time.monotonic() + 10
    while app.load.value != 2300.0 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert app.load.value == 2300.0  # pushed once the box rested: the accepted value
    app.load.value = before
    quiet(app)
