"""Damping models of the reduced system: modal ζ or Rayleigh (γ1 M + γ2 K), none by default.

Both are diagonal in the mass-normalised basis: ``Φᵀ C Φ = diag(d)`` with ``d = 2 ζ ω`` (modal) or
``d = γ1 + γ2 ω²`` (Rayleigh, K the tangent stiffness of the basis's state). Damping acts on the
objective, co-rotational rate of the displacement (docs/design.md), which adds the rotating damping
``Ω Φᵀ C (∂β − e_z×) Φ = Ω diag(d) (ΦᵀBΦ − ΦᵀM(e_z×)Φ)`` to the stiffness; since
φᵢᵀK = ωᵢ² φᵢᵀM exactly, no full-order matrix is needed for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Damping"]


@dataclass(frozen=True, kw_only=True)
class Damping:
    """Damping of the structure.

    Parameters
    ----------
    zeta : float or array, optional
        Modal damping ratio (uniform, or one per mode of the basis), dimensionless, ≥ 0.
    mass_coefficient : float
        Rayleigh γ1 (1/s), C = γ1 M + γ2 K.
    stiffness_coefficient : float
        Rayleigh γ2 (s).
    """

    zeta: float | tuple | np.ndarray | None = None
    mass_coefficient: float = 0.0
    stiffness_coefficient: float = 0.0

    def __post_init__(self):
        z = None if self.zeta is None else np.asarray(self.zeta, dtype=float)
        if z is not None and (np.any(~np.isfinite(z)) or np.any(z < 0) or np.any(z >= 10)):
            raise ValueError(f"damping zeta = {self.zeta!r} must be in [0, 10)")
        if z is not None and (self.mass_coefficient or self.stiffness_coefficient):
            raise ValueError("give either modal zeta or Rayleigh coefficients, not both")
        for name in ("mass_coefficient", "stiffness_coefficient"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"damping {name} = {v!r} must be >= 0")

    @classmethod
    def none(cls) -> Damping:
        return cls()

    @classmethod
    def modal(cls, zeta) -> Damping:
        return cls(zeta=zeta)

    @classmethod
    def rayleigh(cls, mass_coefficient: float = 0.0, stiffness_coefficient: float = 0.0):
        return cls(mass_coefficient=mass_coefficient, stiffness_coefficient=stiffness_coefficient)

    def modal_coefficients(self, omega: np.ndarray) -> np.ndarray:
        """Diagonal d of ΦᵀCΦ for natural frequencies ``omega`` (rad/s), in 1/s."""
        omega = np.asarray(omega, dtype=float)
        if self.zeta is not None:
            z = np.broadcast_to(np.asarray(self.zeta, dtype=float), omega.shape)
            return 2.0 * z * omega
        return self.mass_coefficient + self.stiffness_coefficient * omega**2

    @property
    def is_zero(self) -> bool:
        return (self.zeta is None or not np.any(np.asarray(self.zeta))) and not (
            self.mass_coefficient or self.stiffness_coefficient
        )
