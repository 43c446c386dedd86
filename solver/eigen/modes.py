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
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.elasticity import geometric_matrices, internal_force_and_tangent
from ..fe.model import FEModel
from ..rolling.convection import convective_matrices, spin_operator
from ..static.equilibrium import Equilibrium, solve_inflation
from ..static.road_contact import road_for
from .eigensolvers import mass_operator, solve_eigen
from .mirror import factor_mirror, split_for_solves

__all__ = ["ModalBasis", "compute_modes", "label_modes", "mac"]

log = logging.getLogger(__name__)

RIGID_BODY_HZ = 1e-2
"""Modes below this frequency (Hz) are flagged as rigid-body modes."""

DIRECTIONS = ("radial", "tangential", "axial")


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Modes of a tyre model about a static state.

    Attributes
    ----------
    model : str
        Preset name.
    omega : ndarray, shape (nmodes,)
        Natural angular frequencies ω (rad/s), ascending; rigid-body modes ~0.
    shapes : ndarray, shape (ndof, nmodes)
        Mass-normalised mode shapes on all DOFs (zeros at clamped DOFs), ``shapes[dof, mode]``.
    coords : ndarray, shape (nnodes, dim)
        Reference node coordinates (m); DOF ``dim*node + c`` is component c of that node.
    free_dofs : ndarray of int
        Unconstrained DOFs.
    n : ndarray of int, shape (nmodes,)
        Circumferential wave number of each mode.
    direction : tuple of str
        Dominant direction of each mode: "radial", "tangential" or "axial".
    rigid : ndarray of bool, shape (nmodes,)
        Rigid-body flag (f < 0.01 Hz).
    tread_nodes : ndarray of int
        The tread-centre line, by angle (``tread_beta``, rad).
    pressure : float
        Inflation pressure of the state (Pa).
    convective, convective2, spin : ndarray, shape (nmodes, nmodes)
        Projected Eulerian operators ΦᵀBΦ (skew), ΦᵀW̃Φ and ΦᵀM(e_z×)Φ (see
        :mod:`solver.rolling.convection`); the rotating model builds G = 2Ω ΦᵀBΦ, W = Ω² ΦᵀW̃Φ and
        the rotating damping from them.
    hub : ndarray, shape (4, dim, nmodes)
        Force of the tyre on the hub per unit modal coordinate, split as the coefficients of
        (u, ü, Ω u̇ ... ) terms: rows [K, M, B, W̃] so that
        ``F_hub = hub[0] η + hub[1] η̈ + 2Ω hub[2] η̇ - Ω² hub[3] η`` (N).
    road_nodes : ndarray of int, optional
        Candidate contact nodes of a loaded state (empty when unloaded).
    road_springs : ndarray, optional
        Linearised road spring k_j at each candidate node: the bed spring where the node is in
        contact in the static state, 0 elsewhere (N/m).
    road_penetration : ndarray, optional
        Static penetration g_j of each candidate node (m), positive in contact.
    road_bed : ndarray, optional
        Bed spring of each candidate node whether in contact or not (N/m).
    road_area : ndarray, optional
        Tributary length (ring, m) or area (torus, m²) of each candidate node.
    rolling_load : ndarray, shape (4, nmodes), optional
        Projections [ΦᵀW̃u_d, ΦᵀBu_d, ΦᵀM(e_z×)u_d, ΦᵀK_σu_d] of the road's static deformation
        u_d (loaded minus inflated state), K_σ the centrifugal prestress stiffness per unit Ω²:
        the steady convective load on a rolling loaded tyre (see
        :func:`solver.rolling.steady_load.steady_rolling_force`).
    deflection, load : float
        Road rise δ (m) and contact force F (N) of the state (0 when unloaded).
    centrifugal : ndarray, shape (nmodes, nmodes), optional
        Projected geometric stiffness of the centrifugal prestress per unit Ω² (see
        :func:`centrifugal_stiffness`); the rotating model adds Ω² times it on request.
    state_speed : float
        Ω_s (rad/s) of the spinning state the basis is about (0: not spinning); the linear
        prestress model is ``Λ + (Ω² − Ω_s²) ΦᵀK_σΦ``.
    spin_range : (float, float) or None
        Speeds (rad/s) between which that linear model is within 0.5 % of the consistent
        spinning state (:func:`solver.rolling.spinning.with_certified_range`);
        ``rotating_model(prestress="auto")`` refuses outside. None: not measured.
    static_displacement : ndarray, shape (nnodes, dim), optional
        Displacement of the static state the basis is about, from the reference mesh (m).
    road_height : float or None
        Road plane y = h of a loaded state (m).
    includes_road : bool
        True when the road springs are inside the eigenproblem (the "tyre on the road" modes).
    info : dict
        Provenance: DOF count, timings, solver, state summary.
    """

    model: str
    omega: np.ndarray
    shapes: np.ndarray
    coords: np.ndarray
    free_dofs: np.ndarray
    n: np.ndarray
    direction: tuple
    rigid: np.ndarray
    tread_nodes: np.ndarray
    tread_beta: np.ndarray
    pressure: float = 0.0
    convective: np.ndarray | None = None
    convective2: np.ndarray | None = None
    spin: np.ndarray | None = None
    hub: np.ndarray | None = None
    road_nodes: np.ndarray | None = None
    road_springs: np.ndarray | None = None
    road_penetration: np.ndarray | None = None
    road_bed: np.ndarray | None = None
    road_area: np.ndarray | None = None
    rolling_load: np.ndarray | None = None
    centrifugal: np.ndarray | None = None
    state_speed: float = 0.0
    spin_range: tuple | None = None
    static_displacement: np.ndarray | None = None
    road_height: float | None = None
    deflection: float = 0.0
    load: float = 0.0
    includes_road: bool = False
    info: dict = field(default_factory=dict)

    _OPERATORS = (
        "convective",
        "convective2",
        "spin",
        "hub",
        "rolling_load",
        "static_displacement",
        "centrifugal",
    )
    _ROAD = ("road_nodes", "road_springs", "road_penetration", "road_bed", "road_area")

    def road_stiffness(self) -> np.ndarray:
        """Reduced linearised road stiffness Φ_yᵀ diag(k_j) Φ_y at the active nodes (m×m).

        Zero for an unloaded basis, and zero when the road is already inside the basis's own
        eigenproblem (never count the road springs twice).
        """
        m = self.nmodes
        if self.road_nodes is None or self.road_nodes.size == 0 or self.includes_road:
            return np.zeros((m, m))
        rows = self.shapes[self.dim * self.road_nodes + 1]
        return rows.T @ (self.road_springs[:, None] * rows)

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
        """A basis with a subset of the modes (index array or boolean mask)."""
        idx = np.arange(self.nmodes)[index]

        def sub2(a):
            return None if a is None else a[np.ix_(idx, idx)]

        return ModalBasis(
            model=self.model,
            omega=self.omega[idx],
            shapes=self.shapes[:, idx],
            coords=self.coords,
            free_dofs=self.free_dofs,
            n=self.n[idx],
            direction=tuple(self.direction[i] for i in idx),
            rigid=self.rigid[idx],
            tread_nodes=self.tread_nodes,
            tread_beta=self.tread_beta,
            pressure=self.pressure,
            convective=sub2(self.convective),
            convective2=sub2(self.convective2),
            spin=sub2(self.spin),
            hub=None if self.hub is None else self.hub[:, :, idx],
            road_nodes=self.road_nodes,
            road_springs=self.road_springs,
            road_penetration=self.road_penetration,
            road_bed=self.road_bed,
            road_area=self.road_area,
            rolling_load=None if self.rolling_load is None else self.rolling_load[:, idx],
            centrifugal=sub2(self.centrifugal),
            state_speed=self.state_speed,
            spin_range=self.spin_range,
            static_displacement=self.static_displacement,
            road_height=self.road_height,
            deflection=self.deflection,
            load=self.load,
            includes_road=self.includes_road,
            info=dict(self.info),
        )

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
        """The arrays to store (``.npz``), with the scalars and labels."""
        return {
            "model": np.array(self.model),
            "omega": self.omega,
            "shapes": self.shapes,
            "coords": self.coords,
            "free_dofs": self.free_dofs,
            "n": self.n,
            "direction": np.array(self.direction),
            "rigid": self.rigid,
            "tread_nodes": self.tread_nodes,
            "tread_beta": self.tread_beta,
            "pressure": np.array(self.pressure),
            **{
                k: getattr(self, k)
                for k in (*self._OPERATORS, *self._ROAD)
                if getattr(self, k) is not None
            },
            **({} if self.road_height is None else {"road_height": np.array(self.road_height)}),
            "state_speed": np.array(self.state_speed),
            **({} if self.spin_range is None else {"spin_range": np.array(self.spin_range)}),
            "deflection": np.array(self.deflection),
            "load": np.array(self.load),
            "includes_road": np.array(self.includes_road),
        }

    @classmethod
    def from_arrays(cls, a, info: dict | None = None) -> ModalBasis:
        return cls(
            model=str(a["model"]),
            omega=np.asarray(a["omega"]),
            shapes=np.asarray(a["shapes"]),
            coords=np.asarray(a["coords"]),
            free_dofs=np.asarray(a["free_dofs"]),
            n=np.asarray(a["n"]),
            direction=tuple(str(d) for d in a["direction"]),
            rigid=np.asarray(a["rigid"], dtype=bool),
            tread_nodes=np.asarray(a["tread_nodes"]),
            tread_beta=np.asarray(a["tread_beta"]),
            pressure=float(a["pressure"]),
            convective=np.asarray(a["convective"]) if "convective" in a else None,
            convective2=np.asarray(a["convective2"]) if "convective2" in a else None,
            spin=np.asarray(a["spin"]) if "spin" in a else None,
            hub=np.asarray(a["hub"]) if "hub" in a else None,
            rolling_load=np.asarray(a["rolling_load"]) if "rolling_load" in a else None,
            centrifugal=np.asarray(a["centrifugal"]) if "centrifugal" in a else None,
            state_speed=float(a["state_speed"]) if "state_speed" in a else 0.0,
            spin_range=(tuple(float(x) for x in a["spin_range"]) if "spin_range" in a else None),
            static_displacement=(
                np.asarray(a["static_displacement"]) if "static_displacement" in a else None
            ),
            road_height=float(a["road_height"]) if "road_height" in a else None,
            **{k: (np.asarray(a[k]) if k in a else None) for k in cls._ROAD},
            deflection=float(a["deflection"]) if "deflection" in a else 0.0,
            load=float(a["load"]) if "load" in a else 0.0,
            includes_road=bool(a["includes_road"]) if "includes_road" in a else False,
            info={} if info is None else info,
        )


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


def project_rotating_operators(
    model: FEModel,
    state: Equilibrium,
    shapes: np.ndarray,
    *,
    static_solve: Callable[[np.ndarray], np.ndarray] | None = None,
) -> dict:
    """Projected Eulerian operators and hub-force rows of a basis (see :class:`ModalBasis`)."""
    B, Wt = convective_matrices(model)
    E = spin_operator(model.ndof, model.dim)
    M = model.mass
    phi = shapes
    out = {
        "convective": phi.T @ (B @ phi),
        "convective2": phi.T @ (Wt @ phi),
        "spin": phi.T @ (mass_operator(M, model.dim) @ (E @ phi)),
    }
    out["convective"] = 0.5 * (out["convective"] - out["convective"].T)
    out["convective2"] = 0.5 * (out["convective2"] + out["convective2"].T)
    if model.fixed_dofs.size:  # clamped rim: minus the reactions at the clamped DOFs
        S = component_sum(model.dim, model.ndof, model.fixed_dofs)
        rows = [-((S @ A) @ phi) for A in (state.tangent, M, B, Wt)]  # S A: a few rows
    else:  # foundation springs pull the rim along the ring's displacement
        S = component_sum(model.dim, model.ndof, np.arange(model.ndof))
        zero = np.zeros((model.dim, phi.shape[1]))
        rows = [S @ (model.foundation @ phi), zero, zero, zero]
    out["hub"] = np.stack(rows)
    kg = centrifugal_geometric(model, state, static_solve=static_solve)
    cent = phi.T @ (kg @ phi)
    out["centrifugal"] = 0.5 * (cent + cent.T)
    if state.reference_displacement is not None:
        ud = (state.displacement - state.reference_displacement).ravel()
        out["rolling_load"] = np.stack(
            [phi.T @ (Wt @ ud), phi.T @ (B @ ud), phi.T @ (M @ (E @ ud)), phi.T @ (kg @ ud)]
        )
    return out


def _road_fields(model: FEModel, state: Equilibrium) -> dict:
    """Road candidates of the basis: the loaded state's contact, or for an unloaded state the
    candidates with their gap to a road touching the lowest tread node (negative penetration)."""
    c = state.contact
    if c is None:
        if model.dim == 2 and model.fixed_dofs.size == 0 and model.foundation.nnz == 0:
            return {}  # a free ring has no hub to push against
        road = road_for(model)
        y = model.coords[road.nodes, 1] + state.displacement[road.nodes, 1]
        return {
            "road_nodes": road.nodes,
            "road_springs": np.zeros(road.nodes.size),
            "road_penetration": y.min() - y,
            "road_bed": road.stiffness,
            "road_area": road.area,
        }
    return {
        "road_nodes": c.road.nodes,
        "road_springs": np.where(c.active, c.road.stiffness, 0.0),
        "road_penetration": c.penetration,
        "road_bed": c.road.stiffness,
        "road_area": c.road.area,
        "deflection": c.deflection,
        "load": c.total_force,
    }


def compute_modes(
    model: FEModel,
    state: Equilibrium | None = None,
    *,
    n_modes: int = 40,
    method: str = "auto",
    sigma: float | None = None,
    tol: float = 1e-10,
    with_road: bool = False,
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
    method : {"auto", "cyclic", "mirror", "splu", "cholespy", "scipy-default"}
        ``"auto"`` (default): ``"cyclic"`` when the model and its state are cyclically symmetric
        (uniform mesh, no road; checked on the matrices, see :mod:`solver.eigen.cyclic`), else
        ``"mirror"`` when they are mirror symmetric (a loaded tyre on a flat road, see
        :mod:`solver.eigen.mirror`), else ``"splu"``. ``"cyclic"``: one sector-sized problem per
        harmonic; ``"mirror"``: the even and odd halves (each an error when the symmetry is
        missing). The full-size shift-invert Lanczos solves factorise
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
    sol = solve_eigen(model, K, M, n_modes, method=method, sigma=sigma, tol=tol)
    vals, vecs, method = sol.eigenvalues, sol.vectors, sol.method
    t_eig = time.perf_counter() - t1
    order = np.argsort(vals, kind="stable")
    vals, vecs = vals[order], vecs[:, order]
    # mass-normalise exactly (ARPACK's M-orthonormality is to its tolerance)
    vecs = vecs / np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    omega = np.sqrt(np.clip(vals, 0.0, None))
    rigid = omega / (2 * np.pi) < RIGID_BODY_HZ
    shapes = model.expand(vecs)
    n, direction = label_model_modes(model, shapes)
    ops = project_rotating_operators(model, state, shapes, static_solve=sol.static_solve)
    log.info("modes of %s: %d DOF, eigen %.2f s", model.name, nfree, t_eig)
    return ModalBasis(
        model=model.name,
        omega=omega,
        shapes=shapes,
        coords=model.coords,
        free_dofs=model.free_dofs,
        n=n,
        direction=direction,
        rigid=rigid,
        tread_nodes=model.tread_nodes,
        tread_beta=model.tread_beta,
        pressure=state.pressure,
        **ops,
        **_road_fields(model, state),
        static_displacement=state.displacement.copy(),
        state_speed=float(state.speed),
        road_height=None if state.contact is None else float(state.contact.road_height),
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
