"""One speed, one Ω: the tread radius, the effective rolling radius and km/h ↔ rad/s.

Every command and the explorer convert a vehicle speed with these functions, so "60 km/h" is
the same Ω everywhere.

Conventions
-----------
* ``R`` — tread radius (m): the mean distance of the undeformed tread nodes from the axle.
* ``R_e = R − δ/3`` — effective rolling radius (m) of a tyre deflected by ``δ`` (m) on a flat
  road. A tyre whose belt is nearly inextensible rolls as a wheel of this radius: the belt length
  laid on the road per revolution is 2πR, and the patch chord shortens the loaded radius R − δ by
  only about a third of δ on the way round (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., §7.2;
  the 1/3 is the classical thin-ring estimate). Unloaded (δ = 0), ``R_e = R``.
* ``v = Ω R_e`` — vehicle speed (m/s); km/h = 3.6 m/s.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "KMH_PER_M_S",
    "kmh_from_omega",
    "omega_from_kmh",
    "rolling_radius",
    "rolling_radius_of",
    "tread_radius",
]

KMH_PER_M_S = 3.6
"""km/h in one m/s."""


def tread_radius(coords: np.ndarray, tread_nodes: np.ndarray) -> float:
    """Tread radius R (m): mean distance of the tread nodes from the axle (the z axis).

    Parameters
    ----------
    coords : (n_nodes, dim) array
        Undeformed node coordinates (m); the axle is the z axis through the origin.
    tread_nodes : (k,) int array
        Indices of the tread nodes.
    """
    c = np.asarray(coords, dtype=float)[np.asarray(tread_nodes, dtype=int)]
    return float(np.mean(np.hypot(c[:, 0], c[:, 1])))


def rolling_radius(radius_m: float, deflection_m: float = 0.0) -> float:
    """Effective rolling radius R_e = R − δ/3 (m) for tread radius ``radius_m`` and static
    deflection ``deflection_m`` (both m)."""
    return float(radius_m) - float(deflection_m) / 3.0


def rolling_radius_of(obj) -> float:
    """R_e (m) of a modal basis, or of anything holding one as ``.basis`` (a rotating model).

    Reads ``coords``, ``tread_nodes`` and ``deflection`` (m) of the basis.
    """
    b = getattr(obj, "basis", obj)
    return rolling_radius(tread_radius(b.coords, b.tread_nodes), float(b.deflection or 0.0))


def omega_from_kmh(v_kmh, *, radius_m: float):
    """Ω (rad/s) = v / 3.6 / R_e for a vehicle speed ``v_kmh`` (km/h, scalar or array) and the
    effective rolling radius ``radius_m`` (m, from :func:`rolling_radius`)."""
    return (
        np.asarray(v_kmh, dtype=float) / KMH_PER_M_S / float(radius_m)
        if np.ndim(v_kmh)
        else float(v_kmh) / KMH_PER_M_S / float(radius_m)
    )


def kmh_from_omega(omega, *, radius_m: float):
    """v (km/h) = 3.6 Ω R_e for a spin ``omega`` (rad/s, scalar or array) and the effective
    rolling radius ``radius_m`` (m)."""
    return (
        np.asarray(omega, dtype=float) * KMH_PER_M_S * float(radius_m)
        if np.ndim(omega)
        else float(omega) * KMH_PER_M_S * float(radius_m)
    )
