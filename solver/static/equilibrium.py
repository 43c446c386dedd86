"""Geometrically nonlinear static equilibrium (total Lagrangian, St Venant–Kirchhoff), by Newton.

Solves ``r(u) = f_int(u) - f_ext(u) = 0`` on the free DOFs with load stepping, where the external
loads are follower terms (inflation pressure now; road contact builds on the same loop) with their
load stiffness in the tangent ``K_T = K_mat + K_geo + K_load + K_f``. The tangent at the converged
state is what the modes about the loaded state use.

An unclamped ring (its foundation carries no inflation load) is kept from drifting by three
linear constraints
``Rᵀu = 0`` on its rigid-body fields R, imposed with Lagrange multipliers; a self-equilibrated load
(uniform pressure) gives zero multipliers, so the constraints do not change the solution.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..eigen.mirror import split_for_solves
from ..fe.assembly import SparsePattern, element_dofs, factor_spd
from ..fe.elasticity import internal_force_and_tangent
from ..fe.model import FEModel
from ..fe.pressure import pressure_force_and_stiffness
from ..fe.reused_factor import ReusedFactor
from ..results_io import SavedResult
from ..rolling.convection import convective_matrices
from .road_contact import ContactState, Road, patch_length, road_for
from .validity import (
    DEFAULT_LIMITS,
    ValidityError,
    ValidityLimits,
    check_validity,
    deflection_limit,
    section_height,
)

__all__ = [
    "ConvergenceError",
    "Equilibrium",
    "ValidityError",
    "solve_inflation",
    "solve_loaded",
]

log = logging.getLogger(__name__)


class ConvergenceError(RuntimeError):
    """Newton's method did not converge; the message gives the last residual and a hint."""


@dataclass(frozen=True, eq=False)
class Equilibrium(SavedResult):
    """A converged static state and its tangent.

    Attributes
    ----------
    displacement : ndarray, shape (nnodes, dim)
        Displacement from the reference configuration (m).
    stress : ndarray, shape (nel, nqp, nvoigt)
        Second Piola–Kirchhoff stress at the quadrature points (Pa).
    tangent : scipy.sparse.csr_matrix
        Symmetric part of the tangent stiffness at the state, full DOFs (N/m): material +
        geometric + pressure-load stiffness + foundation.
    tangent_asymmetry : float
        max |K - Kᵀ| / max |K| on the free DOFs before symmetrising (load stiffness of an open
        surface is symmetric only up to boundary terms).
    pressure : float
        Inflation pressure (Pa).
    converged : bool
        Always True for a returned state (failures raise :class:`ConvergenceError`).
    iterations : int
        Newton iterations over all load steps.
    residual_history : tuple of float
        Relative residual norm after each iteration.
    reaction : ndarray, shape (ndof,)
        ``f_int - f_ext`` at every DOF: the support reactions at the clamped DOFs (N).
    contact : ContactState or None
        The road contact of a loaded state.
    hub_force : ndarray, shape (dim,)
        Force of the tyre on the hub (rim clamp or foundation) (N).
    speed : float
        Spin Ω of the centrifugal prestress (rad/s), 0 without.
    reference_displacement : ndarray or None, shape (nnodes, dim)
        For a loaded state, the inflated (axisymmetric) state it was loaded from: the road's
        deformation is ``displacement - reference_displacement``.
    context : dict
        Where the state comes from, JSON-ready (:meth:`with_context`), printed after
        :meth:`to_dict`'s own fields.

    Notes
    -----
    :meth:`to_dict` is the ``tyremodal static --json`` object (a loaded state);
    :meth:`save` / :meth:`load` write and read every field as npz, the sparse tangent and the
    contact state included (:mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes the node
    table (``node``, ``u_{x,y,z}_m``, and ``contact_force_n`` of a loaded state).
    """

    displacement: np.ndarray
    stress: np.ndarray
    tangent: sp.csr_matrix
    tangent_asymmetry: float
    pressure: float
    converged: bool
    iterations: int
    residual_history: tuple
    reaction: np.ndarray
    contact: ContactState | None = None
    hub_force: np.ndarray | None = None
    speed: float = 0.0
    reference_displacement: np.ndarray | None = None
    context: dict = field(default_factory=dict)

    def max_displacement(self) -> float:
        """Largest nodal displacement magnitude (m)."""
        return float(np.linalg.norm(self.displacement, axis=1).max())

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object of a loaded state: deflection (m), contact force (N),
        contact length (m; and the footprint area, m², of a 3D model), the largest contact
        pressure (Pa), Newton iterations, then the context.

        Raises
        ------
        ValueError
            For a state without road contact (nothing to report as a loaded state).
        """
        c = self.contact
        if c is None:
            raise ValueError("an equilibrium without road contact has no static summary")
        three_d = self.displacement.shape[1] == 3
        own = {
            "deflection_m": c.deflection,
            "force_n": c.total_force,
            ("footprint_area_m2" if three_d else "contact_length_m"): (
                c.footprint_area if three_d else c.patch_length
            ),
            "max_contact_pressure": c.max_pressure,
            "newton_iterations": self.iterations,
            "converged": self.converged,
        }
        if three_d:
            own["contact_length_m"] = c.patch_length
        return own | {k: v for k, v in self.context.items() if k not in own}

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """One row per node: its displacement (m) and, when loaded, its contact force (N)."""
        u = self.displacement
        cols = [("node", np.arange(u.shape[0]))]
        cols += [(f"u_{c}_m", u[:, i]) for i, c in enumerate("xyz"[: u.shape[1]])]
        if self.contact is not None:
            force = np.zeros(u.shape[0])
            force[self.contact.road.nodes] = self.contact.force
            cols.append(("contact_force_n", force))
        return cols


def _pressure_terms(model: FEModel, u_nodes: np.ndarray, p: float):
    surf = model.pressure_surface
    fe, ke = pressure_force_and_stiffness(model.coords, u_nodes, surf, p)
    edofs = element_dofs(surf.nodes, model.dim)
    pat = model.extra.get("_pressure_pattern")
    if pat is None:
        pat = SparsePattern(edofs, model.ndof)
        model.extra["_pressure_pattern"] = pat
    return pat.assemble_vector(fe), pat.assemble(ke)


def _needs_rigid_constraint(model: FEModel) -> bool:
    # the inflation solve leaves the foundation out (its natural length is the inflated state),
    # so an unclamped ring is free during it, foundation or not
    return model.fixed_dofs.size == 0


def pressure_state(model: FEModel, u: np.ndarray, p: float, *, tangent: bool = True):
    """Residual r = f_int − f_p, tangent (None without ``tangent``), stress, pressure force."""
    u_nodes = u.reshape(-1, model.dim)
    fe, ke, stress, _ = internal_force_and_tangent(
        model.quad, model.material, u_nodes, tangent=tangent
    )
    f_int = model.pattern.assemble_vector(fe)
    if p != 0.0 and model.pressure_surface is not None:
        f_p, K_p = _pressure_terms(model, u_nodes, p)
    else:
        f_p, K_p = np.zeros(model.ndof), None
    if not tangent:
        return f_int - f_p, None, stress, f_p
    K = model.pattern.assemble(ke)
    K_T = K if K_p is None else K + K_p
    return f_int - f_p, K_T, stress, f_p


def symmetric_tangent(
    model: FEModel, K_T: sp.spmatrix, extra: sp.spmatrix
) -> tuple[sp.csr_matrix, float]:
    """The symmetrized tangent stiffness of a converged state and the asymmetry it drops.

    Parameters
    ----------
    model : FEModel
        The model (its ``restrict`` picks the free dofs for the asymmetry measure).
    K_T : sparse matrix
        Tangent stiffness at the state (N/m), follower pressure included (not symmetric).
    extra : sparse matrix
        Symmetric stiffness added to it (N/m): the foundation, or foundation plus spin terms.

    Returns
    -------
    tangent : scipy.sparse.csr_matrix
        ``0.5 (K_T + K_Tᵀ) + extra`` (N/m).
    asymmetry : float
        ``max|A − Aᵀ| / max|A|`` of ``A = restrict(K_T + extra)`` (dimensionless).
    """
    A = model.restrict(K_T + extra)
    asym = abs(A - A.T).max() / max(abs(A).max(), 1e-300)
    return sp.csr_matrix(0.5 * (K_T + K_T.T) + extra), float(asym)


def solve_inflation(
    model: FEModel,
    *,
    pressure: float | None = None,
    steps: int | None = None,
    tol: float = 1e-10,
    max_iter: int = 25,
    limits: ValidityLimits = DEFAULT_LIMITS,
    load_stiffness: float = 1.0,
) -> Equilibrium:
    """Inflated equilibrium of a model and its tangent stiffness.

    Solves ``f_int(u) = f_p(u)`` (SVK solid, follower pressure on the current inner surface) and
    returns the symmetric tangent ``K_T = K_mat(u) + K_σ(u) + c K_p(u)`` with the pressure's load
    stiffness ``K_p = -∂f_p/∂x`` (:mod:`tyremodal.solver.fe.pressure`).

    Parameters
    ----------
    model : FEModel
        The reference model.
    pressure : float, optional
        Inflation pressure (Pa); default: the preset's.
    steps : int, optional
        Load steps of the pressure ramp (default 2).
    tol : float
        Convergence when the free-DOF residual norm is below ``tol`` times the external force norm.
    max_iter : int
        Newton iterations allowed per load step.
    limits : ValidityLimits
        Range of validity of the state (:mod:`tyremodal.solver.static.validity`: strain ≤ 5 % by
        default).
    load_stiffness : float
        Factor c on the load stiffness in the *returned* tangent (the Newton iterations always
        use the consistent one, so the state does not depend on it). 1 (default): the
        consistent linearisation of the follower pressure, the model we use. 0: prestress
        (material + stress stiffness) only, what CalculiX gives with the pressure removed from
        its frequency step. 2: what CalculiX 2.20's perturbation step assembles on faces whose
        normal is not along a coordinate axis (docs/validation/calculix-inflation.md). For
        peer-code comparisons only; range [0, 2].

    Raises
    ------
    ValueError
        For a negative pressure or ``load_stiffness`` outside [0, 2].
    ConvergenceError
        When a load step does not converge.
    ValidityError
        When the inflated state leaves the range of validity (e.g. a strain beyond 5 %).
    """
    p_target = model.preset.pressure if pressure is None else float(pressure)
    if not np.isfinite(p_target) or p_target < 0:
        raise ValueError(f"pressure = {p_target!r} Pa is out of range [0, 5e6]")
    if not (np.isfinite(load_stiffness) and 0.0 <= load_stiffness <= 2.0):
        raise ValueError(f"load_stiffness = {load_stiffness!r} is out of range [0, 2]")
    ndof = model.ndof
    u = np.zeros(ndof)
    free = model.free_dofs
    history: list[float] = []
    iterations = 0
    if p_target == 0.0:  # the reference state: the model's linear stiffness, no stress
        nel, nqp = model.quad.weight.shape
        stress = np.zeros((nel, nqp, 3 if model.dim == 2 else 6))
        r = np.zeros(ndof)
        return Equilibrium(
            displacement=u.reshape(-1, model.dim),
            stress=stress,
            tangent=(model.stiffness + model.foundation).tocsr(),
            tangent_asymmetry=0.0,
            pressure=0.0,
            converged=True,
            iterations=0,
            residual_history=(),
            reaction=r,
        )
    constraint = model.rigid_body_vectors()[free] if _needs_rigid_constraint(model) else None
    nsteps = steps or 2
    for step in range(1, nsteps + 1):
        p = p_target * step / nsteps
        for _ in range(max_iter):
            r, K_T, stress, f_p = pressure_state(model, u, p)
            scale = max(np.linalg.norm(f_p[free]), 1e-300)
            res = np.linalg.norm(r[free]) / scale
            history.append(res)
            log.debug("inflation step %d/%d: relative residual %.3e", step, nsteps, res)
            if res < tol:
                break
            iterations += 1
            A = model.restrict(K_T)
            A = 0.5 * (A + A.T)
            rhs = -r[free]
            if constraint is not None:
                c = sp.csr_matrix(constraint)
                A = sp.bmat([[A, c], [c.T, None]], format="csc")
                rhs = np.concatenate([rhs, np.zeros(constraint.shape[1])])
            if constraint is None:  # symmetric positive definite: MMD ordering, no pivoting
                du = factor_spd(A).solve(rhs)
            else:  # bordered by the rigid-body constraints (zero diagonal block): pivoting
                du = spla.spsolve(sp.csc_matrix(A), rhs)[: free.size]
            u[free] += du
        else:
            raise ConvergenceError(
                f"inflation to p = {p:g} Pa (step {step}/{nsteps}) did not converge in "
                f"{max_iter} Newton iterations: last relative residual {history[-1]:.3e} "
                f"(tolerance {tol:g}). Hint: use more load steps (steps=...) or check that the "
                "pressure is physical for this model."
            )
    if load_stiffness != 1.0 and model.pressure_surface is not None:
        _, K_p = _pressure_terms(model, u.reshape(-1, model.dim), p_target)
        K_T = K_T + (load_stiffness - 1.0) * K_p
    tangent, asym = symmetric_tangent(model, K_T, model.foundation)
    state = Equilibrium(
        displacement=u.reshape(-1, model.dim),
        stress=stress,
        tangent=tangent,
        tangent_asymmetry=asym,
        pressure=p_target,
        converged=True,
        iterations=iterations,
        residual_history=tuple(history),
        reaction=r,
    )
    check_validity(model, state, limits=limits, what=f"inflated state at {p_target:g} Pa")
    return state


LINEAR_FORCING = 0.01
"""Newton's linear solves stop at a relative residual of this times the nonlinear one (at most
1e-4, at least 1e-12): an inexact Newton method that converges as the exact one."""

TRIAL_TOL = 1e-4
"""Relative residual of the trial step of load control (a predictor point, not a result)."""


def hub_force(model: FEModel, u: np.ndarray, u_ref: np.ndarray, r: np.ndarray) -> np.ndarray:
    dim = model.dim
    if model.fixed_dofs.size:
        # the rim holds the clamped nodes: force of the tyre on the rim = -reaction on the tyre
        comp = model.fixed_dofs % dim
        return -np.bincount(comp, weights=r[model.fixed_dofs], minlength=dim)
    f = model.foundation @ (u - u_ref)
    return np.array([f[c::dim].sum() for c in range(dim)])


def solve_loaded(
    model: FEModel,
    *,
    deflection: float | None = None,
    load: float | None = None,
    pressure: float | None = None,
    speed: float = 0.0,
    road: Road | None = None,
    steps: int | None = None,
    tol: float = 1e-9,
    max_iter: int = 40,
    progress=None,
    contact: bool = True,
    limits: ValidityLimits = DEFAULT_LIMITS,
    initial: Equilibrium | None = None,
) -> Equilibrium:
    """Loaded equilibrium: inflation, then the road pressed against the tyre, with its tangent.

    The road rises by δ above the first touch of the inflated tyre (deflection control), or δ is
    found so that the total contact force equals ``load`` (load control; δ joins the Newton
    unknowns through a bordered system solved by one factorisation per iteration). The active set
    of contact nodes is updated every iteration (semi-smooth Newton). The tangent returned is
    material + geometric + pressure-load stiffness + foundation, *without* the road springs.

    Parameters
    ----------
    deflection : float, optional
        Road rise δ (m), 0 ≤ δ ≤ ``limits.deflection_fraction`` × section height
        (:func:`tyremodal.solver.static.validity.section_height`: 0.06 m for tyre-ring by default).
    load : float, optional
        Vertical hub load F (N) > 0 instead of δ.
    pressure : float, optional
        Inflation pressure (Pa); default the preset's.
    speed : float
        Ω (rad/s): the steady rolling state at that spin (undamped, in the axle-fixed frame): the
        centrifugal load Ω²(M X_⊥ + W̃u) of the displaced material joins the residual, and
        −Ω²W̃ Newton's tangent (:mod:`tyremodal.solver.rolling.spinning`; W̃ u carries the
        convective part of the road's deformation). The returned ``tangent`` stays the structural
        one.
    road : Road, optional
        Candidate nodes and bed springs (default
        :func:`tyremodal.solver.static.road_contact.road_for`).
    steps : int, optional
        Load steps. Default: one step, and on a failure to converge the load is cut into
        2, 4 and 8 steps before giving up (one step is the fastest where it converges: 12 Newton
        iterations for the torus at 4500 N against 34 in four steps).
    progress : callable, optional
        ``progress(step, steps, iteration, residual)``.
    contact : bool
        False: no road at all (only with ``deflection=0``), for the centrifugal prestress alone.
    limits : ValidityLimits
        Range of validity of the result (:mod:`tyremodal.solver.static.validity`): deflection ≤ 0.4
        × section height, contact length ≤ 0.2 × circumference, Green–Lagrange strain ≤ 5 % by
        default.
    initial : Equilibrium, optional
        A converged loaded state of the same model (e.g. at a neighbouring load) to start
        Newton from instead of the inflated state: u starts at its displacement and, under load
        control with a touching ``initial``, the trial step is skipped and δ is predicted from
        its (δ₀, F₀) by F ∝ δ^1.3 (the load steps then go from F₀ to ``load``). The equilibrium
        solved is the same (to Newton's tolerance ``tol``); only the start changes. Default
        None: from the inflated state.

    Raises
    ------
    ValueError
        Unphysical requests: both or neither of deflection/load, δ out of range, F ≤ 0, an
        unsupported free ring, an ``initial`` state of another model size.
    ConvergenceError
        Newton did not converge (last residual and a hint in the message).
    ValidityError
        The equilibrium (or, under load control, the deflection Newton is heading for) is
        outside the range of validity; the message names the limit.
    """
    if steps is None:
        for n in (1, 2, 4, 8):
            try:
                return solve_loaded(
                    model,
                    deflection=deflection,
                    load=load,
                    pressure=pressure,
                    speed=speed,
                    road=road,
                    steps=n,
                    tol=tol,
                    max_iter=max_iter,
                    progress=progress,
                    contact=contact,
                    limits=limits,
                    initial=initial,
                )
            except ConvergenceError as exc:
                if n == 8:
                    raise
                log.info("loaded equilibrium in %d step(s) failed (%s); retrying", n, exc)
    if steps < 1:
        raise ValueError(f"steps = {steps} must be >= 1")
    run = _loaded_setup(
        model,
        deflection=deflection,
        load=load,
        pressure=pressure,
        speed=speed,
        road=road,
        contact=contact,
        limits=limits,
    )
    done: list[tuple[float, float]] = [(0.0, 0.0)]  # converged (δ, F) pairs for the predictor
    start = _warm_start(run, initial) if initial is not None else None
    plan = _control_plan(
        deflection=deflection,
        load=load,
        steps=steps,
        height=run.height_max,
        start=None if start is None else start[1],
    )
    if start is not None and load is not None:
        done.append(start)
    last = None
    for step, (mode, target) in enumerate(plan, start=1):
        if mode in ("deflection", "trial"):
            run.delta = target
            f_target = None
        else:
            f_target = target
            run.delta = _predict_deflection(done, f_target)
        last = _solve_step(
            run,
            step=step,
            steps=len(plan),
            mode=mode,
            f_target=f_target,
            tol=tol,
            max_iter=max_iter,
            progress=progress,
        )
        done.append((run.delta, float(run.road.force(run.penetration()).sum())))
    state = _loaded_state(run, last, speed=speed)
    check_validity(model, state, limits=limits, what="loaded equilibrium")
    return state


@dataclass(eq=False)
class _LoadedRun:
    """The loaded equilibrium being solved by :func:`solve_loaded`: fixed data of the model,
    road and spin, and the unknowns (displacement u, road rise δ) with the Newton history."""

    model: FEModel
    limits: ValidityLimits
    pressure: float
    u_inf: np.ndarray
    road: Road
    y_touch: float
    height_max: float
    d_max: float
    load: float | None
    f_cent: np.ndarray
    w_spin: sp.spmatrix | None  # Ω² W̃: the centrifugal load's dependence on the displacement
    split: object
    u: np.ndarray
    delta: float = 0.0
    history: list[float] = field(default_factory=list)
    iterations: int = 0

    def penetration(self) -> np.ndarray:
        """Penetration of the road's candidates at the current u and δ (m)."""
        return self.road.penetration(self.model.coords, self.u, self.y_touch + self.delta)


def _loaded_setup(
    model: FEModel,
    *,
    deflection: float | None,
    load: float | None,
    pressure: float | None,
    speed: float,
    road: Road | None,
    contact: bool,
    limits: ValidityLimits,
) -> _LoadedRun:
    """Set-up of :func:`solve_loaded`: the request checked, the inflated state, the road and
    the centrifugal load of the spin."""
    if (deflection is None) == (load is None):
        raise ValueError("give exactly one of deflection (m) or load (N)")
    if not contact and (load is not None or deflection):
        raise ValueError("without the road (contact=False) the deflection must be 0 and no load")
    height_max = section_height(model)
    d_max = deflection_limit(model, limits)
    if deflection is not None and not (0.0 <= deflection <= d_max):
        raise ValueError(
            f"deflection = {deflection!r} m is out of range [0, {d_max:.4g}] "
            f"({limits.deflection_fraction:g} × the section height {height_max:.4g} m of this "
            "model, tyremodal.solver.static.validity)"
        )
    if load is not None and not (np.isfinite(load) and load > 0):
        raise ValueError(f"load = {load!r} N must be > 0")
    if not np.isfinite(speed):
        raise ValueError(f"speed = {speed!r} rad/s must be finite")
    if model.fixed_dofs.size == 0 and model.foundation.nnz == 0:
        raise ValueError(
            f"model {model.name!r} has neither a rim nor a foundation: a road load needs a hub "
            "(use a preset with a foundation, e.g. tyre-ring)"
        )
    inflated = solve_inflation(model, pressure=pressure, limits=limits)
    u_inf = inflated.displacement.ravel().copy()
    road = road or road_for(model)
    coords = model.coords
    y_touch = float(np.min(coords[road.nodes, 1] + inflated.displacement[road.nodes, 1]))
    if not contact:  # no road: e.g. the centrifugal prestress alone
        road = Road(
            nodes=road.nodes[:0], stiffness=road.stiffness[:0], area=road.area[:0], dim=road.dim
        )
    f_cent = np.zeros(model.ndof)
    w_spin = None
    if speed:
        x_plane = coords.copy()
        if model.dim == 3:
            x_plane[:, 2] = 0.0
        f_cent = speed**2 * (model.mass @ x_plane.ravel())
        w_spin = speed**2 * convective_matrices(model)[1]
    return _LoadedRun(
        model=model,
        limits=limits,
        pressure=inflated.pressure,
        u_inf=u_inf,
        road=road,
        y_touch=y_touch,
        height_max=height_max,
        d_max=d_max,
        load=load,
        f_cent=f_cent,
        w_spin=w_spin,
        split=split_for_solves(model),  # Newton solves on the even half when the state allows
        u=u_inf.copy(),
        delta=float(deflection) if deflection is not None else 0.0,
    )


def _warm_start(run: _LoadedRun, initial: Equilibrium) -> tuple[float, float] | None:
    """Start ``run`` from the displacement of ``initial``; its (δ₀, F₀) when it touches the
    road (the load predictor's point), else None.

    Raises
    ------
    ValueError
        ``initial`` has another number of DOFs than the model.
    """
    u0 = np.asarray(initial.displacement, dtype=float).ravel()
    if u0.size != run.u.size or not np.all(np.isfinite(u0)):
        raise ValueError(
            f"initial state has {u0.size} DOFs (finite: {bool(np.all(np.isfinite(u0)))}); "
            f"the model has {run.u.size}"
        )
    run.u = u0.copy()
    c = initial.contact
    if c is None or not c.total_force > 0 or not c.deflection > 0:
        return None
    run.delta = float(c.deflection)
    return float(c.deflection), float(c.total_force)


def _control_plan(
    *,
    deflection: float | None,
    load: float | None,
    steps: int,
    height: float,
    start: float | None = None,
) -> list[tuple[str, float]]:
    """The load steps: (mode, target) with mode "deflection" (δ, m), "trial" (a first δ that
    gives the load predictor a point) or "load" (F, N). ``start``: the load F₀ (N) of a touching
    warm start, the steps then go from F₀ to ``load`` with no trial step."""
    if load is None:
        return [("deflection", deflection * k / steps) for k in range(1, steps + 1)]
    if start is not None:
        return [("load", start + (load - start) * k / steps) for k in range(1, steps + 1)]
    return [("trial", 0.02 * height)] + [("load", load * k / steps) for k in range(1, steps + 1)]


def _predict_deflection(done: list[tuple[float, float]], f_target: float) -> float:
    """δ predicted for the load F: secant through the last two converged (δ, F), or a power
    law F ∝ δ^1.3 from the last one."""
    (d1, f1), (d2, f2) = done[-2], done[-1]
    if len(done) > 2 and f2 > f1:
        return d2 + (f_target - f2) * (d2 - d1) / (f2 - f1)
    return d2 * (f_target / f2) ** (1 / 1.3)


@dataclass(eq=False)
class _Residual:
    """The loaded residual at the current iterate (:func:`_residual`)."""

    r: np.ndarray  # out-of-balance force on all DOFs (N)
    stress: np.ndarray
    g: np.ndarray  # penetration of the candidates (m)
    K_c: sp.spmatrix  # the road's contact stiffness
    active: np.ndarray
    res: float  # relative force residual
    r_d: float  # load-control residual (N), 0 under deflection control
    res_d: float
    touching: bool  # any contact force


def _residual(run: _LoadedRun, f_target: float | None) -> _Residual:
    model, u = run.model, run.u
    free = model.free_dofs
    r_int, _, stress, f_p = pressure_state(model, u, run.pressure, tangent=False)
    g = run.penetration()
    f_c, K_c = run.road.assemble(g, model.ndof)
    f_f = model.foundation @ (u - run.u_inf)
    r = r_int - f_c + f_f - run.f_cent
    if run.w_spin is not None:
        r = r - run.w_spin @ u
    scale = max(np.linalg.norm(f_p[free]), np.linalg.norm(f_c[free]), np.linalg.norm(f_f), 1e-300)
    r_d = 0.0 if f_target is None else float(run.road.force(g).sum() - f_target)
    return _Residual(
        r=r,
        stress=stress,
        g=g,
        K_c=K_c,
        active=g > 0,
        res=np.linalg.norm(r[free]) / scale,
        r_d=r_d,
        res_d=0.0 if f_target is None else abs(r_d) / f_target,
        touching=bool(f_c.any()),
    )


def _solve_step(
    run: _LoadedRun,
    *,
    step: int,
    steps: int,
    mode: str,
    f_target: float | None,
    tol: float,
    max_iter: int,
    progress,
) -> _Residual:
    """The Newton iterations of one load step (semi-smooth: the active set is updated every
    iteration); returns the converged residual.

    Raises
    ------
    ConvergenceError
        When ``max_iter`` iterations do not converge.
    """
    prev_active = None
    newton = _Newton(run)
    # the trial step only gives the load predictor a point: 1e-4 is plenty for it
    step_tol = max(tol, TRIAL_TOL) if mode == "trial" else tol
    for it in range(max_iter):
        res = _residual(run, f_target)
        run.history.append(max(res.res, res.res_d))
        if progress is not None:
            progress(step, steps, it, run.history[-1])
        same_set = prev_active is not None and np.array_equal(res.active, prev_active)
        if res.res < step_tol and res.res_d < tol and (same_set or it > 0 or res.touching):
            return res
        prev_active = res.active
        run.iterations += 1
        newton.update(res, f_target)
    raise ConvergenceError(
        f"loaded equilibrium (step {step}/{steps}, "
        f"{f'δ = {run.delta:.4g} m' if run.load is None else f'F = {f_target:.4g} N'}) did not "
        f"converge in {max_iter} Newton iterations: last relative residual "
        f"{run.history[-1]:.3e} (tolerance {tol:g}). Hint: use more load steps (steps=...) "
        "or a smaller load; check the road stiffness."
    )


def _with_diagonal(a: sp.csr_matrix, d: sp.csr_matrix) -> sp.csr_matrix:
    """A + D for a diagonal D (the road springs, N/m) added in place to A's diagonal entries:
    a sparse sum is a full pass over A's 16 M non-zeros on the seed torus, the road has a few
    hundred springs. A must be a fresh canonical CSR matrix (an assembled tangent); where a
    diagonal entry is missing from its pattern the sparse sum is formed instead."""
    d = sp.csr_matrix(d)
    rows = np.repeat(np.arange(d.shape[0]), np.diff(d.indptr))
    if not np.array_equal(rows, d.indices) or not a.has_canonical_format:
        return a + d
    pos = np.empty(rows.size, dtype=np.int64)
    for j, r in enumerate(rows):
        lo, hi = a.indptr[r], a.indptr[r + 1]
        k = lo + np.searchsorted(a.indices[lo:hi], r)
        if k >= hi or a.indices[k] != r:
            return a + d
        pos[j] = k
    np.add.at(a.data, pos, d.data)
    return a


class _Newton:
    """One Newton step of a load step: the tangent factorised (or the last one reused), the
    displacement update and, under load control, the road's move from the bordered system."""

    def __init__(self, run: _LoadedRun):
        self.run = run
        self.lu, self.lu_active, self.res_prev = None, None, np.inf
        # one factorisation serves many Newton iterations: CG on the current tangent,
        # preconditioned by it, until CG drifts (tyremodal.solver.fe.reused_factor)
        self.linear = ReusedFactor(run.split)

    def _factor(self, res: _Residual):
        """The factorised tangent; modified Newton: while the residual falls fast and the
        contact set holds, the last factorisation is reused (a residual costs a third of a
        tangent, a tenth of a factorisation)."""
        run = self.run
        reuse = (
            self.lu is not None
            and np.array_equal(res.active, self.lu_active)
            and res.res < 0.1 * self.res_prev
        )
        self.res_prev = res.res
        if not reuse:
            model = run.model
            _, K_T, _, _ = pressure_state(model, run.u, run.pressure)
            K_all = _with_diagonal(K_T, res.K_c)
            if model.foundation.nnz:
                K_all = K_all + model.foundation
            A = model.restrict(K_all if run.w_spin is None else K_all - run.w_spin)
            if run.pressure != 0.0 and model.pressure_surface is not None:
                # the follower-pressure stiffness is not symmetric; without it the tangent is
                # symmetric up to round-off and forming A + Aᵀ (two passes over 16 M non-zeros
                # on the seed torus, 0.25 s per iteration) is skipped
                A = 0.5 * (A + A.T.tocsr())
            self.linear.update(A)  # the even half when mirror symmetric
            self.lu, self.lu_active = self.linear, res.active.copy()
        return self.lu

    def update(self, res: _Residual, f_target: float | None) -> None:
        """u (and δ under load control) moved by one Newton step from ``res``."""
        run = self.run
        model, road = run.model, run.road
        free = model.free_dofs
        lu = self._factor(res)
        # inexact Newton: a linear residual well below the nonlinear one (forcing term)
        eta = float(np.clip(LINEAR_FORCING * res.res, 1e-12, 1e-4))
        du0 = lu.solve(-res.r[free], rtol=eta)
        du = du0
        if f_target is not None:
            active = res.active
            c = np.zeros(model.ndof)
            np.add.at(c, road.dofs()[active], road.stiffness[active])
            c = c[free]
            s = float(road.stiffness[active].sum())
            span = float(np.ptp(model.coords[:, 1]))
            if s == 0.0:  # not touching yet: move the road up to the lowest node
                d_delta = max(-float(res.g.max()), 0.0) + 1e-6 * span
            else:
                ac = lu.solve(c, rtol=eta)
                d_delta = (-res.r_d - c @ du0) / (s - c @ ac)
                # the active set may still change: limit the road's move per iteration
                limit = 0.25 * abs(run.delta) + 1e-6 * span
                d_delta = float(np.clip(d_delta, -limit, limit))
                du = du0 + ac * d_delta
            run.delta += d_delta
            if run.delta > run.height_max:  # the road would pass the rim: no valid state ahead
                raise ValidityError(
                    f"load = {run.load:.4g} N needs a deflection beyond the section height "
                    f"{run.height_max:.4g} m (valid: δ ≤ {run.d_max:.4g} m, "
                    f"{run.limits.deflection_fraction:g} × the section height, "
                    "tyremodal.solver.static.validity); use a smaller load"
                )
        run.u[free] += du


def _loaded_state(run: _LoadedRun, last: _Residual, *, speed: float) -> Equilibrium:
    """The :class:`Equilibrium` of the converged loaded state, with its tangent and contact."""
    model, road, u = run.model, run.road, run.u
    _, K_T, _, _ = pressure_state(model, u, run.pressure)  # the tangent at the converged state
    height = run.y_touch + run.delta
    g = run.penetration()
    fc = road.force(g)
    x_cur = model.coords + u.reshape(-1, model.dim)
    width = model.preset.width if model.dim == 2 else 1.0
    pressures = fc / (road.area * width)
    contact = ContactState(
        deflection=run.delta,
        road_height=height,
        road=road,
        penetration=g,
        force=fc,
        total_force=float(fc.sum()),
        patch_length=patch_length(model, x_cur, height),
        footprint_area=float((road.area * width)[g > 0].sum()),
        max_pressure=float(pressures.max()) if pressures.size else 0.0,
    )
    tangent, asym = symmetric_tangent(model, K_T, model.foundation)
    return Equilibrium(
        displacement=u.reshape(-1, model.dim),
        stress=last.stress,
        tangent=tangent,
        tangent_asymmetry=asym,
        pressure=run.pressure,
        converged=True,
        iterations=run.iterations,
        residual_history=tuple(run.history),
        reaction=last.r,
        contact=contact,
        hub_force=hub_force(model, u, run.u_inf, last.r),
        speed=float(speed),
        reference_displacement=run.u_inf.reshape(-1, model.dim),
    )
