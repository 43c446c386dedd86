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
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .assembly import SparsePattern, element_dofs
from .elasticity import internal_force_and_tangent
from .model import FEModel
from .pressure import pressure_force_and_stiffness

__all__ = ["ConvergenceError", "Equilibrium", "solve_inflation"]

log = logging.getLogger(__name__)


class ConvergenceError(RuntimeError):
    """Newton's method did not converge; the message gives the last residual and a hint."""


@dataclass(frozen=True, eq=False)
class Equilibrium:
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

    def max_displacement(self) -> float:
        """Largest nodal displacement magnitude (m)."""
        return float(np.linalg.norm(self.displacement, axis=1).max())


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


def _state(model: FEModel, u: np.ndarray, p: float):
    u_nodes = u.reshape(-1, model.dim)
    fe, ke, stress, _ = internal_force_and_tangent(model.quad, model.material, u_nodes)
    f_int = model.pattern.assemble_vector(fe)
    K = model.pattern.assemble(ke)
    if p != 0.0 and model.pressure_surface is not None:
        f_p, K_p = _pressure_terms(model, u_nodes, p)
    else:
        f_p, K_p = np.zeros(model.ndof), None
    K_T = K if K_p is None else K + K_p
    return f_int - f_p, K_T, stress, f_p


def solve_inflation(
    model: FEModel,
    *,
    pressure: float | None = None,
    steps: int | None = None,
    tol: float = 1e-10,
    max_iter: int = 25,
) -> Equilibrium:
    """Inflated equilibrium of a model and its tangent stiffness.

    Parameters
    ----------
    model : FEModel
        The reference model.
    pressure : float, optional
        Inflation pressure (Pa); default: the preset's.
    steps : int, optional
        Load steps of the pressure ramp (default: 1 below 1e5 Pa·m/E·h scale, else 4).
    tol : float
        Convergence when the free-DOF residual norm is below ``tol`` times the external force norm.
    max_iter : int
        Newton iterations allowed per load step.

    Raises
    ------
    ValueError
        For a negative pressure.
    ConvergenceError
        When a load step does not converge.
    """
    p_target = model.preset.pressure if pressure is None else float(pressure)
    if not np.isfinite(p_target) or p_target < 0:
        raise ValueError(f"pressure = {p_target!r} Pa is out of range [0, 5e6]")
    ndof = model.ndof
    u = np.zeros(ndof)
    free = model.free_dofs
    history: list[float] = []
    iterations = 0
    if p_target == 0.0:
        r, K_T, stress, _ = _state(model, u, 0.0)
        K_T = K_T + model.foundation
        return Equilibrium(
            displacement=u.reshape(-1, model.dim),
            stress=stress,
            tangent=K_T.tocsr(),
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
            r, K_T, stress, f_p = _state(model, u, p)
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
            du = spla.spsolve(sp.csc_matrix(A), rhs)[: free.size]
            u[free] += du
        else:
            raise ConvergenceError(
                f"inflation to p = {p:g} Pa (step {step}/{nsteps}) did not converge in "
                f"{max_iter} Newton iterations: last relative residual {history[-1]:.3e} "
                f"(tolerance {tol:g}). Hint: use more load steps (steps=...) or check that the "
                "pressure is physical for this model."
            )
    A = model.restrict(K_T + model.foundation)
    asym = abs(A - A.T).max() / max(abs(A).max(), 1e-300)
    K_sym = 0.5 * (K_T + K_T.T) + model.foundation
    return Equilibrium(
        displacement=u.reshape(-1, model.dim),
        stress=stress,
        tangent=sp.csr_matrix(K_sym),
        tangent_asymmetry=float(asym),
        pressure=p_target,
        converged=True,
        iterations=iterations,
        residual_history=tuple(history),
        reaction=r,
    )
