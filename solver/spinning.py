"""The steady spinning state, consistently: nonlinear equilibrium under the centrifugal load at Ω.

In the axle-fixed (Eulerian) description every DOF is an inertial Cartesian component on the
fixed reference mesh and the material acceleration of a steady state is Ω²∂β²(X + u). Its weak
form, integrated by parts along β, is −Ω² W̃ (X + u), and W̃ X = M X_⊥ (X_⊥: the in-plane
position). A steady spinning state (no road) therefore solves

    r(u) = f_int(u) − f_p(u) + K_f (u − u_inf) − Ω² (M X_⊥ + W̃ u) = 0,

with Newton's tangent ``K_T(u) + K_f − Ω² W̃``: the centrifugal load on the *displaced*
position, −Ω² W̃ u, is the same W that the rotating model subtracts for the perturbations, so the
steady state and its linearisation share one operator and nothing is counted twice.

About that state the perturbation η obeys (see :mod:`solver.rotating`)

    M ü + (G + C) u̇ + (K_T(u_s) − Ω² W̃ + Ω C_β) u = f,

i.e. the tangent at the spun state (material + stress stiffness of its nonlinear stress + pressure
load stiffness + foundation) replaces ``K_T(u_inf) + Ω² K_σ`` of the cheap model, in which K_σ is
the stress stiffness of the *linear* stress ``K_T(u_inf)⁻¹ M X_⊥`` scaled with Ω². G, W̃ and B live
on the reference mesh and stay exact: the kinetic energy ½∫ρ|∂t u + Ω∂β(X + u)|² dV is written
over the reference volume, so the deformed geometry enters only through K_T(u_s).

:func:`spinning_table` evaluates Φᵀ(K_T(u_s(Ω)) − K_f-free parts unchanged)Φ at a few speeds,
uniform in Ω², for a fixed basis Φ (a Rayleigh–Ritz projection: the basis about the inflated
state spans the spun state's low modes to well below 0.1 %, see the tests), and
:class:`SpinningTable` interpolates it in Ω² (cubic spline) for any speed up to its last node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.interpolate as si
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .convection import convective_matrices
from .equilibrium import ConvergenceError, Equilibrium, _state, solve_inflation
from .mirror import factor_mirror, split_for_solves
from .model import FEModel
from .validity import DEFAULT_LIMITS, ValidityError, ValidityLimits, check_validity

__all__ = [
    "LINEAR_TOLERANCE",
    "SpinningTable",
    "solve_spinning",
    "spinning_table",
    "table_speeds",
]

LINEAR_TOLERANCE = 0.005
"""Largest relative frequency error of the cheap Ω²K_σ model accepted by ``prestress="auto"``."""

TABLE_NODES = 7
"""Speeds of a :func:`spinning_table`: uniform in Ω² from 0 to the top speed."""


def centrifugal_load(model: FEModel) -> np.ndarray:
    """M X_⊥: the centrifugal load of the reference per unit Ω² (N s² = kg m), full DOFs."""
    x = model.coords.copy()
    if model.dim == 3:
        x[:, 2] = 0.0
    return model.mass @ x.ravel()


def solve_spinning(
    model: FEModel,
    *,
    speed: float,
    inflated: Equilibrium | None = None,
    start: Equilibrium | None = None,
    tol: float = 1e-9,
    max_iter: int = 30,
    limits: ValidityLimits = DEFAULT_LIMITS,
) -> Equilibrium:
    """Steady spinning equilibrium at Ω (no road), geometrically nonlinear, and its tangent.

    Solves ``f_int(u) − f_p(u) + K_f (u − u_inf) − Ω² (M X_⊥ + W̃ u) = 0`` (module docstring) by
    Newton from ``start`` (default: the inflated state), with the tangent
    ``K_T(u) + K_f − Ω² W̃``. An unclamped ring without a foundation is held by the rigid-body
    constraints Rᵀu = 0 (its centrifugal load is self-equilibrated, the multipliers vanish).

    Parameters
    ----------
    model : FEModel
    speed : float
        Ω (rad/s), finite.
    inflated : Equilibrium, optional
        The inflated state (default :func:`solver.equilibrium.solve_inflation`); the foundation's
        natural length is its displacement.
    start : Equilibrium, optional
        Initial guess (e.g. the state at a lower speed).
    tol : float
        Relative residual (against the norm of the centrifugal and pressure loads).
    max_iter : int
    limits : ValidityLimits
        The state must stay within them (Green–Lagrange strain ≤ 5 % by default).

    Returns
    -------
    Equilibrium
        ``tangent`` is the symmetric structural tangent K_T(u_s) + K_f *without* −Ω²W̃ (the
        rotating model subtracts it); ``speed`` = Ω.

    Raises
    ------
    ValueError
        A non-finite speed.
    ConvergenceError
        Newton did not converge (e.g. above a divergence speed, where K_T − Ω²W̃ is singular).
    ValidityError
        The spun state is outside ``limits`` (the message names the limit).
    """
    om = float(speed)
    if not np.isfinite(om):
        raise ValueError(f"speed = {speed!r} rad/s must be finite")
    inflated = inflated or solve_inflation(model, limits=limits)
    p = inflated.pressure
    u_inf = inflated.displacement.ravel().copy()
    u = (start or inflated).displacement.ravel().copy()
    free = model.free_dofs
    _, Wt = convective_matrices(model)
    f_cent = om**2 * centrifugal_load(model)
    F = model.foundation
    constraint = None
    if model.fixed_dofs.size == 0 and F.nnz == 0:
        constraint = sp.csr_matrix(model.rigid_body_vectors()[free])
    split = split_for_solves(model) if constraint is None else None
    history: list[float] = []
    iterations = 0
    lu, res_prev = None, np.inf
    for _ in range(max_iter):
        r_int, _, stress, f_p = _state(model, u, p, tangent=False)
        r = r_int + F @ (u - u_inf) - f_cent - om**2 * (Wt @ u)
        scale = max(np.linalg.norm(f_cent[free]), np.linalg.norm(f_p[free]), 1e-300)
        res = float(np.linalg.norm(r[free]) / scale)
        history.append(res)
        if res < tol or (om == 0.0 and p == 0.0):
            break
        iterations += 1
        if lu is None or res > 0.1 * res_prev:  # modified Newton while it converges fast
            _, K_T, _, _ = _state(model, u, p)
            A = model.restrict(K_T + F - om**2 * Wt)
            A = sp.csc_matrix(0.5 * (A + A.T))
            if constraint is None:
                lu = factor_mirror(A, split)
            else:
                A = sp.bmat([[A, constraint], [constraint.T, None]], format="csc")
                lu = spla.splu(A)
        res_prev = res
        rhs = -r[free]
        if constraint is not None:
            rhs = np.concatenate([rhs, np.zeros(constraint.shape[1])])
        u[free] += lu.solve(rhs)[: free.size]
    else:
        raise ConvergenceError(
            f"spinning equilibrium at Ω = {om:.6g} rad/s did not converge in {max_iter} Newton "
            f"iterations: last relative residual {history[-1]:.3e} (tolerance {tol:g}); the "
            "speed may be above the model's divergence speed (use a lower speed)"
        )
    _, K_T, _, _ = _state(model, u, p)
    A = model.restrict(K_T + F)
    asym = abs(A - A.T).max() / max(abs(A).max(), 1e-300)
    state = Equilibrium(
        displacement=u.reshape(-1, model.dim),
        stress=stress,
        tangent=sp.csr_matrix(0.5 * (K_T + K_T.T) + F),
        tangent_asymmetry=float(asym),
        pressure=p,
        converged=True,
        iterations=iterations,
        residual_history=tuple(history),
        reaction=r,
        speed=om,
        reference_displacement=None,
    )
    check_validity(model, state, limits=limits, what=f"spinning state at Ω = {om:.6g} rad/s")
    return state


@dataclass(frozen=True, eq=False)
class SpinningTable:
    """Reduced tangents of the consistent spinning state at a few speeds, interpolated in Ω².

    Attributes
    ----------
    speeds : ndarray, shape (nk,)
        Ω_k (rad/s), ascending from 0, uniform in Ω².
    stiffness : ndarray, shape (nk, m, m)
        Φᵀ K_T(u_s(Ω_k)) Φ (N/m per unit modal mass, i.e. rad²/s²).
    """

    speeds: np.ndarray
    stiffness: np.ndarray

    @property
    def top_speed(self) -> float:
        """Ω of the last node (rad/s): the table covers |Ω| ≤ this."""
        return float(self.speeds[-1])

    def covers(self, speed: float) -> bool:
        return abs(float(speed)) <= self.top_speed * (1 + 1e-12)

    def stiffness_at(self, speed: float) -> np.ndarray:
        """Φᵀ K_T(u_s(Ω)) Φ at |Ω| ≤ ``top_speed`` by a cubic spline in Ω² through the nodes.

        Raises
        ------
        ValueError
            Beyond the last node (no extrapolation).
        """
        if not self.covers(speed):
            raise ValueError(
                f"speed = {speed:.6g} rad/s is beyond the spinning states computed "
                f"(|Ω| ≤ {self.top_speed:.6g} rad/s)"
            )
        s = float(speed) ** 2
        if self.speeds.size == 1:
            return self.stiffness[0]
        if self.speeds.size < 4:
            k = si.interp1d(self.speeds**2, self.stiffness, axis=0)(s)
        else:
            k = si.CubicSpline(self.speeds**2, self.stiffness, axis=0)(s)
        return 0.5 * (k + k.T)


def table_speeds(top_speed: float, *, nodes: int = TABLE_NODES) -> np.ndarray:
    """Ω_k = Ω_top √(k / (nodes − 1)), k = 0..nodes−1 (rad/s): uniform in Ω²."""
    if not (np.isfinite(top_speed) and top_speed > 0):
        raise ValueError(f"top_speed = {top_speed!r} rad/s must be > 0")
    if nodes < 2:
        raise ValueError(f"nodes = {nodes} must be >= 2")
    return float(top_speed) * np.sqrt(np.arange(nodes) / (nodes - 1))


def spinning_table(
    model: FEModel,
    inflated: Equilibrium,
    shapes: np.ndarray,
    speeds,
    *,
    limits: ValidityLimits = DEFAULT_LIMITS,
) -> tuple[SpinningTable, list[Equilibrium]]:
    """Consistent spinning states at ``speeds`` and their tangents projected on ``shapes``.

    The states are solved in ascending order, each from the last (continuation). The table stops
    at the last speed whose state exists and is valid: a speed beyond a divergence speed
    (Newton fails) or beyond ``limits`` (e.g. strain > 5 %) ends it, so the table's
    ``top_speed`` is the highest speed the consistent model stands behind on this grid.

    Parameters
    ----------
    model : FEModel
    inflated : Equilibrium
        The inflated state (the basis's own state).
    shapes : ndarray, shape (ndof, m)
        Mass-normalised basis on full DOFs.
    speeds : array_like
        Ascending Ω ≥ 0 (rad/s), the first 0.

    Returns
    -------
    (SpinningTable, list of Equilibrium)
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size == 0 or speeds[0] != 0.0 or np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds must be ascending, starting at 0 rad/s")
    ks, states, done = [], [], []
    prev = inflated
    for om in speeds:
        if om == 0.0:
            st = inflated
        else:
            try:
                st = solve_spinning(model, speed=om, inflated=inflated, start=prev, limits=limits)
            except (ConvergenceError, ValidityError):
                break
        k = shapes.T @ (st.tangent @ shapes)
        ks.append(0.5 * (k + k.T))
        states.append(st)
        done.append(om)
        prev = st
    return SpinningTable(speeds=np.array(done), stiffness=np.array(ks)), states


def frequency_error(
    reference: np.ndarray,
    other: np.ndarray,
    *,
    floor_hz: float = 1.0,
    count: int | None = None,
) -> float:
    """max_k |f_k − f_ref,k| / max(f_ref,k, floor) over the sorted frequencies (Hz).

    Sorted lists are compared entry by entry (for real spectra the matching that minimises the
    largest deviation); the floor keeps a branch passing near 0 Hz (a backward wave near its
    critical speed) from counting as an unbounded relative error: below 1 Hz the error is
    measured against 1 Hz, i.e. 5 mHz passes at 0.5 %. ``count``: only the lowest so many.
    """
    a = np.sort(np.asarray(reference, dtype=float))
    b = np.sort(np.asarray(other, dtype=float))
    k = min(a.size, b.size) if count is None else min(a.size, b.size, count)
    return float(np.max(np.abs(b[:k] - a[:k]) / np.maximum(a[:k], floor_hz), initial=0.0))


def _crossing(speeds: np.ndarray, errors: np.ndarray, tolerance: float) -> float:
    """Speed where ``errors`` (at ``speeds``) first reach ``tolerance``, linear in Ω² between
    the nodes around it; the last speed when they never do, 0 when the first node exceeds it."""
    over = np.flatnonzero(errors > tolerance)
    if over.size == 0:
        return float(speeds[-1])
    j = int(over[0])
    if j == 0:
        return 0.0
    s0, s1 = speeds[j - 1] ** 2, speeds[j] ** 2
    e0, e1 = errors[j - 1], errors[j]
    return float(np.sqrt(s0 + (tolerance - e0) * (s1 - s0) / (e1 - e0)))


def ritz_error(basis, model: FEModel, state: Equilibrium, *, nmodes: int) -> float:
    """Error of the table's reduced model at ``state.speed`` against re-solved modes.

    The reference is the rotating model of ``nmodes`` modes computed about the spinning state
    itself (:func:`solver.modes.compute_modes` on its tangent, no added prestress); the other is
    ``rotating_model(basis, Ω, prestress="consistent")``. Both undamped; compared on the lower
    half of the spectrum (:func:`frequency_error`), where neither basis's truncation shows;
    frequencies below 0.01 Hz (the neutral rigid rotation of a free ring) are left out.
    """
    from .modes import compute_modes
    from .rotating import rotating_model

    om = state.speed
    spun = compute_modes(model, state, n_modes=nmodes).elastic()
    f_ref = rotating_model(spun, om, prestress="none").modes().frequencies_hz
    f_tab = rotating_model(basis, om, prestress="consistent").modes().frequencies_hz
    f_ref, f_tab = f_ref[f_ref > 0.01], f_tab[f_tab > 0.01]
    return frequency_error(f_ref, f_tab, count=min(f_ref.size, f_tab.size) // 2)


def linear_limit(basis, *, tolerance: float = LINEAR_TOLERANCE) -> tuple[float, np.ndarray]:
    """Highest speed at which the linear Ω²K_σ model stays within ``tolerance`` of the table.

    At every node Ω_k of the basis's table the undamped frequencies of the rotating model with
    ``prestress="linear"`` are compared with ``prestress="consistent"``
    (:func:`frequency_error`); the limit is the speed where the error, interpolated linearly in
    Ω² between the last node below and the first above the tolerance, reaches it (the top speed
    when it never does).

    Parameters
    ----------
    basis : ModalBasis
        A basis with its table (``spin_speeds``, ``spin_stiffness``), usually ``.elastic()``.
    tolerance : float
        Relative frequency error (default 0.5 %).

    Returns
    -------
    (limit in rad/s, errors at the nodes)
    """
    from .rotating import rotating_model

    speeds = np.asarray(basis.spin_speeds, dtype=float)
    errors = np.zeros(speeds.size)
    for i, om in enumerate(speeds):
        f_lin = rotating_model(basis, om, prestress="linear").modes().frequencies_hz
        f_con = rotating_model(basis, om, prestress="consistent").modes().frequencies_hz
        errors[i] = frequency_error(f_con, f_lin)
    return _crossing(speeds, errors, tolerance), errors


def with_spinning_states(
    basis,
    model: FEModel,
    state: Equilibrium,
    *,
    top_speed: float,
    nodes: int = TABLE_NODES,
    certify: bool = True,
    limits: ValidityLimits = DEFAULT_LIMITS,
):
    """``basis`` with its table of consistent spinning states and the linear model's limit.

    Parameters
    ----------
    basis : ModalBasis
        A basis about the unloaded (inflated) ``state`` of ``model``.
    top_speed : float
        Ω of the last table node (rad/s); the table stops earlier where the spinning state
        does not exist or leaves ``limits``.
    nodes : int
        Table nodes, uniform in Ω² (:func:`table_speeds`).
    certify : bool
        At every node, re-solve the modes about the spinning state and compare the rotating
        frequencies with the table's (:func:`ritz_error`): the basis is a Rayleigh–Ritz space
        about the inflated state, and at high speed the spun state's modes leave its span.
        ``spin_valid_limit`` is where that error reaches 0.5 %, and the table is cut after the
        first node beyond it. Without, the limit is the table's top speed (uncertified).

    Returns
    -------
    ModalBasis
        With ``spin_speeds``, ``spin_stiffness``, ``spin_linear_limit`` and
        ``spin_valid_limit`` set, and ``info["spinning"]``: the node speeds, Newton iterations,
        the tread's radial growth (m), the linear model's and the table's errors at each node.
    """
    import dataclasses

    if state.contact is not None:
        raise ValueError("the spinning table is for an unloaded state (no road contact)")
    table, states = spinning_table(
        model, state, basis.shapes, table_speeds(top_speed, nodes=nodes), limits=limits
    )
    out = dataclasses.replace(
        basis, spin_speeds=table.speeds, spin_stiffness=table.stiffness, info=dict(basis.info)
    )
    el = out.elastic()
    if table.speeds.size >= 2:
        limit, errors = linear_limit(el)
    else:
        limit, errors = 0.0, np.zeros(1)
    tread = model.tread_nodes
    r0 = np.hypot(model.coords[tread, 0], model.coords[tread, 1])

    def growth(st: Equilibrium) -> float:
        x = model.coords[tread, :2] + st.displacement[tread, :2]
        return float(np.mean(np.hypot(x[:, 0], x[:, 1]) - r0))

    ritz = [0.0]
    if certify:
        ritz += [ritz_error(el, model, st, nmodes=basis.nmodes) for st in states[1:]]
        valid = _crossing(table.speeds, np.array(ritz), LINEAR_TOLERANCE)
        # the table is kept up to the first node beyond the certified speed (the spline needs it)
        n_keep = int(np.searchsorted(table.speeds, valid, side="right"))
        n_keep = max(n_keep + (1 if n_keep < table.speeds.size else 0), 1)
        out = dataclasses.replace(
            out,
            spin_speeds=table.speeds[:n_keep],
            spin_stiffness=table.stiffness[:n_keep],
        )
    else:
        valid = float(table.speeds[-1])
    out = dataclasses.replace(out, spin_linear_limit=limit, spin_valid_limit=valid)
    out.info["spinning"] = {
        "speeds_rad_s": [float(s) for s in table.speeds],
        "newton_iterations": [int(s.iterations) for s in states],
        "tread_growth_m": [growth(s) - growth(states[0]) for s in states],
        "linear_error": [float(e) for e in errors],
        "linear_limit_rad_s": limit,
        "ritz_error": [float(e) for e in ritz],
        "valid_limit_rad_s": valid,
        "requested_top_speed_rad_s": float(top_speed),
    }
    return out
