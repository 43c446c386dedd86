"""Static correction vectors: complete a truncated modal basis at chosen DOFs.

The residual flexibility of the modes left out is carried by the static shapes ψ_j = K⁻¹ e_j of
unit loads at the DOFs (the road's candidate contact DOFs). Appending them and applying
Rayleigh–Ritz on span[Φ, Ψ] gives a basis that is still mass-normalised and diagonal in stiffness
(so every reduced-model routine applies unchanged) and that reproduces the static compliance at
those DOFs exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg as sla

from ..eigen.modes import ModalBasis, label_model_modes, project_rotating_operators
from ..fe.assembly import factor_spd
from ..fe.model import FEModel
from ..static.equilibrium import Equilibrium

__all__ = ["static_shapes", "with_static_correction"]


def static_shapes(model: FEModel, state: Equilibrium, dofs: np.ndarray) -> np.ndarray:
    """ψ_j = K⁻¹ e_j on the free DOFs for unit loads at the free ``dofs``, shape (nfree, ndofs)."""
    free = model.free_dofs
    pos = np.searchsorted(free, dofs)
    if pos.max(initial=-1) >= free.size or not np.array_equal(free[pos], dofs):
        raise ValueError("correction DOFs must be free DOFs")
    rhs = np.zeros((free.size, dofs.size))
    rhs[pos, np.arange(dofs.size)] = 1.0
    return factor_spd(model.restrict(state.tangent)).solve(rhs)


def with_static_correction(
    model: FEModel, state: Equilibrium, basis: ModalBasis, dofs: np.ndarray
) -> ModalBasis:
    """The basis augmented by static correction vectors at ``dofs`` (Ritz vectors, ascending).

    Parameters
    ----------
    model, state : FEModel, Equilibrium
        The model and the static state the basis is about (its tangent is used).
    basis : ModalBasis
        Elastic basis of that state (rigid-body modes removed).
    dofs : ndarray of int
        Free DOFs to correct (e.g. the y-DOFs of the road's candidate nodes).
    """
    free = model.free_dofs
    M = model.restrict(model.mass)
    psi = static_shapes(model, state, dofs)
    phi = basis.shapes[free]
    # M-orthogonalise Ψ against Φ, then orthonormalise the rest (drop dependent directions)
    psi = psi - phi @ (phi.T @ (M @ psi))
    g = psi.T @ (M @ psi)
    w, v = np.linalg.eigh(0.5 * (g + g.T))
    keep = w > 1e-12 * w.max()
    q = psi @ (v[:, keep] / np.sqrt(w[keep]))
    Q = np.hstack([phi, q])
    kq = Q.T @ (model.restrict(state.tangent) @ Q)
    lam, y = sla.eigh(0.5 * (kq + kq.T))
    vecs = Q @ y
    vecs = vecs / np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    shapes = model.expand(vecs)
    n, direction = label_model_modes(model, shapes)
    ops, rolling_load = project_rotating_operators(model, state, shapes)
    road = basis.road
    if road is not None:
        road = dataclasses.replace(road, rolling_load=rolling_load)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    return dataclasses.replace(
        basis,
        omega=omega,
        shapes=shapes,
        n=n,
        direction=direction,
        rigid=np.zeros(omega.size, dtype=bool),
        rotating=dataclasses.replace(
            ops,
            state_speed=basis.rotating.state_speed if basis.rotating else 0.0,
            spin_range=basis.rotating.spin_range if basis.rotating else None,
        ),
        road=road,
        info={**basis.info, "static_corrections": int(q.shape[1])},
    )
