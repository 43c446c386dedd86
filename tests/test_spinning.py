"""The consistent spinning state (solver.spinning) and the default prestress model ("auto")."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from solver import build_model, compute_modes, load_preset, solve_inflation
from solver.campbell import campbell
from solver.damping import Damping
from solver.pipeline import modal_basis
from solver.rotating import RotatingModel, rotating_model
from solver.spinning import (
    LINEAR_TOLERANCE,
    frequency_error,
    ritz_error,
    solve_spinning,
    with_spinning_states,
)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _hoop_tension(model, state, radius):
    """T = ∫ S_θθ dV / (2π a) (N): the ring's mean hoop force from the 2nd P-K stress."""
    q = model.quad
    x = q.X
    r = np.hypot(x[..., 0], x[..., 1])
    tx, ty = -x[..., 1] / r, x[..., 0] / r
    s = state.stress
    s_tt = tx**2 * s[..., 0] + ty**2 * s[..., 1] + 2 * tx * ty * s[..., 2]
    return float((s_tt * q.weight * model.material.thickness).sum() / (2 * np.pi * radius))


def _direct(basis, model, inflated, speed):
    """The consistent reduced model at one speed, from its own spinning state (no table)."""
    st = solve_spinning(model, speed=speed, inflated=inflated)
    k = basis.shapes.T @ (st.tangent @ basis.shapes)
    lin = rotating_model(basis, speed, prestress="linear")
    return RotatingModel(
        basis=basis,
        speed=speed,
        damping=Damping(),
        stiffness=0.5 * (k + k.T) - speed**2 * basis.convective2,
        damping_matrix=lin.damping_matrix,
    )


@pytest.fixture(scope="module")
def seed_ring():
    p = load_preset("seed-ring")
    m = build_model(p)
    inf = solve_inflation(m)
    return p, m, inf, compute_modes(m, inf, n_modes=30).elastic()


@pytest.fixture(scope="module")
def tyre_ring():
    p = load_preset("tyre-ring")
    m = build_model(p)
    inf = solve_inflation(m)
    basis = compute_modes(m, inf, n_modes=40)
    return p, m, inf, with_spinning_states(basis, m, inf, top_speed=300.0)


def test_spinning_ring_carries_the_thin_ring_hoop_tension(seed_ring):
    p, m, inf, _ = seed_ring
    for speed in (2.5, 10.0):
        st = solve_spinning(m, speed=speed, inflated=inf)
        tension = _hoop_tension(m, st, p.radius)
        # analytic: T = ρAΩ²a² (thin ring); measured -2.08e-5 (continuum section vs thin ring)
        assert_allclose(tension, p.mass_per_length * speed**2 * p.radius**2, rtol=1e-4)
    # analytic (St Venant–Kirchhoff thin ring, nominal hoop force EA λ(λ²−1)/2 balancing the
    # centrifugal load on the *displaced* radius aλ, ρAΩ²a²λ): λ² = 1 + 2ρAΩ²a²/EA. Both the
    # −Ω²W̃u load and the nonlinear strain are in it: measured −1.0e-4 (leaving out −Ω²W̃u: −0.36 %)
    speed = 100.0
    st = solve_spinning(m, speed=speed, inflated=inf)
    c = m.coords[m.centre_nodes]
    w = np.mean(np.einsum("ij,ij->i", st.displacement[m.centre_nodes], c) / np.hypot(*c.T))
    a = p.radius
    lam = np.sqrt(1 + 2 * p.mass_per_length * speed**2 * a**2 / p.axial_stiffness)
    assert_allclose(w, a * (lam - 1), rtol=1e-3)
    assert st.speed == speed and st.iterations <= 8


def test_consistent_model_converges_to_the_linear_one_as_speed_falls(seed_ring):
    _, m, inf, basis = seed_ring
    errors = []
    for speed in (5.0, 10.0, 20.0):
        f_lin = rotating_model(basis, speed, prestress="linear").modes().frequencies_hz
        f_con = _direct(basis, m, inf, speed).modes().frequencies_hz
        errors.append(np.max(np.abs(f_lin - f_con) / f_con))
    errors = np.array(errors)
    # analytic order: the linear model is the consistent one's first-order expansion in Ω² of the
    # stress (not of the material stiffness's dependence on u), so they part as Ω²
    # (measured ratios 0.249, 0.248 per halving of Ω, difference 8.8e-6 at 5 rad/s)
    assert_allclose(errors[:-1] / errors[1:], 0.25, rtol=0.02)
    assert errors[0] < 2e-5
    # and at Ω = 0 the spinning state is the inflated one
    st = solve_spinning(m, speed=0.0, inflated=inf)
    assert np.abs(st.displacement - inf.displacement).max() == 0.0


def test_auto_stays_within_half_a_percent_of_the_consistent_state_over_a_sweep(tyre_ring):
    _, m, inf, basis = tyre_ring
    el = basis.elastic()
    info = basis.info["spinning"]
    # the linear model's error grows past 0.5 % inside the table (measured 0.62 % at 122 rad/s)
    assert 0.0 < basis.spin_linear_limit < basis.spin_valid_limit <= 300.0
    speeds = np.linspace(0.0, basis.spin_valid_limit, 13)
    camp = campbell(el, speeds)
    assert camp.prestress[0] == "linear" and camp.prestress[-1] == "consistent"
    worst = 0.0
    for i, om in enumerate(speeds):
        f_ref = _direct(el, m, inf, om).modes().frequencies_hz
        worst = max(worst, frequency_error(f_ref, camp.frequencies_hz[i]))
    # cross-method: switch + cubic interpolation in Ω² against the state solved at each speed;
    # the worst is the linear model just below its limit
    assert worst <= LINEAR_TOLERANCE
    # where the table is used, the interpolation itself is exact to far below that (measured ≤ 1e-8)
    mid = 0.5 * (basis.spin_linear_limit + basis.spin_valid_limit)
    f_tab = rotating_model(el, mid).modes().frequencies_hz
    assert frequency_error(_direct(el, m, inf, mid).modes().frequencies_hz, f_tab) < 1e-6
    # cross-method: against modes re-solved about the spinning state (the table is a Ritz
    # projection on the inflated basis) at the certified limit's nodes
    assert (
        max(
            e
            for s, e in zip(info["speeds_rad_s"], info["ritz_error"], strict=True)
            if s <= basis.spin_valid_limit
        )
        <= LINEAR_TOLERANCE
    )
    st = solve_spinning(m, speed=basis.spin_valid_limit, inflated=inf)
    assert ritz_error(el, m, st, nmodes=basis.nmodes) <= 1.02 * LINEAR_TOLERANCE


def test_auto_refuses_beyond_the_certified_speed(tyre_ring):
    basis = tyre_ring[3].elastic()
    top = basis.spin_valid_limit
    with pytest.raises(ValueError, match="beyond the spinning model's range"):
        rotating_model(basis, 1.01 * top)
    # the explicit models still answer there
    assert rotating_model(basis, 1.01 * top, prestress="linear").prestress == "linear"
    assert rotating_model(basis, 1.01 * top, centrifugal=False).prestress == "none"


def test_pipeline_basis_carries_its_table_through_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    a = modal_basis("tyre-ring", n_modes=12)
    b = modal_basis("tyre-ring", n_modes=12)
    assert b.info["cache_hit"] and not a.info["cache_hit"]
    assert_allclose(b.spin_stiffness, a.spin_stiffness, rtol=0, atol=0)
    assert b.spin_linear_limit == a.spin_linear_limit and b.spin_valid_limit == a.spin_valid_limit
    assert rotating_model(a.elastic(), 200.0).prestress == "consistent"
    # a loaded basis has no table: the linear model, said so
    loaded = modal_basis("tyre-ring", n_modes=12, load=3000.0)
    assert loaded.spin_speeds is None
    assert rotating_model(loaded.elastic(), 200.0).prestress == "linear"


def test_cli_says_which_model_gave_each_speed_and_refuses_beyond(tmp_path):
    env = dict(os.environ, TYREMODAL_CACHE=str(tmp_path), PYTHONPATH=ROOT)
    cmd = [sys.executable, "-m", "explorer.cli", "campbell", "tyre-ring", "--modes", "12"]
    run = subprocess.run(
        [*cmd, "--speeds", "0:200:5", "--json"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    lim = out["prestress_linear_limit_rad_s"]
    assert out["prestress_model"] == [
        "linear" if s <= lim else "consistent" for s in out["speeds_rad_s"]
    ]
    assert "consistent" in out["prestress_model"]
    bad = subprocess.run(
        [*cmd, "--speeds", "0:400:3"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr and "--speeds" in bad.stderr.splitlines()[-1]


def test_loaded_solver_at_speed_is_the_same_spinning_state(tyre_ring):
    from solver.equilibrium import solve_loaded

    _, m, inf, _ = tyre_ring
    a = solve_loaded(m, deflection=0.0, speed=150.0, contact=False)
    b = solve_spinning(m, speed=150.0, inflated=inf)
    # cross-method: the road-contact Newton with its centrifugal terms and the spinning Newton
    # (measured 1e-16 of the 3.4 mm growth)
    assert_allclose(
        a.displacement, b.displacement, rtol=0, atol=1e-9 * np.abs(b.displacement).max()
    )
