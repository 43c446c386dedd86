"""Full-order Eulerian FE integration of the rolling ring: the reference for the reduced model.

The same equations as the reduced model, without reduction, on the free DOFs:

    M ü + (γ₁M + 2ΩB) u̇ + (K_T − Ω²W̃ + Ωγ₁(B − M e_z×)) u = Sᵀ(f_c − f_c0) + f_ext + F_s

with F_s = (Ω²W̃ − Ωγ₁(B − M e_z×)) u_d the steady load of the road's static deformation u_d
(:mod:`tyremodal.solver.rolling.steady_load`)
(mass-proportional damping γ₁ acting on the co-rotational rate; stiffness-proportional damping
would need M⁻¹ in full order and is left out here). Newmark's average-acceleration scheme with a
constant, factorised effective stiffness; the contact forces at the candidate nodes are solved each
step consistently with the step's response through the compliance ``S K_eff⁻¹ Sᵀ``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from ..fe.model import FEModel
from ..rolling.convection import convective_matrices, spin_operator
from ..rolling.speed import rolling_radius as speed_rolling_radius
from ..rolling.speed import tread_radius
from ..static.equilibrium import Equilibrium
from ..static.road_contact import road_for
from .contact_set import solve_contact
from .road_profiles import RoadProfile, flat

__all__ = ["FullOrderResult", "fullorder_transient"]


@dataclass(frozen=True, eq=False)
class FullOrderResult:
    """Time histories of the full-order run: time (s), displacement of the output DOFs (m),
    contact force per candidate node (N), wall time (s)."""

    time: np.ndarray
    displacement: np.ndarray
    output_dofs: np.ndarray
    contact_nodes: np.ndarray
    contact_force: np.ndarray
    wall_time: float

    @property
    def total_contact_force(self) -> np.ndarray:
        return self.contact_force.sum(axis=0)


def fullorder_transient(
    model: FEModel,
    state: Equilibrium,
    *,
    speed: float,
    duration: float,
    dt: float,
    road: RoadProfile | None = None,
    mass_damping: float = 0.0,
    output_dofs: np.ndarray | None = None,
    margin: float = 0.01,
    rolling_radius: float | None = None,
) -> FullOrderResult:
    """Newmark integration of the full-order Eulerian ring on a road (see module docstring)."""
    free = model.free_dofs
    B, Wt = convective_matrices(model)
    E = spin_operator(model.ndof, model.dim)
    M = model.mass
    Kt = state.tangent
    om = float(speed)
    g1 = float(mass_damping)
    C = g1 * M + 2 * om * B
    Ks = Kt - om**2 * Wt + om * g1 * (B - M @ E)
    # the steady convective load of the road's static deformation (see
    # tyremodal.solver.rolling.steady_load)
    f_roll = np.zeros(model.ndof)
    if state.reference_displacement is not None:
        ud = (state.displacement - state.reference_displacement).ravel()
        f_roll = om**2 * (Wt @ ud) - om * g1 * (B @ ud - M @ (E @ ud))
    f_roll = f_roll[free]
    M, C, Ks = (model.restrict(a) for a in (M, C, Ks))
    beta, gamma = 0.25, 0.5
    a0, a1 = 1 / (beta * dt**2), gamma / (beta * dt)
    a2, a3 = 1 / (beta * dt), 1 / (2 * beta) - 1
    a4, a5 = gamma / beta - 1, dt / 2 * (gamma / beta - 2)
    Keff = sp.csc_matrix(Ks + a0 * M + a1 * C)
    t0 = time.perf_counter()
    lu = spla.splu(Keff, permc_spec="COLAMD")
    road = road or flat()
    rd = road_for(model)
    contact = state.contact
    y_stat = model.coords[rd.nodes, 1] + state.displacement[rd.nodes, 1]
    height = contact.road_height if contact is not None else float(y_stat.min())
    gap_all = height - y_stat
    cand = np.flatnonzero(gap_all > -margin)
    nodes_c = rd.nodes[cand]
    k_c = rd.stiffness[cand]
    gap0 = gap_all[cand]
    f_static = k_c * np.maximum(gap0, 0.0)
    x_c = model.coords[nodes_c, 0]
    dof_c = model.dim * nodes_c + 1
    pos_c = np.searchsorted(free, dof_c)
    S = sp.csr_matrix(
        (np.ones(cand.size), (np.arange(cand.size), pos_c)), shape=(cand.size, free.size)
    )
    comp = lu.solve(S.T.toarray())  # K_eff⁻¹ Sᵀ
    D = S @ comp
    if rolling_radius is None:
        rolling_radius = speed_rolling_radius(
            tread_radius(model.coords, model.tread_nodes),
            contact.deflection if contact else 0.0,
        )
    v_belt = om * rolling_radius
    out = np.asarray(output_dofs if output_dofs is not None else dof_c[:1])
    out_pos = np.searchsorted(free, out)
    n = int(np.ceil(duration / dt - 1e-9))
    u = np.zeros(free.size)
    v = np.zeros(free.size)
    a = np.zeros(free.size)
    t_out = np.arange(n + 1) * dt
    u_out = np.zeros((out.size, n + 1))
    fc_out = np.zeros((cand.size, n + 1))
    # consistent start: the road as it is at t = 0, and the acceleration it causes
    g_start = gap0 + road.height(x_c, 0.0, v_belt)
    f_c = k_c * np.maximum(g_start, 0.0)
    force0 = np.zeros(free.size)
    force0[pos_c] = f_c - f_static
    force0 += f_roll
    a = spla.spsolve(sp.csc_matrix(M), force0)
    fc_out[:, 0] = f_c
    active = f_c > 0
    with threadpool_limits(1):
        for k in range(1, n + 1):
            t = k * dt
            rhs = M @ (a0 * u + a2 * v + a3 * a) + C @ (a1 * u + a4 * v + a5 * a)
            rhs[pos_c] -= f_static
            rhs += f_roll
            ustar = lu.solve(rhs)
            gstar = gap0 + road.height(x_c, t, v_belt) - ustar[pos_c]
            f_c, active = solve_contact(k_c, gstar, D, active)
            u_new = ustar + comp @ f_c
            a_new = a0 * (u_new - u) - a2 * v - a3 * a
            v = v + dt * ((1 - gamma) * a + gamma * a_new)
            u, a = u_new, a_new
            u_out[:, k] = u[out_pos]
            fc_out[:, k] = f_c
    return FullOrderResult(
        time=t_out,
        displacement=u_out,
        output_dofs=out,
        contact_nodes=nodes_c,
        contact_force=fc_out,
        wall_time=time.perf_counter() - t0,
    )
