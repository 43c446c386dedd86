"""The discrete-time operators of the transient: what :func:`~.stepping.simulate` needs that
depends on neither the road nor the duration (:class:`TransientOperators`), built once per
rotating model, candidate set and time step (:func:`transient_operators`, memoised on the
model), and the contact candidates of a run (:func:`contact_candidates`).

The first-order hold of a step Δt with eigenvalue λ:

    γ₀ = (e^{λΔt} − 1)/λ,   γ₁ = (e^{λΔt} − 1 − λΔt)/(λ²Δt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rolling.rotating import RotatingModel, rotating_model
from ..rolling.steady_load import steady_rolling_force
from ..threads import one_blas_thread
from .road_profiles import RoadProfile

__all__ = ["TransientOperators", "contact_candidates", "transient_operators"]


def _foh(lam: np.ndarray, dt: float):
    """e^{λΔt}, γ₀, γ₁ of the first-order hold; ValueError naming ``dt`` when they overflow
    (|λ|Δt far beyond any meaningful step: the exact step is then not representable)."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        x = lam * dt
        e = np.exp(x)
        small = np.abs(x) < 1e-4
        g0 = np.where(small, dt * (1 + x / 2 + x**2 / 6), (e - 1) / np.where(small, 1, lam))
        g1 = np.where(
            small, dt * (0.5 + x / 6 + x**2 / 24), (e - 1 - x) / np.where(small, 1, lam**2 * dt)
        )
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(g0)) and np.all(np.isfinite(g1))):
        raise ValueError(
            f"dt = {dt:g} s: the exact step operators e^(λ dt) overflow for the fastest mode "
            f"(|λ| = {np.abs(lam).max():.4g} 1/s); use a smaller time step"
        )
    return e, g0, g1


def contact_candidates(basis, margin: float, road: RoadProfile | None):
    """Indices into ``basis.road.nodes`` of the nodes whose static gap is above −``margin`` (m):
    the candidates of a run's road contact (none without a road or a loaded basis)."""
    if basis.road is None or basis.road.nodes.size == 0 or road is None:
        return np.zeros(0, dtype=int)
    return np.flatnonzero(basis.road.penetration > -margin)


@dataclass(frozen=True, eq=False)
class TransientOperators:
    """What :func:`simulate` needs that depends on neither the road nor the duration: the
    discrete-time operators of one rotating model, candidate set and time step, and the output
    projections. Built by :func:`transient_operators`, once per model, set and step.

    With λ the eigenvalues of the linear system (the static patch's road springs included) and
    z = V⁻¹x its complex modal state (one of each conjugate pair), a step is
    z*_{k+1} = E ⊙ z*_k + b₀ ⊙ q_k + γ₁ ⊙ q_{k+1} + β ⊙ P_c r_k (see :func:`simulate`).

    Attributes
    ----------
    dt : float
        Time step Δt (s).
    candidates : ndarray of int
        Indices into ``basis.road.nodes`` of the contact candidates (nc of them).
    nodes, stiffness, gap0, static_on, x, on_line, segment : ndarray, (nc,)
        Their nodes, road spring k_j (N/m), static gap (m, > 0 in contact), static contact flag,
        x coordinate (m), whether on the tread centre line, and tributary length (m).
    phi_c : ndarray, (nc, m)
        Vertical rows of the mode shapes at the candidates.
    E, gamma1, b0, beta : ndarray, (nz,) complex
        e^{λΔt}, γ₁, γ₀ − γ₁ and β = e^{λΔt}γ₁ + γ₀ − γ₁.
    V1, V2 : ndarray, (m, nz) complex
        [η; η̇] = Re([V1; V2] z) (doubled for the conjugate pairs).
    Vinv : ndarray, (nz, 2m) complex
        z = V⁻¹ x.
    W2 : ndarray, (nz, m) complex
        Modal force of a generalised force: q = W2 F.
    Pc : ndarray, (nz, nc) complex
        W2 Φ_cᵀ.
    ac_ri, pbt_ri : ndarray, (nc, 2nz)
        The gap rows (Re(A_c z) = ac_ri @ z_ri) and (β ⊙ P_c)ᵀ on the interleaved (re, im)
        view of z.
    lin : ndarray of int
        The candidates in the static patch (their springs are in the linear system).
    pct_lin_ri : ndarray, (nlin, 2nz)
        P_cᵀ of those on the interleaved view: the road moves the linear springs' ends.
    D : ndarray, (nc, nc)
        One-step compliance Re(A_c γ₁ P_c) (m/N).
    q_static : ndarray, (nz,) complex
        Modal force of the steady rolling load.
    f_roll : ndarray, (m,)
        The steady rolling load (generalised, N·m/√kg).
    v_ri : ndarray, (2m, 2nz)
        [η; η̇] of z* on its interleaved view.
    v_g1p : ndarray, (2m, nc)
        [η; η̇] of a contact residual r through z = z* + γ₁ P_c r.
    hub_z, hub_r, hub_f : ndarray, (dim, 2nz), (dim, nc), (dim, nc)
        Hub force = hub_z z*_ri + hub_r r + hub_f f_c + hub_0 (rows of the basis's hub).
    hub_0 : ndarray, (dim,)
    """

    dt: float
    candidates: np.ndarray
    nodes: np.ndarray
    stiffness: np.ndarray
    gap0: np.ndarray
    static_on: np.ndarray
    x: np.ndarray
    on_line: np.ndarray
    segment: np.ndarray
    phi_c: np.ndarray
    E: np.ndarray
    gamma1: np.ndarray
    b0: np.ndarray
    beta: np.ndarray
    V1: np.ndarray
    V2: np.ndarray
    Vinv: np.ndarray
    W2: np.ndarray
    Pc: np.ndarray
    ac_ri: np.ndarray
    lin: np.ndarray
    pct_lin_ri: np.ndarray
    pbt_ri: np.ndarray
    D: np.ndarray
    q_static: np.ndarray
    f_roll: np.ndarray
    v_ri: np.ndarray
    v_g1p: np.ndarray
    hub_z: np.ndarray
    hub_r: np.ndarray
    hub_f: np.ndarray
    hub_0: np.ndarray
    system: RotatingModel | None = None
    """The stepped linear system (the model with the static patch's road springs), whose
    stability :func:`simulate` checks before stepping."""

    @property
    def nz(self) -> int:
        return self.E.size


def _interleaved(a: np.ndarray) -> np.ndarray:
    """Real matrix R with Re(a @ z) = R @ z.view(float) (columns re, im, re, im, …)."""
    out = np.empty((a.shape[0], 2 * a.shape[1]))
    out[:, 0::2] = a.real
    out[:, 1::2] = -a.imag
    return out


def transient_operators(rot: RotatingModel, *, candidates: np.ndarray, dt: float):
    """The :class:`TransientOperators` of a model, candidate set and step, built once.

    Memoised on the model (:meth:`RotatingModel.memo`, so they live exactly as long as the
    model): a second simulation at the same speed, candidate set and step does no set-up at
    all. The first call diagonalises the linear system: the reduced model plus the static
    patch's road springs Φ_cᵀ K_A Φ_c (a second rotating model, also kept on ``rot``).

    Parameters
    ----------
    rot : RotatingModel
    candidates : ndarray of int
        Indices into ``rot.basis.road.nodes`` (from the static gap and ``margin``).
    dt : float
        Time step (s).
    """
    cand = np.asarray(candidates, dtype=int)
    key = ("transient-ops", cand.tobytes(), float(dt))
    return rot.memo(key, lambda: _build_operators(rot, cand, float(dt)))


def _build_operators(rot: RotatingModel, cand: np.ndarray, dt: float) -> TransientOperators:
    b = rot.basis
    m, dim = rot.nmodes, b.dim
    nodes_c = b.road.nodes[cand] if cand.size else np.zeros(0, dtype=int)
    k_c = b.road.bed[cand] if cand.size else np.zeros(0)
    gap0 = b.road.penetration[cand] if cand.size else np.zeros(0)
    static_on = gap0 > 0
    phi_c = b.shapes[dim * nodes_c + 1] if cand.size else np.zeros((0, m))
    k_lin = k_c * static_on
    with one_blas_thread():
        # the static patch's road springs go into the linear system, integrated exactly; only
        # the nodes that leave or join the patch are left to the per-step contact solve
        lin = rot
        if np.any(static_on):
            lin = rot.memo(
                ("transient-linear", cand.tobytes()),
                lambda: rotating_model(
                    b,
                    rot.speed,
                    damping=rot.damping,
                    extra_stiffness=phi_c.T @ (k_lin[:, None] * phi_c),
                    centrifugal=rot.centrifugal,
                ),
            )
        lam, V, Vinv = lin.diagonalise()
        # a real system's modes come in conjugate pairs: step one of each and double its real
        # part (exact, half the work); with real eigenvalues (overdamped modes) keep them all
        upper = np.flatnonzero(lam.imag > 0)
        lower = np.flatnonzero(lam.imag < 0)
        paired = upper.size == lower.size and upper.size * 2 == lam.size
        keep = upper if paired else np.arange(lam.size)
        twice = 2.0 if paired else 1.0
        lam = lam[keep]
        V1 = twice * V[:m, keep]
        V2 = twice * V[m:, keep]
        W2 = Vinv[keep, m:]
        E, g0, g1 = _foh(lam, dt)
        f_roll = steady_rolling_force(rot)
        Pc = W2 @ phi_c.T  # (nz, nc)
        Ac = phi_c @ V1  # (nc, nz)
        v12 = np.vstack([V1, V2])
        v_ri = _interleaved(v12)
        v_g1p = np.real(v12 @ (g1[:, None] * Pc))
        beta = E * g1 + (g0 - g1)
        hub_z, hub_r, hub_f, hub_0 = _hub_rows(
            rot, v_ri, v_g1p, phi_c, k_c * np.maximum(gap0, 0.0), f_roll
        )
    return TransientOperators(
        dt=dt,
        candidates=cand,
        nodes=nodes_c,
        stiffness=k_c,
        gap0=gap0,
        static_on=static_on,
        x=b.coords[nodes_c, 0] if cand.size else np.zeros(0),
        on_line=np.isin(nodes_c, b.tread_nodes),
        segment=b.road.area[cand] if cand.size else np.zeros(cand.size),
        phi_c=phi_c,
        E=E,
        gamma1=g1,
        b0=g0 - g1,
        beta=beta,
        V1=V1,
        V2=V2,
        Vinv=Vinv[keep],
        W2=W2,
        Pc=Pc,
        ac_ri=_interleaved(Ac),
        lin=np.flatnonzero(static_on),
        pct_lin_ri=np.ascontiguousarray(Pc.T[static_on]).view(float),
        pbt_ri=np.ascontiguousarray((beta[:, None] * Pc).T).view(float),
        D=np.ascontiguousarray(np.real(Ac @ (g1[:, None] * Pc))),
        q_static=W2 @ f_roll,  # the rolling static deformation
        f_roll=f_roll,
        v_ri=v_ri,
        v_g1p=v_g1p,
        hub_z=hub_z,
        hub_r=hub_r,
        hub_f=hub_f,
        hub_0=hub_0,
        system=lin,
    )


def _hub_rows(rot, v_ri, v_g1p, phi_c, f_static, f_roll):
    """Hub force as rows on the saved state: k_eff η + c_eff η̇ + m_h η̈-forcing + static load,

        η̈ = −K̃η − C̃η̇ + f_roll + Φ_cᵀ(f_c − f_c0)

    (point forces are left out of the hub's inertia term), with [η; η̇] = v_ri z*_ri + v_g1p r.
    Returns (hub_z, hub_r, hub_f, hub_0)."""
    b = rot.basis
    dim, nc = b.dim, phi_c.shape[0]
    static = np.zeros(dim)
    static[1] = b.load
    ops = b.rotating
    if ops is None or not ops.has_hub:
        return np.zeros((dim, v_ri.shape[1])), np.zeros((dim, nc)), np.zeros((dim, nc)), static
    k_h, m_h, b_h, w_h = ops.hub_stiffness, ops.hub_mass, ops.hub_convective, ops.hub_w
    om = rot.speed
    # m_h η̈ without forming η̈ (dim rows instead of nmodes)
    k_eff = k_h - om**2 * w_h - m_h @ rot.stiffness
    c_eff = 2 * om * b_h - m_h @ rot.damping_matrix
    h = np.hstack([k_eff, c_eff])
    hub_f = m_h @ phi_c.T
    return h @ v_ri, h @ v_g1p, hub_f, static + m_h @ f_roll - hub_f @ f_static
