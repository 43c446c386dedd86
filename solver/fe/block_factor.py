"""Factorisations of symmetric positive definite matrices for solves with many right-hand sides.

A block eigen-solver (:mod:`tyremodal.solver.eigen.block`) applies A⁻¹ to blocks of 10–30
vectors. SuperLU's triangular solve (:func:`tyremodal.solver.fe.assembly.factor_spd`) treats
the columns of a block one after another: on the seed-torus even half (27 456 DOF, 16 M
non-zeros in L + U) 0.02–0.03 s per column whatever the block. CHOLMOD's supernodal Cholesky
(through the ``cholespy`` wheel) solves a block with dense level-3 kernels: 0.0065 s per column
for 8–256 columns, one thread, and factorises in about the same time as SuperLU.

:func:`factor_spd_blocks` returns a CHOLMOD factor when ``cholespy`` is importable and A is
positive definite, and SuperLU's otherwise (logged, never silent): the answers are the same
to round-off, only the time differs.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp

from .assembly import factor_spd

__all__ = ["BlockFactor", "factor_spd_blocks"]

log = logging.getLogger(__name__)


class BlockFactor:
    """``x = A⁻¹ b`` for a vector (n,) or a block (n, k) of right-hand sides.

    Attributes
    ----------
    backend : str
        ``"cholmod"`` (cholespy) or ``"superlu"``.
    """

    def __init__(self, solve, backend: str, n: int):
        self._solve = solve
        self.backend = backend
        self.shape = (n, n)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """A⁻¹ b (same shape as b)."""
        return self._solve(b)


def _cholmod(a: sp.spmatrix) -> BlockFactor | None:
    """CHOLMOD factor of SPD ``a``, or None (no cholespy, indices beyond int32, not SPD)."""
    try:
        from cholespy import CholeskySolverD, MatrixType
    except ImportError:
        return None
    low = sp.tril(a, format="csc")  # CHOLMOD reads the lower triangle of a CSC matrix
    low.sort_indices()
    if low.nnz >= 2**31 - 1:
        return None
    n = a.shape[0]
    try:
        chol = CholeskySolverD(
            n,
            np.ascontiguousarray(low.indptr, dtype=np.int32),
            np.ascontiguousarray(low.indices, dtype=np.int32),
            np.ascontiguousarray(low.data, dtype=np.float64),
            MatrixType.CSC,
        )
    except ValueError as exc:  # "Matrix is not positive definite!"
        log.info("CHOLMOD: %s; using SuperLU", exc)
        return None

    def solve(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=np.float64)
        rhs = np.ascontiguousarray(b.reshape(n, -1))  # cholespy wants (n, nrhs), C order
        x = np.empty_like(rhs)
        chol.solve(rhs, x)
        return x.reshape(b.shape)

    return BlockFactor(solve, "cholmod", n)


def factor_spd_blocks(a: sp.spmatrix, *, backend: str = "auto") -> BlockFactor:
    """Factorisation of a symmetric positive definite matrix for block solves.

    Parameters
    ----------
    a : sparse matrix, shape (n, n)
        Symmetric positive definite (only its lower triangle is read by CHOLMOD).
    backend : {"auto", "cholmod", "superlu"}
        ``"auto"``: CHOLMOD when ``cholespy`` is installed and A is positive definite, else
        SuperLU. ``"cholmod"`` falls back to SuperLU the same way (with a log message);
        ``"superlu"``: SuperLU (:func:`tyremodal.solver.fe.assembly.factor_spd`) always.

    Raises
    ------
    ValueError
        An unknown backend.
    """
    if backend not in ("auto", "cholmod", "superlu"):
        raise ValueError(f"unknown backend {backend!r}: use 'auto', 'cholmod' or 'superlu'")
    if backend != "superlu":
        f = _cholmod(a)
        if f is not None:
            return f
        if backend == "cholmod":
            log.info("cholespy unavailable or A not positive definite: SuperLU instead")
    lu = factor_spd(a)
    return BlockFactor(lu.solve, "superlu", a.shape[0])
