"""The rotating (Eulerian) model: closed forms, FE operator properties, objectivity of damping,
reduced vs full-order FE, dispersion ridges and FRFs.

Every pinned number says where it comes from: analytic (formula stated here), cross-method
(full-order FE vs reduced model), or measured (the observed level, with the margin kept).
The Eulerian vs Lagrangian (body-fixed frame) transient comparison is in
``test_rotating_lagrangian.py``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from lagrangian_ring import full_order_eigenvalues
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset, solve_inflation
from tyremodal.solver.rolling.campbell import campbell
from tyremodal.solver.rolling.convection import convective_matrices, spin_operator
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.frf import dispersion, frf, probe, tread_node_at
from tyremodal.solver.rolling.rotating import rotating_model


@pytest.fixture(scope="module")
def seed_ring():
    m = build_model(load_preset("seed-ring"))
    return m, compute_modes(m, n_modes=40)


@pytest.fixture(scope="module")
def tyre_ring():
    p = load_preset("tyre-ring")
    m = build_model(p)
    st = solve_inflation(m)
    return p, m, st, compute_modes(m, st, n_modes=40)


def _pair(cm, n):
    """Fixed-frame frequencies (rad/s) and labels of the lowest n-wave pair of complex modes."""
    idx = np.where(cm.n == n)[0]
    idx = idx[np.argsort(cm.eigenvalues.imag[idx])][:2]
    return cm.eigenvalues.imag[idx], [cm.direction[i] for i in idx]


def _radial_field(model, shape):
    """Nodal field shape(β) e_r on every node of a ring model."""
    x = model.coords
    r = np.hypot(x[:, 0], x[:, 1])
    s = shape(np.arctan2(x[:, 1], x[:, 0]))
    return (s[:, None] * x / r[:, None]).ravel()


def _translation(model, axis=0):
    c = np.zeros_like(model.coords)
    c[:, axis] = 1.0
    return c.ravel()


# ---------------------------------------------------------------------------------------------
# 1. free spinning thin ring: Bryan's factor, not the thesis's ±nΩ


@pytest.mark.parametrize("speed", [2.0, 5.0, 10.0])
def test_free_ring_fixed_frame_frequencies_bryan(seed_ring, speed):
    """Free spinning inextensional ring, fixed-frame frequencies (analytic).

    Derivation. Body frame, tangential v = A cos nθ + B sin nθ, radial w = -∂v/∂θ (inextensional).
    With q = (w, v) the body-frame displacement, the kinetic energy in the rotating frame
    ½ρA∫[(ẇ - Ωv)² + (v̇ + Ωw)²] a dθ contains the Coriolis term Ω(w v̇ - v ẇ) and the centrifugal
    term ½Ω²(w² + v²) (no centrifugal prestress: the model has none). Per unit πa ρA (n²+1),
    with z = A + iB and ω_n the standing-ring frequency,

        z̈ + 2iγ ż + (ω_n² - Ω²) z = 0,   γ = 2nΩ/(n²+1),

    so z = e^{iλt}, λ = -γ ± S, S² = ω_n² + γ² - Ω². The root S - γ is a wave travelling forward
    in the body (cos(nθ - λt)), -(S + γ) one travelling backward. A body-frame wave of order n at
    ω_b appears in the fixed frame at ω_b ± nΩ (θ = β - Ωt), so the fixed-frame pair is

        ω = S ± nΩ (n² - 1)/(n² + 1)      (forward: +, Bryan's factor (n²-1)/(n²+1)),

    not ω_n ± nΩ (thesis eqs. 5.44–5.51, valid only for purely radial motion).
    """
    _, basis = seed_ring
    el = basis.elastic()
    cm = rotating_model(el, speed, centrifugal=False).modes()
    tol = 0.01  # the brief's 1 %; measured ≤ 1e-4 (ring thickness, extensibility)
    for n in range(2, 6):
        w_n = el.omega[el.n == n][:2].mean()  # FE standing-ring ω_n (rad/s)
        gamma = 2 * n * speed / (n**2 + 1)
        s = np.sqrt(w_n**2 + gamma**2 - speed**2)
        split = n * speed * (n**2 - 1) / (n**2 + 1)
        expected = np.array([s - split, s + split])  # analytic (docstring)
        got, labels = _pair(cm, n)
        print(f"Ω={speed:4.1f} n={n}: FE {got} closed form {expected} err {got / expected - 1}")
        assert_allclose(got, expected, rtol=tol)
        assert labels == ["backward", "forward"]  # the faster wave travels with the rotation
        if n == 2:
            thesis = np.array([w_n - n * speed, w_n + n * speed])  # ω_n ± nΩ
            # measured 4.1 % (Ω = 2) to 28 % (Ω = 10) away: the model is clearly not ±nΩ
            assert np.all(np.abs(got / thesis - 1) > 3 * tol)


# ---------------------------------------------------------------------------------------------
# 2. ring on foundation: the hub-translation pair n = 1 does not split


def _rotating_thin_ring(p, n, speed):
    """Fixed-frame frequencies (rad/s, ascending) of the n-wave modes of a spinning extensible
    thin ring on a foundation, with inflation tension (analytic).

    Body frame, w = W cos φ, v = V sin φ, φ = nθ - λt; the body-frame equations
    ρA(ẅ - 2Ωv̇ - Ω²w) + ... and ρA(v̈ + 2Ωẇ - Ω²v) + ... with the thin-ring stiffness K
    (tests/ring_theory.py: membrane, bending, foundation, tension with load stiffness) give

        det(K/ρA - (λ² + Ω²) I + 2Ωλ [[0, 1], [1, 0]]) = 0,

    a quartic in λ; a body-frame wave at λ is at λ + nΩ in the fixed frame.
    """
    a = p.radius
    k = (
        p.axial_stiffness / a**2 * np.array([[1.0, n], [n, n**2]])
        + p.bending_stiffness * n**2 / a**4 * np.array([[n**2, n], [n, 1.0]])
        + np.diag([p.foundation_radial, p.foundation_tangential])
        + p.tension / a**2 * np.array([[n**2, n], [n, n**2]])
    ) / p.mass_per_length
    s = np.poly1d([1.0, 0.0, speed**2])
    poly = (np.poly1d([k[0, 0]]) - s) * (np.poly1d([k[1, 1]]) - s) - np.poly1d(
        [2 * speed, k[0, 1]]
    ) ** 2
    lam = poly.roots.real
    return np.sort(np.abs(lam + n * speed))


def test_foundation_ring_n1_does_not_split(tyre_ring):
    p, _, _, basis = tyre_ring
    speeds = np.linspace(0.0, 50.0, 6)
    c = campbell(basis, speeds, centrifugal=False)
    last = c.eigenvalues[-1].imag
    w1 = np.sort(last[c.n == 1])[:2]
    w2 = np.sort(last[c.n == 2])[:2]
    split1 = (w1[1] - w1[0]) / w1.mean()
    split2 = (w2[1] - w2[0]) / w2.mean()
    th1 = _rotating_thin_ring(p, 1, 50.0)[:2]
    th2 = _rotating_thin_ring(p, 2, 50.0)[:2]
    print(f"\nΩ=50: n=1 {w1} split {split1:.2e} (thin ring {th1}, {np.ptp(th1) / th1.mean():.2e})")
    print(f"      n=2 {w2} split {split2:.3f} (thin ring {th2}, {np.ptp(th2) / th2.mean():.3f})")
    # the n = 1 mode is (nearly) a rigid translation on the foundation: a steady translation
    # has no gyroscopic or centrifugal force in inertial components. Measured 5.3e-5 (the
    # analytic thin ring gives 5.5e-5: k_r ≠ k_t deforms the mode slightly).
    assert split1 < 1e-3
    assert split2 > 0.1  # measured 0.182
    # analytic: extensible thin ring on foundation (docstring of _rotating_thin_ring);
    # measured 1e-4 (frequencies) and 6e-5 (n = 2 split)
    assert_allclose(w1, th1, rtol=5e-4)
    assert_allclose(w2, th2, rtol=5e-4)
    assert_allclose(split2, np.ptp(th2) / th2.mean(), rtol=2e-3)
    i1 = np.where(c.n == 1)[0]
    assert sorted(c.direction[i] for i in i1[:2]) == ["backward", "forward"]


# ---------------------------------------------------------------------------------------------
# 3. FE operators: B skew, W̃ symmetric PSD, translation in their kernels


@pytest.mark.parametrize("name", ["seed-ring", "tyre-ring"])
def test_convective_operators(name):
    m = build_model(load_preset(name))
    B, Wt = convective_matrices(m)
    assert abs(B + B.T).max() <= 1e-14 * abs(B).max()
    assert abs(Wt - Wt.T).max() <= 1e-14 * abs(Wt).max()
    # the raw consistent matrix ∫ρ Nᵀ∂βN is itself skew up to the boundary term
    # ∮ρ NᵀN (e_z×X)·n ds, non-zero only because the isoparametric arcs are not exact circles
    q = m.quad
    w = q.weight * m.material.density * m.material.thickness
    db = -q.X[..., 1, None] * q.dN[..., 0] + q.X[..., 0, None] * q.dN[..., 1]
    be = np.einsum("eq,eqa,eqb->eab", w, q.N, db)
    nel, nen, _ = be.shape
    raw = m.pattern.assemble(
        (be[:, :, None, :, None] * np.eye(2)[None, None, :, None, :]).reshape(nel, 2 * nen, 2 * nen)
    )
    # measured 6e-8 (seed-ring) and 1.2e-7 (tyre-ring)
    assert abs(raw + raw.T).max() <= 1e-6 * abs(raw).max()
    # steady rigid translation: ∂β c = 0, so no gyroscopic and no centrifugal force
    for axis in (0, 1):
        c = _translation(m, axis)
        # measured 1e-14 and 1e-16 (roundoff)
        assert np.linalg.norm(B @ c) <= 1e-12 * abs(B).max() * np.linalg.norm(c)
        assert np.linalg.norm(Wt @ c) <= 1e-12 * abs(Wt).max() * np.linalg.norm(c)
    # analytic: a rigid rotation r = e_z × x has ∂β r = e_z × (e_z × x) = -x, hence
    # rᵀW̃r = ∫ρ|x|² = rᵀMr (and it is not in the kernel: it is not steady)
    r = m.rigid_body_vectors()[:, 2]
    assert_allclose(r @ (Wt @ r), r @ (m.mass @ r), rtol=1e-10)


def test_convective_w_positive_semidefinite():
    m = build_model(load_preset("seed-ring").with_options(circumferential_elements=60))
    _, Wt = convective_matrices(m)
    ev = np.linalg.eigvalsh(Wt.toarray())
    # W̃ = ∫ρ (∂βN)ᵀ∂βN is a Gram matrix: PSD. Its kernel is the steady fields, ∂βu = 0:
    # Cartesian components constant round each circle, c g(r): 2 components times the 3 node
    # radii of the one 9-node element layer; the translations (g = 1) among them
    assert ev[0] >= -1e-13 * ev[-1]
    assert np.all(np.abs(ev[:6]) <= 1e-13 * ev[-1])  # measured 4e-17
    assert ev[6] > 1e-6 * ev[-1]  # measured 7.5e-5 (the n = 1 fields)
    r = np.hypot(*m.coords.T)
    for g, tol in ((np.ones_like, 1e-13), (lambda r: (r - r.mean()) ** 2 / np.ptp(r) ** 2, 1e-4)):
        u = np.zeros_like(m.coords)
        u[:, 1] = g(r)
        # g = 1 exact (measured 1e-16); for g(r) ≠ const the nodal field c g(r) is steady only
        # up to the isoparametric chord effect (the kernel vectors differ from it by ~1e-6,
        # measured |W̃u| = 4e-6 |W̃| |u|)
        assert np.linalg.norm(Wt @ u.ravel()) <= tol * ev[-1] * np.linalg.norm(u)


# ---------------------------------------------------------------------------------------------
# 4. objectivity of damping


def _rotating_stiffness_damping(model, stiffness):
    """u -> K (M⁻¹B - E) u: the full-order rotating damping per unit Ω γ2 (C = γ2 K)."""
    B, _ = convective_matrices(model)
    E = spin_operator(model.ndof, model.dim)
    lu = spla.splu(model.mass.tocsc())

    def op(u):
        return stiffness @ (lu.solve(B @ u) - E @ u)

    def cartesian(u):  # the same on the (non-objective) Cartesian rate Ω∂βu
        return stiffness @ lu.solve(B @ u)

    return op, cartesian


def test_stiffness_damping_objective_full_order():
    """Free spinning seed-ring, C = γ2 K, full order: C_β = γ2 K (M⁻¹B - E).

    The co-rotational rate of a steady rigid translation c is -Ω e_z×c, a rigid field: no strain
    rate. That of a steady expansion w0 e_r is Ω w0 (e_θ - e_θ) = 0. The Cartesian material rate
    Ω∂β(w0 e_r) = Ω w0 e_θ instead carries the shear strain rate -Ωw0/(2r) (docs/design.md).
    """
    ratios = []
    for nc in (90, 180):
        m = build_model(load_preset("seed-ring").with_options(circumferential_elements=nc))
        op, cartesian = _rotating_stiffness_damping(m, m.stiffness)
        expansion = _radial_field(m, np.ones_like)
        bending = _radial_field(m, lambda b: np.cos(2 * b))  # same amplitude, n = 2
        f_bend = np.linalg.norm(op(bending))
        f_trans = max(np.linalg.norm(op(_translation(m, a))) for a in (0, 1))
        f_exp = np.linalg.norm(op(expansion))
        f_spurious = np.linalg.norm(cartesian(expansion))
        ratios.append(f_exp / f_spurious)
        print(
            f"\n{nc} elements: |C_β c|/|C_β u_bend| = {f_trans / f_bend:.1e}, "
            f"|C_β u_exp|/|C_β u_bend| = {f_exp / f_bend:.1e}, "
            f"|C_β u_exp|/|K M⁻¹B u_exp| = {f_exp / f_spurious:.1e}"
        )
        # translation: roundoff (measured 1.5e-10 relative to the bending field's force)
        assert f_trans < 1e-8 * f_bend
    # expansion: discretisation error of the interpolated e_r field, O(h^2.3):
    # measured 4.7e-4 (90 elements) and 9.1e-5 (180) of the force the Cartesian rate would give
    assert ratios[1] < 2e-4
    assert ratios[0] / ratios[1] > 3.0  # measured 5.1: it is discretisation, and it converges


@pytest.mark.parametrize(
    "damping", [Damping.modal(0.02), Damping.rayleigh(0.0, 1e-5)], ids=["modal", "rayleigh-K"]
)
def test_damping_objective_reduced(seed_ring, damping):
    """Reduced model (rigid modes excluded): the rotating damping Ω D (B_r - E_r)."""
    m, basis = seed_ring
    el = basis.elastic()
    speed = 10.0
    rd = (
        rotating_model(el, speed, damping=damping, centrifugal=False).stiffness
        - rotating_model(el, speed, centrifugal=False).stiffness
    )
    M = m.mass
    # steady translation: orthogonal to the elastic basis, nothing to damp
    c = _translation(m)
    eta_c = el.shapes.T @ (M @ c)
    assert np.linalg.norm(eta_c) <= 1e-9 * np.sqrt(c @ (M @ c))
    # steady expansion: it is the breathing mode (measured 99.9994 % of its mass norm)
    u = _radial_field(m, np.ones_like)
    eta = el.shapes.T @ (M @ u)
    assert eta @ eta > 0.9999 * (u @ (M @ u))
    eta_bend = np.zeros(el.nmodes)
    eta_bend[np.where(el.n == 2)[0][0]] = np.linalg.norm(eta)
    f_exp = np.linalg.norm(rd @ eta)
    f_bend = np.linalg.norm(rd @ eta_bend)
    print(f"\n|F(expansion)| / |F(bending n=2)| = {f_exp / f_bend:.1e}")
    # measured 2e-13 (modal) and 1.5e-11 (Rayleigh): the breathing mode is axisymmetric, so
    # (B - M E)φ₀ has only n = 0 content, and its only n = 0 partner in the basis is φ₀ itself,
    # where B - M E is skew
    assert f_exp < 1e-9 * f_bend


def test_foundation_damping_acts_on_hub_offset(tyre_ring):
    """Ring on foundation, C = γ2 K_T: a steady hub offset c stretches the springs, which rotate
    with the tyre, so their co-rotational elongation rate -Ω e_z×c is not zero (analytic:
    the solid and prestress parts of K_T vanish on rigid fields, leaving -γ2 K_f (e_z×c))."""
    _, m, st, basis = tyre_ring
    g2, speed = 1e-4, 30.0
    c = _translation(m)
    E = spin_operator(m.ndof, m.dim)
    op, _ = _rotating_stiffness_damping(m, st.tangent)
    f = g2 * op(c)
    expected = -g2 * (m.foundation @ (E @ c))
    assert_allclose(f, expected, atol=1e-5 * np.linalg.norm(expected))  # measured 7e-7
    # clearly non-zero: as large as the springs' own force on the offset, times γ2
    assert np.linalg.norm(f) > 0.5 * g2 * np.linalg.norm(m.foundation @ c)
    # the reduced model's rotating damping on the same offset (cross-method; measured 3e-11)
    damp = Damping.rayleigh(0.0, g2)
    rd = (
        rotating_model(basis, speed, damping=damp, centrifugal=False).stiffness
        - rotating_model(basis, speed, centrifugal=False).stiffness
    )
    eta = basis.shapes.T @ (m.mass @ c)
    ref = speed * basis.shapes.T @ expected
    assert_allclose(rd @ eta, ref, atol=1e-8 * np.linalg.norm(ref))


# ---------------------------------------------------------------------------------------------
# 5. reduced model vs full-order Eulerian FE


@pytest.fixture(scope="module")
def coarse_tyre_ring():
    m = build_model(load_preset("tyre-ring").with_options(circumferential_elements=60))
    st = solve_inflation(m)
    return m, st, compute_modes(m, st, n_modes=80)


@pytest.mark.parametrize(("g1", "g2"), [(0.0, 0.0), (2.0, 2e-5)], ids=["undamped", "rayleigh"])
def test_reduced_converges_to_full_order(coarse_tyre_ring, g1, g2):
    """Cross-method: lowest 10 complex eigenvalues of the reduced model vs the full-order FE
    quadratic eigenproblem (same equations, no reduction; tests/lagrangian_ring.py), tyre-ring
    on 60 elements (720 DOF), Ω = 30 rad/s."""
    m, st, basis80 = coarse_tyre_ring
    speed = 30.0
    lam = full_order_eigenvalues(m, st.tangent, speed, g1=g1, g2=g2, sigma=700j, k=20)
    # Rayleigh's γ2 K overdamps the stiff through-thickness modes (real parts ~ -1/γ2): keep the
    # oscillating ones
    lam = lam[(lam.imag > 0) & (-lam.real < 0.3 * np.abs(lam))]
    ref = lam[np.argsort(lam.imag)][:10]
    assert ref.imag[0] < 410.0 and ref.imag[-1] > 1000.0  # n = 0 ... 5 branches, 407-1041 rad/s
    errors = []
    for nm in (10, 20, 40, 80):
        basis = basis80.select(np.arange(nm))  # the nm lowest modes
        red = (
            rotating_model(basis, speed, damping=Damping.rayleigh(g1, g2), centrifugal=False)
            .modes()
            .eigenvalues
        )
        err = max(np.min(np.abs(red - z)) / abs(z) for z in ref)
        errors.append(err)
    print(f"\nmax relative eigenvalue error vs modes (10, 20, 40, 80): {np.array(errors)}")
    # measured [8.4e-2, 3.5e-4, 2.9e-5, 3e-9] (undamped; the last is the full-order solve's own
    # precision) and [8.4e-2, 3.5e-4, 2.9e-5, 4e-8] (Rayleigh; 4e-8 also with 160 modes, so not
    # truncation). 10 modes hold only one of the n = 5 pair; 20 lack the n = 0 extensional mode
    # (2298 rad/s), which the Coriolis term couples to the breathing mode
    assert all(b <= a * 1.0001 for a, b in itertools.pairwise(errors))
    assert errors[-1] < 1e-4  # the brief's bound
    assert errors[-1] < 1e-6  # measured level, with margin
    if g1 or g2:
        assert np.all(ref.real < 0)  # damped and stable


# ---------------------------------------------------------------------------------------------
# 6. Eulerian vs Lagrangian: test_rotating_lagrangian.py
# 7. dispersion ridges sit on the rotating eigenvalues, not on Kim–Bolton lines


def test_dispersion_ridges_on_rotating_eigenvalues(tyre_ring):
    _, _, _, basis = tyre_ring
    speed = 30.0
    rot = rotating_model(basis, speed, damping=Damping.modal(0.02), centrifugal=False)
    cm = rot.modes()
    df = 0.1  # Hz, frequency resolution
    f = np.arange(90.0, 160.0, df)
    d = dispersion(rot, 2 * np.pi * f, max_order=6)
    for n, direction in ((3, "forward"), (-3, "backward")):
        i = [k for k in range(cm.n.size) if cm.n[k] == 3 and cm.direction[k] == direction]
        f_eig = cm.frequencies_hz[i[0]]  # lowest n = 3 branch of that direction
        ridge = d.ridge_frequency(n)
        col = d.kim_bolton[:, np.searchsorted(d.n, n)]
        kb = col[~np.isnan(col)][0]  # f_s + nΩ/2π of the standing n = 3 pair
        print(f"\nn={n:+d}: ridge {ridge:.2f} Hz, eigenvalue {f_eig:.3f} Hz, Kim–Bolton {kb:.3f}")
        # cross-method: resonance peak vs eigenvalue, within one step (measured 0.065 Hz for
        # n = +3 and 0.007 Hz for n = -3 on this grid; on a 0.02 Hz grid the peaks sit 0.03 Hz
        # below Im λ/2π, pulled by the conjugate pole and the other modes)
        assert abs(ridge - f_eig) <= df
        # pure transport misses by ~3 Hz (measured 29 steps)
        assert abs(kb - f_eig) > 10 * df
        assert abs(kb - ridge) > 10 * df


# ---------------------------------------------------------------------------------------------
# 8. FRF of the standing tyre is the classical modal sum


def test_frf_at_rest_is_modal_sum(tyre_ring):
    _, _, _, basis = tyre_ring
    zeta = 0.02
    rot = rotating_model(basis, 0.0, damping=Damping.modal(zeta), centrifugal=False)
    drive = probe(basis, tread_node_at(basis, 0.0), "radial")
    other = probe(basis, tread_node_at(basis, 1.0), "tangential")
    omega = np.linspace(10.0, 3000.0, 2000)
    w = basis.omega
    for out in (drive, other):
        h = frf(rot, omega, outputs=out, inputs=drive).frf[0, 0]
        a, b = basis.shapes.T @ out, basis.shapes.T @ drive
        # analytic: Σ φ_out φ_in / (ω_k² - ω² + 2iζω_kω)
        ref = np.sum(
            (a * b)[:, None]
            / (w[:, None] ** 2 - omega[None, :] ** 2 + 2j * zeta * w[:, None] * omega[None, :]),
            axis=0,
        )
        assert_allclose(h, ref, rtol=1e-10)  # measured 2e-14


def test_frf_free_ring_with_rigid_modes_at_rest():
    """A free ring's point receptance needs its rigid-body modes (the mass line -1/(mω²)).
    Reference: the resolvent Φ(-ω²I + iωC̃ + K̃)⁻¹Φᵀ solved directly (cross-method). At Ω = 0
    the state matrix is defective (Jordan blocks at λ = 0, cond V ~ 1e292): the modal expansion
    gave 260 % errors until tyremodal.solver.rolling.frf detected it and switched to direct
    solves."""
    m = build_model(load_preset("seed-ring").with_options(circumferential_elements=60))
    basis = compute_modes(m, n_modes=40)
    assert basis.rigid_body_modes == 3
    rot = rotating_model(basis, 0.0, centrifugal=False)
    p = probe(basis, tread_node_at(basis, 0.0), "radial")
    omega = np.linspace(5.0, 500.0, 50)
    h = frf(rot, omega, outputs=p, inputs=p).frf[0, 0]
    a = basis.shapes.T @ p
    eye = np.eye(basis.nmodes)
    ref = np.array(
        [
            a @ np.linalg.solve(-(w**2) * eye + 1j * w * rot.damping_matrix + rot.stiffness, a)
            for w in omega
        ]
    )
    assert_allclose(h, ref, rtol=1e-8)


def test_centrifugal_prestress_is_the_hoop_tension_of_a_spinning_ring():
    """Analytic: a free ring spinning at Ω carries the hoop tension T = ρAΩ²a². Its geometric
    stiffness alone (frozen at Ω, no W, no Coriolis) must give the thin-ring frequencies with
    that tension and no follower load stiffness (ring_theory, load_stiffness=False)."""
    from ring_theory import ring_frequencies

    p = load_preset("seed-ring")
    basis = compute_modes(build_model(p), n_modes=20)
    el = basis.elastic()
    speed = 15.0
    w = np.sqrt(
        np.clip(
            np.linalg.eigvalsh(np.diag(el.omega**2) + speed**2 * el.rotating.centrifugal), 0, None
        )
    )
    tension = p.mass_per_length * speed**2 * p.radius**2
    for n in (2, 3, 4):
        th = ring_frequencies(
            n,
            radius=p.radius,
            ea=p.axial_stiffness,
            ei=p.bending_stiffness,
            rho_a=p.mass_per_length,
            tension=tension,
            load_stiffness=False,
        )[0]
        # measured 3e-5, 6e-4, 1.4e-3: the same continuum-vs-thin-ring gap as at rest
        assert_allclose(np.sort(w)[2 * (n - 2)], th, rtol=2e-3)
    # with the prestress the free ring's rigid rotation is no longer driven unstable by W
    speeds = np.linspace(0.0, 20.0, 5)
    assert campbell(basis, speeds, centrifugal=False).critical_speed is not None
    assert campbell(basis, speeds, centrifugal=True).critical_speed is None
