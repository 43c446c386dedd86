"""Mechanism frequencies of a rolling tyre: where an FRF's peaks may come from besides the
structural modes.

* Tread impact: tread blocks of pitch λ enter the contact patch at f = v / λ (v the belt speed).
* Cavity resonance: the first acoustic mode of the torus-shaped air cavity, one wavelength round
  its mean circumference l_cav = 2π r_cav, at f = c / (2π r_cav).
"""

from __future__ import annotations

import math

__all__ = [
    "RING_CAVITY_FRACTION",
    "SPEED_OF_SOUND",
    "cavity_radius",
    "cavity_resonance_hz",
    "mechanism_frequencies",
    "tread_impact_hz",
]

SPEED_OF_SOUND = 343.0
"""Speed of sound c in air at 20 °C (m/s)."""

RING_CAVITY_FRACTION = 0.8
"""A ring preset has no cavity geometry: its mean cavity radius is taken as this share of the
tread radius (a passenger tyre's cavity centre sits at about 0.8 R)."""


def tread_impact_hz(belt_speed_m_s: float, block_length_m: float) -> float:
    """Tread-impact frequency f = v / λ (Hz) for belt speed v (m/s) and tread pitch λ (m).

    Raises
    ------
    ValueError
        ``block_length_m`` is not > 0.
    """
    lam = float(block_length_m)
    if not lam > 0:
        raise ValueError(f"block length = {block_length_m!r} m must be > 0")
    return abs(float(belt_speed_m_s)) / lam


def cavity_resonance_hz(
    cavity_radius_m: float, *, sound_speed_m_s: float = SPEED_OF_SOUND
) -> float:
    """First cavity resonance f = c / (2π r_cav) (Hz) for mean cavity radius r_cav (m).

    Raises
    ------
    ValueError
        ``cavity_radius_m`` is not > 0.
    """
    r = float(cavity_radius_m)
    if not r > 0:
        raise ValueError(f"cavity radius = {cavity_radius_m!r} m must be > 0")
    return float(sound_speed_m_s) / (2.0 * math.pi * r)


def cavity_radius(preset, tread_radius_m: float) -> float:
    """Mean cavity radius r_cav (m) of a preset: a torus's tube-centre radius, a ring's
    :data:`RING_CAVITY_FRACTION` of its tread radius ``tread_radius_m`` (m)."""
    if getattr(preset, "kind", "") == "torus":
        return float(preset.tube_centre_radius)
    return RING_CAVITY_FRACTION * float(tread_radius_m)


def mechanism_frequencies(
    belt_speed_m_s: float,
    *,
    block_length_m: float,
    cavity_radius_m: float,
    sound_speed_m_s: float = SPEED_OF_SOUND,
) -> dict[str, float]:
    """The mechanism markers of an FRF at belt speed v (m/s).

    Returns
    -------
    dict
        ``tread_impact_hz`` (v / λ), ``cavity_hz`` (c / (2π r_cav)), and the inputs
        ``block_length_m`` and ``cavity_radius_m`` (m).
    """
    return {
        "tread_impact_hz": tread_impact_hz(belt_speed_m_s, block_length_m),
        "cavity_hz": cavity_resonance_hz(cavity_radius_m, sound_speed_m_s=sound_speed_m_s),
        "cavity_radius_m": float(cavity_radius_m),
        "block_length_m": float(block_length_m),
    }
