"""Thin-ring theory used as the analytic reference in the tests.

Extensible Euler–Bernoulli ring of radius a (centre line), membrane stiffness EA, bending stiffness
EI, mass per length ρA, on a foundation (k_r, k_t per metre), with inflation tension T0 = p b a.
For the n-wave mode w = W cos nθ (radial), v = V sin nθ (tangential):

    strain ε = (w + v')/a,   curvature change κ = (v' - w'')/a²

gives, per unit (πa) of the energy ½ [W V] K [W V]ᵀ,

    K_mem  = EA/a² [[1, n], [n, n²]]
    K_bend = EI n²/a⁴ [[n², n], [n, 1]]
    K_f    = [[k_r, 0], [0, k_t]]

Inflation prestress: the hoop tension's geometric stiffness with the Green–Lagrange strain
(T0/2a)∫[(w' - v)² + (w + v')²] dθ, minus the follower pressure's potential (the enclosed-area
change, (p b/2)∫(w² + v² + 2 w v') dθ), nets

    K_T0 = T0/a² [[n², n], [n, n²]].

For a radial-only motion this is the classical tension term T0 (n² - 1)/a² once the part
T0/a² [[1, n], [n, n²]] = (T0/EA) K_mem, the membrane-strain square that a Green–Lagrange continuum
also has, is set aside; forgetting the load stiffness would leave T0 [[n²+1, 2n], [2n, n²+1]]/a²,
i.e. T0 n²/a² for radial motion. The natural frequencies are the eigenvalues ω² of K/ρA.
"""

from __future__ import annotations

import numpy as np


def ring_frequencies(
    n: int,
    *,
    radius: float,
    ea: float,
    ei: float,
    rho_a: float,
    k_r: float = 0.0,
    k_t: float = 0.0,
    tension: float = 0.0,
    load_stiffness: bool = True,
) -> np.ndarray:
    """Both natural angular frequencies (rad/s, ascending) of the n-wave ring modes."""
    a = radius
    k = (
        ea / a**2 * np.array([[1.0, n], [n, n**2]])
        + ei * n**2 / a**4 * np.array([[n**2, n], [n, 1.0]])
        + np.diag([k_r, k_t])
    )
    if load_stiffness:
        k = k + tension / a**2 * np.array([[n**2, n], [n, n**2]])
    else:
        k = k + tension / a**2 * np.array([[n**2 + 1.0, 2 * n], [2 * n, n**2 + 1.0]])
    lam = np.linalg.eigvalsh(k / rho_a)
    return np.sqrt(np.clip(lam, 0.0, None))


def inextensional_free_ring(n: int, *, radius: float, ei: float, rho_a: float) -> float:
    """ω_n² = EI n²(n²-1)² / (ρA a⁴ (n²+1)) (Love / Rayleigh), rad/s."""
    return float(np.sqrt(ei * n**2 * (n**2 - 1) ** 2 / (rho_a * radius**4 * (n**2 + 1))))


def ring_vertical_compliance(
    phi: np.ndarray,
    *,
    radius: float,
    ea: float,
    ei: float,
    rho_a: float = 1.0,
    k_r: float = 0.0,
    k_t: float = 0.0,
    tension: float = 0.0,
    nmax: int = 400,
) -> np.ndarray:
    """Vertical compliance C[i, j] (m/N) between ring points at angles φ from the contact centre.

    Fourier series of the ring on foundation with tension (``ring_frequencies``'s K(n)): a unit
    radial line load δ(ψ)/a has coefficients Q₀ = 1/(2πa), Qₙ = 1/(πa) on w = W cos nψ,
    v = V sin nψ; a unit tangential load, by the π/(2n) shift, acts on w = W sin nψ,
    v = −V cos nψ with generalised load −Pₙ. A vertical (+y) unit force at φ_j has radial part
    −cos φ_j and tangential part sin φ_j; the vertical displacement is u_y = −w cos φ + v sin φ.
    """
    del rho_a
    a = radius
    phi = np.asarray(phi, dtype=float)
    psi = phi[:, None] - phi[None, :]
    ww = np.zeros_like(psi)  # w at i from unit radial load at j
    vw = np.zeros_like(psi)
    wv = np.zeros_like(psi)  # w at i from unit tangential load at j
    vv = np.zeros_like(psi)
    for n in range(nmax + 1):
        k = (
            ea / a**2 * np.array([[1.0, n], [n, n**2]])
            + ei * n**2 / a**4 * np.array([[n**2, n], [n, 1.0]])
            + np.diag([k_r, k_t])
            + tension / a**2 * np.array([[n**2, n], [n, n**2]])
        )
        q = 1.0 / (2 * np.pi * a) if n == 0 else 1.0 / (np.pi * a)
        if n == 0:
            ww += q / k[0, 0]
            vv += q / k[1, 1]
            continue
        wr, vr = np.linalg.solve(k, [q, 0.0])
        wt, vt = np.linalg.solve(k, [0.0, -q])
        ww += wr * np.cos(n * psi)
        vw += vr * np.sin(n * psi)
        wv += wt * np.sin(n * psi)
        vv += -vt * np.cos(n * psi)
    fr = -np.cos(phi)[None, :]
    ft = np.sin(phi)[None, :]
    w = ww * fr + wv * ft
    v = vw * fr + vv * ft
    return -w * np.cos(phi)[:, None] + v * np.sin(phi)[:, None]


def winkler_contact(compliance: np.ndarray, springs: np.ndarray, gap0: np.ndarray) -> np.ndarray:
    """Forces f_j = k_j max(g_j, 0) with g = g₀ − C f, by active-set iteration."""
    active = gap0 > 0
    for _ in range(200):
        a = np.flatnonzero(active)
        f = np.zeros(gap0.size)
        A = np.eye(a.size) + springs[a, None] * compliance[np.ix_(a, a)]
        f[a] = np.linalg.solve(A, springs[a] * gap0[a])
        new = (gap0 - compliance @ f) > 0
        if np.array_equal(new, active):
            return f
        active = new
    raise RuntimeError("active set did not settle")
