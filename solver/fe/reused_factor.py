"""Newton's linear solves with a factorisation reused across iterations as a preconditioner.

A Newton iteration of the loaded torus assembles a new tangent, but the tangent changes little
from one iteration to the next (and not at all in its sparsity). Factorising it anew each time is
most of the cost of the loaded solve (seed-torus: 3.3 s CPU per factorisation of the even half,
against 0.04 s per triangular solve). :class:`ReusedFactor` instead solves with the *current*
tangent A by conjugate gradients preconditioned by the factorisation of an earlier tangent A₀:
the preconditioned spectrum A₀⁻¹A clusters at 1 while A stays close to A₀, so a few solves
replace a factorisation. When CG does not reach the requested tolerance within
:data:`MAX_CG_ITERATIONS` (the contact set moved a lot, say), A is factorised and becomes the new
preconditioner; the answer is then the direct one.

The tolerance is a Newton forcing term: an inexact Newton step with relative linear residual η
reduces the nonlinear residual by about η (Eisenstat & Walker, SIAM J. Sci. Comput. 17, 1996), so
the caller asks for η no smaller than its current nonlinear residual needs.

Mirror-symmetric states solve on the even half only (:mod:`tyremodal.solver.eigen.mirror`), as
:func:`tyremodal.solver.eigen.mirror.factor_mirror` does.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .assembly import factor_spd

__all__ = ["MAX_CG_ITERATIONS", "ReusedFactor"]

log = logging.getLogger(__name__)

MAX_CG_ITERATIONS = 40
"""CG iterations before the matrix is factorised for the solve at hand."""

REFACTOR_AFTER = 6
"""A solve that needed more CG iterations than this makes the next :meth:`ReusedFactor.update`
factorise its matrix: on the seed torus a factorisation of the even half costs about 20
triangular solves, and the preconditioner has drifted."""


class ReusedFactor:
    """Solves with the latest matrix given to :meth:`update`, preconditioned by an older factor.

    Parameters
    ----------
    split : MirrorSplit or None
        Mirror bases (:func:`tyremodal.solver.eigen.mirror.split_for_solves`); a matrix that
        decouples the halves is solved on its even half (right-hand sides must then be mirror-even).
    max_iter : int
        CG iterations before the matrix is factorised itself.

    Attributes
    ----------
    factorisations : int
        Factorisations made so far.
    cg_iterations : int
        CG iterations made so far.
    """

    def __init__(self, split=None, *, max_iter: int = MAX_CG_ITERATIONS) -> None:
        self._split = split
        self._max_iter = int(max_iter)
        self._a = None  # the current matrix (even half when halved)
        self._halved = False
        self._lu = None  # factor of an earlier (or the current) matrix
        self._lu_halved = False
        self._lu_current = False  # the factor is of the current matrix: solve directly
        self._drifted = False  # CG needed many iterations: factorise at the next update
        self.factorisations = 0
        self.cg_iterations = 0

    def update(self, a: sp.spmatrix, *, refactor: bool = False) -> None:
        """Make ``a`` (symmetric positive definite, free DOFs) the matrix to solve with.

        ``refactor``: factorise it now (else on the first solve that CG cannot finish).
        """
        split = self._split
        self._halved = split is not None and split.decouples(a)
        if self._halved:
            self._a = sp.csr_matrix(split.symmetric_t @ sp.csr_matrix(a) @ split.symmetric)
        else:
            self._a = sp.csr_matrix(a)
        self._lu_current = False
        if refactor or self._drifted or self._lu is None or self._lu_halved != self._halved:
            self._factorise()

    def _factorise(self) -> None:
        self._lu = factor_spd(self._a)
        self._lu_halved = self._halved
        self._lu_current = True
        self._drifted = False
        self.factorisations += 1

    def solve(self, b: np.ndarray, *, rtol: float = 1e-10) -> np.ndarray:
        """x with ‖A x − b‖ ≤ rtol ‖b‖ (direct when the factor is of A itself)."""
        if self._a is None:
            raise RuntimeError("ReusedFactor.solve before update")
        b = np.asarray(b, dtype=float)
        q = self._split.symmetric if self._halved else None
        bh = q.T @ b if q is not None else b
        x = self._solve_half(bh, rtol)
        return q @ x if q is not None else x

    def _solve_half(self, b: np.ndarray, rtol: float) -> np.ndarray:
        if self._lu_current:
            return self._lu.solve(b)
        count = [0]

        def counted(k):
            count[0] += 1

        pre = spla.LinearOperator(self._a.shape, matvec=self._lu.solve, dtype=float)
        x, info = spla.cg(
            self._a,
            b,
            rtol=rtol,
            atol=0.0,
            maxiter=self._max_iter,
            M=pre,
            callback=counted,
        )
        self.cg_iterations += count[0]
        self._drifted = self._drifted or count[0] > REFACTOR_AFTER
        if info == 0:
            return x
        log.debug("CG with the reused factor: no convergence in %d iterations", count[0])
        self._factorise()
        return self._lu.solve(b)
