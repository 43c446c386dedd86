"""The rolling tyre in the axle-fixed frame: the Eulerian reduced model and its complex modes.

Projected on a mass-normalised basis Φ about the (loaded) state, with modal coordinates η,

    η̈ + (D + 2Ω B_r) η̇ + (Λ − Ω² W̃_r + Ω D (B_r − E_r) + K_road) η = Φᵀ f

where Λ = diag(ω²), B_r = ΦᵀBΦ (skew, G = 2ΩB_r), W̃_r = ΦᵀW̃Φ, E_r = ΦᵀM(e_z×)Φ and
D = ΦᵀCΦ = diag(d) (:mod:`tyremodal.solver.rolling.damping`). Inertia uses the material derivative
of the inertial Cartesian components; damping the co-rotational rate (docs/design.md). There are no
Ω̂ component-rotation terms: the thesis's eqs. 5.44–5.51 had them, and they are wrong in inertial
components.

The first-order form x = [η, η̇], ẋ = A x + [0; Φᵀf] is diagonalised for complex modes (Campbell)
and responses (FRF, transient).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..eigen.modes import ModalBasis, angle_weights, cylindrical_components
from ..results_io import SavedResult
from .damping import Damping

__all__ = [
    "PRESTRESS_MODELS",
    "PURITY_THRESHOLD",
    "ComplexModes",
    "RotatingModel",
    "WaveLabels",
    "check_spin_range",
    "coupling_blocks",
    "rotating_model",
    "travelling_wave_labels",
    "tread_components",
    "wave_label",
]

PURITY_THRESHOLD = 0.6
"""A complex mode whose dominant wave part carries less than this share of its tread energy is
labelled "mixed" (:func:`travelling_wave_labels`).

Above 1/2, one part carries most of the mode. It is not 1/2 itself because a signed harmonic has
a radial and a tangential coefficient: two modes can each hold more than half of their energy in
the same harmonic (on the loaded tyre-ring, 3000 N, 0..150 km/h, two modes below 300 Hz shared
one signed harmonic at purities up to 0.56 each with 60 modes, 0.51 with 40;
``tests/test_mode_labels.py``). Unloaded, every
mode has purity 1 (to 1e-5: the tread line's resolution of the highest harmonics)."""

COUPLING_TOL = 1e-9
"""Reduced-matrix entries below this scaled size count as no coupling (:func:`coupling_blocks`).

On an axisymmetric mesh the projected operators couple modes of different n only through round-off
(measured ≤ 1e-11 in the scaled measure on ``tyre-ring``, 200 modes, against ≥ 1e-4 for typical
genuine same-n couplings), so the state matrix splits into small exact blocks."""


def damping_ratio(lam: np.ndarray) -> np.ndarray:
    """ζ = -Re λ / |λ| of complex eigenvalues (dimensionless)."""
    return -lam.real / np.maximum(np.abs(lam), 1e-300)


def is_stable(lam: np.ndarray) -> np.ndarray:
    """False where Re λ > 1e-8 max|λ| (a growing mode).

    The tolerance is √ε-scaled, not ε-scaled: a round-off δ in the reduced stiffness moves a
    double zero eigenvalue (the rigid rotation of a free spinning ring, neutrally stable) to
    ±√δ, so a free ring's rigid modes show Re λ ~ 1e-9 … 1e-8 max|λ| from round-off alone.
    Physical instabilities (divergence, flutter) grow at rates of order Ω and far above it.
    """
    tol = 1e-8 * max(np.abs(lam).max(), 1.0)
    return lam.real <= tol


def tread_components(basis: ModalBasis) -> np.ndarray:
    """Cylindrical components (r, θ, z) of every mode along the tread line, (3, ntread, nmodes)."""
    dim = basis.dim
    dofs = (dim * basis.tread_nodes[:, None] + np.arange(dim)).ravel()
    sub = basis.shapes[dofs]
    return cylindrical_components(basis.coords[basis.tread_nodes], sub)


@dataclass(frozen=True, eq=False)
class WaveLabels:
    """Signed-harmonic labels of complex modes (see :func:`travelling_wave_labels`).

    Attributes
    ----------
    n : ndarray of int, (k,)
        |n| of the dominant wave part.
    harmonic : ndarray of int, (k,)
        Signed harmonic of the dominant part: +n forward, −n backward; a standing part (and
        n = 0) is reported as +n with ``direction`` "standing".
    direction : tuple of str
        "forward", "backward" or "standing": the kind of the dominant part.
    forward_share : ndarray, (k,)
        E₊ₙ / (E₊ₙ + E₋ₙ) of the dominant |n| (0.5 for n = 0).
    purity : ndarray, (k,)
        Energy share of the dominant part in the whole tread spectrum, 0..1.
    """

    n: np.ndarray
    harmonic: np.ndarray
    direction: tuple
    forward_share: np.ndarray
    purity: np.ndarray


def travelling_wave_labels(
    tread: np.ndarray, beta: np.ndarray, vectors: np.ndarray, *, speed: float = 1.0
) -> WaveLabels:
    """Dominant signed harmonic, travel direction and purity of complex modal vectors.

    Sign convention (used by every label in the package). The tyre spins at Ω about +z; β is
    the angle about +z in the axle-fixed frame. A mode's response is ``Re(Φ z e^{iωt})`` with
    ω > 0, and its tread displacement (radial, tangential and, for the torus, axial
    components) is expanded in signed harmonics,

        u(β) e^{iωt} = Σₖ cₖ e^{−ikβ} e^{iωt},  i.e. real waves cos(kβ − ωt + φₖ),

    so harmonic k > 0 is the travelling wave e^{i(kβ − ωt)}, whose crests move towards +β at
    ω/k. With Ω > 0 that is *with* the rotation: **+n = forward, −n = backward**. For Ω < 0 the
    signs are flipped, so that +n always means "with the rotation".

    Energy. Eₖ = Σ_c |cₖ,c|² over the components c: by Parseval, the tread line's kinetic energy
    density in harmonic k (the tread nodes carry equal mass per angle; trapezoidal weights on a
    graded mesh). The pair ±n is split into a standing part S = 2 min(E₊ₙ, E₋ₙ) (the part where
    both are equal) and a travelling part T = |E₊ₙ − E₋ₙ| signed by the larger one; n = 0 is
    standing. The dominant part over all n and both kinds labels the mode, and its share of
    Σₖ Eₖ is the ``purity``. Below :data:`PURITY_THRESHOLD` the mode is "mixed".

    Parameters
    ----------
    tread : ndarray, shape (3, nbeta, nmodes)
        Tread-line cylindrical components of the basis.
    beta : ndarray, shape (nbeta,)
        Angles of the tread nodes (rad).
    vectors : ndarray, shape (nmodes, k)
        Complex modal coordinates of k modes (response ``Re(Φ z e^{iωt})``, ω > 0).
    speed : float
        Ω (rad/s); only its sign is used.

    Returns
    -------
    WaveLabels
    """
    return labels_from_coefficients(_wave_projector(tread, beta), vectors, speed=speed)


def harmonic_energies(projector: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Tread energy Eₖ of each signed harmonic k = −nmax..nmax (sign convention of
    :func:`travelling_wave_labels`, before any flip for Ω < 0), shape (2 nmax + 1, k)."""
    nk = projector.shape[1] // 3
    if vectors.size and np.count_nonzero(vectors) < 0.25 * vectors.size:
        # block-structured vectors (see coupling_blocks): the same products, skipping zeros
        coef = np.asarray(sp.csr_matrix(vectors.T) @ projector)
    else:
        coef = vectors.T @ projector  # (k, 3·nk)
    coef = coef.reshape(vectors.shape[1], 3, nk)
    return (np.abs(coef) ** 2).sum(axis=1).T  # (nk, k) ; positive k: towards +β


def _wave_projector(tread: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Fourier coefficients e^{ikβ} of the tread components of every basis mode, (nmodes, 3·nk).

    Columns are ordered (component, k) with k = -nmax..nmax, nmax = nbeta // 2.
    """
    w = angle_weights(beta)
    nmax = beta.size // 2
    kk = np.arange(-nmax, nmax + 1)
    fourier = np.exp(1j * np.outer(kk, beta)) * w  # (nk, nbeta)
    coef = np.matmul(fourier[None], tread)  # (3, nk, nmodes)
    return np.ascontiguousarray(coef.reshape(-1, tread.shape[2]).T)


_PROJECTORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def basis_projector(basis: ModalBasis) -> np.ndarray:
    """:func:`_wave_projector` of a basis, computed once per basis object."""
    p = _PROJECTORS.get(basis)
    if p is None:
        p = _wave_projector(tread_components(basis), basis.tread_beta)
        _PROJECTORS[basis] = p
    return p


def labels_from_coefficients(projector: np.ndarray, vectors: np.ndarray, *, speed: float):
    """The body of :func:`travelling_wave_labels` from a :func:`_wave_projector`."""
    power = harmonic_energies(projector, vectors)
    nmax = (power.shape[0] - 1) // 2
    k = vectors.shape[1]
    pos = power[nmax:]  # k = 0..nmax: towards +β
    neg = power[nmax::-1]  # k = 0..-nmax
    if speed < 0:  # "+n" is with the rotation
        pos, neg = neg, pos
    total = np.maximum(power.sum(axis=0), 1e-300)
    standing = 2.0 * np.minimum(pos, neg)
    standing[0] = pos[0]  # n = 0 is standing (pos[0] is neg[0])
    travelling = np.abs(pos - neg)
    travelling[0] = 0.0
    parts = np.concatenate([standing, travelling])  # (2 (nmax+1), k)
    best = np.argmax(parts, axis=0)
    is_travelling = best > nmax
    n = np.where(is_travelling, best - (nmax + 1), best)
    cols = np.arange(k)
    fwd, bwd = pos[n, cols], neg[n, cols]
    share = np.where(n > 0, fwd / np.maximum(fwd + bwd, 1e-300), 0.5)
    direction = tuple(
        ("forward" if f > r else "backward") if t else "standing"
        for t, f, r in zip(is_travelling, fwd, bwd, strict=True)
    )
    sign = np.where(is_travelling & (bwd > fwd), -1, 1)
    return WaveLabels(
        n=n,
        harmonic=sign * n,
        direction=direction,
        forward_share=share,
        purity=parts[best, cols] / total,
    )


def wave_label(harmonic: int, direction: str, purity: float) -> str:
    """The wave kind to display: "forward", "backward", "standing" or "mixed" (purity below
    :data:`PURITY_THRESHOLD`)."""
    return "mixed" if purity < PURITY_THRESHOLD else direction


@dataclass(frozen=True, eq=False)
class ComplexModes(SavedResult):
    """Complex modes of the rotating model at one speed, one per conjugate pair.

    Attributes
    ----------
    speed : float
        Ω (rad/s).
    eigenvalues : ndarray, complex, shape (k,)
        λ = σ + iω with ω ≥ 0, ascending ω (rad/s).
    vectors : ndarray, complex, shape (nmodes, k)
        Displacement part of the right eigenvectors in modal coordinates (unit 2-norm).
    n : ndarray of int
        Circumferential wave number.
    direction : tuple of str
        "forward" (travels with the rotation), "backward" or "standing": the kind of the
        dominant wave part (see :func:`travelling_wave_labels` for the sign convention).
    forward_share : ndarray
        Share of the dominant |n|'s power travelling forward.
    harmonic : ndarray of int
        Signed harmonic of the dominant part (+n forward, −n backward, +n standing).
    purity : ndarray
        Energy share of the dominant part, 0..1; "mixed" below :data:`PURITY_THRESHOLD`.
    context : dict
        Where the modes come from, JSON-ready (:meth:`with_context`), printed after
        :meth:`to_dict`'s own fields.

    Notes
    -----
    :meth:`to_dict` gives ``speed_rad_s`` and one row per mode (:meth:`rows`, as the
    ``modes`` list of ``tyremodal dispersion --json``); :meth:`save` / :meth:`load` write and
    read every field as npz (:mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes the mode
    table (``mode``, ``n``, ``direction``, ``harmonic``, ``purity``, ``label``, ``frequency_hz``,
    ``damping_ratio``, ``growth_rate_1_s`` = Re λ, ``stable``).
    """

    speed: float
    eigenvalues: np.ndarray
    vectors: np.ndarray
    n: np.ndarray
    direction: tuple
    forward_share: np.ndarray
    harmonic: np.ndarray
    purity: np.ndarray
    context: dict = field(default_factory=dict)

    @property
    def mixed(self) -> np.ndarray:
        """True where no wave part carries :data:`PURITY_THRESHOLD` of the energy."""
        return self.purity < PURITY_THRESHOLD

    @property
    def labels(self) -> tuple:
        """Wave kind per mode: "forward", "backward", "standing" or "mixed"."""
        return tuple(
            wave_label(h, d, p)
            for h, d, p in zip(self.harmonic, self.direction, self.purity, strict=True)
        )

    def take(self, index) -> ComplexModes:
        """The modes ``index`` (an index array), in that order."""
        idx = np.asarray(index, dtype=int)
        return ComplexModes(
            speed=self.speed,
            eigenvalues=self.eigenvalues[idx],
            vectors=self.vectors[:, idx],
            n=self.n[idx],
            direction=tuple(self.direction[j] for j in idx),
            forward_share=self.forward_share[idx],
            harmonic=self.harmonic[idx],
            purity=self.purity[idx],
        )

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """ζ = -Re λ / |λ| (dimensionless)."""
        return damping_ratio(self.eigenvalues)

    @property
    def stable(self) -> np.ndarray:
        """False where a mode grows (Re λ > 1e-8 |λ|max, see :func:`is_stable`)."""
        return is_stable(self.eigenvalues)

    def physical(self, basis: ModalBasis) -> np.ndarray:
        """Complex mode shapes on all DOFs, ``shapes[dof, mode]``."""
        return basis.shapes @ self.vectors

    def rows(self) -> list[dict]:
        """One JSON object per mode: ``n``, ``direction``, ``harmonic``, ``purity``, ``label``,
        ``frequency_hz`` and ``damping_ratio``."""
        labels, f, zeta = self.labels, self.frequencies_hz, self.damping_ratio
        return [
            {
                "n": int(self.n[j]),
                "direction": self.direction[j],
                "harmonic": int(self.harmonic[j]),
                "purity": float(self.purity[j]),
                "label": labels[j],
                "frequency_hz": float(f[j]),
                "damping_ratio": float(zeta[j]),
            }
            for j in range(self.n.size)
        ]

    def to_dict(self) -> dict:
        """``speed_rad_s``, the mode rows (:meth:`rows`), then the context."""
        return {"speed_rad_s": float(self.speed), "modes": self.rows()} | {
            k: v for k, v in self.context.items() if k not in ("speed_rad_s", "modes")
        }

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """The mode table, one row per complex mode (units in the header names)."""
        return [
            ("mode", np.arange(1, self.n.size + 1)),
            ("n", np.asarray(self.n, dtype=int)),
            ("direction", np.array(self.direction, dtype=str)),
            ("harmonic", np.asarray(self.harmonic, dtype=int)),
            ("purity", np.asarray(self.purity, dtype=float)),
            ("label", np.array(self.labels, dtype=str)),
            ("frequency_hz", self.frequencies_hz),
            ("damping_ratio", np.asarray(self.damping_ratio, dtype=float)),
            ("growth_rate_1_s", self.eigenvalues.real),
            ("stable", np.asarray(self.stable, dtype=bool)),
        ]


@dataclass(frozen=True, eq=False)
class RotatingModel:
    """The reduced Eulerian model of a basis at speed Ω.

    Attributes
    ----------
    basis : ModalBasis
    speed : float
        Ω (rad/s), positive counter-clockwise about +z.
    damping : Damping
    stiffness, damping_matrix : ndarray, shape (m, m)
        K̃ = Λ − Ω² W̃_r + Ω D (B_r − E_r) (+ Ω² K̃_σ) (+ road) and C̃ = D + 2Ω B_r.
    extra_stiffness : ndarray or None
        The added reduced stiffness (road springs) inside ``stiffness``.
    centrifugal : bool
        Whether ``stiffness`` contains a centrifugal prestress (so that the model can be
        rebuilt at other speeds with the same options, e.g. by
        :func:`tyremodal.solver.rolling.campbell.track_pair`).
    prestress : str
        Which: "linear" (Λ + (Ω² − Ω_s²) ΦᵀK_σΦ about the basis's state Ω_s), "none", or, for
        ``prestress="consistent"``, the state that served the speed: "linear" (the rest state)
        or "spinning state at Ω_s = … rad/s" (:meth:`SpinningStates.describe`).
    states : SpinningStates or None
        The consistent spinning states the model was chosen from (``prestress="consistent"``),
        so that it can be rebuilt at other speeds the same way; ``basis`` is then the chosen
        state's basis.
    """

    basis: ModalBasis
    speed: float
    damping: Damping
    stiffness: np.ndarray
    damping_matrix: np.ndarray
    extra_stiffness: np.ndarray | None = None
    centrifugal: bool = False
    prestress: str = "none"
    states: object = None
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def nmodes(self) -> int:
        return self.stiffness.shape[0]

    def memo(self, key: tuple, build: Callable[[], Any]) -> Any:
        """``build()`` computed once per ``key`` and kept as long as this model (e.g. the
        transient's step operators,
        :func:`tyremodal.solver.transient.operators.transient_operators`).

        Parameters
        ----------
        key : tuple
            Hashable; its first element names the kind of object (``"transient-ops"``).
        build : callable
            Makes the object on the first call with that key.
        """
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    def state_matrix(self) -> np.ndarray:
        """A = [[0, I], [−K̃, −C̃]], shape (2m, 2m)."""
        m = self.nmodes
        a = np.zeros((2 * m, 2 * m))
        a[:m, m:] = np.eye(m)
        a[m:, :m] = -self.stiffness
        a[m:, m:] = -self.damping_matrix
        return a

    def blocks(self) -> list[np.ndarray]:
        """Groups of modal coordinates the reduced matrices couple (:func:`coupling_blocks`)."""
        if "blocks" not in self._cache:
            self._cache["blocks"] = coupling_blocks(
                self.stiffness, self.damping_matrix, self.basis.omega
            )
        return self._cache["blocks"]

    def _eig(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues λ (2m,) and right vectors V of the state matrix (cached).

        When the reduced matrices split into several uncoupled blocks (an axisymmetric basis:
        modes of different n do not couple), the state matrix is a permuted block-diagonal
        matrix and each block is diagonalised on its own (batched by block size); V is then
        block-structured. Otherwise, one dense eigen-decomposition of A.
        """
        if "eig" not in self._cache:
            blocks = self.blocks()
            if len(blocks) == 1:
                lam, v = sla.eig(self.state_matrix(), overwrite_a=True, check_finite=False)
                self._cache["eig"] = (lam, v)
                self._cache["blocks_of_state"] = None
            else:
                self._cache["eig"], self._cache["blocks_of_state"] = _block_eig(
                    self.stiffness, self.damping_matrix, blocks
                )
        return self._cache["eig"]

    def diagonalise(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eigenvalues λ (2m,), right vectors V and V⁻¹ of the state matrix (cached)."""
        if "inv" not in self._cache:
            lam, v = self._eig()
            pieces = self._cache["blocks_of_state"]
            if pieces is None:
                vinv = np.linalg.inv(v)
            else:  # block by block: V⁻¹ has the transposed block structure of V
                vinv = np.zeros_like(v)
                for rows, cols, vb in pieces:
                    vinv[cols[:, :, None], rows[:, None, :]] = np.linalg.inv(vb)
                self.eigenvector_condition()
            self._cache["inv"] = vinv
        lam, v = self._eig()
        return lam, v, self._cache["inv"]

    def eigenvector_condition(self) -> float:
        """2-norm condition number of V (cached under ``_cache["condition"]``).

        For a block-structured V (see :meth:`_eig`) the singular values of V are those of its
        blocks, so the condition number is max σ / min σ over the blocks, without an SVD of
        the full 2m × 2m matrix. :func:`tyremodal.solver.rolling.frf` reads the same cache entry to
        decide whether the modal expansion is usable (a defective state matrix has cond(V) → ∞).
        """
        if "condition" not in self._cache:
            _, v = self._eig()
            pieces = self._cache["blocks_of_state"]
            if pieces is None:
                cond = float(np.linalg.cond(v))
            else:
                sv = [np.linalg.svd(vb, compute_uv=False) for _, _, vb in pieces]
                hi = max(float(s.max()) for s in sv)
                lo = min(float(s.min()) for s in sv)
                cond = hi / lo if lo > 0 else float("inf")
            self._cache["condition"] = cond
        return self._cache["condition"]

    def modes(self) -> ComplexModes:
        """Complex modes, one per conjugate pair, labelled (n, forward/backward, ζ)."""
        lam, v = self._eig()
        return _select_modes(self.basis, self.speed, lam, v[: self.nmodes])


def coupling_blocks(
    stiffness: np.ndarray,
    damping_matrix: np.ndarray,
    omega: np.ndarray | None = None,
    *,
    tol: float = COUPLING_TOL,
) -> list[np.ndarray]:
    """Connected groups of modal coordinates coupled by K̃ or C̃.

    Entry (i, j) couples when ``|K̃ij| > tol·sᵢsⱼ`` or ``|C̃ij| > tol·√(sᵢsⱼ)``, with sᵢ = ωᵢ
    (floored at 1e-6 max ω; default: √|K̃ii|): the size of the entry relative to the modes' own
    frequencies, i.e. the relative change of an eigenvalue it can cause. Smaller entries are the
    round-off of the projected operators. Returns the blocks (sorted index arrays) covering
    0..m-1; a single block means everything couples.
    """
    k = np.asarray(stiffness)
    c = np.asarray(damping_matrix)
    m = k.shape[0]
    s = np.sqrt(np.abs(np.diag(k))) if omega is None else np.asarray(omega, dtype=float)
    s = np.maximum(s, 1e-6 * max(float(s.max(initial=0.0)), 1e-300))
    ss = np.outer(s, s)
    coupled = (np.abs(k) > tol * ss) | (np.abs(c) > tol * np.sqrt(ss))
    np.fill_diagonal(coupled, True)
    nblocks, label = connected_components(sp.csr_matrix(coupled), directed=False)
    if nblocks == 1:
        return [np.arange(m)]
    order = np.argsort(label, kind="stable")
    bounds = np.flatnonzero(np.diff(label[order])) + 1
    return np.split(order, bounds)


def _block_eig(stiffness: np.ndarray, damping_matrix: np.ndarray, blocks: list[np.ndarray]):
    """Eigen-decomposition of the state matrix of block-uncoupled reduced matrices.

    Blocks of equal size are diagonalised in one batched LAPACK ``geev`` call (unit-norm
    vectors, as for the full matrix). Returns ((λ, V), pieces) with ``pieces`` a list of
    (rows, cols, blocks of V), arrays of shape (nb, 2s), (nb, 2s), (nb, 2s, 2s), such that
    ``V[rows[j][:, None], cols[j]] = blocks[j]`` and V is zero elsewhere.
    """
    m = stiffness.shape[0]
    lam = np.empty(2 * m, dtype=complex)
    v = np.zeros((2 * m, 2 * m), dtype=complex)
    pieces = []
    start = 0
    sizes = np.array([b.size for b in blocks])
    for size in np.unique(sizes):
        idx = np.stack([blocks[i] for i in np.flatnonzero(sizes == size)])  # (nb, s)
        nb = idx.shape[0]
        a = np.zeros((nb, 2 * size, 2 * size))
        a[:, :size, size:] = np.eye(size)
        a[:, size:, :size] = -stiffness[idx[:, :, None], idx[:, None, :]]
        a[:, size:, size:] = -damping_matrix[idx[:, :, None], idx[:, None, :]]
        lam_b, v_b = np.linalg.eig(a)  # batched LAPACK geev, unit-norm vectors
        rows = np.concatenate([idx, m + idx], axis=1)  # (nb, 2s)
        cols = start + np.arange(nb * 2 * size).reshape(nb, 2 * size)
        lam[cols] = lam_b
        v[rows[:, :, None], cols[:, None, :]] = v_b
        pieces.append((rows, cols, v_b.astype(complex)))
        start += nb * 2 * size
    return (lam, v), pieces


def _select_modes(basis: ModalBasis, speed: float, lam: np.ndarray, vec: np.ndarray):
    m = vec.shape[0]
    order = np.lexsort((-lam.real, -lam.imag))[:m]  # Im ≥ 0 half; of a real pair keep Re > 0
    order = order[np.argsort(lam[order].imag, kind="stable")]
    lam, vec = lam[order], vec[:, order]
    vec = vec / np.linalg.norm(vec, axis=0)
    lab = labels_from_coefficients(basis_projector(basis), vec, speed=speed)
    return ComplexModes(
        speed=speed,
        eigenvalues=lam,
        vectors=vec,
        n=lab.n,
        direction=lab.direction,
        forward_share=lab.forward_share,
        harmonic=lab.harmonic,
        purity=lab.purity,
    )


PRESTRESS_MODELS = ("auto", "consistent", "linear", "none")
"""Values of ``rotating_model(prestress=...)``."""


def rotating_model(
    basis: ModalBasis,
    speed: float,
    *,
    damping: Damping | None = None,
    extra_stiffness: np.ndarray | None = None,
    centrifugal: bool = True,
    prestress: str = "linear",
    states=None,
) -> RotatingModel:
    """Reduced Eulerian model of ``basis`` spinning at ``speed`` (rad/s).

    Parameters
    ----------
    basis : ModalBasis
        Mass-normalised basis with its projected convective operators (rigid-body modes are
        usually removed first: ``basis.elastic()``).
    speed : float
        Ω in rad/s (any sign; negative spins clockwise).
    damping : Damping, optional
        Structural damping (default none).
    centrifugal : bool
        The centrifugal prestress of the spinning state (default True): the hoop tension
        ρAΩ²a² of the spinning tyre, which balances the softening −Ω²W̃ of the rigid rotation.
        ``False`` is the thesis's model (no prestress, the same as ``prestress="none"``), under
        which a free ring diverges at a low speed (seed-ring: about 45 km/h).
    prestress : {"linear", "auto", "none"}
        ``"linear"`` (default): Λ + (Ω² − Ω_s²) ΦᵀK_σΦ, the stress stiffness of the *linear*
        centrifugal stress scaled with Ω², expanded about the basis's own state (Ω_s =
        ``basis.rotating.state_speed``: 0, or the speed of a basis computed about the consistent
        spinning state, ``modal_basis(centrifugal_speed=Ω_s)``), unchecked. ``"auto"``: the
        same inside ``basis.rotating.spin_range`` (where it is within 0.5 % of the consistent
        spinning state, :mod:`tyremodal.solver.rolling.spinning`; measured by
        ``modal_basis(spin_checks=...)`` or
        :func:`tyremodal.solver.rolling.spinning.with_certified_range`), an error outside it that
        names the range and an error on an unloaded basis whose range was not measured; a loaded
        basis (road contact, no range can be measured) gets the linear model. ``"none"``: no
        prestress (as ``centrifugal=False``). ``"consistent"``: the model of the consistent spinning
        state that serves the speed, from ``states``
        (:class:`tyremodal.solver.rolling.spinning.SpinningStates`,
        :func:`tyremodal.solver.pipeline.spinning_states`): the rest basis with Ω²K_σ at low speed,
        above it the basis about the nearest spinning state below Ω with its own first-order
        correction, each certified within 0.5 % for its interval; ``basis`` is then only checked to
        have the same FE mesh, and the model is built on the state's basis (with that state's own
        road springs when loaded). ``RotatingModel.prestress`` says which model was used.
    states : SpinningStates, optional
        Required by (and only used with) ``prestress="consistent"``.
    extra_stiffness : ndarray, shape (m, m), optional
        Added reduced stiffness, e.g. linearised road springs ΦᵀK_roadΦ.

    Raises
    ------
    ValueError
        A non-finite speed, an unknown ``prestress``, a basis without the operators asked for,
        or (``"auto"``) a speed outside the basis's certified range.
    """
    ops = basis.rotating
    if ops is None or ops.convective is None:
        raise ValueError("the basis has no convective operators (compute it with compute_modes)")
    if not np.isfinite(speed):
        raise ValueError(f"speed = {speed!r} rad/s must be finite")
    if prestress not in PRESTRESS_MODELS:
        raise ValueError(f"prestress = {prestress!r} must be one of {', '.join(PRESTRESS_MODELS)}")
    damping = damping or Damping()
    om = float(speed)
    model = "none" if not centrifugal else prestress
    label = None
    if model == "consistent":
        basis, extra_stiffness, label = _consistent_choice(basis, om, states, extra_stiffness)
        ops = basis.rotating
        model = "linear"
    if model == "auto":
        check_spin_range(basis, om)
        model = "linear"
    d = damping.modal_coefficients(basis.omega)
    b = ops.convective
    k = np.diag(basis.omega**2) - om**2 * ops.convective2 + om * d[:, None] * (b - ops.spin)
    if model == "linear":
        if ops.centrifugal is None:
            raise ValueError("the basis has no centrifugal prestress operator")
        k = k + (om**2 - ops.state_speed**2) * ops.centrifugal
    elif ops.state_speed:  # its Λ holds the prestress of Ω_s: taking it out is not offered
        raise ValueError(
            f"prestress = 'none' needs a basis about a non-spinning state (this one spins at "
            f"{ops.state_speed:.6g} rad/s)"
        )
    if extra_stiffness is not None:
        k = k + extra_stiffness
    c = np.diag(d) + 2.0 * om * b
    return RotatingModel(
        basis=basis,
        speed=om,
        damping=damping,
        stiffness=k,
        damping_matrix=c,
        extra_stiffness=extra_stiffness,
        centrifugal=model != "none",
        prestress=label or model,
        states=states if label else None,
    )


def _consistent_choice(basis: ModalBasis, speed: float, states, extra_stiffness):
    """(state basis, its road springs or None, label) of ``prestress="consistent"``."""
    if states is None:
        raise ValueError(
            "prestress = 'consistent' needs the consistent spinning states of the model "
            "(states=tyremodal.solver.pipeline.spinning_states(...))"
        )
    if extra_stiffness is not None and np.any(extra_stiffness):
        raise ValueError(
            "prestress = 'consistent' takes the road springs of each spinning state's own "
            "basis (the contact patch moves with speed): do not pass extra_stiffness"
        )
    chosen = states.basis_at(speed)
    if chosen.ndof != basis.ndof or chosen.dim != basis.dim:
        raise ValueError(
            f"the spinning states are of another mesh ({chosen.ndof} DOFs) than the basis "
            f"({basis.ndof} DOFs)"
        )
    road = chosen.road_stiffness() if chosen.road is not None else None
    if road is not None and not np.any(road):
        road = None
    return chosen, road, states.describe(speed)["prestress_model"]


def check_spin_range(basis: ModalBasis, speed: float) -> None:
    """ValueError when |Ω| is outside the basis's certified prestress range (``spin_range``),
    or when an unloaded basis has no measured range (a loaded one has none to measure)."""
    ops = basis.rotating
    rng = None if ops is None else ops.spin_range
    if rng is None:
        if basis.road_height is None:
            raise ValueError(
                "prestress = 'auto' needs the certified speed range of this basis's prestress "
                "model, which was not measured: compute the basis with "
                "modal_basis(..., spin_checks=8) or "
                "tyremodal.solver.rolling.spinning.with_certified_range"
            )
        return
    lo, hi = rng
    if not (lo * (1 - 1e-12) <= abs(speed) <= hi * (1 + 1e-12)):
        raise ValueError(
            f"speed = {speed:.6g} rad/s is outside the spinning model's range: the centrifugal "
            f"prestress of this basis (about Ω_s = {ops.state_speed:.6g} rad/s) is within "
            f"0.5 % of the consistent spinning state only for {lo:.6g} ≤ |Ω| ≤ {hi:.6g} rad/s "
            "(tyremodal.solver.rolling.spinning); use a basis about the spinning state "
            "(modal_basis(centrifugal_speed=Ω)), or prestress='linear' (the default, unchecked)"
        )
