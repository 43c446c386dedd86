"""Ring models: FE modes against thin-ring theory, properties of the matrices and modes."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from ring_theory import inextensional_free_ring, ring_frequencies

from tyremodal.solver import build_model, compute_modes, load_preset, solve_inflation


@pytest.fixture(scope="module")
def seed_ring():
    p = load_preset("seed-ring")
    m = build_model(p)
    return p, m, compute_modes(m, n_modes=26)


@pytest.fixture(scope="module")
def tyre_ring():
    p = load_preset("tyre-ring")
    m = build_model(p)
    return p, m, compute_modes(m, n_modes=30)


def _theory(p, n, **kw):
    return ring_frequencies(
        n,
        radius=p.radius,
        ea=p.axial_stiffness,
        ei=p.bending_stiffness,
        rho_a=p.mass_per_length,
        k_r=p.foundation_radial,
        k_t=p.foundation_tangential,
        tension=p.tension,
        **kw,
    )


def _pair(basis, n):
    el = basis.elastic()
    f = el.omega[el.n == n]
    assert f.size >= 2, f"no n={n} pair among the computed modes"
    return f[:2]


def test_seed_ring_n2_is_thesis_value(seed_ring):
    p, _, b = seed_ring
    # analytic: inextensional free ring, EI n²(n²-1)²/(ρA a⁴(n²+1)) -> 37.74 rad/s, ω² = 1424 s⁻²
    # (the thesis's "V = 37.73" in §6.2.1 is this ω₂ in rad/s)
    w2 = inextensional_free_ring(
        2, radius=p.radius, ei=p.bending_stiffness, rho_a=p.mass_per_length
    )
    assert_allclose(w2, 37.74, rtol=2e-4)
    assert_allclose(w2**2, 1424, rtol=5e-4)
    assert_allclose(_pair(b, 2), w2, rtol=1e-3)


def test_seed_ring_against_thin_ring_theory(seed_ring):
    p, _, b = seed_ring
    print("\n n   FE (rad/s)   thin ring   rel. error")
    for n in range(2, 11):
        fe = _pair(b, n)
        th = _theory(p, n)[0]  # analytic: extensible Euler–Bernoulli ring, lower branch
        err = fe[0] / th - 1
        print(f"{n:2d} {fe[0]:12.4f} {th:11.4f} {err:+.2e}")
        # the continuum adds shear and rotary inertia (≈ (n h/a)² effects) that thin-ring
        # theory leaves out: 1 % up to n = 6 as required, 1.5 % to n = 10 (measured 1.13 %)
        assert_allclose(fe, th, rtol=0.01 if n <= 6 else 0.015)


def test_seed_ring_mesh_convergence_rate():
    p = load_preset("seed-ring")
    freqs = []
    for nc in (90, 180, 360):
        b = compute_modes(build_model(p.with_options(circumferential_elements=nc)), n_modes=18)
        freqs.append(_pair(b, 6)[0])
    e1, e2 = abs(freqs[0] - freqs[1]), abs(freqs[1] - freqs[2])
    rate = np.log2(e1 / e2)
    print(f"\nn=6 frequencies {freqs}, observed order {rate:.2f}")
    # analytic: quadratic elements converge eigenvalues at O(h⁴); measured 3.7 on these meshes
    # (pre-asymptotic: 3.4 one level coarser)
    assert rate > 3.3


def test_seed_ring_rigid_body_modes(seed_ring):
    _, _, b = seed_ring
    assert b.rigid_body_modes == 3
    assert np.all(b.frequencies_hz[b.rigid] < 1e-2)
    assert b.elastic().rigid_body_modes == 0


def test_tyre_ring_against_ring_on_foundation_theory(tyre_ring):
    p, _, b = tyre_ring
    el = b.elastic()
    assert el.rigid_body_modes == 0 and b.rigid_body_modes == 0
    print("\n n   FE (rad/s)   theory   rel. error")
    for n in range(0, 11):
        fe = el.omega[el.n == n][0]
        th = _theory(p, n)[0]  # analytic: ring on foundation with inflation tension, lower branch
        print(f"{n:2d} {fe:12.4f} {th:10.4f} {fe / th - 1:+.2e}")
        # measured |error| <= 1e-4 (nonlinear inflated state and thickness effects)
        assert_allclose(fe, th, rtol=5e-4)


def test_pressure_load_stiffness_is_needed(tyre_ring):
    p, _, b = tyre_ring
    for n in (0, 2, 4):
        fe = _pair(b, n)[0]
        right = _theory(p, n)[0]  # analytic, with the follower pressure's load stiffness
        wrong = _theory(p, n, load_stiffness=False)[0]  # analytic, without it
        # the FE model sits on the right theory and clearly off the wrong one
        assert abs(fe / wrong - 1) > 1e-2
        assert abs(fe / wrong - 1) > 30 * abs(fe / right - 1)


def test_inflated_ring_expansion_is_exact():
    p = load_preset("tyre-ring")
    m = build_model(p)
    eq = solve_inflation(m)
    r = np.hypot(*m.coords.T)
    ur = np.einsum("ij,ij->i", eq.displacement, m.coords) / r
    # analytic (SVK, ν = 0, pressure on the centre line): hoop force EA λ(λ²-1)/2 = p b a λ
    lam = np.sqrt(1 + 2 * p.pressure * p.width * p.radius / p.axial_stiffness)
    # measured 1.4e-5: the section's finite thickness (strain varies across it), O((h/a)²)
    assert_allclose(ur[m.centre_nodes], p.radius * (lam - 1), rtol=5e-5)
    assert eq.residual_history[-1] < 1e-10


def test_free_ring_with_pressure_keeps_rigid_body_modes():
    # the follower pressure's load stiffness and the hoop stress's geometric stiffness cancel
    # for rigid motion; without the load stiffness a rigid rotation would be resisted
    p = load_preset("seed-ring").with_options(pressure=2e4)
    m = build_model(p)
    b = compute_modes(m, n_modes=8)
    assert b.rigid_body_modes == 3
    unpressurised = compute_modes(build_model(load_preset("seed-ring")), n_modes=8)
    assert _pair(b, 2)[0] > 1.05 * _pair(unpressurised, 2)[0]


@pytest.mark.parametrize("name", ["seed-ring", "tyre-ring"])
def test_matrix_and_mode_properties(name):
    p = load_preset(name)
    m = build_model(p)
    # analytic: mass = ρ · volume of the annulus (equivalent rectangle) = ρA · 2πa
    assert_allclose(m.total_mass(), p.mass_per_length * 2 * np.pi * p.radius, rtol=1e-7)
    K = m.restrict(m.stiffness + m.foundation)
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
    b = compute_modes(m, n_modes=20, method="splu")  # no symmetry assumed: pairs are a test
    assert b.omega.min() >= 0.0
    assert b.info["min_eigenvalue"] > -1e-6 * b.omega.max() ** 2  # K positive semi-definite
    phi = b.shapes[m.free_dofs]
    assert_allclose(phi.T @ (m.restrict(m.mass) @ phi), np.eye(b.nmodes), atol=1e-9)
    el = b.elastic()
    for n in range(2, 6):  # degenerate pairs of the axisymmetric ring
        pair = el.omega[el.n == n][:2]
        assert_allclose(pair[0], pair[1], rtol=1e-6)


def test_graded_mesh_keeps_frequencies_and_rotating_split():
    """Finer elements at the contact patch (contact_refinement): the consistent G and W need no
    uniform spacing (the thesis's spat_der.m did)."""
    from tyremodal.solver.rolling.rotating import rotating_model

    p = load_preset("seed-ring")
    uniform = compute_modes(build_model(p), n_modes=16).elastic()
    graded = compute_modes(
        build_model(p.with_options(contact_refinement=0.6)), n_modes=16
    ).elastic()
    for n in (2, 3, 4):
        # cross-method: same ring, graded vs uniform mesh
        assert_allclose(
            graded.omega[graded.n == n][:2], uniform.omega[uniform.n == n][:2], rtol=2e-3
        )
    speed = 5.0
    cm = rotating_model(graded, speed, centrifugal=False).modes()
    for n in (2, 3):
        w = graded.omega[graded.n == n].mean()
        s = np.sqrt(w**2 + (2 * n * speed / (n**2 + 1)) ** 2 - speed**2)
        split = n * speed * (n**2 - 1) / (n**2 + 1)
        f = np.sort(cm.eigenvalues.imag[cm.n == n])[:2]
        # analytic (Bryan, inextensional ring): S ∓ nΩ(n²-1)/(n²+1)
        assert_allclose(f, [s - split, s + split], rtol=5e-3)
