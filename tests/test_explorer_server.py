"""The explorer at server level, without a browser: GUI callbacks -> state -> worker -> GUI.

A real viser server runs on a free local port; the tests drive it through the GUI handles, the
way viser does for a client's input (``handle.value = x`` runs the update callbacks). Expected
numbers are cross-method: the same solver calls made directly.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("trimesh")

from explorer_helpers import running_explorer, settle, wait_for

from tyremodal.explorer.gui.panels.base import Panel
from tyremodal.explorer.gui.state import Check, Params, RequestSlot, Superseded, Worker
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import rotating_model

N_MODES = 24


@pytest.fixture(scope="module")
def app():
    with running_explorer(n_modes=N_MODES) as a:
        yield a


def test_first_result_is_the_solver_result(app):
    res = app.result
    b = res.bundle
    assert b.preset.name == "tyre-ring"
    assert b.basis.nmodes == N_MODES  # the ring on a foundation has no rigid-body modes
    # unloaded: R_e = R, the mean tread radius, and Ω = v / R (analytic)
    r = np.mean(np.hypot(*b.basis.coords[b.basis.tread_nodes].T))
    assert res.speed == pytest.approx(res.params.speed_kmh / 3.6 / r, rel=1e-12)
    assert res.params.centrifugal  # the GUI's default: the centrifugal prestress is on
    ref = rotating_model(b.basis, res.speed, damping=Damping.modal(0.02), centrifugal=True).modes()
    np.testing.assert_allclose(res.modes.eigenvalues, ref.eigenvalues, rtol=1e-10)
    assert "n = 2 split" in app.status.content
    assert app.tyre_view.frames > 0  # the animation loop is sending frames


def test_slider_values_reach_the_state(app):
    app.speed.value = 80.0
    app.damping.value = 3.0
    settle(app)
    res = app.result
    assert res.params.speed_kmh == 80.0 and res.params.damping_pct == 3.0
    assert app.params == res.params
    ref = rotating_model(
        res.bundle.basis, res.speed, damping=Damping.modal(0.03), centrifugal=True
    ).modes()
    np.testing.assert_allclose(res.modes.frequencies_hz, ref.frequencies_hz, rtol=1e-10)
    assert f"{res.speed:.2f} rad/s" in app.speed_note.content
    table = app.panels[0].table.content
    assert f"{res.modes.frequencies_hz[0]:.2f}" in table
    # at standstill, uncoupled modal damping gives every mode exactly ζ (analytic)
    app.speed.value = 0.0
    settle(app)
    np.testing.assert_allclose(app.result.modes.damping_ratio, 0.03, rtol=1e-6)
    app.damping.value = 2.0
    app.speed.value = 60.0
    settle(app)


def test_slider_updates_table_and_animation(app):
    """Speed changes on the ring: modes, table and animation follow (their latency against the
    150 ms target is measured by ``benchmarks/explorer_latency.py``, not asserted here)."""
    for v in (61.0, 75.0, 90.0, 120.0, 45.0, 62.0):
        settle(app)
        app.speed.value = v
        assert wait_for(lambda v=v: app.result.params.speed_kmh == v, 30)
        gen = app.result.generation
        assert wait_for(lambda gen=gen: app.animation.shown_generation >= gen, 30)
        assert f"at {v:.0f} km/h" in app.panels[0].head.content


def test_stale_requests_are_dropped(app):
    settle(app)
    started = app.worker.started_count
    fast = app.engine.fast_count
    values = [100.0 + k for k in range(20)]
    for v in values:
        app.speed.value = v
    settle(app)
    computed = app.worker.started_count - started
    assert computed <= 5, computed  # far fewer than 20
    assert app.engine.fast_count - fast <= 5
    assert app.result.params.speed_kmh == values[-1]
    assert app.params.speed_kmh == values[-1]
    assert f"at {values[-1]:.0f} km/h" in app.panels[0].head.content


def test_concurrent_clients_stay_consistent(app):
    """Several clients editing at once (viser runs their callbacks on a thread pool)."""
    settle(app)
    barrier = threading.Barrier(3)

    def speed():
        barrier.wait()
        for v in range(30, 50):
            app.speed.value = float(v)

    def damping():
        barrier.wait()
        for z in np.linspace(1.0, 4.0, 16):
            app.damping.value = float(z)

    def amplitude():
        barrier.wait()
        for a in (2.0, 3.0, 5.0, 6.0):
            app.amplitude.value = a

    threads = [threading.Thread(target=f) for f in (speed, damping, amplitude)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    settle(app)
    res = app.result
    assert res.params == app.params
    assert res.params.speed_kmh == 49.0 and res.params.damping_pct == pytest.approx(4.0)
    assert app.speed.value == 49.0 and app.damping.value == pytest.approx(4.0)
    assert app.view.amplitude_pct == 6.0
    ref = rotating_model(
        res.bundle.basis, res.speed, damping=Damping.modal(0.04), centrifugal=True
    ).modes()
    np.testing.assert_allclose(res.modes.eigenvalues, ref.eigenvalues, rtol=1e-10)
    app.damping.value = 2.0
    app.speed.value = 60.0
    app.amplitude.value = 4.0
    settle(app)


def test_bad_upload_is_shown_and_the_server_lives(app):
    settle(app)
    shown = app.result
    bad = b'[model]\nname = "x"\nkind = "ring"\n[geometry]\nradius_m = -1.0\n'
    assert not app.user_input(app.upload_preset, app.add_preset_upload, ("bad.toml", bad))
    settle(app)
    assert app.error is not None and "geometry.radius_m" in app.error
    assert "Error" in app.model_note.content
    assert app.result is shown and app.params.model == "tyre-ring"
    assert app.model_dd.value == "tyre-ring"
    assert not app.user_input(app.upload_preset, app.add_preset_upload, ("x.toml", b"[[["))
    assert "not valid TOML" in app.error
    # still serving: the next slider change is computed
    app.speed.value = 70.0
    settle(app)
    assert app.result.params.speed_kmh == 70.0 and app.error is None
    assert app.worker.is_alive()


def test_loaded_tyre_uses_the_road_springs(app):
    settle(app)
    app.load.value = 2000.0
    settle(app)
    res = app.result
    b = res.bundle
    assert b.basis.load == pytest.approx(2000.0, rel=1e-6)
    # Ω = v / R_e with R_e = R − δ/3 (tyremodal.solver.rolling.speed; analytic from the basis's own
    # δ)
    r = np.mean(np.hypot(*b.basis.coords[b.basis.tread_nodes].T))
    r_e = r - b.basis.deflection / 3
    assert b.basis.deflection > 1e-3
    assert res.speed == pytest.approx(res.params.speed_kmh / 3.6 / r_e, rel=1e-12)
    k_road = b.basis.road_stiffness()
    assert np.abs(k_road).max() > 0
    np.testing.assert_array_equal(res.rot.extra_stiffness, k_road)
    ref = rotating_model(
        b.basis,
        res.speed,
        damping=Damping.modal(0.02),
        extra_stiffness=k_road,
        centrifugal=True,
    ).modes()
    np.testing.assert_allclose(res.modes.eigenvalues, ref.eigenvalues, rtol=1e-10)
    assert f"{b.basis.deflection * 1e3:.2f} mm" in app.load_note.content
    assert b.contact.loaded and b.contact.patch_points.shape[0] > 0
    assert b.static_exact
    # the static shape sits on the road: its lowest point is the deepest Winkler-bed
    # penetration below the road plane (cross-method: the basis's own contact state)
    low = (b.surface.node_reference + b.static_u)[:, 1].min()
    assert low == pytest.approx(b.contact.road_y - b.basis.road.penetration.max(), abs=1e-6)
    app.load.value = 0.0
    settle(app)
    assert app.result.bundle.basis.load == 0.0


def test_mode_selection_and_animation(app):
    settle(app)
    labels = list(app._mode_labels)
    app.mode_dd.value = labels[5]
    time.sleep(0.2)
    assert app.view.mode_index == 5
    shown = app.tyre_view.frames
    assert wait_for(lambda: app.tyre_view.frames > shown + 2, 5)
    app.play_button.value = True  # pause
    assert not app.view.playing and app.play_button.label == "Play"
    time.sleep(0.15)
    frames = app.tyre_view.frames
    time.sleep(0.3)
    assert app.tyre_view.frames == frames  # paused: nothing sent
    app.play_button.value = True
    assert app.view.playing


class _CountingPanel(Panel):
    """What the transient panel will do: a tab, a computation on the worker, a display."""

    title = "Test"

    def build(self, app):
        self.md = app.server.gui.add_markdown("")
        self.computed = []

    def compute(self, app, fast, check):
        check()
        self.computed.append(fast.params.speed_kmh)
        return float(fast.modes.frequencies_hz[0])

    def show(self, app, fast, data):
        self.md.content = f"{data:.3f}"


def test_a_panel_can_be_added(app):
    panel = app.add_panel(_CountingPanel())
    app.speed.value = 66.0
    settle(app)
    assert panel.computed and panel.computed[-1] == 66.0
    assert panel.md.content == f"{app.result.modes.frequencies_hz[0]:.3f}"
    app.panels.remove(panel)


def test_plots_are_drawn(app):
    settle(app)
    names = {type(p).__name__: p for p in app.panels}
    assert "Stable" in names["CampbellPanel"].note.content or "unstable" in (
        names["CampbellPanel"].note.content
    )
    assert "Tread impact" in names["FRFPanel"].note.content
    assert "Kim–Bolton" in names["DispersionPanel"].note.content
    v = app.result.params.speed_kmh / 3.6
    assert f"{v / 0.03:.0f} Hz" in names["FRFPanel"].note.content
    assert app.renderer.rendered >= 3


def test_worker_drops_stale_work_without_gui():
    """The coalescing slot and worker on their own: 20 rapid requests, few computed."""
    slot = RequestSlot()
    seen = []

    def compute(p, check):
        time.sleep(0.02)
        check()
        seen.append(p.speed_kmh)

    w = Worker(slot, compute)
    w.start()
    for k in range(20):
        slot.submit(Params(speed_kmh=float(k)))
    assert w.wait_idle(10)
    w.stop()
    assert w.started_count <= 3 and seen[-1] == 19.0
    assert w.completed_params[-1].speed_kmh == 19.0


def test_check_lets_a_basis_finish_for_the_same_key():
    slot = RequestSlot()
    g = slot.submit(Params(speed_kmh=1.0))
    slot.take()
    check = Check(slot, g)
    slot.submit(Params(speed_kmh=2.0))  # same basis, other speed
    assert not check.basis_stale(Params().basis_key())
    with pytest.raises(Superseded):
        check()
    slot.submit(Params(load_n=500.0))
    assert check.basis_stale(Params().basis_key())


def test_explore_command_is_registered():
    from tyremodal.explorer.cli import build_parser
    from tyremodal.explorer.cli.explore import check_port

    args = build_parser().parse_args(["explore"])
    assert args.model == "tyre-ring" and args.port == 8080 and args.host == "127.0.0.1"
    assert args.rerun == "off" and not args.light
    args = build_parser().parse_args(
        ["explore", "seed-torus", "--port", "9000", "--rerun", "serve", "--light"]
    )
    assert (args.model, check_port(args.port), args.rerun, args.light) == (
        "seed-torus",
        9000,
        "serve",
        True,
    )


def test_basis_in_a_child_process_and_cancel():
    """The slow-model path (a child process filling the disk cache), run on the ring."""
    import threading as th

    from tyremodal.explorer.gui.engine import Engine

    eng = Engine(subprocess_kinds=("ring",))
    slot = RequestSlot()
    p = Params(n_modes=18)
    gen = slot.submit(p)
    slot.take()
    bundle = eng.bundle(p, Check(slot, gen))
    assert bundle.info["cache_hit"]  # the child computed it, the parent loaded it
    assert bundle.basis.nmodes == 18

    cancel = th.Event()
    p2 = Params(n_modes=20, load_n=1500.0)
    gen = slot.submit(p2)
    slot.take()
    th.Timer(0.8, cancel.set).start()
    t0 = time.perf_counter()
    with pytest.raises(Superseded):
        eng.bundle(p2, Check(slot, gen, cancel))
    assert time.perf_counter() - t0 < 3.0


def test_model_switch_to_a_free_ring_drops_the_load(app):
    settle(app)
    app.load.value = 2000.0
    settle(app)
    app.model_dd.value = "seed-ring"
    settle(app)
    res = app.result
    assert res.bundle.preset.name == "seed-ring" and app.error is None
    assert res.params.load_n == 0.0 and app.params.load_n == 0.0 and app.load.value == 0.0
    assert app.load.disabled and not app.pressure.visible  # no foundation, no inflation
    assert res.bundle.basis.nmodes == N_MODES - 3  # the free ring's rigid-body modes dropped
    app.model_dd.value = "tyre-ring"
    settle(app)
    assert app.result.bundle.preset.name == "tyre-ring"
    assert not app.load.disabled and app.pressure.visible


def test_a_slow_model_shows_progress_and_can_be_cancelled(app):
    """The 3D torus's basis takes minutes: progress in the GUI, Cancel kills its child process."""
    settle(app)
    shown = app.result
    app.model_dd.value = "seed-torus"
    assert wait_for(lambda: app.progress.visible and app.cancel_button.visible, 30)
    assert wait_for(lambda: "computing the modal basis of seed-torus" in app.model_note.content, 30)
    app.cancel_button.value = True  # a click
    settle(app)
    assert app.result is shown and app.model_dd.value == "tyre-ring"
    assert app.params.model == "tyre-ring"
    assert "cancelled" in app.model_note.content
    assert not app.progress.visible
    assert app.engine.child is not None and app.engine.child.poll() is not None
    app.speed.value = 64.0
    settle(app)
    assert app.result.params.speed_kmh == 64.0


def test_free_ring_keeps_the_linear_prestress_and_says_why(app):
    """The free seed-ring at the explorer's 90 km/h: no consistent-state ladder (its backward
    n = 2 wave passes standstill), the linear model that reproduces Bryan's split instead."""
    from tyremodal.explorer.gui.engine import prestress_text

    settle(app)
    app.model_dd.value = "seed-ring"
    settle(app)
    assert app.error is None and app.result.bundle.preset.name == "seed-ring"
    assert app.result.rot.states is None and app.result.rot.centrifugal
    assert "free thin ring" in prestress_text(app.result)
    app.model_dd.value = "tyre-ring"
    settle(app)
    assert app.result.rot.states is not None  # the mounted ring keeps the consistent default
