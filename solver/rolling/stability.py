"""Stability of the rolling tyre: a response at an unstable speed is an error, not a result.

The reduced rotating model (:mod:`tyremodal.solver.rolling.rotating`) in first-order form ẋ = A(Ω) x
has the eigenvalues λ_k(Ω). Its free response grows as e^{max Re λ · t} when some Re λ > 0
(divergence or flutter above a critical speed): a transient then grows without bound and an FRF
describes no steady state. :func:`check_stable` refuses such a speed with
:class:`UnstableSpeedError`, naming the speed, the first unstable speed below it and the growth
rate; callers that want the numbers anyway pass ``allow_unstable=True`` and carry the
:class:`StabilityReport`.

"Unstable" is Re λ > 10⁻⁸ max|λ| (:func:`tyremodal.solver.rolling.rotating.is_stable`; a neutrally
stable free rigid rotation shows round-off of that size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotating import RotatingModel, is_stable, rotating_model

__all__ = [
    "StabilityReport",
    "UnstableSpeedError",
    "check_stable",
    "first_unstable_speed",
    "growth_rate",
    "stability_report",
]

SCAN_POINTS = 32
"""Speeds of the scan 0 … |Ω| for the first unstable speed (then refined by bisection)."""

BISECTIONS = 24
"""Bisection steps refining the first unstable speed (relative resolution 2⁻²⁴ / SCAN_POINTS)."""


@dataclass(frozen=True)
class StabilityReport:
    """Stability of a rotating model at its speed.

    Attributes
    ----------
    speed : float
        Ω (rad/s) of the model.
    stable : bool
        No eigenvalue of the state matrix has Re λ > 10⁻⁸ max|λ|.
    growth_rate : float
        max Re λ over all eigenvalues (1/s); > 0 grows, ≤ 0 decays or is neutral.
    first_unstable_speed : float or None
        The lowest speed of the same sign in [0, Ω] at which the model is unstable (rad/s), on
        a scan of :data:`SCAN_POINTS` speeds refined by bisection; None when stable at Ω.
    centrifugal : bool
        Whether the model includes the centrifugal prestress.
    """

    speed: float
    stable: bool
    growth_rate: float
    first_unstable_speed: float | None
    centrifugal: bool

    def to_dict(self) -> dict:
        """The JSON fields of a result: ``unstable``, ``growth_rate_1_s``,
        ``first_unstable_speed_rad_s``, ``centrifugal``."""
        return {
            "unstable": not self.stable,
            "growth_rate_1_s": float(self.growth_rate),
            "first_unstable_speed_rad_s": self.first_unstable_speed,
            "centrifugal": bool(self.centrifugal),
        }

    def message(self) -> str:
        """One line naming the speed, the speed limit and the growth rate."""
        first = self.first_unstable_speed
        limit = (
            f"the model is unstable from {first:.4g} rad/s"
            if first is not None
            else "the model is unstable"
        )
        prestress = "" if self.centrifugal else " (without the centrifugal prestress)"
        return (
            f"speed {self.speed:.4g} rad/s is unstable: {limit}{prestress}; the worst mode grows "
            f"at max Re(λ) = {self.growth_rate:.4g} 1/s. Use a speed below "
            f"{first if first is not None else self.speed:.4g} rad/s, more damping, or "
            "allow_unstable (--allow-unstable) to compute it anyway"
        )


class UnstableSpeedError(ValueError):
    """A response was asked for at a speed where the rolling model is unstable.

    Attributes
    ----------
    report : StabilityReport
    """

    def __init__(self, report: StabilityReport):
        super().__init__(report.message())
        self.report = report


def growth_rate(rot: RotatingModel) -> tuple[float, bool]:
    """(max Re λ (1/s), stable) of the model's state matrix (eigenvalues cached on ``rot``)."""
    lam, _ = rot._eig()
    return float(lam.real.max()), bool(np.all(is_stable(lam)))


def _stable_at(rot: RotatingModel, speed: float) -> bool:
    """Stability at another speed of the same model: the same prestress model, and with the
    consistent spinning states (``rot.states``) the state serving that speed, its own road."""
    if rot.states is not None:
        other = rotating_model(
            rot.basis,
            speed,
            damping=rot.damping,
            prestress="consistent",
            states=rot.states,
        )
    else:
        other = rotating_model(
            rot.basis,
            speed,
            damping=rot.damping,
            extra_stiffness=rot.extra_stiffness,
            centrifugal=rot.centrifugal,
            prestress="linear" if rot.prestress == "linear" else "none",
        )
    return growth_rate(other)[1]


def first_unstable_speed(rot: RotatingModel) -> float | None:
    """The lowest speed in [0, Ω] (same sign as Ω) at which ``rot``'s model is unstable (rad/s).

    The model is rebuilt with the same basis, damping, added stiffness and prestress (with
    ``prestress="consistent"``: the spinning state serving each speed) at
    :data:`SCAN_POINTS` speeds from 0 to Ω; the first unstable one is refined by
    :data:`BISECTIONS` bisection steps. None when the model is stable at Ω itself. An unstable
    window narrower than the scan spacing |Ω|/SCAN_POINTS below the first one found can be
    missed.
    """
    if growth_rate(rot)[1]:
        return None
    speeds = np.linspace(0.0, rot.speed, SCAN_POINTS + 1)
    lo, hi = 0.0, float(rot.speed)
    if not _stable_at(rot, 0.0):
        return 0.0
    for s in speeds[1:-1]:
        if _stable_at(rot, float(s)):
            lo = float(s)
        else:
            hi = float(s)
            break
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if _stable_at(rot, mid):
            lo = mid
        else:
            hi = mid
    return hi


def stability_report(rot: RotatingModel) -> StabilityReport:
    """:class:`StabilityReport` of a rotating model at its own speed."""
    rate, stable = growth_rate(rot)
    return StabilityReport(
        speed=float(rot.speed),
        stable=stable,
        growth_rate=rate,
        first_unstable_speed=None if stable else first_unstable_speed(rot),
        centrifugal=bool(rot.centrifugal),
    )


def check_stable(rot: RotatingModel, *, allow_unstable: bool = False) -> StabilityReport:
    """The :class:`StabilityReport` of ``rot``; raises :class:`UnstableSpeedError` when the
    model is unstable at its speed unless ``allow_unstable``."""
    report = stability_report(rot)
    if not report.stable and not allow_unstable:
        raise UnstableSpeedError(report)
    return report
