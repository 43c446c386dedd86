"""Eigen-solvers for K φ = λ M φ on the free DOFs: symmetry first, then a good factorisation.

:func:`solve_eigen` picks, for ``method="auto"``:

1. ``"cyclic"`` when K and M are block circulant (a uniform mesh in an axisymmetric state): one
   sector-sized problem per harmonic (:mod:`tyremodal.solver.eigen.cyclic`) and a Rayleigh–Ritz step
   on the original matrices (:func:`ritz_refine`);
2. ``"mirror"`` when they commute with the reflection about the mid-plane (a tyre on a flat
   road): the even and odd halves (:func:`mirror_eigsh`, :mod:`tyremodal.solver.eigen.mirror`),
   each by block shift-invert Lanczos on a CHOLMOD factor (:mod:`tyremodal.solver.eigen.block`);
   ``"mirror-arpack"`` is the same split solved by ARPACK with single SuperLU solves (the
   previous default, kept for comparison);
3. ``"splu"``: full-size shift-invert Lanczos (ARPACK) with SuperLU (MMD ordering on AᵀA + A,
   symmetric mode) as the operator (:func:`shift_invert_operator`).

``"cholespy"`` (CHOLMOD through cholespy) and ``"scipy-default"`` (scipy's own
``eigsh(sigma=…)``, the benchmark baseline) are the other full-size operators. Every Lanczos
run applies M through :func:`mass_operator` (the scalar mass of a solid, one pass for all
components).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.assembly import factor_spd
from ..fe.block_factor import factor_spd_blocks
from .block import block_lanczos, inertia_check
from .cyclic import cyclic_blocks, cyclic_modes, solve_axisymmetric
from .mirror import MirrorSplit, mirror_split
from .spectrum import lowest_over_groups

__all__ = [
    "METHODS",
    "EigenSolution",
    "mass_operator",
    "mirror_eigsh",
    "ritz_refine",
    "shift_invert_operator",
    "solve_eigen",
]

log = logging.getLogger(__name__)

METHODS = ("auto", "cyclic", "mirror", "mirror-arpack", "splu", "cholespy", "scipy-default")


@dataclass(frozen=True, eq=False)
class EigenSolution:
    """Eigenpairs of one solve.

    Attributes
    ----------
    eigenvalues : ndarray, shape (k,)
        λ = ω² (rad²/s²), ascending.
    vectors : ndarray, shape (nfree, k)
        Eigenvectors on the free DOFs (M-normalised to the solver's accuracy).
    method : str
        The method that ran (``"auto"`` resolved).
    harmonic : ndarray of int or None
        Harmonic of each mode (``"cyclic"`` only).
    static_solve : callable or None
        ``b -> K⁻¹ b`` on the free DOFs for a load with the matrices' symmetry (axisymmetric for
        ``"cyclic"``: one sector; mirror-even for ``"mirror"``: conjugate gradients on the even
        half preconditioned by its shifted factorisation), reusing the solve's set-up.
    parity : ndarray of int or None
        Mirror parity of each mode, +1 even, −1 odd (``"mirror"`` only).
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    method: str
    harmonic: np.ndarray | None = None
    static_solve: Callable[[np.ndarray], np.ndarray] | None = None
    parity: np.ndarray | None = None


def shift_invert_operator(A: sp.csc_matrix, method: str):
    """The operator x -> A⁻¹ x for shift-invert Lanczos, and the factor object it keeps alive.

    ``"splu"``: SuperLU with the ``MMD_AT_PLUS_A`` ordering in symmetric mode (no pivoting, works
    for indefinite A too). ``"cholespy"``: sparse Cholesky (CHOLMOD through ``cholespy``) of the
    lower triangle; A must be symmetric positive definite (the default shift below zero makes it
    so for a stable state); when it is not, or when the indices do not fit in int32, this falls
    back to ``"splu"`` with a warning, so the method is safe to request for any state.
    """
    if method == "splu":
        lu = factor_spd(A)
        return spla.LinearOperator(A.shape, matvec=lu.solve, matmat=lu.solve, dtype=float), lu
    if method == "cholespy":
        try:
            import cholespy  # noqa: F401
        except ImportError:  # a dependency; a trimmed environment may lack it
            log.warning(
                "eigen method 'cholespy' needs the cholespy package (a dependency of tyre-modal, "
                'also its "bench" extra); using splu'
            )
            return shift_invert_operator(A, "splu")
        # CHOLMOD's factor, SuperLU's when the indices do not fit int32 or A is not positive
        # definite (factor_spd_blocks logs which)
        factor = factor_spd_blocks(A, backend="cholmod")
        if factor.backend != "cholmod":
            log.warning("cholespy: K - σM is not positive definite (or too large); using splu")
        op = spla.LinearOperator(A.shape, matvec=factor.solve, matmat=factor.solve, dtype=float)
        return op, factor
    raise ValueError(f"unknown eigen method {method!r}: use 'splu', 'cholespy' or 'scipy-default'")


def mass_operator(M: sp.csr_matrix, dim: int):
    """x -> M x through the scalar mass matrix when M = M_s ⊗ I (a solid's consistent mass acts
    on each component alike): one pass over M_s for all components, a ninth of the memory
    traffic of M in 3D (ARPACK calls it about three times per Lanczos step). Falls back to M
    itself when the structure does not hold (checked on a random vector)."""
    n = M.shape[0]
    if dim == 1 or n % dim:
        return M
    Ms = sp.csr_matrix(M)[0::dim][:, 0::dim]

    def matvec(x):  # a vector (n,) or a block (n, k): rows node*dim + component
        x = np.asarray(x)
        return (Ms @ x.reshape(Ms.shape[0], -1)).reshape(x.shape)

    x = np.random.default_rng(0).standard_normal(n)
    ref = M @ x
    if np.abs(matvec(x) - ref).max() > 1e-12 * np.abs(ref).max():
        return M
    return spla.LinearOperator(M.shape, matvec=matvec, matmat=matvec, dtype=float)


def ritz_refine(K: sp.spmatrix, M, vals: np.ndarray, vecs: np.ndarray, harmonic: np.ndarray):
    """Rayleigh–Ritz of the original K, M on the cyclic modes of each harmonic.

    The harmonic problems are built from K and M turned into cylindrical components, whose
    rounding (ε‖K‖) shifts the lowest eigenvalues of a thin ring by ~1e-8 relative. The Ritz
    values and vectors of the untouched matrices, harmonic by harmonic, remove that error to
    first order (the neglected coupling between harmonics is itself round-off, so its effect
    is second order) and keep every mode a pure harmonic.
    """
    kv = K @ vecs
    mv = M @ vecs
    vals = vals.copy()
    out = vecs.copy()
    for n in np.unique(harmonic):
        j = np.flatnonzero(harmonic == n)
        kr = vecs[:, j].T @ kv[:, j]
        mr = vecs[:, j].T @ mv[:, j]
        w, q = sla.eigh(0.5 * (kr + kr.T), 0.5 * (mr + mr.T))
        vals[j] = w
        out[:, j] = vecs[:, j] @ q
    order = np.argsort(vals, kind="stable")
    return vals[order], out[:, order], harmonic[order]


def mirror_eigsh(
    K,
    M,
    split: MirrorSplit,
    n_modes: int,
    *,
    sigma: float,
    tol: float,
    solver: str = "block",
    verify: bool = False,
):
    """The lowest modes from the mirror-even and mirror-odd halves
    (:mod:`tyremodal.solver.eigen.mirror`).

    Each half is solved for about 0.55 n modes by shift-invert Lanczos; a half whose highest
    computed eigenvalue lies below the global cut-off is solved again for more, so that no
    mode can be missing.

    ``solver``: ``"block"`` (default) block shift-invert Lanczos on a CHOLMOD factor where
    available (:func:`tyremodal.solver.eigen.block.block_lanczos`), ``"arpack"`` ARPACK with
    single-vector SuperLU solves (the previous path, kept for the benchmarks' ratio).
    ``verify``: after the solve, Sylvester's inertia of each half at a shift above the global
    cut-off confirms that no mode below it is missing
    (:func:`tyremodal.solver.eigen.block.inertia_check`; one extra factorisation per half).

    Returns the eigenvalues (ascending), the vectors on the free DOFs, the even-half static
    solve (``even_solve`` below) and the mirror parity of each mode (+1 even, −1 odd).
    """
    if solver not in ("block", "arpack"):
        raise ValueError(f"unknown mirror solver {solver!r}: use 'block' or 'arpack'")
    parts = {}
    for name, q in split.halves():
        qt = sp.csr_matrix(q.T)
        kh = qt @ K @ q
        kh = sp.csc_matrix(0.5 * (kh + kh.T))
        mh = sp.csr_matrix(qt @ M @ q)  # explicit: a sixth of M's non-zeros, the fastest M x
        mh = 0.5 * (mh + mh.T.tocsr())
        parts[name] = {
            "q": q,
            "K": kh,
            "M": mh,
            "lu": (factor_spd if solver == "arpack" else factor_spd_blocks)(
                (kh - sigma * mh).tocsc()
            ),
        }

    def solve(name, k):
        p = parts[name]
        if k >= p["K"].shape[0] - 1:  # a small half: all of it, dense
            return sla.eigh(p["K"].toarray(), p["M"].toarray())
        if solver == "block":
            r = block_lanczos(p["K"], p["M"], k, sigma=sigma, tol=tol, solve=p["lu"].solve)
            return r.eigenvalues, r.vectors
        op = spla.LinearOperator(p["K"].shape, matvec=p["lu"].solve, matmat=p["lu"].solve)
        w, v = spla.eigsh(p["K"], k=k, M=p["M"], sigma=sigma, which="LM", OPinv=op, tol=tol)
        order = np.argsort(w)
        return w[order], v[:, order]

    # each degenerate pair of the unloaded tyre gives one even and one odd mode, so the halves
    # hold about n/2 each (measured 104 + 96 for the seed torus at 4500 N)
    found = lowest_over_groups(
        solve,
        sizes={name: p["K"].shape[0] for name, p in parts.items()},
        first={name: int(np.ceil(0.55 * n_modes)) + 6 for name in parts},
        n_modes=n_modes,
    )
    vals = np.concatenate([found[name][0] for name in parts])
    vecs = np.hstack([parts[name]["q"] @ found[name][1] for name in parts])
    order = np.argsort(vals, kind="stable")[:n_modes]
    sign = {"symmetric": 1, "antisymmetric": -1}
    parity = np.concatenate([np.full(found[name][0].size, sign[name]) for name in parts])[order]
    if verify:
        cut = float(vals[order[-1]])
        for name, p in parts.items():
            lam = found[name][0]
            if lam.size < p["K"].shape[0]:  # a half solved in full has nothing to miss
                inertia_check(p["K"], p["M"], lam, above=min(cut, float(lam[-1])))
    even = parts["symmetric"]

    def even_solve(b: np.ndarray) -> np.ndarray:
        """K x = b for mirror-even b: CG on the even half, preconditioned by (K - σM)⁻¹ there
        (its spectrum λ/(λ - σ) lies in [λ₁/(λ₁ - σ), 1): a dozen iterations)."""
        q = even["q"]
        bh = q.T @ b
        pre = spla.LinearOperator(even["K"].shape, matvec=even["lu"].solve, dtype=float)
        x, info = spla.cg(even["K"], bh, rtol=1e-12, atol=0.0, maxiter=200, M=pre)
        if info != 0:  # not converged: solve directly
            x = factor_spd(even["K"]).solve(bh)
        return q @ x

    return vals[order], vecs[:, order], even_solve, parity


def solve_eigen(
    model,
    K: sp.spmatrix,
    M: sp.spmatrix,
    n_modes: int,
    *,
    method: str,
    sigma: float,
    tol: float,
    verify: bool = False,
) -> EigenSolution:
    """The ``n_modes`` lowest eigenpairs of free-DOF K, M by ``method`` (see module docstring).

    Raises
    ------
    ValueError
        An unknown method, or ``"cyclic"`` / ``"mirror"`` requested where the matrices lack
        that symmetry.
    """
    harmonic = blocks = static_solve = parity = None
    requested = method
    if method not in METHODS:
        raise ValueError(f"unknown eigen method {method!r}: use one of {', '.join(METHODS)}")
    if method in ("auto", "cyclic"):
        blocks = cyclic_blocks(model, K, M)
        if blocks is None and method == "cyclic":
            raise ValueError(
                f"method 'cyclic': {model.name} in this state is not cyclically symmetric "
                "(graded mesh, road contact or a non-axisymmetric load); use method='splu'"
            )
        method = "mirror" if blocks is None and method == "auto" else method
        method = "cyclic" if blocks is not None else method
    split = None
    half_solver = "arpack" if method == "mirror-arpack" else "block"
    method = "mirror" if method == "mirror-arpack" else method
    if method == "mirror":
        split = mirror_split(model)
        if split is None or not (split.decouples(K) and split.decouples(M)):
            if requested in ("mirror", "mirror-arpack"):
                raise ValueError(
                    f"method 'mirror': {model.name} in this state is not mirror symmetric "
                    "(mesh, constraints or load); use method='splu'"
                )
            split, method = None, "splu"
    if method == "cyclic":
        vals, vecs, harmonic = cyclic_modes(blocks, n_modes, sigma=sigma, tol=tol)
        vals, vecs, harmonic = ritz_refine(K, mass_operator(M, model.dim), vals, vecs, harmonic)

        def static_solve(b, blocks=blocks):
            return solve_axisymmetric(blocks, b)

    elif method == "mirror":
        vals, vecs, static_solve, parity = mirror_eigsh(
            K, M, split, n_modes, sigma=sigma, tol=tol, solver=half_solver, verify=verify
        )
    elif method == "scipy-default":
        vals, vecs = spla.eigsh(K, k=n_modes, M=M, sigma=sigma, which="LM", tol=tol)
    else:
        op, _lu = shift_invert_operator((K - sigma * M).tocsc(), method)
        vals, vecs = spla.eigsh(
            K, k=n_modes, M=mass_operator(M, model.dim), sigma=sigma, which="LM", OPinv=op, tol=tol
        )
    return EigenSolution(
        eigenvalues=np.asarray(vals),
        vectors=np.asarray(vecs),
        method=method,
        harmonic=harmonic,
        static_solve=static_solve,
        parity=parity,
    )
