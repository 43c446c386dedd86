"""The parametric reduced model over load (and pressure): reduced against full solves.

Reference numbers are cross-method: the full loaded solve (``solve_loaded`` + ``compute_modes``)
at the same load. Meshes are coarse (a 96-element tyre-ring, a 12 × 12 seed-torus) so the offline
stage stays in seconds.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset, mac
from tyremodal.solver.eigen.reduced import (
    EIGEN_RESIDUAL_LIMIT,
    STATIC_RESIDUAL_LIMIT,
    build_reduced,
    default_sample_loads,
    reduced_basis,
)
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.static.equilibrium import solve_loaded

RING = dict(circumferential_elements=96)
TORUS = dict(circumferential_elements=12, section_elements=12, wall_elements=1)
N_MODES = 40


@pytest.fixture(scope="module")
def ring():
    return build_reduced(load_preset("tyre-ring").with_options(**RING), samples=4, n_modes=60)


@pytest.fixture(scope="module")
def torus():
    return build_reduced(load_preset("seed-torus").with_options(**TORUS), samples=4, n_modes=60)


def _full(rm, load):
    state = solve_loaded(rm.model, load=load)
    return state, compute_modes(rm.model, state, n_modes=N_MODES + 10)


def _check_against_full(rm, load, *, element_length):
    ans = reduced_basis(rm, load=load, n_modes=N_MODES)
    state, full = _full(rm, load)
    assert ans.trusted, ans.reasons
    # static state within 1 % (cross-method), patch within one element
    assert_allclose(ans.deflection, state.contact.deflection, rtol=1e-2)
    assert_allclose(ans.contact_force, state.contact.total_force, rtol=1e-2)
    assert abs(ans.patch_length - state.contact.patch_length) < element_length
    assert_allclose(ans.hub_force, state.hub_force, rtol=0, atol=1e-2 * load)
    # lowest elastic frequencies within 0.5 %, paired by MAC >= 0.98 (cross-method)
    el = ~ans.basis.rigid
    m = mac(ans.basis.shapes[:, el], full.shapes, rm.model.mass)
    pair = m.argmax(axis=1)
    assert m.max(axis=1).min() >= 0.98
    assert_allclose(ans.basis.frequencies_hz[el], full.frequencies_hz[pair], rtol=5e-3)
    # indicators within their limits where the answer is good
    assert ans.static_residual < STATIC_RESIDUAL_LIMIT
    assert ans.eigen_residuals[el].max() < EIGEN_RESIDUAL_LIMIT
    return ans, state, full


def test_default_sample_loads():
    # analytic: F_max (k / (n - 1))^1.3
    assert_allclose(default_sample_loads(4500.0, 3), [0.0, 4500.0 * 0.5**1.3, 4500.0])
    with pytest.raises(ValueError, match="max_load"):
        default_sample_loads(-1.0)


def test_ring_reduced_matches_full_at_non_sample_load(ring):
    radius = ring.model.preset.radius
    _check_against_full(
        ring, 2300.0, element_length=2 * np.pi * radius / RING["circumferential_elements"]
    )


@pytest.mark.slow  # ~35 s CPU: four coarse-torus samples and a full reference solve
def test_torus_reduced_matches_full_at_non_sample_load(torus):
    pr = torus.model.preset
    ans, _, full = _check_against_full(
        torus,
        3900.0,
        element_length=2 * np.pi * pr.outer_radius / TORUS["circumferential_elements"],
    )
    # the rotating operators work on the reduced basis unchanged: at 50 rad/s with the road
    # springs and the centrifugal stiffening the complex frequencies follow the full basis's
    # (cross-method, both 40-mode bases)
    lows = []
    for b in (ans.basis, full.select(np.arange(N_MODES))):
        rot = rotating_model(
            b.elastic(), 50.0, extra_stiffness=b.elastic().road_stiffness(), centrifugal=True
        )
        f = np.sort(np.abs(rot.modes().frequencies_hz))
        lows.append(f[f > 1.0][:20])
    assert_allclose(lows[0], lows[1], rtol=5e-3)


def test_sample_load_reproduces_stored_solution(ring):
    il = 2
    load = float(ring.loads[il])
    ans = reduced_basis(ring, load=load, n_modes=N_MODES)
    # golden: the stored full solution of the offline stage, to solver tolerance
    assert_allclose(ans.basis.omega, ring.sample_omega(il)[:N_MODES], rtol=1e-8)
    assert_allclose(ans.deflection, ring.sample_deflection(il), rtol=1e-8)
    assert_allclose(ans.displacement.ravel(), ring.sample_displacement(il), rtol=0, atol=1e-12)
    m = mac(ans.basis.shapes, ring.sample_shapes(il)[:, :N_MODES], ring.model.mass)
    assert (
        np.diag(m)[np.diff(ring.sample_omega(il)[: N_MODES + 1]) > 1e-6 * ans.basis.omega].min()
        > 1 - 1e-8
    )
    assert ans.static_residual < 1e-8
    assert ans.eigen_residuals.max() < 1e-6


def test_indicators_flag_a_load_far_outside_the_samples(ring):
    good = reduced_basis(ring, load=2300.0, n_modes=N_MODES)
    far = reduced_basis(ring, load=2.0 * float(ring.loads[-1]), n_modes=N_MODES)
    assert good.trusted and not far.trusted
    assert any("outside the sampled loads" in r for r in far.reasons)
    # the indicators themselves see it, not only the range rule
    assert far.static_residual > STATIC_RESIDUAL_LIMIT > good.static_residual
    assert far.eigen_residuals.max() > EIGEN_RESIDUAL_LIMIT > good.eigen_residuals.max()
    d = far.indicators()
    assert d["trusted"] is False and d["static_residual"] == far.static_residual


def test_reduced_refuses_bad_requests(ring):
    with pytest.raises(ValueError, match="load"):
        reduced_basis(ring, load=-1.0)
    with pytest.raises(ValueError, match=r"pressure .* outside the sampled pressures"):
        reduced_basis(ring, load=1000.0, pressure=1.0)
    with pytest.raises(ValueError, match="n_modes"):
        reduced_basis(ring, load=1000.0, n_modes=ring.n_sample_modes + 1)
    with pytest.raises(ValueError, match="loads"):
        build_reduced("tyre-ring", loads=[100.0, 200.0])


def test_offline_stage_is_cached(ring):
    again = build_reduced(load_preset("tyre-ring").with_options(**RING), samples=4, n_modes=60)
    assert again.info["cache_hit"]
    assert_allclose(again.arrays["omega"], ring.arrays["omega"], rtol=0, atol=0)


@pytest.mark.slow
def test_reduced_over_pressure():
    # two sample pressures: a pressure between them is interpolated (cross-method: full solve)
    pr = load_preset("tyre-ring").with_options(**RING)
    rm = build_reduced(pr, samples=3, pressures=(1.6e5, 2.4e5), n_modes=50)
    ans = reduced_basis(rm, load=2000.0, pressure=2.0e5, n_modes=N_MODES)
    fe = build_model(pr)
    state = solve_loaded(fe, load=2000.0, pressure=2.0e5)
    full = compute_modes(fe, state, n_modes=N_MODES + 10)
    assert ans.trusted, ans.reasons
    assert_allclose(ans.deflection, state.contact.deflection, rtol=1e-2)
    m = mac(ans.basis.shapes, full.shapes, fe.mass)
    assert m.max(axis=1).min() >= 0.98
    assert_allclose(ans.basis.frequencies_hz, full.frequencies_hz[m.argmax(axis=1)], rtol=5e-3)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "tyremodal.explorer.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize(("name", "options"), [("tyre-ring", RING), ("seed-torus", TORUS)])
def test_warm_start_reaches_the_same_equilibrium(name, options):
    model = build_model(load_preset(name).with_options(**options))
    near = solve_loaded(model, load=1000.0)
    cold = solve_loaded(model, load=2500.0)
    warm = solve_loaded(model, load=2500.0, initial=near)
    # cross-method: the same equilibrium from the inflated state, to Newton's tolerance (1e-9)
    assert_allclose(warm.contact.deflection, cold.contact.deflection, rtol=1e-8)
    assert_allclose(warm.contact.total_force, 2500.0, rtol=1e-8)
    scale = np.abs(cold.displacement).max()
    assert_allclose(warm.displacement, cold.displacement, rtol=0, atol=1e-8 * scale)
    # the point of it: fewer Newton iterations (ring 12 -> 8, coarse torus 11 -> 8 measured)
    assert warm.iterations < cold.iterations
    with pytest.raises(ValueError, match="DOFs"):
        short = dataclasses.replace(near, displacement=near.displacement[:-1])
        solve_loaded(model, load=2500.0, initial=short)


def test_offline_warm_start_matches_the_previous_path(ring):
    cold = build_reduced(
        load_preset("tyre-ring").with_options(**RING),
        samples=4,
        n_modes=60,
        use_cache=False,
        warm_start=False,
    )
    # cross-method: the same sample solutions whichever start each sample's Newton had
    assert_allclose(ring.arrays["deflection"], cold.arrays["deflection"], rtol=1e-8)
    assert_allclose(ring.arrays["omega"], cold.arrays["omega"], rtol=1e-8)
    warm_its = ring.arrays["sample_newton_iterations"]
    cold_its = cold.arrays["sample_newton_iterations"]
    assert warm_its.sum() < cold_its.sum()  # measured 31 against 38


def test_cli_modes_reduced_json(ring):
    # the same preset and sample count as the fixture: the CLI reads its offline stage back
    run = _cli(
        "modes", "tyre-ring", "--circumferential-elements", "96", "--modes", "40",
        "--load", "2300", "--reduced", "--json",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    ans = reduced_basis(ring, load=2300.0, n_modes=N_MODES)
    assert out["reduced"]["trusted"] is True
    assert_allclose(out["reduced"]["static_residual"], ans.static_residual, rtol=1e-9)
    assert_allclose(out["frequencies_hz"], ans.basis.frequencies_hz, rtol=1e-9)
    assert_allclose(out["static"]["deflection_m"], ans.deflection, rtol=1e-9)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("modes", "tyre-ring", "--load", "9000", "--reduced"), "outside the reduced model"),
        (("static", "tyre-ring", "--deflection", "0.01", "--reduced"), "--reduced needs --load"),
        (("modes", "tyre-ring", "--reduced"), "--reduced needs --load"),
    ],
)
def test_cli_reduced_refuses_bad_options(args, message):
    run = _cli(*args)
    assert run.returncode == 2
    assert message in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_simulate_runs_on_the_reduced_basis(ring):
    # the transient of the reduced basis follows the full basis's (cross-method, both 40 modes):
    # total contact force on a sine road at 20 rad/s
    from tyremodal.solver.transient.road_profiles import sine
    from tyremodal.solver.transient.stepping import simulate

    ans = reduced_basis(ring, load=2300.0, n_modes=N_MODES)
    _, full = _full(ring, 2300.0)
    forces = []
    for b in (ans.basis, full.select(np.arange(N_MODES))):
        rot = rotating_model(b.elastic(), 20.0)
        res = simulate(rot, duration=0.05, road=sine(0.002, 0.3))
        forces.append(res.total_contact_force)
    dyn = np.ptp(forces[1])
    assert dyn > 100.0  # the road really excites the tyre (N)
    assert_allclose(forces[0], forces[1], rtol=0, atol=1e-2 * dyn)
