"""The one active-set contact solver shared by the modal static scheme and the transient."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from tyremodal.solver.transient.contact_set import ActiveSetContact, solve_contact


def _problem(nc: int = 12, seed: int = 3):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(nc, nc))
    D = 1e-7 * (a @ a.T / nc + np.eye(nc))  # SPD compliance (m/N)
    k = 1e6 * (1 + rng.random(nc))  # N/m
    gstar = 1e-3 * rng.normal(size=nc)  # about half the nodes penetrate
    return k, D, gstar


def test_the_contact_force_solves_the_complementarity_problem():
    """Analytic: f = k max(g* − D f, 0) holds for the returned f (to 1e-12 relative)."""
    k, D, gstar = _problem()
    sol = ActiveSetContact(k, D).solve(gstar)
    assert sol.converged and sol.iterations >= 1
    f = sol.r
    assert_allclose(f, k * np.maximum(gstar - D @ f, 0.0), rtol=0, atol=1e-12 * np.abs(f).max())
    assert_array_equal(sol.active, sol.g > 0)
    assert 0 < sol.active.sum() < k.size
    f2, active = solve_contact(k, gstar, D, None)
    assert_array_equal(f2, f) and assert_array_equal(active, sol.active)


def test_no_penetration_is_no_force():
    k, D, gstar = _problem()
    sol = ActiveSetContact(k, D).solve(-np.abs(gstar))
    assert_array_equal(sol.r, 0.0)
    assert (sol.iterations, sol.converged, sol.pr) == (1, True, None)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_transient_step_is_the_same_iteration_as_solve(seed):
    """Cross-method: the stepping loop's folded products give solve's g and P r to 1e-12."""
    k, D, gstar = _problem(seed=seed)
    static = np.zeros(k.size, dtype=bool)
    static[:4] = True  # springs already inside the linear system
    rows = np.random.default_rng(seed).normal(size=(5, k.size))
    beta = np.linspace(0.5, 1.5, 5)
    solver = ActiveSetContact(k, D, static=static, rows=rows)
    sol = solver.solve(gstar)
    solver.stepper(beta)
    g, a, ga, op = solver.step(gstar)
    assert a is not None
    assert_allclose(g, sol.g, rtol=0, atol=1e-12 * np.abs(gstar).max())
    assert_allclose(op[3] @ ga, beta * sol.pr, rtol=1e-12, atol=1e-12 * np.abs(sol.pr).max())
    # the residual is the contact force minus what the static springs already carry
    assert_allclose(sol.r, k * (np.maximum(sol.g, 0) - static * sol.g), rtol=0, atol=1e-9)


def test_an_unsettled_set_says_so():
    k, D, gstar = _problem()
    stiff = ActiveSetContact(k, 1e3 * D)  # strong coupling: the first guess does not hold
    full = stiff.solve(gstar)
    assert full.converged and full.iterations > 1
    one = stiff.solve(gstar, max_iter=1)
    assert one.iterations == 1 and not one.converged
