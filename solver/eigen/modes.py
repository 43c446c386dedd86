"""Natural modes about a static state: shift-invert Lanczos, labels, MAC.

Solves ``K_T φ = ω² M φ`` on the free DOFs, where K_T is the tangent stiffness of the state
(material + stress + pressure-load stiffness, plus foundation) and M the reference mass, for the
``n_modes`` lowest modes, mass-normalised (ΦᵀMΦ = I).

The default solver is ARPACK's shift-invert Lanczos (``scipy.sparse.linalg.eigsh``) with the
operator (K - σM)⁻¹ factorised once by SuperLU with the ``MMD_AT_PLUS_A`` ordering in symmetric
mode. scipy's own ``eigsh(sigma=...)`` factorises with SuperLU's default COLAMD column ordering,
which fills in badly on these meshes (see ``benchmarks/modes.py`` for the measured ratio).

Each mode is labelled by its circumferential wave number n (largest Fourier coefficient of the
displacement along the tread-centre line), its dominant direction in cylindrical components about
the axle (radial / tangential / axial, mass-weighted over all nodes), and a rigid-body flag.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.elasticity import geometric_matrices, internal_force_and_tangent
from ..fe.model import FEModel
from ..rolling.convection import convective_matrices, spin_operator
from ..static.equilibrium import Equilibrium, solve_inflation
from ..static.road_contact import road_for
from .eigensolvers import mass_operator, solve_eigen
from .fields import (
    MODE_COLUMNS,
    MODE_PAIRS,
    MODES,
    dataclass_from_arrays,
    dataclass_to_arrays,
    select_modes,
)
from .mirror import factor_mirror, split_for_solves

__all__ = [
    "ModalBasis",
    "RoadLinearisation",
    "RotatingOperators",
    "compute_modes",
    "label_modes",
    "mac",
    "modal_basis",
]

log = logging.getLogger(__name__)

RIGID_BODY_HZ = 1e-2
"""Modes below this frequency (Hz) are flagged as rigid-body modes."""

DIRECTIONS = ("radial", "tangential", "axial")


@dataclass(frozen=True, eq=False)
class RotatingOperators:
    """Projected Eulerian operators of a basis and the hub-force rows (see
    :mod:`tyremodal.solver.rolling.convection`); m is the number of modes, dim the space dimension.

    Attributes
    ----------
    spin : ndarray, shape (m, m)
        ΦᵀM(e_z×)Φ (kg), the spin operator (Cartesian-frame damping term).
    convective : ndarray, shape (m, m), optional
        ΦᵀBΦ (kg/rad, skew); the gyroscopic matrix is G = 2Ω ΦᵀBΦ. None: not projected (an
        imported basis without the model's geometry).
    convective2 : ndarray, shape (m, m), optional
        ΦᵀW̃Φ (kg/rad², symmetric); the convective stiffness is W = Ω² ΦᵀW̃Φ.
    centrifugal : ndarray, shape (m, m), optional
        Projected geometric stiffness ΦᵀK_σΦ of the centrifugal prestress per unit Ω² (kg) (see
        :func:`centrifugal_stiffness`); the rotating model adds Ω² times it on request.
    hub_stiffness, hub_mass, hub_convective, hub_w : ndarray, shape (dim, m), optional
        Force of the tyre on the hub per unit modal coordinate, by term:
        ``F_hub = hub_stiffness η + hub_mass η̈ + 2Ω hub_convective η̇ − Ω² hub_w η`` (N per
        unit η; units N, kg, kg/rad and kg/rad² per unit η respectively).
    state_speed : float
        Ω_s (rad/s) of the spinning state the basis is about (0: not spinning); the linear
        prestress model is ``Λ + (Ω² − Ω_s²) ΦᵀK_σΦ``.
    spin_range : (float, float) or None
        Speeds (rad/s) between which that linear model is within 0.5 % of the consistent
        spinning state (:func:`tyremodal.solver.rolling.spinning.with_certified_range`);
        ``rotating_model(prestress="auto")`` refuses outside. None: not measured.
    """

    spin: np.ndarray = field(metadata=MODE_PAIRS)
    convective: np.ndarray | None = field(default=None, metadata=MODE_PAIRS)
    convective2: np.ndarray | None = field(default=None, metadata=MODE_PAIRS)
    centrifugal: np.ndarray | None = field(default=None, metadata=MODE_PAIRS)
    hub_stiffness: np.ndarray | None = field(default=None, metadata=MODE_COLUMNS)
    hub_mass: np.ndarray | None = field(default=None, metadata=MODE_COLUMNS)
    hub_convective: np.ndarray | None = field(default=None, metadata=MODE_COLUMNS)
    hub_w: np.ndarray | None = field(default=None, metadata=MODE_COLUMNS)
    state_speed: float = 0.0
    spin_range: tuple | None = None

    @property
    def has_hub(self) -> bool:
        """True when the four hub-force rows are there."""
        return self.hub_stiffness is not None


@dataclass(frozen=True, eq=False)
class RoadLinearisation:
    """Road contact candidates of a basis, linearised about its static state (nc candidates).

    Attributes
    ----------
    nodes : ndarray of int, shape (nc,)
        Candidate contact nodes.
    springs : ndarray, shape (nc,)
        Linearised road spring k_j at each candidate (N/m): the bed spring where the node is in
        contact in the static state, 0 elsewhere.
    penetration : ndarray, shape (nc,)
        Static penetration g_j of each candidate (m), positive in contact; for an unloaded state
        the gap to a road touching the lowest tread node (≤ 0).
    bed : ndarray, shape (nc,)
        Bed spring of each candidate whether in contact or not (N/m).
    area : ndarray, shape (nc,)
        Tributary length (ring, m) or area (torus, m²) of each candidate.
    rolling_load : ndarray, shape (4, m), optional
        Projections [ΦᵀW̃u_d, ΦᵀBu_d, ΦᵀM(e_z×)u_d, ΦᵀK_σu_d] of the road's static deformation
        u_d (loaded minus inflated state, m), K_σ the centrifugal prestress stiffness per unit
        Ω²: the steady convective load on a rolling loaded tyre (see
        :func:`tyremodal.solver.rolling.steady_load.steady_rolling_force`). None for an unloaded
        state.
    """

    nodes: np.ndarray
    springs: np.ndarray
    penetration: np.ndarray
    bed: np.ndarray
    area: np.ndarray
    rolling_load: np.ndarray | None = field(default=None, metadata=MODE_COLUMNS)


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Modes of a tyre model about a static state (m modes).

    The per-mode arrays are declared with their mode axes (field metadata), from which
    :meth:`select` and the storage (:meth:`arrays`, :meth:`from_arrays`) are derived.

    Attributes
    ----------
    model : str
        Preset name.
    omega : ndarray, shape (m,)
        Natural angular frequencies ω (rad/s), ascending; rigid-body modes ~0.
    shapes : ndarray, shape (ndof, m)
        Mass-normalised mode shapes on all DOFs (zeros at clamped DOFs), ``shapes[dof, mode]``
        (m per unit modal coordinate, ΦᵀMΦ = I with M in kg).
    coords : ndarray, shape (nnodes, dim)
        Reference node coordinates (m); DOF ``dim*node + c`` is component c of that node.
    free_dofs : ndarray of int
        Unconstrained DOFs.
    n : ndarray of int, shape (m,)
        Circumferential wave number of each mode.
    direction : tuple of str
        Dominant direction of each mode: "radial", "tangential" or "axial".
    rigid : ndarray of bool, shape (m,)
        Rigid-body flag (f < 0.01 Hz).
    tread_nodes : ndarray of int
        The tread-centre line, by angle (``tread_beta``, rad).
    tread_beta : ndarray
        Angle (rad) of each tread-centre node.
    pressure : float
        Inflation pressure of the state (Pa).
    static_displacement : ndarray, shape (nnodes, dim), optional
        Displacement of the static state the basis is about, from the reference mesh (m).
    road_height : float or None
        Road plane y = h of a loaded state (m).
    deflection, load : float
        Road rise δ (m) and contact force F (N) of the state (0 when unloaded).
    includes_road : bool
        True when the road springs are inside the eigenproblem (the "tyre on the road" modes).
    rotating : RotatingOperators or None
        Projected Eulerian operators and hub rows; None for a basis without them (measured).
    road : RoadLinearisation or None
        Road contact candidates; None when the basis has none (a free ring has no hub to push
        against; imported bases). An unloaded state has candidates with zero springs.
    info : dict
        Provenance: DOF count, timings, solver, state summary (not stored with the arrays).
    """

    model: str
    omega: np.ndarray = field(metadata=MODES)
    shapes: np.ndarray = field(metadata=MODE_COLUMNS)
    coords: np.ndarray
    free_dofs: np.ndarray
    n: np.ndarray = field(metadata=MODES)
    direction: tuple = field(metadata=MODES)
    rigid: np.ndarray = field(metadata=MODES)
    tread_nodes: np.ndarray
    tread_beta: np.ndarray
    pressure: float = 0.0
    static_displacement: np.ndarray | None = None
    road_height: float | None = None
    deflection: float = 0.0
    load: float = 0.0
    includes_road: bool = False
    rotating: RotatingOperators | None = None
    road: RoadLinearisation | None = None
    info: dict = field(default_factory=dict)

    def road_stiffness(self) -> np.ndarray:
        """Reduced linearised road stiffness Φ_yᵀ diag(k_j) Φ_y at the active nodes (m×m, N/m
        per unit modal coordinate squared).

        Zero for a basis without road candidates, and zero when the road is already inside the
        basis's own eigenproblem (never count the road springs twice).
        """
        m = self.nmodes
        road = self.road
        if road is None or road.nodes.size == 0 or self.includes_road:
            return np.zeros((m, m))
        rows = self.shapes[self.dim * road.nodes + 1]
        return rows.T @ (road.springs[:, None] * rows)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies f = ω / 2π (Hz)."""
        return self.omega / (2 * np.pi)

    @property
    def dim(self) -> int:
        return self.coords.shape[1]

    @property
    def ndof(self) -> int:
        return self.shapes.shape[0]

    @property
    def nmodes(self) -> int:
        return self.omega.size

    @property
    def rigid_body_modes(self) -> int:
        return int(self.rigid.sum())

    def select(self, index) -> ModalBasis:
        """A basis with a subset of the modes (index array or boolean mask); every field
        declared with mode axes (see :mod:`tyremodal.solver.eigen.fields`) is indexed."""
        return select_modes(self, np.arange(self.nmodes)[index])

    def elastic(self) -> ModalBasis:
        """The basis without its rigid-body modes (the default for rotating models)."""
        return self.select(~self.rigid)

    def to_dict(self) -> dict:
        """JSON-ready summary of the elastic modes (the CLI's ``--json`` object)."""
        el = ~self.rigid
        return {
            "model": self.model,
            "dof": int(self.free_dofs.size),
            "rigid_body_modes": self.rigid_body_modes,
            "frequencies_hz": [float(f) for f in self.frequencies_hz[el]],
            "n": [int(k) for k in self.n[el]],
            "direction": [d for d, e in zip(self.direction, el, strict=True) if e],
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays to store (``.npz``): every field but ``info``, nested parts as
        ``rotating.convective``, ``road.nodes``, ... (None fields left out)."""
        return dataclass_to_arrays(self)

    @classmethod
    def from_arrays(cls, a, info: dict | None = None) -> ModalBasis:
        """The basis stored by :meth:`arrays`.

        Raises
        ------
        TypeError
            When a required field is missing (an entry of another layout).
        """
        return dataclass_from_arrays(cls, a, info={} if info is None else info)


def mac(a: np.ndarray, b: np.ndarray, m: sp.spmatrix | np.ndarray | None = None) -> np.ndarray:
    """Modal assurance criterion between two sets of (possibly complex) shapes.

    ``MAC[i, j] = |a_iᴴ M b_j|² / ((a_iᴴ M a_i)(b_jᴴ M b_j))`` with M = I when not given.

    Parameters
    ----------
    a, b : ndarray, shape (ndof, na) and (ndof, nb)
    m : matrix, optional
        Weighting (mass) matrix.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    mb = b if m is None else m @ b
    ma = a if m is None else m @ a
    cross = a.conj().T @ mb
    na = np.real(np.einsum("ij,ij->j", a.conj(), ma))
    nb = np.real(np.einsum("ij,ij->j", b.conj(), mb))
    return np.abs(cross) ** 2 / np.outer(na, nb)


def modal_basis(model: FEModel, omega: np.ndarray, shapes: np.ndarray, **fields) -> ModalBasis:
    """A :class:`ModalBasis` of ``model``'s modes, the fields that follow from the model filled in.

    The preset name, node coordinates, free DOFs and tread line come from ``model``; the wave
    number and direction of each mode from :func:`label_model_modes`; the rigid-body flag from
    f = ω/2π < :data:`RIGID_BODY_HZ`. Used by :func:`compute_modes` and the reduced model's
    online stage (:func:`tyremodal.solver.eigen.reduced.reduced_basis`).

    Parameters
    ----------
    model : FEModel
    omega : ndarray, shape (m,)
        Angular frequencies ω (rad/s), ascending.
    shapes : ndarray, shape (ndof, m)
        Mass-normalised shapes on all DOFs of ``model``.
    **fields
        The other :class:`ModalBasis` fields (state, operators, road, info).
    """
    n, direction = label_model_modes(model, shapes)
    return ModalBasis(
        model=model.name,
        omega=omega,
        shapes=shapes,
        coords=model.coords,
        free_dofs=model.free_dofs,
        n=n,
        direction=direction,
        rigid=omega / (2 * np.pi) < RIGID_BODY_HZ,
        tread_nodes=model.tread_nodes,
        tread_beta=model.tread_beta,
        **fields,
    )


def cylindrical_components(coords: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Cylindrical components (r, θ, z) of nodal vectors, shape (3, nnodes, nmodes)."""
    dim = coords.shape[1]
    u = shapes.reshape(coords.shape[0], dim, -1)
    r = np.hypot(coords[:, 0], coords[:, 1])
    c, s = coords[:, 0] / r, coords[:, 1] / r
    ur = c[:, None] * u[:, 0] + s[:, None] * u[:, 1]
    ut = -s[:, None] * u[:, 0] + c[:, None] * u[:, 1]
    uz = u[:, 2] if dim == 3 else np.zeros_like(ur)
    return np.stack([ur, ut, uz])


def angle_weights(beta: np.ndarray) -> np.ndarray:
    """Trapezoidal weights of sorted periodic angles."""
    nxt = np.roll(beta, -1)
    nxt[-1] += 2 * np.pi
    prv = np.roll(beta, 1)
    prv[0] -= 2 * np.pi
    return 0.5 * (nxt - prv)


def node_masses(model: FEModel) -> np.ndarray:
    """Row-sum (lumped) mass of each node, one component (kg)."""
    return np.asarray(model.mass.sum(axis=1)).ravel().reshape(-1, model.dim)[:, 0]


def label_modes(
    coords: np.ndarray,
    shapes: np.ndarray,
    tread_nodes: np.ndarray,
    tread_beta: np.ndarray,
    node_mass: np.ndarray,
) -> tuple[np.ndarray, tuple]:
    """Wave number n and dominant direction of each mode (see module docstring).

    Returns
    -------
    n : ndarray of int, shape (nmodes,)
    direction : tuple of str
    """
    cyl = cylindrical_components(coords, shapes)
    energy = np.einsum("n,cnm->cm", node_mass, np.abs(cyl) ** 2)
    direction = tuple(DIRECTIONS[i] for i in np.argmax(energy, axis=0))
    tread = cyl[:, tread_nodes]  # (3, nbeta, nmodes)
    w = angle_weights(tread_beta)
    nmax = tread_beta.size // 2
    k = np.arange(nmax + 1)
    basis = np.exp(-1j * np.outer(k, tread_beta)) * w  # (nk, nbeta)
    coef = np.einsum("kb,cbm->ckm", basis, tread)
    spectrum = (np.abs(coef) ** 2).sum(axis=0)  # (nk, nmodes)
    return np.argmax(spectrum, axis=0), direction


def label_model_modes(model: FEModel, shapes: np.ndarray) -> tuple[np.ndarray, tuple]:
    """:func:`label_modes` on the model's own geometry: its node coordinates (m), tread line
    and lumped node masses (kg, :func:`node_masses`).

    Parameters
    ----------
    model : FEModel
    shapes : ndarray, shape (ndof, nmodes)
        Mode shapes on all DOFs of ``model``.

    Returns
    -------
    n : ndarray of int, shape (nmodes,)
    direction : tuple of str
    """
    return label_modes(
        model.coords, shapes, model.tread_nodes, model.tread_beta, node_masses(model)
    )


def component_sum(dim: int, ndof: int, rows: np.ndarray) -> sp.csr_matrix:
    """(dim × ndof) matrix summing the given DOFs by Cartesian component."""
    comp = rows % dim
    return sp.csr_matrix((np.ones(rows.size), (comp, rows)), shape=(dim, ndof))


def centrifugal_stiffness(
    model: FEModel,
    state: Equilibrium,
    phi: np.ndarray,
    *,
    static_solve: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Φᵀ K_σ Φ of the centrifugal prestress per unit Ω² (kg) (:func:`centrifugal_geometric`
    projected).
    """
    r = phi.T @ (centrifugal_geometric(model, state, static_solve=static_solve) @ phi)
    return 0.5 * (r + r.T)


def centrifugal_geometric(
    model: FEModel,
    state: Equilibrium,
    *,
    static_solve: Callable[[np.ndarray], np.ndarray] | None = None,
) -> sp.csr_matrix:
    """K_σ: geometric stiffness of the centrifugal prestress per unit Ω² (kg), full DOFs.

    The steady centrifugal load of the reference, Ω² M X_⊥ (X_⊥: in-plane position), is applied
    to the tangent of the state (a linear solve; an unclamped ring's self-equilibrated load is
    solved with its rigid-body fields constrained) and the geometric stiffness of the resulting
    stress is projected. The load's dependence on the displacement is already in W. With the
    ``static_solve`` (free-DOF b -> K⁻¹ b for a load with the state's symmetry, from the eigen
    solve: one sector, or the even half) the solve reuses what the eigen-solve set up.
    """
    x = model.coords.copy()
    if model.dim == 3:
        x[:, 2] = 0.0
    f = model.mass @ x.ravel()
    free = model.free_dofs
    K = model.restrict(state.tangent)
    rhs = f[free]
    if model.fixed_dofs.size == 0 and model.foundation.nnz == 0:
        c = sp.csr_matrix(model.rigid_body_vectors()[free])
        K = sp.bmat([[K, c], [c.T, None]], format="csc")
        rhs = np.concatenate([rhs, np.zeros(c.shape[1])])
    u = np.zeros(model.ndof)
    if static_solve is not None and K.shape[0] == free.size:
        u[free] = static_solve(rhs)
    elif K.shape[0] == free.size:  # supported: positive definite (the even half if mirrored)
        u[free] = factor_mirror(sp.csc_matrix(K), split_for_solves(model)).solve(rhs)
    else:  # bordered by the rigid-body constraints (zero diagonal block): pivoting
        u[free] = spla.spsolve(sp.csc_matrix(K), rhs)[: free.size]
    # linear stress of u: evaluate at a tiny multiple so the quadratic strain terms vanish
    scale = 1e-6 / max(np.abs(u).max(), 1e-300)
    _, _, stress, _ = internal_force_and_tangent(
        model.quad, model.material, scale * u.reshape(-1, model.dim), tangent=False
    )
    return model.pattern.assemble(geometric_matrices(model.quad, model.material, stress / scale))


def _project(phi: np.ndarray, xphi: np.ndarray, parity: np.ndarray | None) -> np.ndarray:
    """Φᵀ(XΦ) (m × m); block-diagonal by ``parity`` when X is checked not to couple the groups
    (|φ_oᵀ X φ_e| ≤ 1e-11 ‖φ_o‖‖Xφ_e‖ on random combinations, both ways)."""
    if parity is None:
        return phi.T @ xphi
    groups = [np.flatnonzero(parity == s) for s in (1, -1)]
    if min(g.size for g in groups) == 0:
        return phi.T @ xphi
    rng = np.random.default_rng(0)
    for a, b in (groups, groups[::-1]):
        xa = xphi[:, a] @ rng.standard_normal(a.size)
        pb = phi[:, b] @ rng.standard_normal(b.size)
        if abs(pb @ xa) > 1e-11 * np.linalg.norm(pb) * np.linalg.norm(xa):
            return phi.T @ xphi  # X couples the parities: the full product
    out = np.zeros((phi.shape[1], phi.shape[1]))
    for g in groups:
        out[np.ix_(g, g)] = phi[:, g].T @ xphi[:, g]
    return out


def project_rotating_operators(
    model: FEModel,
    state: Equilibrium,
    shapes: np.ndarray,
    *,
    static_solve: Callable[[np.ndarray], np.ndarray] | None = None,
    parity: np.ndarray | None = None,
) -> tuple[RotatingOperators, np.ndarray | None]:
    """Projected Eulerian operators and hub-force rows of a basis, and its rolling load.

    With ``parity`` (the mirror parity ±1 of each mode, from the ``"mirror"`` eigen-solve) the
    dense projections ΦᵀXΦ are formed block by block: B, W̃, M(e_z×) and K_σ of a mirror-symmetric
    state map even fields to even and odd to odd, so the even–odd blocks are zero and half the
    flops of the products go (checked on random combinations of each pair of groups; where the
    check fails the full product is formed).

    Parameters
    ----------
    model : FEModel
    state : Equilibrium
        The static state of the basis.
    shapes : ndarray, shape (ndof, m)
        Mode shapes on all DOFs.
    static_solve : callable, optional
        See :func:`centrifugal_geometric`.
    parity : ndarray of ±1, shape (m,), optional
        Mirror parity of each mode (see above).

    Returns
    -------
    operators : RotatingOperators
        With ``state_speed`` 0 and no ``spin_range`` (the caller sets them).
    rolling_load : ndarray, shape (4, m) or None
        :attr:`RoadLinearisation.rolling_load` of a loaded state; None when unloaded.
    """
    B, Wt = convective_matrices(model)
    E = spin_operator(model.ndof, model.dim)
    M = model.mass
    phi = shapes

    def project(X):
        return _project(phi, X @ phi, parity)

    convective = project(B)
    convective2 = project(Wt)
    if model.fixed_dofs.size:  # clamped rim: minus the reactions at the clamped DOFs
        S = component_sum(model.dim, model.ndof, model.fixed_dofs)
        rows = [-((S @ A) @ phi) for A in (state.tangent, M, B, Wt)]  # S A: a few rows
    else:  # foundation springs pull the rim along the ring's displacement
        S = component_sum(model.dim, model.ndof, np.arange(model.ndof))
        zero = np.zeros((model.dim, phi.shape[1]))
        rows = [S @ (model.foundation @ phi), zero, zero, zero]
    kg = centrifugal_geometric(model, state, static_solve=static_solve)
    cent = project(kg)
    operators = RotatingOperators(
        spin=_project(phi, mass_operator(M, model.dim) @ (E @ phi), parity),
        convective=0.5 * (convective - convective.T),
        convective2=0.5 * (convective2 + convective2.T),
        centrifugal=0.5 * (cent + cent.T),
        hub_stiffness=rows[0],
        hub_mass=rows[1],
        hub_convective=rows[2],
        hub_w=rows[3],
    )
    rolling_load = None
    if state.reference_displacement is not None:
        ud = (state.displacement - state.reference_displacement).ravel()
        rolling_load = np.stack(
            [phi.T @ (Wt @ ud), phi.T @ (B @ ud), phi.T @ (M @ (E @ ud)), phi.T @ (kg @ ud)]
        )
    return operators, rolling_load


def road_linearisation(
    model: FEModel, state: Equilibrium, *, rolling_load: np.ndarray | None = None
) -> RoadLinearisation | None:
    """Road candidates of a basis about ``state``: the loaded state's contact, or for an unloaded
    state the candidates with their gap to a road touching the lowest tread node (negative
    penetration, zero springs).

    Parameters
    ----------
    model : FEModel
    state : Equilibrium
    rolling_load : ndarray, shape (4, m), optional
        From :func:`project_rotating_operators`.

    Returns
    -------
    RoadLinearisation or None
        None for a free ring (no hub to push against).
    """
    c = state.contact
    if c is None:
        if model.dim == 2 and model.fixed_dofs.size == 0 and model.foundation.nnz == 0:
            return None
        road = road_for(model)
        y = model.coords[road.nodes, 1] + state.displacement[road.nodes, 1]
        return RoadLinearisation(
            nodes=road.nodes,
            springs=np.zeros(road.nodes.size),
            penetration=y.min() - y,
            bed=road.stiffness,
            area=road.area,
            rolling_load=rolling_load,
        )
    return RoadLinearisation(
        nodes=c.road.nodes,
        springs=np.where(c.active, c.road.stiffness, 0.0),
        penetration=c.penetration,
        bed=c.road.stiffness,
        area=c.road.area,
        rolling_load=rolling_load,
    )


def compute_modes(
    model: FEModel,
    state: Equilibrium | None = None,
    *,
    n_modes: int = 40,
    method: str = "auto",
    sigma: float | None = None,
    tol: float = 1e-10,
    with_road: bool = False,
    verify: bool = False,
) -> ModalBasis:
    """Lowest modes of a model about a static state.

    Parameters
    ----------
    model : FEModel
        The FE model.
    state : Equilibrium, optional
        The static state (its tangent stiffness is used). Default: the preset's inflated state
        (the reference state when the preset has no pressure).
    n_modes : int
        Number of modes, rigid-body modes included.
    method : {"auto", "cyclic", "mirror", "mirror-arpack", "splu", "cholespy", "scipy-default"}
        ``"auto"`` (default): ``"cyclic"`` when the model and its state are cyclically symmetric
        (uniform mesh, no road; checked on the matrices, see :mod:`tyremodal.solver.eigen.cyclic`),
        else ``"mirror"`` when they are mirror symmetric (a loaded tyre on a flat road, see
        :mod:`tyremodal.solver.eigen.mirror`), else ``"splu"``. ``"cyclic"``: one sector-sized
        problem per harmonic; ``"mirror"``: the even and odd halves (each an error when the symmetry
        is missing). The full-size shift-invert Lanczos solves factorise
        K - σM by SuperLU with MMD ordering in symmetric mode (``"splu"``);
        sparse Cholesky by CHOLMOD through the optional ``cholespy`` package (falls back to
        "splu" when K - σM is not positive definite); or scipy's default ``eigsh(sigma=...)``
        path (baseline for benchmarks).
    sigma : float, optional
        Shift (rad²/s²); default slightly below zero so that K - σM is positive definite even with
        rigid-body modes.
    tol : float
        ARPACK's relative tolerance on the Ritz values (0: machine precision). The default
        1e-10 gives the seed torus's 200 loaded frequencies to 2e-14 of the machine-precision
        run, about 10 % faster.
    with_road : bool
        Put the linearised road springs of a loaded state into the eigenproblem (the thesis's
        chapter-4 "tyre on the road" modes). Off by default: the structural basis excludes them
        and the frequency-domain and transient models add the road explicitly.
    verify : bool
        ``"mirror"`` only: confirm by Sylvester's law of inertia that no mode below the highest
        returned one is missing (one extra factorisation per half; raises
        :class:`tyremodal.solver.eigen.block.MissedModesError` otherwise).
    """
    if n_modes < 1:
        raise ValueError(f"n_modes = {n_modes} must be >= 1")
    nfree = model.free_dofs.size
    if n_modes >= nfree - 1:
        raise ValueError(f"n_modes = {n_modes} must be smaller than the {nfree - 1} free DOFs")
    t0 = time.perf_counter()
    if state is None:
        state = solve_inflation(model)
    t_state = time.perf_counter() - t0
    tangent = state.tangent
    if with_road and state.contact is not None:
        road = state.contact.road
        springs = np.where(state.contact.active, road.stiffness, 0.0)
        d = road.dofs()
        tangent = tangent + sp.csr_matrix((springs, (d, d)), shape=tangent.shape)
    K = model.restrict(tangent).tocsc()
    M = model.restrict(model.mass).tocsc()
    if sigma is None:
        # a shift well below the lowest elastic eigenvalue keeps K - σM positive definite
        diag_ratio = np.median(K.diagonal() / M.diagonal())
        sigma = -1e-6 * diag_ratio
    t1 = time.perf_counter()
    sol = solve_eigen(model, K, M, n_modes, method=method, sigma=sigma, tol=tol, verify=verify)
    vals, vecs, method = sol.eigenvalues, sol.vectors, sol.method
    t_eig = time.perf_counter() - t1
    order = np.argsort(vals, kind="stable")
    vals, vecs = vals[order], vecs[:, order]
    # mass-normalise exactly (ARPACK's M-orthonormality is to its tolerance)
    vecs = vecs / np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    omega = np.sqrt(np.clip(vals, 0.0, None))
    shapes = model.expand(vecs)
    ops, rolling_load = project_rotating_operators(
        model,
        state,
        shapes,
        static_solve=sol.static_solve,
        parity=None if sol.parity is None else sol.parity[order],
    )
    log.info("modes of %s: %d DOF, eigen %.2f s", model.name, nfree, t_eig)
    return modal_basis(
        model,
        omega,
        shapes,
        pressure=state.pressure,
        static_displacement=state.displacement.copy(),
        road_height=None if state.contact is None else float(state.contact.road_height),
        deflection=0.0 if state.contact is None else float(state.contact.deflection),
        load=0.0 if state.contact is None else float(state.contact.total_force),
        rotating=replace(ops, state_speed=float(state.speed)),
        road=road_linearisation(model, state, rolling_load=rolling_load),
        includes_road=bool(with_road and state.contact is not None),
        info={
            "dof": int(nfree),
            "method": method,
            "sigma": float(sigma),
            "state_seconds": t_state,
            "eigen_seconds": t_eig,
            "min_eigenvalue": float(vals[0]),
            **({} if sol.harmonic is None else {"harmonic": sol.harmonic[order].tolist()}),
        },
    )
