"""The steady convective load on a rolling *loaded* tyre.

A basis about the static loaded state measures motion η from that state. When the tyre rolls,
the static road deformation u_d (loaded minus inflated state) is itself carried round: the
linearised Eulerian equations for the total displacement u_d + u,

    M ü + (C + G) u̇ + (K − W + Ω C_β)(u_d + u) = f_c(u_d + u),   K u_d = f_c(u_d),

leave on the right-hand side of the equation for u the constant load ``(W − Ω C_β) u_d``. In
modal form, with D = ΦᵀCΦ:

    F_s = Ω² ΦᵀW̃u_d − Ω D (ΦᵀBu_d − ΦᵀM(e_z×)u_d).

It is what makes the stationary rolling state differ from the static one (a rolling tyre's
patch shifts and its contact pressure becomes asymmetric with damping). The inflated state is
axisymmetric and carries no such load beyond the centrifugal effect, which is left out with the
centrifugal prestress (DESIGN.md).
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
    if b.rolling_load is None or rot.speed == 0.0:
        return np.zeros(rot.nmodes)
    w, bb, e = b.rolling_load
    d = rot.damping.modal_coefficients(b.omega)
    om = rot.speed
    return om**2 * w - om * d * (bb - e)
