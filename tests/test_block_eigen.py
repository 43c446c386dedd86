"""Block shift-invert Lanczos (tyremodal.solver.eigen.block) against ARPACK, and its inertia check.

*cross-method*: the same generalised eigenproblem of a loaded coarse torus solved by ARPACK
(``scipy.sparse.linalg.eigsh``, shift-invert with SuperLU) and by the block method; both converge
to ``tol = 1e-10`` on the shift-inverted operator, so eigenvalues agree to 1e-8 relative
(measured 1e-12) and the projected rotating operators to 1e-8 of their largest entry.
*analytic*: Sylvester's law of inertia (an exact count) catches a list with a mode left out or
one found twice.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.eigen.block import (
    MissedModesError,
    block_lanczos,
    count_below,
    inertia_check,
)
from tyremodal.solver.eigen.mirror import mirror_split
from tyremodal.solver.fe.assembly import factor_spd
from tyremodal.solver.fe.block_factor import factor_spd_blocks
from tyremodal.solver.static.equilibrium import solve_loaded

COARSE_TORUS = dict(circumferential_elements=16, section_elements=12, wall_elements=1)
K_MODES = 30


@pytest.fixture(scope="module")
def problem():
    """The even half of a loaded coarse torus (K, M, σ) and ARPACK's 30 lowest eigenvalues."""
    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS))
    state = solve_loaded(model, load=2000.0)
    K = model.restrict(state.tangent)
    M = model.restrict(model.mass)
    q = mirror_split(model).symmetric
    kh = sp.csc_matrix(q.T @ K @ q)
    mh = sp.csr_matrix(q.T @ M @ q)
    kh, mh = 0.5 * (kh + kh.T), 0.5 * (mh + mh.T)
    sigma = -1e-6 * float(np.median(kh.diagonal() / mh.diagonal()))
    lu = factor_spd((kh - sigma * mh).tocsc())
    op = spla.LinearOperator(kh.shape, matvec=lu.solve, matmat=lu.solve)
    w = spla.eigsh(kh, k=K_MODES, M=mh, sigma=sigma, which="LM", OPinv=op, tol=1e-10)[0]
    return model, state, sp.csc_matrix(kh), mh, sigma, np.sort(w)


@pytest.mark.parametrize("backend", ["cholmod", "superlu"])
def test_block_lanczos_equals_arpack(problem, backend):
    _, _, K, M, sigma, ref = problem
    r = block_lanczos(K, M, K_MODES, sigma=sigma, tol=1e-10, backend=backend, verify=True)
    # cross-method: ARPACK on the same problem
    assert_allclose(r.eigenvalues, ref, rtol=1e-8)
    # analytic: M-orthonormal vectors with small residuals
    phi = r.vectors
    assert_allclose(phi.T @ (M @ phi), np.eye(K_MODES), atol=1e-10)
    res = K @ phi - (M @ phi) * r.eigenvalues
    assert np.max(np.linalg.norm(res, axis=0) / np.linalg.norm(K @ phi, axis=0)) < 1e-6
    assert r.verified_below is not None and r.verified_below >= r.eigenvalues[-K_MODES // 4]
    if backend == "superlu" or "cholespy" not in sys.modules:
        assert r.backend == "superlu"


def test_block_lanczos_not_converged_falls_back_to_arpack(problem):
    _, _, K, M, sigma, ref = problem
    r = block_lanczos(K, M, K_MODES, sigma=sigma, tol=1e-10, block=4, max_dim=K_MODES + 4)
    assert r.backend.endswith("+arpack")
    assert_allclose(r.eigenvalues, ref, rtol=1e-8)  # cross-method


def test_inertia_check_catches_a_missed_or_doubled_mode(problem):
    _, _, K, M, _, ref = problem
    tau = inertia_check(K, M, ref, above=ref[20])
    # analytic: Sylvester's count equals the eigenvalues below τ
    assert count_below(K, M, tau) == int(np.sum(ref < tau))
    missed = np.delete(ref, 5)
    with pytest.raises(MissedModesError, match="missed"):
        inertia_check(K, M, missed, above=missed[20])
    doubled = np.sort(np.append(ref, ref[7]))
    with pytest.raises(MissedModesError):
        inertia_check(K, M, doubled, above=doubled[20])


def test_block_factor_without_cholespy_is_superlu(problem, monkeypatch):
    _, _, K, M, sigma, _ = problem
    A = sp.csc_matrix(K - sigma * M)
    b = np.random.default_rng(1).standard_normal((A.shape[0], 3))
    ref = factor_spd_blocks(A).solve(b)
    monkeypatch.setitem(sys.modules, "cholespy", None)  # import cholespy -> ImportError
    f = factor_spd_blocks(A)
    assert f.backend == "superlu"
    # cross-method: two direct solvers, to the conditioning of K − σM (measured 3e-11)
    assert np.linalg.norm(f.solve(b) - ref) <= 1e-8 * np.linalg.norm(ref)
    # an indefinite matrix is never given to CHOLMOD
    monkeypatch.delitem(sys.modules, "cholespy")
    assert factor_spd_blocks(sp.csc_matrix(K - 1e3 * abs(sigma) * M)).backend == "superlu"


def test_mirror_block_equals_mirror_arpack_with_operators(problem):
    model, state, *_ = problem
    new = compute_modes(model, state, n_modes=40, verify=True)
    old = compute_modes(model, state, n_modes=40, method="mirror-arpack")
    assert new.info["method"] == old.info["method"] == "mirror"
    # cross-method: the same halves by two eigen-solvers
    assert_allclose(new.omega, old.omega, rtol=1e-9)
    cross = np.abs(np.sum(new.shapes * (model.mass @ old.shapes), axis=0))
    assert_allclose(cross, 1.0, atol=1e-7)
    # the parity-blocked projections equal the full products (signs follow the shapes)
    s = np.sign(np.sum(new.shapes * (model.mass @ old.shapes), axis=0))
    for name in ("spin", "convective", "convective2", "centrifugal"):
        a = getattr(new.rotating, name)
        b = getattr(old.rotating, name) * np.outer(s, s)
        assert np.abs(a - b).max() <= 1e-8 * np.abs(b).max(), name
    hub_new, hub_old = new.rotating.hub_stiffness, old.rotating.hub_stiffness * s
    assert np.abs(hub_new - hub_old).max() <= 1e-8 * np.abs(hub_old).max()
