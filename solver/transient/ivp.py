"""The thesis's own approach as a baseline and cross-check of :func:`~.stepping.simulate`: the
same reduced equations integrated by ``scipy.integrate.solve_ivp`` (RK45 as Matlab's ode45)
with the contact force evaluated explicitly inside the right-hand side, and ``atol`` scaled
to the response size.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..rolling.rotating import RotatingModel
from ..rolling.speed import rolling_radius_of
from ..rolling.steady_load import steady_rolling_force
from .excitation import PointForce
from .operators import contact_candidates
from .road_profiles import RoadProfile, flat

__all__ = ["simulate_ivp"]


def simulate_ivp(
    rot: RotatingModel,
    *,
    duration: float,
    road: RoadProfile | None = None,
    forces: Sequence[PointForce] = (),
    contact: bool = True,
    margin: float = 0.01,
    t_eval: np.ndarray | None = None,
    rtol: float = 1e-6,
    atol: float | None = None,
    response_scale: float | None = None,
    method: str = "RK45",
):
    """The thesis's approach: the same reduced equations through ``solve_ivp`` (RK45 ≈ ode45).

    The contact force is evaluated inside the right-hand side from the current state (explicit,
    compression only), as in the thesis's ``con_force.m``. ``atol`` defaults to ``rtol`` times
    ``response_scale`` (the expected modal amplitude; default from the static load): the
    default absolute tolerance of 1e-6 is far too loose for modal coordinates of order 1e-4.

    Returns the ``scipy.integrate`` solution object (``.t``, ``.y`` = [η; η̇]).
    """
    from scipy.integrate import solve_ivp

    b = rot.basis
    m = rot.nmodes
    dim = b.dim
    if road is None and b.load > 0:
        road = flat()
    if not contact:
        road = None
    v_belt = rot.speed * rolling_radius_of(rot)
    cand = contact_candidates(b, margin, road)
    nodes_c = b.road.nodes[cand] if cand.size else np.zeros(0, dtype=int)
    k_c = b.road.bed[cand] if cand.size else np.zeros(0)
    gap0 = b.road.penetration[cand] if cand.size else np.zeros(0)
    f_static = k_c * np.maximum(gap0, 0.0)
    x_c = b.coords[nodes_c, 0] if cand.size else np.zeros(0)
    phi_c = b.shapes[dim * nodes_c + 1] if cand.size else np.zeros((0, m))
    K, C = rot.stiffness, rot.damping_matrix
    dist = [(f, b.shapes.T @ f.distribution(b, 0.0, rot.speed)) for f in forces]
    f_steady = steady_rolling_force(rot)

    def rhs(t, y):
        eta, etad = y[:m], y[m:]
        force = f_steady.copy()
        if cand.size:
            g = gap0 - phi_c @ eta
            if road is not None:
                g = g + road.height(x_c, t, v_belt)
            force += phi_c.T @ (k_c * np.maximum(g, 0.0) - f_static)
        for f, p in dist:
            pp = p if f.fixed_to == "space" else b.shapes.T @ f.distribution(b, t, rot.speed)
            force += pp * f.signal(t)
        return np.concatenate([etad, force - K @ eta - C @ etad])

    if atol is None:
        scale = response_scale
        if scale is None:
            lam = np.diag(K).clip(min=1e-12)
            scale = max(float(np.abs(phi_c.T @ f_static / lam).max()) if cand.size else 0.0, 1e-12)
        atol = rtol * scale
    t_end = duration if t_eval is None else max(duration, float(np.max(t_eval)))
    return solve_ivp(
        rhs, (0.0, t_end), np.zeros(2 * m), method=method, rtol=rtol, atol=atol, t_eval=t_eval
    )
