"""The explorer's Transient panel at server level (and one quick check in a real browser).

A real viser server on a free port, driven through the GUI handles as viser does for a client's
input (``handle.value = x`` runs the callbacks; ``button.value = True`` is a click). Expected
numbers are cross-method (the same solver calls made directly: ``rotating_model`` without road
springs, ``parse_road``, ``simulate``) or physical (the mean road force carries the static load).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("trimesh")
pytest.importorskip("rerun")

from explorer_helpers import running_explorer, wait_for
from rerun.chunk import RrdReader

from tyremodal.explorer.gui.panels.transient import (
    MAX_FRAMES,
    TransientPanel,
    output_interval,
    road_spec,
)
from tyremodal.explorer.recording import (
    MESH_PATH,
    PATCH_PATH,
    TRANSIENT_SERIES,
    read_properties,
    read_series,
    read_vertex_positions,
)
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.transient.road_profiles import parse_road
from tyremodal.solver.transient.stepping import simulate

N_MODES = 24
LOAD = 3000.0
ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = Path("/usr/bin/chromium")


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=N_MODES) as a:
        a.load.value = LOAD
        assert a.wait_idle(120) and a.error is None, a.error
        assert a.result.bundle.basis.load == pytest.approx(LOAD, rel=1e-6)
        yield a


@pytest.fixture(scope="module")
def panel(app):
    return next(p for p in app.panels if isinstance(p, TransientPanel))


def run_to_end(app, panel, timeout=60.0):
    done = panel.completed
    panel.run_button.value = True  # a click
    assert app.wait_idle(timeout)
    assert panel.completed == done + 1, panel.status.content
    assert wait_for(lambda: panel.presented is panel.run, 20)
    return panel.run


def set_sine(panel, amp_mm=1.0, wavelength=0.2, duration=0.05):
    panel.road_dd.value = "sine"
    panel.sine_amp.value = amp_mm
    panel.sine_wl.value = wavelength
    panel.duration.value = duration
    panel.dt_ms.value = 0.1


@pytest.fixture(scope="module")
def sine_run(app, panel):
    set_sine(panel)
    return run_to_end(app, panel)


def test_road_specs():
    assert road_spec("sine", amplitude_mm=1.0, wavelength_m=0.2) == "sine:amp=0.001,wavelength=0.2"
    assert road_spec("cleat", height_mm=10.0, length_mm=20.0) == "cleat:height=0.01,length=0.02"
    assert road_spec("ISO 8608 random", road_class="D", seed=3) == "iso8608:class=D,seed=3"
    assert road_spec("flat") == "flat" and road_spec("thesis example") == "thesis"
    for spec in ("flat", "thesis", road_spec("ISO 8608 random", road_class="A", seed=1)):
        parse_road(spec, speed_rad_s=50.0)  # every GUI choice is a valid solver spec
    # 10 kHz output for short runs; at most MAX_FRAMES saved steps for long ones
    assert output_interval(0.05, 1e-4) == 1 and output_interval(0.05, 1e-5) == 10
    assert 10.0 / 1e-4 / output_interval(10.0, 1e-4) + 1 <= MAX_FRAMES


def test_a_run_reaches_the_state(app, panel, sine_run):
    run = sine_run
    res = run.result
    assert run.nframes == 501 and res.time[-1] == pytest.approx(0.05, abs=1e-12)
    assert res.road == "sine:amp=0.001,wavelength=0.2"
    assert run.params == app.result.params and run.params.load_n == LOAD
    # physical: over a few road periods the mean road force carries the static hub load
    assert res.total_contact_force.mean() == pytest.approx(LOAD, rel=0.03)
    # cross-method: the same solver calls made directly (rotating model without road springs)
    fast = app.result
    rot = rotating_model(
        fast.bundle.basis, fast.speed, damping=Damping.modal(0.02), centrifugal=True
    )
    assert rot.extra_stiffness is None
    ref = simulate(
        rot,
        duration=0.05,
        dt=1e-4,
        road=parse_road("sine:amp=0.001,wavelength=0.2", speed_rad_s=fast.speed),
    )
    np.testing.assert_allclose(res.contact_force, ref.contact_force, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.hub_force, ref.hub_force, rtol=1e-9, atol=1e-9)
    # shown: summary, scrubber over the saved steps, plots, the 3D view taken
    assert "501 frames" in panel.status.content and "Run" in panel.status.content
    assert panel.time_slider.max == pytest.approx(50.0) and not panel.time_slider.disabled
    assert panel.time_slider.step == pytest.approx(0.1)
    assert panel.plot.image.shape[0] > 300
    assert app.scene_owner is panel and panel.show3d.value
    assert panel.error is None and app.error is None


def test_scrubber_moves_the_displayed_tyre(app, panel, sine_run):
    run = sine_run
    b = run.fast.bundle
    panel.time_slider.value = 0.0
    p0 = panel.shown_positions.copy()
    band0 = [np.array(h.vertices) for h in app.tyre_view._bands]
    panel.time_slider.value = 25.0
    assert panel.shown_index == 250
    p1 = panel.shown_positions
    # the displayed tyre: static shape + exaggerated dynamic displacement Φ η(t) (t = 25 ms)
    scale = float(panel.exaggeration.value)
    assert scale == run.exaggeration and scale >= 1.0
    u_dyn = (b.basis.shapes @ run.result.modal[:, 250]).reshape(-1, 2)[b.surface.nodes]
    u = b.static_u.copy()
    u[:, :2] += scale * u_dyn
    np.testing.assert_allclose(p1, b.surface.reference + u[b.surface.node_of_vertex], atol=1e-12)
    assert np.abs(p1 - p0).max() > 1e-4  # moved visibly (m)
    band1 = [np.array(h.vertices) for h in app.tyre_view._bands]
    assert any(
        a.shape != c.shape or not np.allclose(a, c) for a, c in zip(band0, band1, strict=True)
    )
    assert "t = 25.00 ms" in panel.readout.content
    # the contact patch: the candidate nodes whose contact force is > 0 at that step
    n_on = int((run.result.contact_force[:, 250] > 0).sum())
    assert n_on > 0 and panel._patch.visible
    assert np.asarray(panel._patch.points).shape[0] == 7 * n_on  # line contact across the width

    # the mode animation waits while the panel owns the 3D view
    frames = app.animation.frames
    time.sleep(0.2)
    assert app.animation.frames == frames
    # play / pause
    panel.play_button.value = True
    assert panel.play_button.label == "Pause"
    assert wait_for(lambda: panel.shown_index != 250, 5)
    panel.play_button.value = True
    assert panel.play_button.label == "Play"
    # hand the view back: the mode animation draws again
    panel.show3d.value = False
    assert app.scene_owner is None
    assert wait_for(lambda: app.animation.frames > frames, 5)
    panel.show3d.value = True
    assert app.scene_owner is panel


def test_recording_reads_back(tmp_path, panel, sine_run):
    run = sine_run
    res = run.result
    path = tmp_path / "transient.rrd"
    path.write_bytes(panel.recording_bytes(run))
    assert RrdReader(path).blueprints()  # the default blueprint is stored
    t, fc = read_series(path, TRANSIENT_SERIES[1])
    np.testing.assert_allclose(t, res.time, atol=1e-9)
    np.testing.assert_allclose(fc[:, 0], res.total_contact_force, rtol=1e-6)
    _, hub = read_series(path, TRANSIENT_SERIES[0])
    np.testing.assert_allclose(hub, res.hub_force.T, rtol=1e-6)
    centre = int(res.output_nodes[run.centre_row])
    _, uc = read_series(path, f"transient/node_displacement/node_{centre}")
    np.testing.assert_allclose(uc[:, 1], run.centre_uy(), rtol=1e-6, atol=1e-12)
    # the mesh per frame, about the static shape, with the panel's exaggeration
    tv, pos = read_vertex_positions(path, MESH_PATH)
    assert pos.shape[1] == run.fast.bundle.surface.nvertices
    # frames by the recording's rule: >= 4 per period of every mode drawn, at most 300
    props = read_properties(path)
    assert pos.shape[0] == props["frames"] <= 300
    assert np.diff(tv).max() <= 1.0 / (4 * props["mesh_max_frequency_hz"]) + 1e-9
    b = run.fast.bundle
    k = int(np.argmin(np.abs(res.time - tv[-1])))
    # the mesh draws the modes its frames resolve (up to mesh_max_frequency_hz), no faster ones
    drawn = b.basis.frequencies_hz <= props["mesh_max_frequency_hz"]
    dyn = np.einsum("ncm,m->nc", b.surface_shapes[..., drawn], res.modal[drawn, k])
    expect = b.surface.positions(b.static_u + run.exaggeration * dyn)
    np.testing.assert_allclose(pos[-1], expect, atol=2e-6)  # float32
    # the modes left out (each below 1 % of the largest reach) move it by < 5 % of the peak
    left_out = run.dynamic(k) - dyn
    assert np.abs(left_out).max() < 0.05 * np.abs(run.dynamic(k)).max()
    chunks = [c for c in RrdReader(path).stream().to_chunks() if c.entity_path == "/" + PATCH_PATH]
    assert any(not c.is_static for c in chunks)  # the contact patch per frame
    panel.download.value = True  # a click: sends the same bytes to the clients
    assert f"Run {run.number} logged" in panel.rec_note.content


def test_cancel_stops_a_long_run(app, panel, sine_run):
    """Cancel stops a running transient (how promptly, against the 1.5 s target, is measured
    by ``benchmarks/explorer_latency.py``, not asserted here)."""
    set_sine(panel, duration=10.0)  # 100 000 steps: several seconds
    cancelled = panel.cancelled
    panel.run_button.value = True
    assert wait_for(lambda: panel.progress_fraction > 0.02, 30), panel.status.content
    assert panel.progress.visible and panel.cancel_button.visible
    panel.cancel_button.value = True
    assert app.wait_idle(30)
    assert panel.progress_fraction < 0.9  # it did not just finish
    assert panel.cancelled == cancelled + 1 and "cancelled" in panel.status.content
    assert panel.run is sine_run and panel.pending is None
    assert not panel.progress.visible and not panel.cancel_button.visible
    assert app.worker.is_alive()


def test_slider_and_new_run_supersede_a_running_one(app, panel, sine_run):
    set_sine(panel, duration=10.0)
    sup = panel.superseded
    panel.run_button.value = True
    assert wait_for(lambda: panel.progress_fraction > 0.02, 30)
    # a slider change stops the run; the request stays pending and restarts at the new speed
    app.speed.value = 70.0
    assert wait_for(lambda: panel.superseded == sup + 1, 10)
    assert panel.pending is not None
    assert wait_for(lambda: "restarting" not in panel.status.content, 10)
    # a new Run (short) supersedes the restarted long one
    assert wait_for(lambda: panel.progress_fraction > 0.0, 30)
    panel.duration.value = 0.02
    run = run_to_end(app, panel)
    assert panel.superseded >= sup + 2
    assert run.request.duration == 0.02 and run.nframes == 201
    assert run.params.speed_kmh == 70.0
    app.speed.value = 60.0
    assert app.wait_idle(30)
    assert "press Run to recompute" in panel.intro.content  # the run on screen is at 70 km/h


def test_bad_road_spec_and_unloaded_tyre_show_errors(app, panel):
    shown = panel.shown
    panel.road_dd.value = "custom spec"
    panel.custom.value = "bumpy:height=0.01"
    panel.duration.value = 0.02
    panel.run_button.value = True
    assert app.wait_idle(30)
    assert panel.error is not None and "road 'bumpy' must be" in panel.error
    assert "Error" in panel.status.content and panel.shown is shown
    assert app.error is None and app.worker.is_alive()
    panel.custom.value = "sine:amp=0.001"  # a missing option
    panel.run_button.value = True
    assert app.wait_idle(30)
    assert "needs wavelength" in panel.error
    # an unloaded tyre has no road contact: said so, nothing run
    app.load.value = 0.0
    assert app.wait_idle(60)
    assert "unloaded" in panel.intro.content
    set_sine(panel, duration=0.02)
    panel.run_button.value = True
    assert app.wait_idle(30)
    assert "unloaded" in panel.error and panel.shown is shown
    app.load.value = LOAD
    assert app.wait_idle(60)
    # still serving: the next run works
    run = run_to_end(app, panel)
    assert run.nframes == 201 and panel.error is None


def test_an_uploaded_road_csv_is_run(app, panel):
    """A road CSV from the client: parsed in memory, chosen by name, run (cross-method: the same
    profile through ``simulate`` directly)."""
    from tyremodal.solver.transient.road_profiles import profile_from_csv_text

    text = "x_m,h_m\n" + "".join(
        f"{x:.4f},{0.002 if 0.3 <= x <= 0.35 else 0.0}\n" for x in np.arange(0.0, 4.0, 0.005)
    )
    panel.road_dd.value = "CSV file"
    assert panel.request_run() is None and "upload a road CSV" in panel.error
    name = panel.add_road_upload("bump.csv", text.encode())
    assert name == "upload: bump.csv" and panel.road_file.value == name
    assert name in panel.road_file.options
    panel.duration.value = 0.02
    panel.dt_ms.value = 0.1
    run = run_to_end(app, panel)
    assert run.result.road == "csv:bump.csv" and panel.error is None
    fast = app.result
    rot = rotating_model(
        fast.bundle.basis, fast.speed, damping=Damping.modal(0.02), centrifugal=True
    )
    ref = simulate(rot, duration=0.02, dt=1e-4, road=profile_from_csv_text(text, name="bump.csv"))
    np.testing.assert_allclose(run.result.contact_force, ref.contact_force, rtol=1e-9, atol=1e-9)
    panel.road_dd.value = "sine"


@pytest.mark.slow  # 37 s wall in the quick run at load 16-19 (2 shared cores)
@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium")
def test_run_button_in_chromium(app, panel):
    sync_api = pytest.importorskip("playwright.sync_api")
    set_sine(panel, duration=0.1)
    done = panel.completed
    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=args)
        try:
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(app.url)
            page.wait_for_selector("canvas", timeout=30_000)
            page.get_by_role("tab", name="Transient").click()
            page.get_by_role("button", name="Run transient").click()
            assert wait_for(lambda: panel.completed == done + 1, 60), panel.status.content
            number = panel.run.number
            page.wait_for_function(
                f"document.body.innerText.includes('Run {number} ✓')", timeout=30_000
            )
            assert "1001 frames" in page.inner_text("body")
            page.add_style_tag(content=".mantine-Notifications-root {display: none !important}")
            panel.time_slider.value = 62.0
            time.sleep(1.5)
            out = ROOT / "artifacts" / "explorer-transient.png"
            out.parent.mkdir(exist_ok=True)
            page.screenshot(path=str(out))
        finally:
            browser.close()
