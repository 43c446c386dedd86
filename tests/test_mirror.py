"""Mirror symmetry (tyremodal.solver.eigen.mirror): the even and odd halves against the full-size
problem.

The split is exact for a mirror-symmetric model and state, so every number here is
*cross-method* (the full-size solve, which assumes no symmetry) with the solvers' accuracy as
tolerance, or *analytic* (exact properties of the split).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.eigen import mirror as mirror_module
from tyremodal.solver.eigen.mirror import SymmetricFactor, mirror_split
from tyremodal.solver.fe.assembly import factor_spd
from tyremodal.solver.static.equilibrium import solve_loaded

COARSE_TORUS = dict(circumferential_elements=16, section_elements=12, wall_elements=1)


@pytest.fixture(scope="module")
def loaded_torus():
    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS))
    return model, solve_loaded(model, load=2000.0)


@pytest.mark.slow  # 57 s wall in the quick run at load 16-19 (2 shared cores)
def test_bases_are_orthonormal_and_complete(loaded_torus):
    model, _ = loaded_torus
    split = mirror_split(model)
    q = sp.hstack([split.symmetric, split.antisymmetric]).toarray()
    # analytic: [Q_s, Q_a] is an orthonormal basis of the free DOFs
    assert q.shape == (model.free_dofs.size, model.free_dofs.size)
    assert_allclose(q.T @ q, np.eye(q.shape[1]), atol=1e-14)


@pytest.mark.parametrize("case", ["ring", "torus"])
def test_loaded_modes_from_the_halves_equal_the_full_solve(case, loaded_torus):
    if case == "ring":
        model = build_model(load_preset("tyre-ring"))
        state = solve_loaded(model, load=3000.0)
    else:
        model, state = loaded_torus
    n = 40
    half = compute_modes(model, state, n_modes=n)
    full = compute_modes(model, state, n_modes=n, method="splu")
    assert half.info["method"] == "mirror"
    # cross-method: the same eigenproblem, split exactly by the reflection
    assert_allclose(half.omega, full.omega, rtol=1e-9)
    M = model.mass
    inside = np.sum((full.shapes.T @ (M @ half.shapes)) ** 2, axis=0)[: n - 4]
    assert_allclose(inside, 1.0, atol=1e-7)
    assert_allclose(half.shapes.T @ (M @ half.shapes), np.eye(n), atol=1e-10)


def test_even_solve_equals_full_solve(loaded_torus):
    model, state = loaded_torus
    split = mirror_split(model)
    A = model.restrict(state.tangent)
    x = model.coords.copy()
    x[:, 2] = 0.0
    b = (model.mass @ x.ravel())[model.free_dofs]  # an even load: the centrifugal force
    # cross-method: the even half vs the full factorisation
    assert_allclose(
        SymmetricFactor(A, split).solve(b), factor_spd(A).solve(b), rtol=1e-9, atol=1e-16
    )


def test_equilibrium_with_even_solves_equals_full_solves(loaded_torus, monkeypatch):
    model, state = loaded_torus
    monkeypatch.setattr(mirror_module, "MIN_DOF", 10**9)  # full-size Newton solves
    full = solve_loaded(model, load=2000.0)
    # cross-method: Newton with the even half of each tangent vs the full tangent
    assert_allclose(state.displacement, full.displacement, rtol=0, atol=1e-9 * 0.01)
    assert_allclose(state.contact.total_force, full.contact.total_force, rtol=1e-9)


def test_an_asymmetric_state_is_detected(loaded_torus):
    import dataclasses

    model, state = loaded_torus
    split = mirror_split(model)
    assert split.decouples(model.restrict(state.tangent))
    spring = np.zeros(model.ndof)
    off_plane = int(np.argmax(model.coords[model.free_dofs[::3] // 3, 2]))
    node = model.free_dofs[3 * off_plane] // 3
    spring[3 * node + 1] = 1e6  # one spring on one side of the mirror plane
    skew = dataclasses.replace(state, tangent=state.tangent + sp.diags(spring, format="csr"))
    assert not split.decouples(model.restrict(skew.tangent))
    assert compute_modes(model, skew, n_modes=6).info["method"] == "splu"
    with pytest.raises(ValueError, match="not mirror symmetric"):
        compute_modes(model, skew, n_modes=6, method="mirror")


def test_static_solve_of_the_mirror_eigen_solution(loaded_torus):
    from tyremodal.solver.eigen.eigensolvers import solve_eigen

    model, state = loaded_torus
    K = model.restrict(state.tangent)
    M = model.restrict(model.mass)
    sol = solve_eigen(model, K, M, 20, method="auto", sigma=-1e3, tol=1e-10)
    assert sol.method == "mirror"
    x = model.coords.copy()
    x[:, 2] = 0.0
    b = (model.mass @ x.ravel())[model.free_dofs]  # even: the centrifugal load
    # cross-method: preconditioned CG on the even half vs the full factorisation
    assert_allclose(sol.static_solve(b), factor_spd(K).solve(b), rtol=1e-8, atol=1e-15)
