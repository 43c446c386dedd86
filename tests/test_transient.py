"""Transient of the rolling tyre: energy, FRF consistency, full order, time step, steady state."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.frf import frf, probe, tread_node_at
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.static.equilibrium import solve_loaded
from tyremodal.solver.transient.correction_vectors import with_static_correction
from tyremodal.solver.transient.excitation import PointForce, half_sine_impulse
from tyremodal.solver.transient.full_order import fullorder_transient
from tyremodal.solver.transient.modal_contact import stationary_rolling_contact
from tyremodal.solver.transient.road_profiles import iso8608, parse_road
from tyremodal.solver.transient.stepping import simulate, simulate_ivp


@pytest.fixture(scope="module")
def unloaded():
    return modal_basis("tyre-ring", n_modes=40).elastic()


@pytest.fixture(scope="module")
def loaded():
    return modal_basis("tyre-ring", n_modes=60, load=3000.0).elastic()


def _energy(rot, res):
    # E = ½(η̇ᵀη̇ + ηᵀK̃η): conserved by the undamped gyroscopic system (G skew, K̃ symmetric)
    k = rot.stiffness
    eta, etad = res.modal, res.modal_velocity
    return 0.5 * (np.einsum("it,it->t", etad, etad) + np.einsum("it,ij,jt->t", eta, k, eta))


def test_undamped_free_vibration_conserves_energy(unloaded):
    rot = rotating_model(unloaded, 30.0, centrifugal=False)
    rng = np.random.default_rng(3)
    res = simulate(
        rot,
        duration=1.0,
        dt=1e-4,
        contact=False,
        initial_modal=1e-4 * rng.standard_normal(rot.nmodes),
        initial_velocity=1e-2 * rng.standard_normal(rot.nmodes),
    )
    assert res.steps == 10_000
    e = _energy(rot, res)
    # analytic: dE/dt = -η̇ᵀC̃η̇ = 0 (C̃ = 2ΩB_r skew); measured drift 1e-13
    assert_allclose(e, e[0], rtol=1e-9)


def test_damped_energy_decays_at_modal_rate(unloaded):
    zeta = 0.01
    rot = rotating_model(unloaded, 0.0, damping=Damping.modal(zeta), centrifugal=False)
    k = 5  # a single mode, excited alone
    x0 = np.zeros(rot.nmodes)
    x0[k] = 1e-4
    res = simulate(rot, duration=0.2, dt=5e-5, contact=False, initial_modal=x0, save_every=1)
    e = _energy(rot, res)
    w = unloaded.omega[k]
    # analytic: E(t) ∝ exp(-2ζωt) on average over a period (oscillation of relative size ~ζ)
    period = round(2 * np.pi / w / 5e-5)
    t_mid = res.time[-period:].mean()
    ratio = e[-period:].mean() / e[:period].mean()
    assert_allclose(ratio, np.exp(-2 * zeta * w * (t_mid - res.time[:period].mean())), rtol=0.02)


def test_impulse_spectrum_equals_rotating_frf(unloaded):
    speed, zeta = 30.0, 0.03
    rot = rotating_model(unloaded, speed, damping=Damping.modal(zeta), centrifugal=False)
    beta = -np.pi / 2
    node = tread_node_at(unloaded, beta)
    dt, width = 1e-4, 3e-4
    imp = half_sine_impulse(1.0, width)
    res = simulate(
        rot,
        duration=2.0,
        dt=dt,
        contact=False,
        forces=[PointForce(beta=beta, direction="radial", signal=imp)],
        output_nodes=[node],
    )
    i = int(np.flatnonzero(res.output_nodes == node)[0])
    x = unloaded.coords[node]
    er = x / np.linalg.norm(x)
    u = res.displacement[i, 0] * er[0] + res.displacement[i, 1] * er[1]
    f = np.array([imp(t) for t in res.time])
    freq = np.fft.rfftfreq(u.size, dt)
    h_fft = np.fft.rfft(u) / np.fft.rfft(f)
    band = (freq > 40) & (freq < 400)
    p = probe(unloaded, node, "radial")
    h = frf(rot, 2 * np.pi * freq[band], outputs=p, inputs=p).frf[0, 0]
    err = np.abs(h_fft[band] - h) / np.abs(h).max()
    # cross-method: FFT of the transient vs the modal FRF; measured max 5.4e-4 of the peak
    # (first-order hold of the pulse, finite record)
    assert err.max() < 5e-3


def _assert_settles_to_stationary(loaded, rot):
    """Run ``rot`` 0.6 s on the flat road; its end state must be the stationary rolling one.

    Cross-method: the transient's last modal coordinates (to 1e-5 of the largest) and contact
    forces (to 1e-6 of the largest) against :func:`stationary_rolling_contact`; returns that.
    """
    steady = stationary_rolling_contact(rot)
    assert steady.converged
    res = simulate(rot, duration=0.6, dt=1e-4)
    assert_allclose(
        res.modal[:, -1],
        steady.displacement_modal,
        atol=1e-5 * np.abs(steady.displacement_modal).max(),
    )
    idx = np.searchsorted(loaded.road.nodes, res.contact_nodes)
    assert_allclose(res.contact_force[:, -1], steady.force[idx], atol=1e-6 * steady.force.max())
    return steady


def test_flat_road_settles_to_stationary_rolling(loaded):
    rot = rotating_model(loaded, 40.0, damping=Damping.modal(0.05), centrifugal=False)
    # cross-method: transient end state vs the modal stationary rolling solution (H_roll)
    steady = _assert_settles_to_stationary(loaded, rot)
    # rolling is not standing: the rolling load changes the contact force (it was 3000 N)
    assert abs(steady.total_force - 3000.0) > 5.0


def test_prestressed_flat_road_settles_to_stationary_rolling(loaded):
    """The default model (centrifugal prestress on): the steady rolling load then carries
    −Ω²ΦᵀK_σu_d as well, in the transient and in the stationary solution alike."""
    rot = rotating_model(loaded, 40.0, damping=Damping.modal(0.05))
    assert rot.centrifugal
    # cross-method: transient end state vs the modal stationary rolling solution; measured
    # 1.3e-6 of the largest modal coordinate, 7e-10 of the largest contact force
    steady = _assert_settles_to_stationary(loaded, rot)
    # the prestress row of the rolling load matters: golden 3020 N with it, 2965 N without
    plain = stationary_rolling_contact(
        rotating_model(loaded, 40.0, damping=Damping.modal(0.05), centrifugal=False)
    )
    assert steady.total_force - plain.total_force == pytest.approx(55.3, abs=2.0)


def test_halving_the_step_changes_a_road_response_little(loaded):
    rot = rotating_model(loaded, 30.0, damping=Damping.modal(0.02), centrifugal=False)
    road = parse_road("sine:amp=0.002,wavelength=0.15")
    a = simulate(rot, duration=0.1, road=road)  # the default step, 1e-4 s
    b = simulate(rot, duration=0.1, dt=a.dt / 2, road=road, save_every=2)
    da = a.total_contact_force - 3000.0
    db = b.total_contact_force - 3000.0
    change = np.abs(da - db).max() / np.abs(db).max()
    print(f"\nhalving dt changes the dynamic contact force by {change:.2e} of its peak")
    # measured 8.4e-4 (3.1e-3 from 2e-4, 2.3e-4 from 5e-5: second order)
    assert change < 1e-3
    ua, ub = a.displacement[0, 1], b.displacement[0, 1]
    assert np.abs(ua - ub).max() < 1e-3 * np.abs(ub).max()


def test_thesis_rk45_baseline_agrees_with_exact_stepping(loaded):
    rot = rotating_model(loaded, 30.0, damping=Damping.modal(0.02), centrifugal=False)
    road = iso8608("C", seed=4)
    ex = simulate(rot, duration=0.05, dt=2.5e-5, road=road)
    ivp = simulate_ivp(rot, duration=0.05, road=road, t_eval=ex.time, rtol=1e-8)
    assert ivp.success
    diff = np.abs(ivp.y[: rot.nmodes] - ex.modal).max() / np.abs(ex.modal).max()
    print(f"\nRK45 (rtol 1e-8, scaled atol) vs exact stepping: {diff:.2e}")
    # cross-method: the explicit contact of RK45 vs per-step consistent contact, same equations
    assert diff < 2e-3


@pytest.mark.slow
def test_reduced_transient_converges_to_full_order():
    """Full-order Eulerian FE (Newmark, sparse) vs the reduced transient on a road case:
    error vs number of modes, with and without static correction vectors (cf. thesis fig. 6.6)."""
    p = load_preset("tyre-ring").with_options(circumferential_elements=120)
    m = build_model(p)
    eq = solve_loaded(m, load=3000.0)
    road = parse_road("sine:amp=0.002,wavelength=0.2")
    g1, speed, duration = 30.0, 30.0, 0.06
    full = compute_modes(m, eq, n_modes=160)
    centre = tread_node_at(full, -np.pi / 2)
    ref = fullorder_transient(
        m,
        eq,
        speed=speed,
        duration=duration,
        dt=1e-5,
        road=road,
        mass_damping=g1,
        output_dofs=np.array([2 * centre + 1]),
    )
    dyn = np.abs(ref.total_contact_force - 3000.0).max()
    rows = []
    for k in (20, 40, 80, 160):
        b = full.select(np.arange(k))
        errs = []
        for corr in (False, True):
            bb = b
            if corr:
                bb = with_static_correction(
                    m, eq, b, 2 * b.road.nodes[b.road.penetration > -0.01] + 1
                )
            res = simulate(
                rotating_model(bb, speed, damping=Damping.rayleigh(g1, 0.0), centrifugal=False),
                duration=duration,
                dt=1e-5,
                road=road,
                save_every=1,
            )
            errs.append(np.abs(res.total_contact_force - ref.total_contact_force).max() / dyn)
        rows.append(errs)
        print(f"{k:4d} modes: plain {errs[0]:.2e}, with correction {errs[1]:.2e}")
    rows = np.array(rows)
    # cross-method: measured plain 1.17, 2.4e-2, 2.9e-3, 2.1e-3; corrected 0.76, 1.4e-2,
    # 2.2e-3, 2.1e-3 (floor: Newmark's period error in the full-order reference)
    assert np.all(np.diff(rows[:, 0]) < 0)
    assert np.all(rows[1:, 1] <= rows[1:, 0] * 1.01)
    assert rows[-1, 0] < 5e-3 and rows[2, 1] < 5e-3


def test_material_fixed_force_travels_with_the_tyre(unloaded):
    speed = 20.0
    f_mat = PointForce(beta=0.0, direction="radial", signal=lambda t: 1.0, fixed_to="material")
    f_sp = PointForce(beta=0.0, direction="radial", signal=lambda t: 1.0, fixed_to="space")
    # at t = 0 both act at β = 0, radially
    assert_allclose(
        f_mat.distribution(unloaded, 0.0, speed),
        f_sp.distribution(unloaded, 0.0, speed),
        atol=1e-12,
    )
    # after a quarter turn the material force acts at β = π/2, radially (along +y), unit total
    t = (np.pi / 2) / speed
    d = f_mat.distribution(unloaded, t, speed).reshape(-1, 2)
    assert_allclose(d.sum(axis=0), [0.0, 1.0], atol=1e-9)
    nodes = np.flatnonzero(np.abs(d).sum(axis=1))
    beta = np.arctan2(unloaded.coords[nodes, 1], unloaded.coords[nodes, 0])
    assert np.all(np.abs(beta - np.pi / 2) < 2 * np.pi / 180)
    # a constant force carried round by the tyre: in the tyre's own frame the load is static,
    # so after the start-up its fixed-frame response is a pattern turning at Ω (the radial
    # displacement under the force stays constant)
    rot = rotating_model(unloaded, speed, damping=Damping.modal(0.2), centrifugal=False)
    res = simulate(rot, duration=0.6, dt=1e-4, contact=False, forces=[f_mat])
    u = unloaded.shapes @ res.modal  # (ndof, nt)
    under = []
    for i in range(res.time.size - 2000, res.time.size, 250):
        dd = f_mat.distribution(unloaded, res.time[i], speed)
        under.append(dd @ u[:, i])
    assert np.ptp(under) < 2e-3 * np.abs(np.mean(under))
