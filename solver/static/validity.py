"""The range a static equilibrium of this model can stand behind, and the check against it.

The loaded tyre is a St Venant–Kirchhoff solid (small strain, large rotation) pressed on a
Winkler road. An equilibrium that Newton finds beyond that range (a 0.3 m tyre deflected by
1.2 m, a contact patch around most of the circumference, 20 % strain) is a converged answer to
a question the model does not model, so :func:`check_validity` refuses it with
:class:`ValidityError`, naming the limit. The limits (:class:`ValidityLimits`, defaults):

* **deflection** δ ≤ 0.4 × section height H. H is the tyre's tread-to-rim height: for the
  torus the tube's cross-section from the tread to the rim clamp (``outer_radius`` minus the
  radius of the rim edge); for the ring presets, which carry no sidewall geometry, H = R/2 (the
  foundation stands for a sidewall of half the tread radius; a passenger tyre's section height
  is 0.35–0.45 R). Even a run-flat tyre is not driven beyond about 40 % of H.
* **contact patch** ≤ 0.2 × circumference 2πR along the tread centre line (a passenger tyre's
  patch is 5–10 % of it; a Winkler road and a flattened ring say nothing useful beyond).
* **strain**: the largest principal Green–Lagrange strain |E| ≤ 5 % at any quadrature point,
  the range of the linear (St Venant–Kirchhoff) material; beyond, SVK is known to soften
  unphysically in compression.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..fe.elasticity import internal_force_and_tangent

if TYPE_CHECKING:  # pragma: no cover
    from ..fe.model import FEModel


class StaticState(Protocol):
    """What the checks read of a static state
    (:class:`tyremodal.solver.static.equilibrium.Equilibrium` is one; a protocol, so that this
    module, which the equilibrium solver calls, does not import it)."""

    displacement: np.ndarray
    """Nodal displacement (n_nodes, dim) (m)."""
    contact: Any
    """The road contact (``tyremodal.solver.static.road_contact.ContactState``) or None."""


__all__ = [
    "DEFAULT_LIMITS",
    "ValidityError",
    "ValidityLimits",
    "ValidityReport",
    "check_validity",
    "max_principal_strain",
    "section_height",
    "validity_report",
]


class ValidityError(ValueError):
    """An equilibrium outside the model's range of validity; the message names the limit."""


@dataclass(frozen=True)
class ValidityLimits:
    """Limits of a static state (dimensionless fractions).

    Attributes
    ----------
    deflection_fraction : float
        Largest deflection δ as a fraction of the section height :func:`section_height`.
    patch_fraction : float
        Largest contact length along the tread centre line as a fraction of 2πR.
    max_strain : float
        Largest principal Green–Lagrange strain magnitude.
    """

    deflection_fraction: float = 0.4
    patch_fraction: float = 0.2
    max_strain: float = 0.05

    def __post_init__(self):
        for name in ("deflection_fraction", "patch_fraction", "max_strain"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"ValidityLimits.{name} = {v!r} must be > 0")


DEFAULT_LIMITS = ValidityLimits()


@dataclass(frozen=True)
class ValidityReport:
    """Where a state stands against the limits.

    Attributes
    ----------
    deflection, deflection_limit : float
        δ and its limit (m).
    patch_length, patch_limit : float
        Contact length and its limit (m).
    strain, strain_limit : float
        Largest principal Green–Lagrange strain magnitude and its limit (-).
    violations : tuple of str
        One sentence per exceeded limit (empty when valid).
    """

    deflection: float
    deflection_limit: float
    patch_length: float
    patch_limit: float
    strain: float
    strain_limit: float
    violations: tuple

    @property
    def valid(self) -> bool:
        return not self.violations


def section_height(model) -> float:
    """Section height H (m): tread to rim clamp (torus), R/2 for the ring presets.

    ``model`` is an :class:`FEModel` or its preset (the CLI checks ranges before building)."""
    pr = getattr(model, "preset", model)
    if pr.kind == "mesh":  # an imported mesh: tread to the rim set's mean radius
        return float(pr.section_height)
    if pr.kind == "torus":
        rim = pr.tube_centre_radius + pr.tube_radius * np.cos(np.pi - pr.rim_half_angle)
        return float(pr.outer_radius - rim)
    return 0.5 * float(pr.radius)


def deflection_limit(model, limits: ValidityLimits = DEFAULT_LIMITS) -> float:
    """Largest valid deflection δ (m): ``limits.deflection_fraction`` × section height
    (``model``: an :class:`FEModel` or its preset)."""
    return limits.deflection_fraction * section_height(model)


def max_principal_strain(model: FEModel, displacement: np.ndarray) -> float:
    """max over quadrature points of the largest |principal Green–Lagrange strain| (-)."""
    _, _, _, strain = internal_force_and_tangent(
        model.quad, model.material, np.asarray(displacement).reshape(-1, model.dim), tangent=False
    )
    dim = model.dim
    e = np.zeros((*strain.shape[:2], dim, dim))
    if dim == 2:  # Voigt [11, 22, 2·12]
        e[..., 0, 0], e[..., 1, 1] = strain[..., 0], strain[..., 1]
        e[..., 0, 1] = e[..., 1, 0] = 0.5 * strain[..., 2]
    else:  # [11, 22, 33, 2·23, 2·13, 2·12]
        for v, (i, j) in enumerate([(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]):
            e[..., i, j] = e[..., j, i] = strain[..., v] * (1.0 if i == j else 0.5)
    return float(np.abs(np.linalg.eigvalsh(e)).max()) if e.size else 0.0


def validity_report(
    model: FEModel, state: StaticState, *, limits: ValidityLimits = DEFAULT_LIMITS
) -> ValidityReport:
    """:class:`ValidityReport` of a static state (inflated or loaded)."""
    nodes = model.tread_nodes
    radius = float(np.mean(np.hypot(*model.coords[nodes, :2].T)))
    c = state.contact
    delta = float(c.deflection) if c is not None else 0.0
    patch = float(c.patch_length) if c is not None else 0.0
    strain = max_principal_strain(model, state.displacement)
    h = section_height(model)
    d_lim = limits.deflection_fraction * h
    p_lim = limits.patch_fraction * 2 * np.pi * radius
    out = []
    if delta > d_lim:
        out.append(
            f"deflection {delta:.4g} m exceeds {limits.deflection_fraction:g} × the section "
            f"height {h:.4g} m = {d_lim:.4g} m"
        )
    if patch > p_lim:
        out.append(
            f"contact length {patch:.4g} m exceeds {limits.patch_fraction:g} × the "
            f"circumference {2 * np.pi * radius:.4g} m = {p_lim:.4g} m"
        )
    if strain > limits.max_strain:
        out.append(
            f"max Green–Lagrange strain {strain:.3g} exceeds {limits.max_strain:g}, the range of "
            "the small-strain (St Venant–Kirchhoff) material"
        )
    return ValidityReport(
        deflection=delta,
        deflection_limit=d_lim,
        patch_length=patch,
        patch_limit=p_lim,
        strain=strain,
        strain_limit=limits.max_strain,
        violations=tuple(out),
    )


def check_validity(
    model: FEModel,
    state: StaticState,
    *,
    limits: ValidityLimits = DEFAULT_LIMITS,
    what: str = "equilibrium",
) -> ValidityReport:
    """The :class:`ValidityReport` of ``state``; :class:`ValidityError` naming every exceeded
    limit when it is outside them."""
    rep = validity_report(model, state, limits=limits)
    if not rep.valid:
        load = ""
        if state.contact is not None:
            load = f" at {state.contact.total_force:.4g} N"
        raise ValidityError(
            f"the {what}{load} is outside the model's range of validity: "
            + "; ".join(rep.violations)
            + " (tyremodal.solver.static.validity; use a smaller load, deflection or pressure)"
        )
    return rep
