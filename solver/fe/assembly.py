"""Vectorised assembly: quadrature data from scikit-fem bases and a fixed sparse pattern.

Element matrices are computed for all elements at once (einsum / batched matmul over quadrature
points) and scattered into a CSR matrix whose pattern is built once: assembling again (every Newton
iteration) is a single ``np.bincount``. No Python loop runs over elements.

DOF numbering: node-major, interleaved components, ``dof = dim * node + component``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementHex2, ElementQuad2

from .mesh import StructuredMesh

__all__ = ["Quadrature", "SparsePattern", "element_dofs", "factor_spd", "quadrature"]


@dataclass(frozen=True, eq=False)
class Quadrature:
    """Shape functions at the quadrature points of every element (reference configuration).

    Attributes
    ----------
    N : ndarray, shape (nel, nqp, nen)
        Shape function values.
    dN : ndarray, shape (nel, nqp, nen, dim)
        Shape function gradients with respect to the reference coordinates X (1/m).
    weight : ndarray, shape (nel, nqp)
        Quadrature weight times |det J| (m^dim).
    X : ndarray, shape (nel, nqp, dim)
        Reference coordinates of the quadrature points (m).
    nodes : ndarray, shape (nel, nen)
        Node index of each element's local node.
    """

    N: np.ndarray
    dN: np.ndarray
    weight: np.ndarray
    X: np.ndarray
    nodes: np.ndarray

    @property
    def dim(self) -> int:
        return self.dN.shape[-1]


def quadrature(mesh: StructuredMesh, *, intorder: int = 4) -> Quadrature:
    """Quadrature data of a quadratic mesh (3×3(×3) Gauss points with ``intorder=4``)."""
    elem = ElementHex2() if mesh.dim == 3 else ElementQuad2()
    basis = Basis(mesh.skfem_mesh, elem, intorder=intorder)
    N = np.stack([np.asarray(phi[0]) for phi in basis.basis], axis=-1)
    dN = np.stack([phi[0].grad for phi in basis.basis], axis=-1)  # (dim, nel, nqp, nen)
    X = np.asarray(basis.global_coordinates())  # (dim, nel, nqp)
    return Quadrature(
        N=np.ascontiguousarray(N),
        dN=np.ascontiguousarray(np.moveaxis(dN, 0, -1)),
        weight=np.ascontiguousarray(basis.dx),
        X=np.ascontiguousarray(np.moveaxis(X, 0, -1)),
        nodes=np.ascontiguousarray(basis.element_dofs.T),
    )


def element_dofs(nodes: np.ndarray, dim: int) -> np.ndarray:
    """Global DOFs of each element, shape (nel, nen*dim), ordered (node, component)."""
    return (dim * nodes[:, :, None] + np.arange(dim)).reshape(nodes.shape[0], -1)


class SparsePattern:
    """The CSR pattern of element matrices on given element DOFs; assembles by ``bincount``.

    Parameters
    ----------
    edofs : ndarray, shape (nel, nloc)
        Global DOFs of each element.
    ndof : int
        Size of the global matrix.
    """

    def __init__(self, edofs: np.ndarray, ndof: int):
        nloc = edofs.shape[1]
        rows = np.repeat(edofs, nloc, axis=1).ravel()
        cols = np.tile(edofs, (1, nloc)).ravel()
        key = rows.astype(np.int64) * ndof + cols
        uniq, self._map = np.unique(key, return_inverse=True)
        self._indices = (uniq % ndof).astype(np.int32)
        row_of = uniq // ndof
        self._indptr = np.zeros(ndof + 1, dtype=np.int64)
        np.cumsum(np.bincount(row_of, minlength=ndof), out=self._indptr[1:])
        self.ndof = ndof
        self.edofs = edofs
        self.nnz = uniq.size

    def assemble(self, ke: np.ndarray) -> sp.csr_matrix:
        """Global matrix from element matrices ``ke`` of shape (nel, nloc, nloc)."""
        data = np.bincount(self._map, weights=ke.ravel(), minlength=self.nnz)
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndof, self.ndof))

    def assemble_vector(self, fe: np.ndarray) -> np.ndarray:
        """Global vector from element vectors ``fe`` of shape (nel, nloc)."""
        return np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=self.ndof)


def factor_spd(a: sp.spmatrix):
    """SuperLU factorisation of a symmetric positive definite matrix (``.solve`` takes vectors or
    blocks): MMD ordering on AᵀA + A, symmetric mode, no pivoting. scipy's default (COLAMD with
    partial pivoting) fills in two to six times more on these meshes."""
    return spla.splu(
        sp.csc_matrix(a),
        permc_spec="MMD_AT_PLUS_A",
        options=dict(SymmetricMode=True),
        diag_pivot_thresh=0.0,
    )
