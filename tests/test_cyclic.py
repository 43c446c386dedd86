"""Cyclic symmetry (tyremodal.solver.eigen.cyclic): the per-harmonic solve against the full-size
Lanczos solve.

The harmonic decomposition is exact for a cyclically symmetric model, so every number here is
*cross-method* (full-size shift-invert Lanczos, ``method="splu"``, which assumes no symmetry) or
*analytic* (exact properties of the Fourier decomposition); tolerances are the solvers' accuracy.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.eigen.cyclic import cyclic_blocks, cyclic_modes, cyclic_structure
from tyremodal.solver.static.equilibrium import solve_loaded

COARSE_TORUS = dict(circumferential_elements=12, section_elements=12, wall_elements=1)


def _compare(model, n_modes, state=None, *, rtol=1e-8):
    cyc = compute_modes(model, state, n_modes=n_modes, method="cyclic")
    ref = compute_modes(model, state, n_modes=n_modes, method="splu")
    assert cyc.info["method"] == "cyclic"
    el = ~ref.rigid
    # cross-method: the same eigenproblem, block-diagonalised exactly by the harmonics
    assert_allclose(cyc.omega[el], ref.omega[el], rtol=rtol)
    assert_allclose(cyc.omega[~el], 0.0, atol=1e-3)
    # cross-method: each cyclic mode lies in the span of the full solve's modes (pairs may be
    # rotated within their plane); the top modes are left out where a pair is cut at n_modes
    M = model.mass
    proj = ref.shapes.T @ (M @ cyc.shapes)
    inside = np.sum(proj**2, axis=0)[: n_modes - 4]
    assert_allclose(inside, 1.0, atol=1e-7)
    # analytic: mass-orthonormal
    phi = cyc.shapes
    assert_allclose(phi.T @ (M @ phi), np.eye(n_modes), atol=1e-10)
    return cyc, ref


@pytest.mark.slow  # 91 s wall in the quick run at load 16-19 (2 shared cores)
def test_torus_cyclic_equals_full_lanczos():
    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS))
    cyc, _ = _compare(model, 60)
    harm = np.array(cyc.info["harmonic"])
    low = harm < 4  # well below the sector count (12): the tread DFT sees the harmonic itself
    # analytic: the wave number from the tread DFT is the harmonic of the decomposition
    assert_allclose(cyc.n[low], harm[low], atol=0)
    # analytic: the two members of a 0 < n < N/2 pair are exactly degenerate
    sectors = COARSE_TORUS["circumferential_elements"]
    for n in np.unique(harm[(harm > 0) & (2 * harm < sectors)]):
        f = cyc.omega[harm == n]
        f = f[: 2 * (f.size // 2)]
        assert_allclose(f[0::2], f[1::2], rtol=1e-11)  # to round-off


@pytest.mark.slow
def test_inflated_torus_cyclic_equals_full_lanczos():
    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS, pressure=2e5))
    _compare(model, 40)


@pytest.mark.parametrize("name", ["seed-ring", "tyre-ring"])
def test_ring_cyclic_equals_full_lanczos(name):
    model = build_model(load_preset(name))
    cyc, ref = _compare(model, 30)
    # analytic: the free ring's three rigid-body modes are found by both methods
    assert cyc.rigid_body_modes == ref.rigid_body_modes == (3 if name == "seed-ring" else 0)


@pytest.mark.slow  # 181 s wall in the quick run at load 16-19 (2 shared cores)
def test_harmonics_are_refined_until_none_is_missing():
    """Starting from one eigenvalue per harmonic, the solve doubles the short harmonics until
    every harmonic's highest computed eigenvalue is above the cut-off."""
    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS))
    K = model.restrict(model.stiffness)
    M = model.restrict(model.mass)
    blocks = cyclic_blocks(model, K, M)
    a, _, ha = cyclic_modes(blocks, 50, sigma=-1.0, initial=1)
    b, _, _ = cyclic_modes(blocks, 50, sigma=-1.0)
    # cross-method: the same spectrum however the harmonics were first sized
    assert_allclose(a, b, rtol=1e-10)
    assert np.bincount(ha).max() > 2  # a harmonic holds several modes: refinement was needed


def test_graded_mesh_falls_back_to_the_mirror_halves():
    model = build_model(load_preset("seed-ring").with_options(contact_refinement=0.5))
    assert cyclic_structure(model) is None
    # graded about the contact patch: no longer cyclic, still mirror symmetric
    assert compute_modes(model, n_modes=10).info["method"] == "mirror"
    with pytest.raises(ValueError, match="not cyclically symmetric"):
        compute_modes(model, n_modes=10, method="cyclic")


def test_loaded_state_is_detected_as_not_axisymmetric():
    model = build_model(load_preset("tyre-ring"))
    state = solve_loaded(model, deflection=0.01)
    # the mesh is uniform, but the tangent about the loaded state is not block circulant
    assert cyclic_structure(model) is not None
    assert cyclic_blocks(model, model.restrict(state.tangent), model.restrict(model.mass)) is None
    assert compute_modes(model, state, n_modes=10).info["method"] == "mirror"


def test_axisymmetric_solve_equals_full_solve():
    from tyremodal.solver.eigen.cyclic import solve_axisymmetric
    from tyremodal.solver.fe.assembly import factor_spd

    model = build_model(load_preset("seed-torus").with_options(**COARSE_TORUS))
    K = model.restrict(model.stiffness)
    blocks = cyclic_blocks(model, K, model.restrict(model.mass))
    x = model.coords.copy()
    x[:, 2] = 0.0
    f = (model.mass @ x.ravel())[model.free_dofs]  # the centrifugal load per unit Ω²
    # cross-method: one sector (n = 0 harmonic) vs the full sparse factorisation
    assert_allclose(solve_axisymmetric(blocks, f), factor_spd(K).solve(f), rtol=1e-9, atol=1e-14)
    with pytest.raises(ValueError, match="not axisymmetric"):
        solve_axisymmetric(blocks, f * (1.0 + model.coords[model.free_dofs // 3, 0]))


def test_unknown_eigen_method_names_the_choices():
    model = build_model(load_preset("seed-ring"))
    with pytest.raises(ValueError, match=r"unknown eigen method 'lanczos'.*cyclic, mirror"):
        compute_modes(model, n_modes=6, method="lanczos")
