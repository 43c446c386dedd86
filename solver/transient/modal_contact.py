"""The thesis's modal contact scheme (§5.7): static and stationary-rolling contact in modal form.

With a basis about the inflated, unloaded state, the static compliance at the candidate road DOFs
is ``H(0) = Φ_c Λ⁻¹ Φ_cᵀ`` (thesis 5.54), optionally completed by the residual flexibility of the
modes left out (static correction vectors): ``H = Φ_c Λ⁻¹ Φ_cᵀ + (K⁻¹ − ΦΛ⁻¹Φᵀ)_cc``, which makes
H exact at the contact DOFs. For stationary rolling at Ω the compliance becomes
``H_roll = Φ_c (Λ − Ω² W̃_r)⁻¹ Φ_cᵀ`` (the corrected form of thesis 5.55; the gyroscopic term
drops out of a steady state).

Contact: penetration ``g = g₀ − H f`` (f upward), ``f_j = k_j max(g_j, 0)``. The iterative
active-set scheme of §5.7.1 solves ``(I + K_A H_AA) f_A = K_A g₀_A`` on the active set A and
updates A until it no longer changes (with a convergence check on f).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..eigen.modes import ModalBasis
from ..fe.model import FEModel
from ..rolling.steady_load import steady_rolling_force
from ..static.equilibrium import Equilibrium
from .contact_set import ActiveSetContact
from .correction_vectors import static_shapes

__all__ = ["ModalContactResult", "modal_static_contact", "residual_flexibility"]


@dataclass(frozen=True, eq=False)
class ModalContactResult:
    """Contact forces from the modal scheme.

    Attributes
    ----------
    force : ndarray
        Contact force per candidate node (N).
    penetration : ndarray
        Final penetration g (m).
    total_force : float
        Σ force (N).
    iterations : int
        Active-set iterations.
    converged : bool
    displacement_modal : ndarray
        Modal coordinates of the static response η = Λ⁻¹ Φ_cᵀ f (plus correction part omitted).
    """

    force: np.ndarray
    penetration: np.ndarray
    total_force: float
    iterations: int
    converged: bool
    displacement_modal: np.ndarray


def _active_set(H: np.ndarray, k: np.ndarray, gap: np.ndarray, max_iter: int):
    """f = k max(gap − H f, 0) by the active-set iteration of thesis §5.7.1
    (:class:`tyremodal.solver.transient.contact_set.ActiveSetContact`, the transient's solver).

    Returns (f, iterations, converged): on an active set A, (I + K_A H_AA) f_A = K_A gap_A; the
    set is updated from the new penetration until it reproduces itself.
    """
    sol = ActiveSetContact(k, H).solve(gap, max_iter=max_iter)
    return sol.r, sol.iterations, sol.converged


def residual_flexibility(
    model: FEModel, state: Equilibrium, basis: ModalBasis, dofs: np.ndarray
) -> np.ndarray:
    """(K⁻¹ − Φ Λ⁻¹ Φᵀ) at the given DOFs: the static correction of a truncated basis (m/N)."""
    exact = static_shapes(model, state, dofs)[np.searchsorted(model.free_dofs, dofs)]
    el = ~basis.rigid
    phi = basis.shapes[dofs][:, el]
    modal = phi @ (phi.T / basis.omega[el, None] ** 2)
    r = exact - modal
    return 0.5 * (r + r.T)


def modal_static_contact(
    basis: ModalBasis,
    *,
    nodes: np.ndarray,
    springs: np.ndarray,
    gap0: np.ndarray,
    correction: np.ndarray | None = None,
    speed: float = 0.0,
    max_iter: int = 100,
) -> ModalContactResult:
    """Static (or stationary rolling) contact by the modal active-set scheme.

    Parameters
    ----------
    basis : ModalBasis
        Basis about the inflated, unloaded state (rigid-body modes are skipped).
    nodes : ndarray of int
        Candidate contact nodes.
    springs : ndarray
        Bed spring k_j per node (N/m).
    gap0 : ndarray
        Penetration of each node with zero contact force (m): road height minus the node's y.
    correction : ndarray, optional
        Residual flexibility at the nodes' y-DOFs (:func:`residual_flexibility`).
    speed : float
        Ω (rad/s) for stationary rolling (H_roll); 0 for static contact.
    """
    el = ~basis.rigid
    dofs = basis.dim * np.asarray(nodes) + 1
    phi = basis.shapes[dofs][:, el]
    lam = basis.omega[el] ** 2
    if speed:
        ops = basis.rotating
        if ops is None or ops.convective2 is None:
            raise ValueError("stationary rolling needs the basis's convective operators")
        kr = np.diag(lam) - speed**2 * ops.convective2[np.ix_(el, el)]
        H = phi @ np.linalg.solve(kr, phi.T)
    else:
        H = phi @ (phi.T / lam[:, None])
    if correction is not None:
        H = H + correction
    k = np.asarray(springs, dtype=float)
    f, iterations, converged = _active_set(H, k, np.asarray(gap0, dtype=float), max_iter)
    f = np.maximum(f, 0.0)
    eta = (phi.T @ f) / lam
    return ModalContactResult(
        force=f,
        penetration=gap0 - H @ f,
        total_force=float(f.sum()),
        iterations=iterations,
        converged=converged,
        displacement_modal=eta,
    )


def stationary_rolling_contact(rot, *, max_iter: int = 100) -> ModalContactResult:
    """Stationary rolling contact of a loaded basis at the rotating model's speed.

    The steady state of the reduced rolling equations on a flat road solves
    ``K̃ η = Φ_cᵀ (f_c − f_c0) + F_s`` (F_s from
    :func:`tyremodal.solver.rolling.steady_load.steady_rolling_force`), with f_c = k max(g₀ − Φ_c η,
    0) and K̃ the rotating model's stiffness (Λ − Ω²W̃_r + rotating damping): the modal scheme with
    ``H_roll = Φ_c K̃⁻¹ Φ_cᵀ`` (the corrected thesis eq. 5.55). The transient on a flat road settles
    to this state.
    """
    b = rot.basis
    if b.road is None or b.road.nodes.size == 0:
        raise ValueError("the basis has no road (compute it about a loaded state)")
    dofs = b.dim * b.road.nodes + 1
    phi = b.shapes[dofs]
    H = phi @ np.linalg.solve(rot.stiffness, phi.T)
    k = b.road.bed
    g0 = b.road.penetration
    f0 = k * np.maximum(g0, 0.0)
    fs = steady_rolling_force(rot)
    u_fs = phi @ np.linalg.solve(rot.stiffness, fs)  # the rolling deformation's own share
    gap_eff = g0 + H @ f0 - u_fs  # g = g₀ − H (f − f₀) − Φ_c K̃⁻¹ F_s
    f, iterations, converged = _active_set(H, k, gap_eff, max_iter)
    eta = np.linalg.solve(rot.stiffness, phi.T @ (f - f0) + fs)
    return ModalContactResult(
        force=f,
        penetration=gap_eff - H @ f,
        total_force=float(f.sum()),
        iterations=iterations,
        converged=converged,
        displacement_modal=eta,
    )
