"""The steady convective load on a rolling *loaded* tyre.

A basis about the static loaded state measures motion η from that state. When the tyre rolls,
the static road deformation u_d (loaded minus inflated state) is itself carried round: the
linearised Eulerian equations for the total displacement u_d + u,

    M ü + (C + G) u̇ + (K + Ω²K_σ − W + Ω C_β)(u_d + u) = f_c(u_d + u),   K u_d = f_c(u_d),

leave on the right-hand side of the equation for u the constant load
``(W − Ω²K_σ − Ω C_β) u_d`` (K_σ the centrifugal prestress stiffness per unit Ω², when the
rotating model includes it). In modal form, with D = ΦᵀCΦ:

    F_s = Ω² (ΦᵀW̃u_d − ΦᵀK_σu_d) − Ω D (ΦᵀBu_d − ΦᵀM(e_z×)u_d).

It is what makes the stationary rolling state differ from the static one (a rolling tyre's
patch shifts and its contact pressure becomes asymmetric with damping). The inflated state is
axisymmetric and carries no such load beyond the steady centrifugal expansion, which is left
out (docs/design.md).
"""

from __future__ import annotations

import numpy as np

from .rotating import RotatingModel

__all__ = ["steady_rolling_force"]


def steady_rolling_force(rot: RotatingModel) -> np.ndarray:
    """F_s (m,) of the rotating model's basis at its speed (zero for an unloaded basis).

    Units of a modal force, N/√kg.
    """
    b = rot.basis
    load = None if b.road is None else b.road.rolling_load
    if load is None or rot.speed == 0.0:
        return np.zeros(rot.nmodes)
    w, bb, e = load[:3]
    d = rot.damping.modal_coefficients(b.omega)
    om = rot.speed
    if rot.centrifugal:
        if load.shape[0] < 4:
            raise ValueError(
                "the basis has no prestress row in rolling_load (an older layout): recompute it"
            )
        w = w - load[3]
    return om**2 * w - om * d * (bb - e)
