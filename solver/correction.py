"""Static correction vectors: complete a truncated modal basis at chosen DOFs.

The residual flexibility of the modes left out is carried by the static shapes ψ_j = K⁻¹ e_j of
unit loads at the DOFs (the road's candidate contact DOFs). Appending them and applying
Rayleigh–Ritz on span[Φ, Ψ] gives a basis that is still mass-normalised and diagonal in stiffness
(so every reduced-model routine applies unchanged) and that reproduces the static compliance at
those DOFs exactly.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from .equilibrium import Equilibrium
from .model import FEModel
from .modes import ModalBasis, label_modes, project_rotating_operators

__all__ = ["with_static_correction"]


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
    pos = np.searchsorted(free, dofs)
    if not np.array_equal(free[pos], dofs):
        raise ValueError("correction DOFs must be free DOFs")
    K = model.restrict(state.tangent).tocsc()
    M = model.restrict(model.mass)
    lu = spla.splu(
        K, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True), diag_pivot_thresh=0.0
    )
    rhs = np.zeros((free.size, dofs.size))
    rhs[pos, np.arange(dofs.size)] = 1.0
    psi = lu.solve(rhs)
    phi = basis.shapes[free]
    # M-orthogonalise Ψ against Φ, then orthonormalise the rest (drop dependent directions)
    psi = psi - phi @ (phi.T @ (M @ psi))
    g = psi.T @ (M @ psi)
    w, v = np.linalg.eigh(0.5 * (g + g.T))
    keep = w > 1e-12 * w.max()
    q = psi @ (v[:, keep] / np.sqrt(w[keep]))
    Q = np.hstack([phi, q])
    kq = Q.T @ (K @ Q)
    lam, y = sla.eigh(0.5 * (kq + kq.T))
    vecs = Q @ y
    vecs = vecs / np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    shapes = model.expand(vecs)
    node_mass = np.asarray(model.mass.sum(axis=1)).ravel().reshape(-1, model.dim)[:, 0]
    n, direction = label_modes(model.coords, shapes, model.tread_nodes, model.tread_beta, node_mass)
    ops = project_rotating_operators(model, state, shapes)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    return ModalBasis(
        model=basis.model,
        omega=omega,
        shapes=shapes,
        coords=basis.coords,
        free_dofs=basis.free_dofs,
        n=n,
        direction=direction,
        rigid=np.zeros(omega.size, dtype=bool),
        tread_nodes=basis.tread_nodes,
        tread_beta=basis.tread_beta,
        pressure=basis.pressure,
        **ops,
        road_nodes=basis.road_nodes,
        road_springs=basis.road_springs,
        road_penetration=basis.road_penetration,
        road_bed=basis.road_bed,
        road_area=basis.road_area,
        static_displacement=basis.static_displacement,
        road_height=basis.road_height,
        deflection=basis.deflection,
        load=basis.load,
        includes_road=basis.includes_road,
        info={**basis.info, "static_corrections": int(q.shape[1])},
    )
