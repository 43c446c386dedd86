"""The loaded tyre: inflation prestress, road contact, modes about the loaded state, the modal
contact scheme of thesis §5.7.1, and the ``static`` / ``load-sweep`` commands."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from explorer_helpers import run_cli
from numpy.testing import assert_allclose
from ring_theory import ring_vertical_compliance, winkler_contact

from tyremodal.solver import build_model, compute_modes, load_preset, mac, solve_inflation
from tyremodal.solver.static.equilibrium import ConvergenceError, solve_loaded
from tyremodal.solver.static.road_contact import road_for
from tyremodal.solver.transient.modal_contact import modal_static_contact, residual_flexibility


@pytest.fixture(scope="module")
def ring():
    p = load_preset("tyre-ring")
    m = build_model(p)
    return p, m, solve_inflation(m), road_for(m)


def _gap0(model, state, road, deflection):
    y = model.coords[road.nodes, 1] + state.displacement[road.nodes, 1]
    return (y.min() + deflection) - y


def _fourier_force(p, model, state, road, deflection):
    """Semi-analytic reference: linear inflated ring on foundation, Fourier series + active set."""
    x = model.coords[road.nodes] + state.displacement[road.nodes]
    phi = np.arctan2(x[:, 0], -x[:, 1])  # angle from the contact centre β = -π/2
    c = ring_vertical_compliance(
        phi,
        radius=p.radius,
        ea=p.axial_stiffness,
        ei=p.bending_stiffness,
        k_r=p.foundation_radial,
        k_t=p.foundation_tangential,
        tension=p.tension,
    )
    rt = np.hypot(*x.T).mean()
    gap0 = (-rt + deflection) + rt * np.cos(phi)
    return winkler_contact(c, road.stiffness, gap0).sum()


def test_inflation_tension_term(ring):
    p, m, _, _ = ring
    loaded = compute_modes(m, n_modes=26).elastic()
    bare = compute_modes(build_model(p.with_options(pressure=0.0)), n_modes=26).elastic()
    for n in (4, 6, 8):
        d_w2 = loaded.omega[loaded.n == n][0] ** 2 - bare.omega[bare.n == n][0] ** 2
        # analytic: inextensional ring, the net tension term T0(n²-1)/a² on w with v = -w/n
        # gives Δω² = T0 n²(n²-1) / (ρA a² (n²+1)); T0 = p b a
        expected = p.tension * n**2 * (n**2 - 1) / (p.mass_per_length * p.radius**2 * (n**2 + 1))
        assert_allclose(d_w2, expected, rtol=0.03)  # measured ≤ 1.6 % (extensibility)


def test_force_deflection_against_fourier_ring(ring):
    p, m, st, road = ring
    print("\n δ (mm)   FE nonlinear (N)   Fourier linear (N)   rel. diff")
    for delta, tol in ((0.005, 0.015), (0.010, 0.03), (0.020, 0.06)):
        fe = solve_loaded(m, deflection=delta).contact.total_force
        ref = _fourier_force(p, m, st, road, delta)  # semi-analytic (cross-method)
        print(f"{delta * 1e3:6.1f} {fe:16.1f} {ref:18.1f} {fe / ref - 1:+11.2e}")
        # measured -0.9 %, -2.1 %, -4.4 %: the nonlinear tyre is softer than the linear ring
        # (it flattens at the patch, thesis ch. 4); the difference shrinks with δ
        assert_allclose(fe, ref, rtol=tol)


def test_small_deflection_tends_to_linear(ring):
    _, m, st, road = ring
    ratios = []
    basis = compute_modes(m, st, n_modes=6)
    corr = residual_flexibility(m, st, basis, 2 * road.nodes + 1)
    for delta in (0.001, 0.005, 0.01, 0.02):
        fe = solve_loaded(m, deflection=delta).contact.total_force
        res = modal_static_contact(
            basis,
            nodes=road.nodes,
            springs=road.stiffness,
            gap0=_gap0(m, st, road, delta),
            correction=corr,
        )  # linear FE contact: exact compliance at the road DOFs
        ratios.append(abs(fe / res.total_force - 1))
    print("\n|nonlinear/linear - 1| at δ = 1, 5, 10, 20 mm:", ratios)
    # cross-method: measured 0.28 %, 1.05 %, 2.4 %, 4.9 %: the gap closes as δ → 0 (below 1 mm
    # the discrete patch edge, a few nodes, dominates at the 1e-3 level)
    assert ratios[0] < 4e-3
    assert ratios[0] < ratios[1] < ratios[2] < ratios[3]


def test_equilibrium_closes_and_is_symmetric(ring):
    _, m, _, _ = ring
    eq = solve_loaded(m, deflection=0.01)
    c = eq.contact
    # analytic: the hub carries the road force; no horizontal force for a frictionless road
    assert_allclose(eq.hub_force[1], c.total_force, rtol=1e-8)
    assert abs(eq.hub_force[0]) < 1e-8 * c.total_force
    assert eq.residual_history[-1] < 1e-8
    x = m.coords[c.road.nodes, 0]
    centroid = (c.force * x).sum() / c.total_force
    assert abs(centroid) < 1e-6  # patch symmetric about β = -π/2
    assert c.patch_length > 0 and c.max_pressure > 0


def test_load_control_matches_deflection_control(ring):
    _, m, _, _ = ring
    by_load = solve_loaded(m, load=3000.0)
    assert_allclose(by_load.contact.total_force, 3000.0, rtol=1e-8)
    by_defl = solve_loaded(m, deflection=by_load.contact.deflection)
    assert_allclose(by_defl.contact.total_force, 3000.0, rtol=1e-7)  # cross-method


@pytest.mark.slow
def test_contact_converges_under_mesh_refinement():
    p = load_preset("tyre-ring")
    rows = []
    for nc in (90, 180, 360):
        eq = solve_loaded(build_model(p.with_options(circumferential_elements=nc)), deflection=0.01)
        rows.append((eq.contact.total_force, eq.contact.patch_length))
    f = np.array(rows)
    print("\nforce, patch length vs mesh (90, 180, 360):", f.tolist())
    df = np.abs(np.diff(f, axis=0))
    assert np.all(df[1] < df[0])  # both converge
    assert df[1, 0] / f[-1, 0] < 5e-3 and df[1, 1] / f[-1, 1] < 0.02


def test_modes_about_loaded_state(ring):
    _, m, st, _ = ring
    b0 = compute_modes(m, st, n_modes=20)
    eq = solve_loaded(m, load=3000.0)
    b1 = compute_modes(m, eq, n_modes=20)
    n2_0 = b0.omega[b0.n == 2][:2]
    n2_1 = b1.omega[b1.n == 2][:2]
    assert abs(n2_0[1] / n2_0[0] - 1) < 1e-6  # degenerate pair before loading
    assert abs(n2_1[1] / n2_1[0] - 1) > 1e-4  # split: axisymmetry broken by the patch
    assert np.all(b1.frequencies_hz[3:12] < b0.frequencies_hz[3:12])  # n >= 2 soften (n=1 flat)
    mm = mac(b0.shapes, b1.shapes, m.mass)
    print("\nMAC diagonal (unloaded vs 3000 N):", np.round(np.diag(mm)[:12], 3))
    assert np.all(mm.max(axis=0)[:12] > 0.5)
    # the road springs are not in the structural basis; with_road adds them once
    br = compute_modes(m, eq, n_modes=20, with_road=True)
    assert br.includes_road and not b1.includes_road
    assert_allclose(br.road_stiffness(), 0.0)
    assert np.trace(b1.road_stiffness()) > 0
    assert br.frequencies_hz[4] > b1.frequencies_hz[4]


def test_modal_contact_scheme_against_fe(ring):
    """Thesis fig. 6.6: total force vs number of modes, with and without correction vectors."""
    _, m, st, road = ring
    delta = 0.005
    fe = solve_loaded(m, deflection=delta).contact.total_force
    full = compute_modes(m, st, n_modes=80)
    gap0 = _gap0(m, st, road, delta)
    dofs = 2 * road.nodes + 1
    print("\nmodes  no correction  with correction  (error vs nonlinear FE)")
    plain_err, corr = [], []
    for k in (5, 10, 20, 30, 50, 80):
        b = full.select(np.arange(k))
        r0 = modal_static_contact(b, nodes=road.nodes, springs=road.stiffness, gap0=gap0)
        r1 = modal_static_contact(
            b,
            nodes=road.nodes,
            springs=road.stiffness,
            gap0=gap0,
            correction=residual_flexibility(m, st, b, dofs),
        )
        assert r0.converged and r1.converged
        plain_err.append(r0.total_force / fe - 1)
        corr.append(r1.total_force)
        print(f"{k:5d} {plain_err[-1]:+14.3e} {r1.total_force / fe - 1:+16.3e}")
    # truncation error of the plain scheme (against the exact compliance) falls with the modes
    trunc = [abs((1 + e) * fe / corr[-1] - 1) for e in plain_err]
    print("truncation error:", np.round(trunc, 5))
    assert all(a > b for a, b in itertools.pairwise(trunc[:5]))
    assert trunc[4] < 1e-3
    # with correction vectors the compliance is exact: the same force at any number of modes
    assert_allclose(corr, corr[-1], rtol=1e-9)
    # ... within 1.1 % of the nonlinear FE with 5 modes (measured 1.05 %: geometric
    # nonlinearity, which modes about the unloaded state cannot see — the thesis's point)
    assert abs(corr[1] / fe - 1) < 0.011
    # without correction, 30 modes are needed for 2 %, 50 for the same 1 %
    assert abs(plain_err[3]) < 0.025 and abs(plain_err[0]) > 0.5


def test_unphysical_requests_are_refused(ring):
    _, m, _, _ = ring
    with pytest.raises(ValueError, match="out of range"):
        solve_loaded(m, deflection=0.2)
    with pytest.raises(ValueError, match="exactly one"):
        solve_loaded(m)
    with pytest.raises(ValueError, match="load"):
        solve_loaded(m, load=-5.0)
    with pytest.raises(ValueError, match="pressure"):
        solve_loaded(m, deflection=0.01, pressure=-1.0)
    with pytest.raises(ValueError, match="neither a rim nor a foundation"):
        solve_loaded(build_model(load_preset("seed-ring")), deflection=0.01)
    with pytest.raises(ConvergenceError, match="last relative residual"):
        solve_loaded(m, deflection=0.02, steps=1, max_iter=2)


def test_static_cli_json():
    run = run_cli("static", "tyre-ring", "--deflection", "0.01", "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert set(out) == {
        "deflection_m",
        "force_n",
        "contact_length_m",
        "max_contact_pressure",
        "newton_iterations",
        "converged",
    }
    assert out["converged"] and out["deflection_m"] == 0.01
    assert 2000 < out["force_n"] < 2400  # golden: 2212 N (this model, this mesh)
    bad = run_cli("static", "tyre-ring", "--deflection", "0.5")
    assert bad.returncode == 2 and "out of range" in bad.stderr and "Traceback" not in bad.stderr


def test_load_sweep_cli_reports_trend():
    run = run_cli("load-sweep", "tyre-ring", "--loads", "0,2000,4500", "--modes", "10", "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["loads_n"] == [0.0, 2000.0, 4500.0]
    n3 = next(row for row in out["modes"] if row["n"] == 3)
    # what this model shows: the structural n = 3 frequency falls with load (thesis fig. 4.5 trend)
    assert n3["frequencies_hz"][2] < n3["frequencies_hz"][0]


def test_centrifugal_body_force_expands_the_ring():
    # uninflated, so that the tangent is the linear one (inflated, SVK's stiffening at 0.7 %
    # hoop strain and the pressure's work change it by about 1.5 %)
    p = load_preset("tyre-ring").with_options(pressure=0.0)
    m = build_model(p)
    st = solve_inflation(m)
    speed = 100.0
    eq = solve_loaded(m, deflection=0.0, speed=speed, contact=False)
    r = np.hypot(*m.coords.T)
    ur = np.einsum("ij,ij->i", eq.displacement - st.displacement, m.coords) / r
    # analytic: ρAΩ²a = (EA/a² + k_r) w for a uniform expansion on the radial foundation
    expected = (
        p.mass_per_length
        * speed**2
        * p.radius
        / (p.axial_stiffness / p.radius**2 + p.foundation_radial)
    )
    # measured -0.26 %: SVK stiffening at the 0.19 % hoop strain of 100 rad/s
    assert_allclose(ur[m.centre_nodes], expected, rtol=5e-3)
    assert eq.speed == speed
