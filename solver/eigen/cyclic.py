"""Modes of an axisymmetric model by cyclic symmetry: one small eigenproblem per harmonic.

A uniform mesh of ``N`` circumferential elements is ``N`` identical sectors. In cylindrical
components (u_r, u_θ, u_z) at each node, the free-DOF matrices of an axisymmetric state are then
block circulant,

    A[(s, l), (s + d, l')] = A_d[l, l'],   d ∈ {-1, 0, +1}  (quadratic elements couple neighbours),

with s the sector and l the DOF inside a sector. The Fourier vectors
``x[s, l] = y[l] exp(i n θ_s) / √N`` (θ_s = 2π s / N, harmonic n = 0 … ⌊N/2⌋) block-diagonalise
the problem exactly (no approximation, the same discretisation):

    K_n y = ω² M_n y,   K_n = Σ_d K_d exp(i d 2πn/N)  (Hermitian, one sector in size).

For 0 < n < N/2 each eigenvalue is a degenerate pair of real modes, ``√2 Re x`` and ``√2 Im x``
(both mass-normalised, M-orthogonal); n = 0 and n = N/2 give single real modes. Each harmonic is
solved by shift-invert Lanczos on a sector-sized sparse matrix (dense ``eigh`` for small sectors),
so the lowest modes of the 54 720-DOF seed torus take a couple of seconds instead of a minute.

Whether a model qualifies is checked, not assumed: :func:`cyclic_blocks` rebuilds the whole matrix
from its sector blocks and returns ``None`` when they differ (graded mesh, loaded state, …), and
:func:`tyremodal.solver.eigen.modes.compute_modes` then falls back to the full-size Lanczos solve.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.assembly import factor_spd
from .spectrum import lowest_over_groups

__all__ = [
    "CyclicBlocks",
    "CyclicStructure",
    "cyclic_blocks",
    "cyclic_modes",
    "cyclic_structure",
    "solve_axisymmetric",
]

log = logging.getLogger(__name__)

CIRCULANT_RTOL = 1e-11
"""Largest |A - rebuilt A| / max |A| accepted as block circulant."""

DENSE_SIZE = 600
"""Sectors up to this many free DOFs are solved by dense ``eigh``."""


@dataclass(frozen=True, eq=False)
class CyclicStructure:
    """How the free DOFs of a uniform mesh split into identical sectors.

    Attributes
    ----------
    sectors : int
        Number of sectors N (one circumferential element each).
    perm : ndarray of int, shape (nfree,)
        Free-DOF index of sector-major position ``s * size + l``.
    size : int
        Free DOFs per sector.
    rotation : scipy.sparse.csr_matrix, shape (nfree, nfree)
        Cartesian from cylindrical components, ``u_cart = rotation @ u_cyl`` (orthogonal).
    """

    sectors: int
    perm: np.ndarray
    size: int
    rotation: sp.csr_matrix


@dataclass(frozen=True, eq=False)
class CyclicBlocks:
    """Sector blocks A_d (d = -1, 0, 1) of the stiffness and the mass, in cylindrical components."""

    structure: CyclicStructure
    stiffness: dict
    mass: dict

    def harmonic(self, n: int) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """K_n and M_n of harmonic n (real for n = 0 and n = N/2, else complex Hermitian)."""
        theta = 2.0 * np.pi * n / self.structure.sectors
        real = n == 0 or 2 * n == self.structure.sectors
        out = []
        for blocks in (self.stiffness, self.mass):
            a = sum(
                b * (np.cos(d * theta) if real else np.exp(1j * d * theta))
                for d, b in blocks.items()
            )
            out.append(sp.csc_matrix(a))
        return out[0], out[1]


def cyclic_structure(model) -> CyclicStructure | None:
    """The sector structure of a model's uniform mesh, or None when the mesh is graded."""
    mesh = model.mesh
    nJ = mesh.grid.shape[0]
    if nJ % 2 or nJ < 6:
        return None
    step = np.diff(np.unwrap(mesh.beta))
    if not np.allclose(step, 2.0 * np.pi / nJ, rtol=0.0, atol=1e-12):
        return None
    dim = model.dim
    N = nJ // 2
    lattice = mesh.grid.reshape(nJ, -1)  # node of (layer J, in-layer point)
    per_layer = lattice.shape[1]
    node_sector = np.empty(mesh.nnodes, dtype=np.int64)
    node_local = np.empty(mesh.nnodes, dtype=np.int64)
    J = np.arange(nJ)
    node_sector[lattice] = (J // 2)[:, None]
    node_local[lattice] = (J % 2)[:, None] * per_layer + np.arange(per_layer)[None, :]
    free = model.free_dofs
    node, comp = free // dim, free % dim
    sector = node_sector[node]
    local = dim * node_local[node] + comp
    # sector-major order; every sector must hold the same local DOFs (axisymmetric constraints)
    order = np.lexsort((local, sector))
    size = free.size // N
    if size * N != free.size:
        return None
    loc = local[order].reshape(N, size)
    if not (loc == loc[0]).all():
        return None
    # rotation on all DOFs, then restricted (the free set holds whole nodes)
    x = mesh.coords
    beta = np.arctan2(x[:, 1], x[:, 0])
    c, s = np.cos(beta), np.sin(beta)
    base = dim * np.arange(mesh.nnodes)
    entries = [(0, 0, c), (0, 1, -s), (1, 0, s), (1, 1, c)]
    if dim == 3:
        entries.append((2, 2, np.ones(mesh.nnodes)))
    rows = np.concatenate([base + a for a, _, _ in entries])
    cols = np.concatenate([base + b for _, b, _ in entries])
    vals = np.concatenate([v for _, _, v in entries])
    R = sp.csr_matrix((vals, (rows, cols)), shape=(model.ndof, model.ndof))
    per_node = np.bincount(node, minlength=mesh.nnodes)
    if not np.isin(per_node, (0, dim)).all():
        return None  # a constraint splits a node's components: not rotation invariant
    rotation = R[free][:, free]
    return CyclicStructure(sectors=N, perm=order, size=size, rotation=rotation.tocsr())


def _sector_blocks(a: sp.spmatrix, st: CyclicStructure) -> dict | None:
    """Blocks A_d of a free-DOF matrix in cylindrical components, or None if not circulant."""
    cyl = (st.rotation.T @ a @ st.rotation).tocsr()[st.perm][:, st.perm].tocoo()
    N, m = st.sectors, st.size
    rs, cs = cyl.row // m, cyl.col // m
    first = rs == 0
    d = cs[first]
    d = np.where(d > N // 2, d - N, d)
    if np.abs(d).max(initial=0) > 1 or N < 3:
        return None
    blocks = {}
    for dd in (-1, 0, 1):
        k = first & np.isin(cs, [dd % N])
        blocks[dd] = sp.csr_matrix((cyl.data[k], (cyl.row[k] % m, cyl.col[k] % m)), shape=(m, m))
    shift = sp.eye(N, k=1, format="csr") + sp.eye(N, k=1 - N, format="csr")  # (s, s+1 mod N)
    rebuilt = (
        sp.kron(sp.eye(N), blocks[0]) + sp.kron(shift, blocks[1]) + sp.kron(shift.T, blocks[-1])
    )
    scale = np.abs(cyl.data).max(initial=0.0)
    err = abs(cyl.tocsr() - rebuilt).max() if scale else 0.0
    if err > CIRCULANT_RTOL * scale:
        log.debug("not block circulant: relative deviation %.2e", err / scale)
        return None
    return blocks


def cyclic_blocks(model, stiffness: sp.spmatrix, mass: sp.spmatrix) -> CyclicBlocks | None:
    """Sector blocks of free-DOF K and M, or None when the model is not cyclically symmetric."""
    st = cyclic_structure(model)
    if st is None:
        return None
    kb = _sector_blocks(stiffness, st)
    if kb is None:
        return None
    mb = _sector_blocks(mass, st)
    if mb is None:
        return None
    return CyclicBlocks(structure=st, stiffness=kb, mass=mb)


def _harmonic_eig(K, M, k: int, sigma: float, tol: float):
    """Lowest k eigenpairs of one harmonic (ascending)."""
    m = K.shape[0]
    if m <= DENSE_SIZE or k >= m - 1:
        # dense shift-invert, M v = μ (K - σM) v with μ = 1/(λ - σ): the low modes are the
        # largest μ, computed to full relative accuracy even when K spans many decades
        Md = M.toarray()
        mu, v = sla.eigh(Md, (K - sigma * M).toarray(), subset_by_index=[m - min(k, m), m - 1])
        lam = sigma + 1.0 / mu[::-1]
        v = v[:, ::-1]
        v = v / np.sqrt(np.real(np.einsum("ij,ij->j", v.conj(), Md @ v)))
        return lam, v
    lu = factor_spd(K - sigma * M)
    op = spla.LinearOperator(K.shape, matvec=lu.solve, matmat=lu.solve, dtype=K.dtype)
    w, v = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=op, tol=tol)
    w = np.real(w)
    order = np.argsort(w)
    return w[order], v[:, order]


def cyclic_modes(
    blocks: CyclicBlocks,
    n_modes: int,
    *,
    sigma: float,
    tol: float = 0.0,
    initial: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``n_modes`` lowest real modes from the harmonic problems.

    Harmonics are solved for a few eigenvalues each, and any harmonic whose highest computed
    eigenvalue lies below the global cut-off (the ``n_modes``-th lowest) is solved again for twice
    as many, so that no mode below the cut-off can be missing.

    Parameters
    ----------
    blocks : CyclicBlocks
    n_modes : int
    sigma : float
        Shift of the harmonic Lanczos solves (rad²/s²), below the lowest eigenvalue.
    tol : float
        ARPACK tolerance (0: machine precision).
    initial : int, optional
        Eigenvalues first computed per harmonic (default: twice the average share plus 4).

    Returns
    -------
    eigenvalues : ndarray, shape (n_modes,)
        ω² (rad²/s²), ascending.
    vectors : ndarray, shape (nfree, n_modes)
        Mass-normalised real modes on the free DOFs (Cartesian components).
    harmonic : ndarray of int, shape (n_modes,)
        The harmonic n of each mode.
    """
    st = blocks.structure
    N, m = st.sectors, st.size
    harmonics = np.arange(N // 2 + 1)
    mult = np.where((harmonics == 0) | (2 * harmonics == N), 1, 2)
    if initial is None:
        initial = int(np.ceil(2.0 * n_modes / mult.sum())) + 4
    mats = {int(n): blocks.harmonic(int(n)) for n in harmonics}
    solved = lowest_over_groups(
        lambda n, k: _harmonic_eig(*mats[n], k, sigma, tol),
        sizes={int(n): m for n in harmonics},
        first={int(n): initial for n in harmonics},
        n_modes=n_modes,
        multiplicity={int(n): int(mult[n]) for n in harmonics},
    )
    # assemble the real modes: (eigenvalue, harmonic, index, part)
    items = []
    for n in solved:
        for j, w in enumerate(solved[n][0]):
            items.extend((w, n, j, p) for p in range(mult[n]))
    items.sort(key=lambda t: (t[0], t[1], t[2], t[3]))
    items = items[:n_modes]
    theta = 2.0 * np.pi * np.arange(N) / N
    vectors = np.empty((N * m, len(items)))
    for col, (_, n, j, part) in enumerate(items):
        y = solved[n][1][:, j]
        phase = np.exp(1j * n * theta)[:, None] / np.sqrt(N)
        x = (phase * y[None, :]).ravel()
        if mult[n] == 1:  # real harmonic (n = 0 or N/2): y and the phases are real
            v = x.real
        else:
            v = np.sqrt(2.0) * (x.real if part == 0 else x.imag)
        vectors[:, col] = v
    out = np.empty_like(vectors)
    out[st.perm] = vectors  # sector-major -> free-DOF order
    out = st.rotation @ out  # cylindrical -> Cartesian
    vals = np.array([t[0] for t in items])
    harm = np.array([t[1] for t in items], dtype=np.int64)
    return vals, out, harm


def solve_axisymmetric(blocks: CyclicBlocks, f: np.ndarray, *, rtol: float = 1e-9) -> np.ndarray:
    """Solve K u = f for an axisymmetric load f (free DOFs, Cartesian) on the n = 0 harmonic.

    An axisymmetric f has the same cylindrical components in every sector, and so has u: the
    sector problem ``K_0 w = f_s`` with ``K_0 = Σ_d K_d`` gives it at the cost of one sector.

    Raises
    ------
    ValueError
        When f is not axisymmetric (relative deviation between sectors above ``rtol``).
    """
    st = blocks.structure
    fs = (st.rotation.T @ f)[st.perm].reshape(st.sectors, st.size)
    g = fs.mean(axis=0)
    dev = np.abs(fs - g).max()
    if dev > rtol * max(np.abs(g).max(), 1e-300):
        raise ValueError(f"load is not axisymmetric (sector deviation {dev:.2e})")
    K0, _ = blocks.harmonic(0)
    w = factor_spd(K0).solve(g)
    u = np.empty(st.sectors * st.size)
    u[st.perm] = np.tile(w, st.sectors)
    return st.rotation @ u
