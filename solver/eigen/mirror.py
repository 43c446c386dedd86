"""Mirror symmetry: a symmetric state's problems split into symmetric and antisymmetric halves.

The torus is symmetric about its equatorial plane z = 0 and the ring about the vertical x = 0,
and so are the road, the inflation, the rim and the loaded state on a flat road. The reflection
R (node to mirror node, the normal component negated) then commutes with the tangent stiffness
and the mass, and with the orthonormal bases Q_s, Q_a of the R-even and R-odd displacement
fields the eigenproblem splits exactly,

    (Q_sᵀ K Q_s) φ_s = λ (Q_sᵀ M Q_s) φ_s,   (Q_aᵀ K Q_a) φ_a = λ (Q_aᵀ M Q_a) φ_a,

into two of half the size: each factorises about three times faster, solves about twice as
fast, and ARPACK's own work for half the modes is a quarter. A symmetric load (the road, the
centrifugal force) has a symmetric response: its static solve needs the symmetric half only.

Nothing is assumed: the mirror node map is found from the coordinates, and a matrix is split
only after checking on random vectors that it does not couple the halves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..fe.assembly import factor_spd
from ..fe.block_factor import factor_spd_blocks

__all__ = [
    "MirrorSplit",
    "SymmetricFactor",
    "factor_mirror",
    "mirror_split",
    "split_for_solves",
]

MIN_DOF = 5000
"""Static solves of models this large use the even half (:func:`split_for_solves`); below it a
full factorisation is as fast as setting the halves up."""

DECOUPLED_RTOL = 1e-10
"""Largest ‖Q_aᵀ A Q_s x‖ / ‖A‖‖x‖ (random x) accepted as no coupling between the halves."""


@dataclass(frozen=True, eq=False)
class MirrorSplit:
    """Orthonormal bases of the mirror-even (``symmetric``) and mirror-odd (``antisymmetric``)
    fields on the free DOFs, sparse (nfree, n_s) and (nfree, n_a), n_s + n_a = nfree."""

    symmetric: sp.csc_matrix
    antisymmetric: sp.csc_matrix

    @property
    def symmetric_t(self) -> sp.csr_matrix:
        """Q_sᵀ in CSR (the transpose of the CSC basis, no copy)."""
        q = self.symmetric
        return sp.csr_matrix((q.data, q.indices, q.indptr), shape=(q.shape[1], q.shape[0]))

    def decouples(self, a: sp.spmatrix, *, seed: int = 0) -> bool:
        """True when A maps even fields to even ones and odd to odd (to round-off)."""
        rng = np.random.default_rng(seed)
        scale = abs(a).max()
        if scale == 0:
            return True
        for q, p in ((self.symmetric, self.antisymmetric), (self.antisymmetric, self.symmetric)):
            x = rng.standard_normal(q.shape[1])
            leak = p.T @ (a @ (q @ x))
            if np.linalg.norm(leak) > DECOUPLED_RTOL * scale * np.linalg.norm(x) * 10:
                return False
        return True

    def halves(self):
        return (("symmetric", self.symmetric), ("antisymmetric", self.antisymmetric))


def mirror_split(model) -> MirrorSplit | None:
    """The mirror bases of a model (plane z = 0 in 3D, x = 0 in 2D), or None when the mesh or
    its constraints are not mirror symmetric."""
    x = model.coords
    dim = model.dim
    axis = 2 if dim == 3 else 0
    xm = x.copy()
    xm[:, axis] *= -1.0
    dist, partner = cKDTree(x).query(xm)
    if dist.max() > 1e-9 * max(np.ptp(x), 1e-300):
        return None
    free = model.free_dofs
    pos = -np.ones(model.ndof, dtype=np.int64)
    pos[free] = np.arange(free.size)
    node, comp = free // dim, free % dim
    mate = pos[dim * partner[node] + comp]
    if (mate < 0).any():
        return None  # a constraint is not mirror symmetric
    sign = np.where(comp == axis, -1.0, 1.0)
    i = np.arange(free.size)
    pair = i < mate  # one column per mirror pair, from its first DOF
    own = i == mate  # DOFs on the plane: even if tangential to it, odd if normal
    h = np.sqrt(0.5)
    cols = []
    for parity in (1.0, -1.0):
        ip = i[pair]
        single = i[own & (sign == parity)]
        ncol = ip.size + single.size
        rows = np.concatenate([ip, mate[pair], single])
        colid = np.concatenate(
            [np.arange(ip.size), np.arange(ip.size), ip.size + np.arange(single.size)]
        )
        vals = np.concatenate([np.full(ip.size, h), parity * sign[pair] * h, np.ones(single.size)])
        cols.append(sp.csc_matrix((vals, (rows, colid)), shape=(free.size, ncol)))
    return MirrorSplit(symmetric=cols[0], antisymmetric=cols[1])


class SymmetricFactor:
    """Solves ``A x = b`` for mirror-even right-hand sides with the even half of A only.

    ``x = Q_s (Q_sᵀ A Q_s)⁻¹ Q_sᵀ b`` is exact when A does not couple the halves and b is even.
    The odd part of b is dropped: use it where b is even by the symmetry of the problem (a
    symmetric state's residual, a symmetric load), so that its odd part is round-off; callers
    that iterate check the full residual, which exposes any misuse. ``blocks=True`` factorises
    for many right-hand sides at once (:func:`tyremodal.solver.fe.block_factor.factor_spd_blocks`).
    """

    def __init__(self, a: sp.spmatrix, split: MirrorSplit, *, blocks: bool = False):
        self._a = a
        self._split = split
        q = split.symmetric
        half = split.symmetric_t @ sp.csr_matrix(a) @ q
        self._lu = factor_spd_blocks(half) if blocks else factor_spd(half)

    def solve(self, b: np.ndarray) -> np.ndarray:
        q = self._split.symmetric
        return q @ self._lu.solve(q.T @ np.asarray(b, dtype=float))


def split_for_solves(model) -> MirrorSplit | None:
    """The mirror split of a model worth using for static solves (``MIN_DOF`` free DOFs or
    more), or None."""
    return mirror_split(model) if model.free_dofs.size >= MIN_DOF else None


def factor_mirror(a: sp.spmatrix, split: MirrorSplit | None, *, blocks: bool = False):
    """:class:`SymmetricFactor` of A when ``split`` is given and A decouples the halves, else
    the full SPD factorisation (:func:`tyremodal.solver.fe.assembly.factor_spd`; with
    ``blocks=True`` :func:`tyremodal.solver.fe.block_factor.factor_spd_blocks`, for solves with
    many right-hand sides)."""
    if split is not None and split.decouples(a):
        return SymmetricFactor(a, split, blocks=blocks)
    return factor_spd_blocks(a) if blocks else factor_spd(a)
