"""What every ``tyremodal`` command group shares: the preset-with-overrides loader, the shared
option types and the ranges several groups check.

The command modules (``cli_loaded``, ``cli_rotating``, ``cli_transient``, ``cli_explore``) and the
range checks (``cli_checks``) import from here, and ``cli`` (the parser) imports them all: the
imports run one way, ``cli`` -> command groups -> ``cli_checks`` -> ``cli_common`` ->
``argtypes``.
"""

from __future__ import annotations

import argparse

from tyremodal.solver.presets import RingPreset, TorusPreset, load_preset

from .argtypes import count, number

__all__ = [
    "MAX_FREQUENCY_HZ",
    "MAX_PRESSURE_PA",
    "damping_ratio_arg",
    "load_model",
    "nonneg_float",
    "positive_int",
    "pressure_arg",
]

MAX_FREQUENCY_HZ = 20_000.0
"""Highest FRF / dispersion frequency (Hz): the top of the audible band, where tyre/road noise
ends; far above the modes any of these meshes resolves."""

MAX_PRESSURE_PA = 5.0e6
"""Highest inflation pressure (Pa), as in the preset schema (``inflation.pressure_pa``)."""


def positive_int(name: str):
    """Argument type: an integer ≥ 1 for option ``name``
    (:func:`tyremodal.explorer.cli.argtypes.count`)."""
    return count(name)


def nonneg_float(name: str):
    """Argument type: a finite number ≥ 0 for option ``name``."""
    return number(name, nonneg=True)


def pressure_arg(name: str = "--pressure"):
    """Argument type: an inflation pressure (Pa) in [0, :data:`MAX_PRESSURE_PA`]."""
    return number(name, nonneg=True, high=MAX_PRESSURE_PA, unit="Pa")


MAX_DAMPING_RATIO = 10.0
"""Modal damping ratios ζ must stay below this (dimensionless; 1 is critical damping)."""


def damping_ratio_arg(name: str = "--damping"):
    """Argument type: a modal damping ratio ζ in [0, :data:`MAX_DAMPING_RATIO`)."""
    return number(name, nonneg=True, below=MAX_DAMPING_RATIO)


def load_model(args: argparse.Namespace) -> RingPreset | TorusPreset:
    """The preset ``args.model`` with the command line's overrides applied.

    Overrides: ``--pressure`` (Pa) and ``--circumferential-elements``, when given; the preset's
    own validation checks their ranges (:class:`tyremodal.solver.presets.PresetError` otherwise).
    """
    preset = load_preset(args.model)
    changes = {}
    if getattr(args, "pressure", None) is not None:
        changes["pressure"] = args.pressure
    if getattr(args, "circumferential_elements", None) is not None:
        changes["circumferential_elements"] = args.circumferential_elements
    return preset.with_options(**changes) if changes else preset


def add_model_overrides(p: argparse.ArgumentParser) -> None:
    """The options every model command shares: ``--pressure`` (Pa), ``--circumferential-elements``
    (8–4000) and ``--no-cache`` (read by :func:`load_model` and the pipeline)."""
    from .argtypes import count

    p.add_argument(
        "--pressure",
        type=pressure_arg(),
        default=None,
        help="inflation pressure in Pa (default: the preset's)",
    )
    p.add_argument(
        "--circumferential-elements",
        type=count("--circumferential-elements", low=8, high=4000),
        default=None,
        help="override the mesh density around the tyre",
    )
    p.add_argument("--no-cache", action="store_true", help="recompute, do not use the disk cache")
