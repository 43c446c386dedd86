"""Convective (Eulerian) operators of a body spinning at Ω about +z, on the reference mesh.

With inertial Cartesian components and the material derivative D/Dt = ∂/∂t + Ω ∂/∂β, where
``∂β = (e_z × X)·∇`` at fixed (r, z) (docs/design.md, "Formulation"), the FE matrices are

    B  = ∫ ρ Nᵀ ∂βN dV ⊗ I          (G = 2Ω B, skew)
    W̃  = ∫ ρ (∂βN)ᵀ (∂βN) dV ⊗ I    (W = Ω² W̃, symmetric)
    E  = M (e_z ×)                   (mass-weighted component rotation)

E enters only the damping, through the co-rotational rate u̇ + Ω(∂βu - e_z × u). They are consistent
FE matrices, exact on non-uniform circumferential meshes (no finite differences along β).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..fe.model import FEModel

__all__ = ["convective_matrices", "spin_operator"]


def _dbeta(quad) -> np.ndarray:
    """∂βN at the quadrature points, shape (nel, nqp, nen): -X₂ ∂N/∂X₁ + X₁ ∂N/∂X₂."""
    X = quad.X
    return -X[..., 1, None] * quad.dN[..., 0] + X[..., 0, None] * quad.dN[..., 1]


def convective_matrices(model: FEModel) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The skew part of B and the matrix W̃ (full DOFs).

    Returns
    -------
    B : scipy.sparse.csr_matrix
        ``skew(∫ ρ Nᵀ ∂βN dV) ⊗ I`` (kg/s per rad/s). B is skew up to the isoparametric
        approximation of the circular boundaries; its skew part is returned.
    Wt : scipy.sparse.csr_matrix
        ``∫ ρ (∂βN)ᵀ ∂βN dV ⊗ I`` (kg).
    """
    quad = model.quad
    dim = model.dim
    w = quad.weight * model.material.density * (model.material.thickness if dim == 2 else 1.0)
    db = _dbeta(quad)
    be = np.einsum("eq,eqa,eqb->eab", w, quad.N, db)
    we = np.einsum("eq,eqa,eqb->eab", w, db, db)
    eye = np.eye(dim)
    nel, nen, _ = be.shape

    def expand(m):
        return (m[:, :, None, :, None] * eye[None, None, :, None, :]).reshape(
            nel, nen * dim, nen * dim
        )

    B = model.pattern.assemble(expand(be))
    Wt = model.pattern.assemble(expand(we))
    return sp.csr_matrix(0.5 * (B - B.T)), sp.csr_matrix(0.5 * (Wt + Wt.T))


def spin_operator(ndof: int, dim: int) -> sp.csr_matrix:
    """The nodal cross product ``u -> e_z × u`` on interleaved DOFs (ndof × ndof)."""
    nodes = ndof // dim
    rows = np.concatenate([dim * np.arange(nodes), dim * np.arange(nodes) + 1])
    cols = np.concatenate([dim * np.arange(nodes) + 1, dim * np.arange(nodes)])
    vals = np.concatenate([-np.ones(nodes), np.ones(nodes)])  # (e_z×u)_x = -u_y, (e_z×u)_y = u_x
    return sp.csr_matrix((vals, (rows, cols)), shape=(ndof, ndof))
