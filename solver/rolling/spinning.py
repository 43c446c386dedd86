"""The steady spinning state, consistently: nonlinear equilibrium under the centrifugal load at Ω.

In the axle-fixed (Eulerian) description every DOF is an inertial Cartesian component on the
fixed reference mesh and the material acceleration of a steady state is Ω²∂β²(X + u). Its weak
form, integrated by parts along β, is −Ω² W̃ (X + u), and W̃ X = M X_⊥ (X_⊥: the in-plane
position). A steady spinning state (no road) therefore solves

    r(u) = f_int(u) − f_p(u) + K_f (u − u_inf) − Ω² (M X_⊥ + W̃ u) = 0,

with Newton's tangent ``K_T(u) + K_f − Ω² W̃``: the centrifugal load on the *displaced*
position, −Ω² W̃ u, is the same W that the rotating model subtracts for the perturbations, so the
steady state and its linearisation share one operator and nothing is counted twice.

About that state the perturbation η obeys (see :mod:`tyremodal.solver.rolling.rotating`)

    M ü + (G + C) u̇ + (K_T(u_s) − Ω² W̃ + Ω C_β) u = f,

i.e. the tangent at the spun state (material + stress stiffness of its nonlinear stress + pressure
load stiffness + foundation) replaces ``K_T(u_inf) + Ω² K_σ`` of the cheap model, in which K_σ is
the stress stiffness of the *linear* stress ``K_T(u_inf)⁻¹ M X_⊥`` scaled with Ω². G, W̃ and B live
on the reference mesh and stay exact: the kinetic energy ½∫ρ|∂t u + Ω∂β(X + u)|² dV is written
over the reference volume, so the deformed geometry enters only through K_T(u_s).

The cheap model expands the tangent linearly about the basis's own state Ω_s (usually 0):
K_T(u_s(Ω)) ≈ K_T(u_s(Ω_s)) + (Ω² − Ω_s²) K_σ. :func:`certify_linear` measures its error against
modes re-solved about the consistent state at a ladder of speeds and
:func:`with_certified_range` records the speed range where it is within 0.5 %. A Rayleigh–Ritz
projection of K_T(u_s(Ω)) on the basis about the inflated state is *not* a substitute: a thin
wall's bending modes are inextensional only relative to their own geometry, and on the grown
torus (5.7 mm at 100π rad/s) they stretch: the projected lowest frequency came out 175 Hz
against 73 Hz re-solved (seed-torus, coarse mesh).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..eigen.mirror import factor_mirror, split_for_solves
from ..fe.model import FEModel
from ..static.equilibrium import (
    ConvergenceError,
    Equilibrium,
    pressure_state,
    solve_inflation,
    symmetric_tangent,
)
from ..static.validity import DEFAULT_LIMITS, ValidityError, ValidityLimits, check_validity
from .convection import convective_matrices

__all__ = [
    "LINEAR_TOLERANCE",
    "SpinningStates",
    "certify_linear",
    "cross_error",
    "frequency_error",
    "solve_spinning",
    "spinning_ladder",
    "state_label",
    "tangent_rate",
    "with_certified_range",
]

LINEAR_TOLERANCE = 0.005
"""Largest relative frequency error of the cheap Ω²K_σ model accepted by ``prestress="auto"``."""

CHECK_STEPS = 8
"""Check speeds of :func:`certify_linear`: the top speed in this many equal steps."""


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
        The inflated state (default :func:`tyremodal.solver.static.equilibrium.solve_inflation`);
        the foundation's natural length is its displacement.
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
        r_int, _, stress, f_p = pressure_state(model, u, p, tangent=False)
        r = r_int + F @ (u - u_inf) - f_cent - om**2 * (Wt @ u)
        scale = max(np.linalg.norm(f_cent[free]), np.linalg.norm(f_p[free]), 1e-300)
        res = float(np.linalg.norm(r[free]) / scale)
        history.append(res)
        if res < tol or (om == 0.0 and p == 0.0):
            break
        iterations += 1
        if lu is None or res > 0.1 * res_prev:  # modified Newton while it converges fast
            _, K_T, _, _ = pressure_state(model, u, p)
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
    _, K_T, _, _ = pressure_state(model, u, p)
    tangent, asym = symmetric_tangent(model, K_T, F)
    state = Equilibrium(
        displacement=u.reshape(-1, model.dim),
        stress=stress,
        tangent=tangent,
        tangent_asymmetry=asym,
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


def tangent_rate(
    model: FEModel, state: Equilibrium, shapes: np.ndarray, *, road: sp.spmatrix | None = None
) -> np.ndarray:
    """Φᵀ (dK_T/dΩ²) Φ at a spinning state (kg): the first-order prestress along the states.

    Along the family of spinning states u_s(Ω), the state moves by
    du/dΩ² = (K_T + K_f − Ω_s² W̃)⁻¹ (M X_⊥ + W̃ u_s) (the derivative of :func:`solve_spinning`'s
    residual) and the structural tangent by its directional derivative K_T'(u_s)[du]: the stress
    stiffness of the stress increment *at the deformed state* plus the change of the material
    and pressure-load stiffness with the displacement. The linear model's K_σ keeps only the
    first part, of the linear stress, with the tangent at rest (no −Ω²W̃): about a state at speed
    its error is first order in Ω² − Ω_s² (tyre-ring, 60 modes, 300 → 360 rad/s: 6.2 % against
    0.50 % with this rate). The derivative is a central difference of the assembled tangent
    (step 10⁻³ of the state's largest displacement), projected on ``shapes``. For a loaded
    (rolling) state the road springs of the active contact nodes join the solve for du at a
    fixed road and active set (under load control the road also moves a little with speed:
    not in this rate; the ladder of :func:`spinning_ladder` measures what it leaves).

    Parameters
    ----------
    model : FEModel
    state : Equilibrium
        A spinning state (:func:`solve_spinning`, or ``solve_loaded(speed=)`` with ``road``).
    shapes : ndarray, (ndof, m)
    road : sparse matrix, optional
        The linearised road springs (N/m, full DOFs) of a loaded state.

    Returns
    -------
    ndarray, (m, m)
        Symmetric.
    """
    om = float(state.speed)
    u = state.displacement.ravel()
    _, Wt = convective_matrices(model)
    free = model.free_dofs
    a = model.restrict(state.tangent - om**2 * Wt + (0 if road is None else road))
    rhs = (centrifugal_load(model) + Wt @ u)[free]
    du = np.zeros(model.ndof)
    if model.fixed_dofs.size == 0 and model.foundation.nnz == 0 and road is None:  # free ring
        c = sp.csr_matrix(model.rigid_body_vectors()[free])
        a = sp.bmat([[a, c], [c.T, None]], format="csc")
        du[free] = spla.spsolve(a, np.concatenate([rhs, np.zeros(c.shape[1])]))[: free.size]
    else:
        a = sp.csc_matrix(0.5 * (a + a.T))
        du[free] = factor_mirror(a, split_for_solves(model)).solve(rhs)
    h = 1e-3 * max(np.abs(u).max(), 1e-9) / max(np.abs(du).max(), 1e-300)
    _, k_plus, _, _ = pressure_state(model, u + h * du, state.pressure)
    _, k_minus, _, _ = pressure_state(model, u - h * du, state.pressure)
    d = shapes.T @ (((k_plus - k_minus) / (2 * h)) @ shapes)
    return 0.5 * (d + d.T)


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


def certify_linear(
    basis,
    model: FEModel,
    inflated: Equilibrium,
    speeds,
    *,
    tolerance: float = LINEAR_TOLERANCE,
    limits: ValidityLimits = DEFAULT_LIMITS,
) -> tuple[np.ndarray, np.ndarray, list[Equilibrium]]:
    """Error of ``rotating_model(basis, Ω, prestress="linear")`` against the consistent model.

    The consistent model at Ω: the spinning state (:func:`solve_spinning`), the modes re-solved
    about it (the same number as ``basis`` holds,
    :func:`tyremodal.solver.eigen.modes.compute_modes`) and the rotating model on them without added
    prestress. Both undamped; compared on the lower half of the spectrum (:func:`frequency_error`),
    where neither basis's truncation shows. Speeds are visited in the given order (ascending away
    from the basis's own speed) and the ladder stops after the first error above ``tolerance``, or
    where no valid state exists.

    Returns
    -------
    (speeds checked, errors, spinning states)
    """
    from ..eigen.modes import compute_modes
    from .rotating import rotating_model

    done, errors, states = [], [], []
    prev = inflated
    for om in np.asarray(speeds, dtype=float):
        try:
            st = solve_spinning(model, speed=om, inflated=inflated, start=prev, limits=limits)
        except (ConvergenceError, ValidityError):
            errors.append(np.inf)
            done.append(om)
            break
        spun = compute_modes(model, st, n_modes=basis.nmodes).elastic()
        # about its own state: (Ω² − Ω_s²) K_σ = 0, Λ holds the consistent prestress
        f_ref = rotating_model(spun, om, prestress="linear").modes().frequencies_hz
        f_lin = rotating_model(basis, om, prestress="linear").modes().frequencies_hz
        f_ref, f_lin = f_ref[f_ref > 0.01], f_lin[f_lin > 0.01]
        errors.append(frequency_error(f_ref, f_lin, count=min(f_ref.size, f_lin.size) // 2))
        done.append(om)
        states.append(st)
        prev = st
        if errors[-1] > tolerance:
            break
    return np.array(done), np.array(errors), states


def _crossing(base: float, speeds: np.ndarray, errors: np.ndarray, tolerance: float) -> float:
    """Speed where the error first reaches ``tolerance``, linear in Ω² between the checked
    speeds (error 0 at the base speed); the last speed when it never does. A speed without a
    valid state (error ∞) ends the range at the check before it."""
    om = np.concatenate([[base], speeds])
    e = np.concatenate([[0.0], errors])
    over = np.flatnonzero(e > tolerance)
    if over.size == 0:
        return float(om[-1])
    j = int(over[0])
    if not np.isfinite(e[j]):
        return float(om[j - 1])
    s0, s1 = om[j - 1] ** 2, om[j] ** 2
    return float(np.sqrt(s0 + (tolerance - e[j - 1]) * (s1 - s0) / (e[j] - e[j - 1])))


def _refine(basis, model, inflated, base, speeds, errors, limits, *, steps: int = 3) -> float:
    """The range end from :func:`_crossing`, checked there and pulled back by bisection
    towards the last passing check until the error at it is within the tolerance."""
    end = _crossing(base, speeds, errors, LINEAR_TOLERANCE)
    passed = [base] + [
        float(s) for s, e in zip(speeds, errors, strict=True) if e <= LINEAR_TOLERANCE
    ]
    good = passed[-1]
    if end == good:
        return end
    for _ in range(steps):
        _, err, _ = certify_linear(basis, model, inflated, [end], tolerance=np.inf, limits=limits)
        if err[0] <= LINEAR_TOLERANCE:
            return end
        end = 0.5 * (end + good)
    return good


def with_certified_range(
    basis,
    model: FEModel,
    state: Equilibrium,
    *,
    top_speed: float,
    steps: int = CHECK_STEPS,
    limits: ValidityLimits = DEFAULT_LIMITS,
):
    """``basis`` with the speed range where its linear prestress model is within 0.5 %.

    The checks run from the basis's own speed Ω_s = ``state.speed`` up to ``top_speed`` and, when
    Ω_s > 0, down to 0, in steps of ``top_speed / steps`` (:func:`certify_linear`); the range
    ends where the error, interpolated linearly in Ω² between the checks, reaches 0.5 %.

    Returns
    -------
    ModalBasis
        With ``rotating.state_speed``, ``rotating.spin_range`` = (low, high) (rad/s) and
        ``info["spinning"]``: the speeds checked, their errors and the tread's radial growth
        there (m).
    """
    import dataclasses

    if state.contact is not None:
        raise ValueError("the certified speed range is for an unloaded state (no road contact)")
    if not (np.isfinite(top_speed) and top_speed > 0):
        raise ValueError(f"top_speed = {top_speed!r} rad/s must be > 0")
    base = float(state.speed)
    inflated = state if base == 0.0 else solve_inflation(model, limits=limits)
    el = basis.elastic()
    step = top_speed / steps
    up = base + step * np.arange(1, steps + 1)
    up = up[up <= top_speed * (1 + 1e-12)]
    s_up, e_up, st_up = certify_linear(el, model, inflated, up, limits=limits)
    high = _refine(el, model, inflated, base, s_up, e_up, limits)
    low, s_dn, e_dn = 0.0, np.zeros(0), np.zeros(0)
    if base > 0.0:
        down = base - step * np.arange(1, steps + 1)
        down = np.append(down[down > 0.0], 0.0)
        s_dn, e_dn, _ = certify_linear(el, model, inflated, down, limits=limits)
        low = _refine(el, model, inflated, base, s_dn, e_dn, limits)
    tread = model.tread_nodes
    r0 = np.hypot(model.coords[tread, 0], model.coords[tread, 1])

    def growth(st: Equilibrium) -> float:
        x = model.coords[tread, :2] + st.displacement[tread, :2] - inflated.displacement[tread, :2]
        return float(np.mean(np.hypot(x[:, 0], x[:, 1]) - r0))

    out = dataclasses.replace(
        basis,
        rotating=dataclasses.replace(basis.rotating, state_speed=base, spin_range=(low, high)),
        info=dict(basis.info),
    )
    out.info["spinning"] = {
        "state_speed_rad_s": base,
        "checked_speeds_rad_s": [float(s) for s in np.concatenate([s_dn, s_up])],
        "linear_error": [float(e) for e in np.concatenate([e_dn, e_up])],
        "tread_growth_m": [growth(s) for s in st_up],
        "range_rad_s": [low, high],
        "top_speed_rad_s": float(top_speed),
    }
    return out


# --------------------------------------------------------------------------- a ladder of states

FIRST_STEP_KMH = 120.0
"""The ladder's first trial state (:func:`spinning_ladder`) is at this tread speed (km/h); the
later steps follow from the measured errors."""

STEP_SAFETY = 0.8
"""A ladder step aims at this share of :data:`LINEAR_TOLERANCE` (the error is about linear in
Ω² − Ω_s², so the next step in Ω² is the last one scaled by ``STEP_SAFETY · tolerance / error``)."""

MAX_TRIALS = 6
"""Trial states per ladder step before the ladder gives up (the step shrinks each time)."""

MAX_STATES = 16
"""Most states of a ladder: past them it stops (each one is an eigen-solve; a basis whose
states must be that dense is too small, or the speed is near a backward wave's standstill)."""


@dataclass(frozen=True, eq=False)
class SpinningStates:
    """Bases about consistent spinning states, each serving the speeds up to the next one.

    State i (basis about the spinning state at Ω_s,i, ascending; state 0 is the rest state with
    the linear Ω²K_σ model) serves Ω_s,i ≤ |Ω| < Ω_s,i+1 with the linear correction
    (Ω² − Ω_s,i²)·``centrifugal`` of its own basis; the last state serves its own speed.
    Neighbouring states certify each other (:func:`spinning_ladder`): state i's model evaluated
    at Ω_s,i+1 is within :data:`LINEAR_TOLERANCE` of the consistent model there (modes
    re-solved about that state) and the other way round. ``bounds[i]``, the error of state i at
    Ω_s,i+1, bounds its error over its interval: the error grows with Ω² − Ω_s,i² (measured:
    about linearly for the K_σ model of the rest state, quadratically for the tangent rate of a
    spinning state), the assumption every certified range in
    :mod:`tyremodal.solver.rolling.spinning` makes between its checks.

    Attributes
    ----------
    bases : tuple of ModalBasis
        Elastic bases, one per state (a loaded one carries its own road springs).
    speeds : ndarray
        Ω_s of each state (rad/s).
    bounds : ndarray
        Error of state i's model at Ω_s,i+1 (relative frequency error; 0 for the last state).
    back : ndarray
        Error of state i+1's model at Ω_s,i (the reverse check), one fewer.
    info : dict
        The ladder's trials (speed, both errors, kept), ``covers_rad_s`` and, when it stopped
        below the requested speed, ``stopped`` (why).
    """

    bases: tuple
    speeds: np.ndarray
    bounds: np.ndarray
    back: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def top_speed(self) -> float:
        """The highest |Ω| covered (rad/s): the last state's speed."""
        return float(self.speeds[-1])

    def index(self, speed: float) -> int:
        """The state serving ``speed`` (rad/s; its magnitude).

        Raises
        ------
        ValueError
            |Ω| above :attr:`top_speed`, naming the covered range (and why the ladder stopped).
        """
        om = abs(float(speed))
        if not om <= self.top_speed * (1 + 1e-12):
            why = self.info.get("stopped", "the states were computed up to this speed")
            raise ValueError(
                f"speed = {speed:.6g} rad/s is outside the consistent spinning model: its states "
                f"cover |Ω| ≤ {self.top_speed:.6g} rad/s ({why})"
            )
        return int(np.searchsorted(self.speeds, om * (1 + 1e-12), side="right") - 1)

    def basis_at(self, speed: float):
        """The elastic basis of the state serving ``speed``."""
        return self.bases[self.index(speed)]

    def describe(self, speed: float) -> dict:
        """``prestress_model`` ("linear" about the rest state, or "spinning state at Ω_s = …
        rad/s"), ``prestress_state_speed_rad_s`` and ``prestress_error_bound`` at ``speed``."""
        i = self.index(speed)
        exact = abs(float(speed)) <= self.speeds[i] * (1 + 1e-12)
        return {
            "prestress_model": state_label(float(self.speeds[i])),
            "prestress_state_speed_rad_s": float(self.speeds[i]),
            "prestress_error_bound": 0.0 if exact else float(self.bounds[i]),
        }


def state_label(state_speed: float) -> str:
    """ "linear" for the rest state, else "spinning state at Ω_s = … rad/s"."""
    if state_speed == 0.0:
        return "linear"
    return f"spinning state at Ω_s = {state_speed:.6g} rad/s"


def _own_frequencies(basis, speed: float) -> np.ndarray:
    """Undamped frequencies (Hz, > 0.01) of ``basis``'s linear model at ``speed``, with its own
    road springs (zero when unloaded)."""
    from .rotating import rotating_model

    rot = rotating_model(basis, speed, extra_stiffness=basis.road_stiffness(), prestress="linear")
    f = rot.modes().frequencies_hz
    return f[f > 0.01]


def cross_error(basis, other) -> float:
    """Error of ``basis``'s linear model at ``other``'s state speed against ``other``'s own
    (consistent) model: :func:`frequency_error` on the lower half of the spectrum."""
    om = other.rotating.state_speed
    f_ref = _own_frequencies(other, om)
    f_lin = _own_frequencies(basis, om)
    return frequency_error(f_ref, f_lin, count=min(f_ref.size, f_lin.size) // 2)


def spinning_ladder(
    basis_at,
    *,
    top_speed: float,
    first_step: float,
    tolerance: float = LINEAR_TOLERANCE,
) -> SpinningStates:
    """Consistent spinning states from rest up to ``top_speed``, each certifying its neighbours.

    From state i at Ω_i the next trial is at Ω² = Ω_i² + d; its basis (``basis_at(Ω)``: modes
    about the consistent spinning state, cached by the caller) is kept when both cross errors
    (:func:`cross_error`, i → trial and trial → i) are within ``tolerance``. d starts at
    ``first_step²`` and follows the measured error e: d ← d · clip(STEP_SAFETY · tolerance / e,
    ¼, 2) after each trial, so the speeds depend only on the model, not on ``top_speed`` (a
    later, longer ladder repeats the shorter one and finds its bases in the cache). The ladder
    stops at the first state at or above ``top_speed``, or where no state can be kept
    (:data:`MAX_TRIALS`, or no valid spinning state: divergence, strain limit), or after
    :data:`MAX_STATES` states; it then covers up to its last state.

    Parameters
    ----------
    basis_at : callable
        ``basis_at(Ω)`` → elastic ModalBasis about the spinning state at Ω (rad/s);
        ``basis_at(0.0)`` is the rest state. May raise ConvergenceError or ValidityError.
    top_speed : float
        Highest |Ω| to cover (rad/s).
    first_step : float
        The first trial speed (rad/s).
    tolerance : float
        Largest accepted cross error (relative).

    Returns
    -------
    SpinningStates
    """
    if not (np.isfinite(top_speed) and top_speed >= 0):
        raise ValueError(f"top_speed = {top_speed!r} rad/s must be finite and ≥ 0")
    if not (np.isfinite(first_step) and first_step > 0):
        raise ValueError(f"first_step = {first_step!r} rad/s must be > 0")
    kept = [basis_at(0.0)]
    fwd_err, bwd_err = [], []  # error of state i at i+1, of state i+1 at i
    trials = []
    d = first_step**2
    stopped = None
    while kept[-1].rotating.state_speed < top_speed * (1 - 1e-12):
        cur = kept[-1]
        if len(kept) >= MAX_STATES:
            stopped = (
                f"{MAX_STATES} states reach only {cur.rotating.state_speed:.6g} rad/s: each "
                f"certifies {100 * tolerance:g} % over a short interval only (more modes may help; "
                "prestress='linear' is the unchecked model)"
            )
            break
        for _ in range(MAX_TRIALS):
            om = float(np.sqrt(cur.rotating.state_speed**2 + d))
            try:
                trial = basis_at(om)
            except (ConvergenceError, ValidityError) as exc:
                trials.append({"speed_rad_s": om, "error": None, "kept": False, "why": str(exc)})
                d *= 0.25
                continue
            e_f, e_b = cross_error(cur, trial), cross_error(trial, cur)
            e = max(e_f, e_b)
            ok = e <= tolerance
            trials.append({"speed_rad_s": om, "error": [e_f, e_b], "kept": ok})
            d *= float(np.clip(STEP_SAFETY * tolerance / max(e, 1e-300), 0.25, 2.0))
            if ok:
                kept.append(trial)
                fwd_err.append(e_f)
                bwd_err.append(e_b)
                break
        else:
            stopped = (
                f"no spinning state above {cur.rotating.state_speed:.6g} rad/s certifies within "
                f"{100 * tolerance:g} % after {MAX_TRIALS} trials (last: {trials[-1]})"
            )
            break
    info = {"trials": trials, "covers_rad_s": [0.0, float(kept[-1].rotating.state_speed)]}
    if stopped:
        info["stopped"] = stopped
    return SpinningStates(
        bases=tuple(kept),
        speeds=np.array([b.rotating.state_speed for b in kept], dtype=float),
        bounds=np.array([*fwd_err, 0.0]),
        back=np.array(bwd_err),
        info=info,
    )
