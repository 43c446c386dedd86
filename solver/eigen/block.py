"""Block shift-invert Lanczos for the lowest eigenpairs of K φ = λ M φ, with an inertia check.

The operator ``A = (K − σM)⁻¹ M`` is self-adjoint in the M-inner product, and its largest
eigenvalues θ = 1/(λ − σ) are the λ nearest above σ. Block Lanczos (Golub & Underwood 1977;
Grimes, Lewis & Simon, *SIAM J. Matrix Anal. Appl.* 15, 1994, the shifted block Lanczos of
the NASTRAN/MSC eigensolvers) builds an M-orthonormal basis V of the block Krylov space
``span{X₀, A X₀, A² X₀, …}`` one block of b vectors at a time:

    A Q_j = Σ_{i≤j} Q_i C_ij + Q_{j+1} B_j,

with full re-orthogonalisation (two passes of block classical Gram–Schmidt, then an
M-orthonormalisation of the block by the eigen-decomposition of its Gram matrix, which drops
directions that have become dependent). ``T = Vᵀ M A V`` holds the C and B blocks; its
eigenpairs (θ, y) give the Ritz pairs (σ + 1/θ, V y), and the Ritz pair's residual in the
M-norm is ``‖A V y − θ V y‖_M = ‖B_j y_j‖`` (y_j: the last block of y), free of any sparse
product. A pair is converged when that is at most ``tol · θ``, ARPACK's criterion.

Why blocks: each step applies (K − σM)⁻¹ to b vectors at once, which a supernodal Cholesky
factor does with level-3 kernels (:mod:`tyremodal.solver.fe.block_factor`: five times less time
per vector than single solves on the seed-torus half), and the re-orthogonalisation is a dense
matrix–matrix product instead of ARPACK's vector-by-vector passes.

Why the check: a Krylov method can miss an eigenvalue (a start block deficient in it, or a
multiplicity above the block size). By Sylvester's law of inertia, the number of negative
pivots of the LDLᵀ factorisation of K − τM is the number of eigenvalues below τ
(:func:`count_below`); ``verify=True`` factorises at a shift τ in a gap near the top of the
converged spectrum and requires that count to equal the number of computed eigenvalues below τ.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.block_factor import factor_spd_blocks
from ..threads import one_blas_thread

__all__ = ["BlockLanczosResult", "MissedModesError", "block_lanczos", "count_below"]

log = logging.getLogger(__name__)

_DROP = 1e-10
"""Block orthonormalisation: Gram eigenvalues below this fraction of the largest are dropped."""


class MissedModesError(RuntimeError):
    """The inertia count disagrees with the computed eigenvalues (a mode was missed)."""


@dataclass(frozen=True, eq=False)
class BlockLanczosResult:
    """The k lowest eigenpairs and how they were found.

    Attributes
    ----------
    eigenvalues : ndarray, shape (k,)
        λ (rad²/s²), ascending.
    vectors : ndarray, shape (n, k)
        M-orthonormal eigenvectors.
    dimension : int
        Size of the Krylov basis at convergence.
    solves : int
        Columns solved with (K − σM)⁻¹.
    backend : str
        Factorisation used (``"cholmod"``, ``"superlu"`` or ``"given"``).
    verified_below : float or None
        The shift τ (rad²/s²) below which the inertia count confirmed that every eigenvalue was
        found (``verify=True``), else None.
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    dimension: int
    solves: int
    backend: str
    verified_below: float | None = None


def count_below(K: sp.spmatrix, M: sp.spmatrix, tau: float) -> int:
    """Number of eigenvalues of K φ = λ M φ below τ (Sylvester's law of inertia).

    SuperLU factorises K − τM with a symmetric ordering and no pivoting (symmetric mode,
    diagonal pivot threshold 0): ``P (K − τM) Pᵀ = L U`` with ``U = D Lᵀ``, so the negative
    diagonal entries of U are the negative eigenvalues of K − τM, that is the λ < τ (M positive
    definite).

    Raises
    ------
    MissedModesError
        When SuperLU permuted rows and columns differently (the factorisation is then not a
        congruence and says nothing about the inertia).
    """
    a = sp.csc_matrix(K - tau * M)
    lu = spla.splu(
        a, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True), diag_pivot_thresh=0.0
    )
    if not np.array_equal(lu.perm_r, lu.perm_c):
        raise MissedModesError(
            "the inertia factorisation pivoted off the diagonal: no count at this shift"
        )
    return int(np.count_nonzero(lu.U.diagonal() < 0))


def _orthonormalise(W: np.ndarray, MW: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M-orthonormal block from W (its M-Gram eigen-decomposition, dependent directions
    dropped): (Q, MQ, R) with W ≈ Q R."""
    G = W.T @ MW
    with one_blas_thread():
        s, U = np.linalg.eigh(0.5 * (G + G.T))
    keep = s > _DROP * max(s.max(), 1e-300)
    U, s = U[:, keep], s[keep]
    X = U / np.sqrt(s)
    return W @ X, MW @ X, np.sqrt(s)[:, None] * U.T


def block_lanczos(
    K: sp.spmatrix,
    M,
    k: int,
    *,
    sigma: float,
    tol: float = 1e-10,
    block: int | None = None,
    solve: Callable[[np.ndarray], np.ndarray] | None = None,
    backend: str = "auto",
    max_dim: int | None = None,
    seed: int = 0,
    verify: bool = False,
) -> BlockLanczosResult:
    """The k eigenpairs of K φ = λ M φ nearest above σ by block shift-invert Lanczos.

    Parameters
    ----------
    K, M : sparse matrices, shape (n, n)
        Symmetric; M positive definite, K − σM positive definite (σ below the spectrum).
    k : int
        Eigenpairs wanted, 1 ≤ k < n.
    sigma : float
        Shift σ (rad²/s²).
    tol : float
        Convergence: the Ritz pair's residual ``‖A x − θ x‖_M ≤ tol · θ`` (ARPACK's criterion
        on the shift-inverted operator A).
    block : int, optional
        Block size b; default ``clip(k // 8, 4, 16)``.
    solve : callable, optional
        ``B -> (K − σM)⁻¹ B`` for blocks B (n, b); default a factorisation by
        :func:`tyremodal.solver.fe.block_factor.factor_spd_blocks` (``backend``).
    backend : {"auto", "cholmod", "superlu"}
        See :func:`tyremodal.solver.fe.block_factor.factor_spd_blocks`.
    max_dim : int, optional
        Largest Krylov basis; default ``min(n, max(4k + 4b, k + 200))`` (measured need:
        k + 60 … k + 140 for k ≤ 60, 3k for k = 116). Not converged by then: ARPACK
        (``scipy.sparse.linalg.eigsh``) with the same operator finishes the job (logged).
    seed : int
        Seed of the random start block.
    verify : bool
        Check by :func:`count_below` that no eigenvalue below the top of the result is missing.

    Raises
    ------
    MissedModesError
        ``verify=True`` and the inertia count disagrees with the computed eigenvalues.
    ValueError
        k out of range.
    """
    n = K.shape[0]
    if not 1 <= k < n:
        raise ValueError(f"k = {k} must be in [1, {n - 1}]")
    return _block_lanczos(
        K,
        M,
        k,
        sigma=sigma,
        tol=tol,
        block=block,
        solve=solve,
        backend=backend,
        max_dim=max_dim,
        seed=seed,
        verify=verify,
    )


def _block_lanczos(K, M, k, *, sigma, tol, block, solve, backend, max_dim, seed, verify):
    n = K.shape[0]
    b = int(block) if block is not None else int(np.clip(k // 8, 4, 16))
    b = max(1, min(b, n))
    cap = int(min(n, max_dim if max_dim is not None else max(4 * k + 4 * b, k + 200)))
    cap = max(cap, min(n, k + b))
    name = "given"
    if solve is None:
        fac = factor_spd_blocks(sp.csc_matrix(K - sigma * M), backend=backend)
        solve, name = fac.solve, fac.backend
    rng = np.random.default_rng(seed)
    X = solve(M @ rng.standard_normal((n, b)))  # in the range of A: no null-space components
    Q, MQ, _ = _orthonormalise(X, M @ X)
    V = np.empty((n, cap + b))  # the basis and M times it, filled block by block
    MV = np.empty((n, cap + b))
    m = Q.shape[1]
    V[:, :m], MV[:, :m] = Q, MQ
    T = np.zeros((0, 0))
    solves = b
    lo = 0  # first column of the newest block
    while True:
        bj = m - lo
        W = solve(MV[:, lo:m])
        solves += bj
        C = MV[:, :m].T @ W  # first pass: the Lanczos coefficients
        W -= V[:, :m] @ C
        C2 = MV[:, :m].T @ W  # second pass (twice is enough: Kahan, Parlett)
        W -= V[:, :m] @ C2
        C += C2
        T_new = np.zeros((m, m))
        T_new[:lo, :lo] = T
        T_new[:, lo:] = C
        T_new[lo:, :] = C.T
        T = T_new
        Qn, MQn, B = _orthonormalise(W, M @ W)
        closed = Qn.shape[1] == 0 or m >= cap
        if m >= k + b or closed:  # Ritz pairs and residuals ‖B_j y_j‖
            with one_blas_thread():  # 2 threads: 30× slower on the shared cores (measured)
                theta, Y = np.linalg.eigh(0.5 * (T + T.T))
            theta, Y = theta[::-1], Y[:, ::-1]  # largest θ first: the λ nearest above σ
            kk = min(k, m)
            res = np.linalg.norm(B @ Y[lo:, :kk], axis=0) if B.size else np.zeros(kk)
            ok = res <= tol * np.abs(theta[:kk])
            done = kk == k and bool(np.all(ok))
            log.debug("block Lanczos: dim %d, %d of %d converged", m, int(ok.sum()), k)
            if done or closed:
                break
        lo, m = m, m + Qn.shape[1]
        V[:, lo:m], MV[:, lo:m] = Qn, MQn
    if not done and m < n and Qn.shape[1] > 0:
        log.info("block Lanczos: not converged at dimension %d; ARPACK finishes", m)
        return _arpack(K, M, k, sigma=sigma, tol=tol, solve=solve, name=name, verify=verify)
    if kk < k:  # the Krylov space closed before k vectors (an invariant subspace): none left
        raise ValueError(f"block Lanczos: the start block spans only {kk} modes of the {k} asked")
    lam = sigma + 1.0 / theta[:k]
    vecs = V[:, :m] @ Y[:, :k]
    order = np.argsort(lam, kind="stable")
    lam, vecs = lam[order], vecs[:, order]
    below = inertia_check(K, M, lam, above=lam[max(0, (3 * k) // 4 - 1)]) if verify else None
    return BlockLanczosResult(
        eigenvalues=lam,
        vectors=vecs,
        dimension=m,
        solves=solves,
        backend=name,
        verified_below=below,
    )


def _arpack(K, M, k, *, sigma, tol, solve, name, verify):
    """ARPACK with the same shift-inverted operator (the rare unconverged block run)."""
    op = spla.LinearOperator(K.shape, matvec=solve, matmat=solve, dtype=float)
    w, v = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=op, tol=tol)
    order = np.argsort(w)
    w, v = w[order], v[:, order]
    below = inertia_check(K, M, w, above=w[max(0, (3 * k) // 4 - 1)]) if verify else None
    return BlockLanczosResult(
        eigenvalues=w,
        vectors=v,
        dimension=-1,
        solves=-1,
        backend=name + "+arpack",
        verified_below=below,
    )


def inertia_check(K, M, lam: np.ndarray, *, above: float) -> float:
    """Sylvester check that ``lam`` holds every eigenvalue of K φ = λ M φ below a shift τ.

    τ is the midpoint of the widest relative gap between consecutive computed eigenvalues both
    at or above ``above`` (just above the last one when there is no such pair), so τ ≥ above;
    the number of eigenvalues below τ (:func:`count_below`) must equal the number of computed
    ones below it.

    Returns
    -------
    float
        τ (rad²/s²).

    Raises
    ------
    MissedModesError
        The counts differ: an eigenvalue below τ is missing (or one was found twice).
    """
    lam = np.sort(np.asarray(lam, dtype=float))
    best, tau = -1.0, None
    for a, c in itertools.pairwise(lam):
        if a < above:
            continue
        gap = (c - a) / max(abs(c), abs(a), 1e-300)
        if gap > best:
            best, tau = gap, 0.5 * (a + c)
    if tau is None:  # nothing above ``above`` but the last: just above it
        tau = lam[-1] + 1e-6 * max(abs(lam[-1]), 1.0)
    expected = int(np.count_nonzero(lam < tau))
    got = count_below(K, M, tau)
    if got != expected:
        raise MissedModesError(
            f"inertia at τ = {tau:.6g}: {got} eigenvalues below it, {expected} computed "
            "(a mode was missed, or found twice)"
        )
    return float(tau)
