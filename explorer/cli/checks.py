"""Every ``tyremodal`` input checked against its physical range before any computation starts.

:func:`check_args` runs after argparse (which has checked what the text alone decides: numbers,
signs, fixed bounds, output folders) and before the subcommand: it loads the preset, applies the
overrides and checks the bounds that depend on the model. The limits are pure functions of the
preset, so they cost microseconds; nothing is assembled.

Limits (each message names the option and the range)
-----------------------------------------------------
* speed: the tread speed |Ω| R stays below the longitudinal wave speed of the tyre's material,
  ``c_L = sqrt(E/ρ)`` (ring: ``sqrt(EA/ρA)``), the speed at which any elastic model of a rolling
  tyre has long lost its meaning (the belt's critical speeds lie far below it);
* deflection: [0, δ_max), δ_max the largest road rise of
  :func:`tyremodal.solver.static.equilibrium.solve_loaded` (ring: half the radius; torus: tread to
  rim);
* load: (0, F_max], F_max the force a *rigid* tread pressed δ_max into the road's Winkler bed
  would feel, and for a ring at most what its foundation passes to the hub at δ_max (a
  deformable tyre at δ_max carries less, so a larger load cannot be in range);
* mesh and modes: the preset's schema ranges, fewer modes than free DOFs, and the memory the
  model would need (:func:`tyremodal.solver.memory.check_fits`);
* simulate: ``duration`` ≤ :data:`MAX_DURATION_S`, at least :data:`MIN_STEPS` and at most
  :data:`MAX_STEPS` time steps, a road whose heights stay within ±δ_max;
* frf / dispersion: at least two frequencies, drive and response nodes inside the mesh, orders
  up to half the tread's lattice lines.
"""

from __future__ import annotations

import argparse
import math

from tyremodal.solver.memory import ModelTooLargeError, check_fits, mesh_counts
from tyremodal.solver.presets import PresetError, RingPreset, TorusPreset, load_preset
from tyremodal.solver.rolling.speed import KMH_PER_M_S, omega_from_kmh
from tyremodal.solver.static.validity import deflection_limit, section_height

from .common import MAX_FREQUENCY_HZ, MAX_PRESSURE_PA

__all__ = [
    "MAX_DURATION_S",
    "MAX_FREQUENCY_HZ",
    "MAX_PRESSURE_PA",
    "MAX_STEPS",
    "MIN_STEPS",
    "UsageError",
    "check_args",
    "free_dofs",
    "largest_deflection",
    "largest_road_rise",
    "load_limit",
    "speed_limit",
    "wave_speed",
]

MAX_DURATION_S = 10.0
"""Longest simulated time (s): 100 revolutions at 60 rad/s; road transients settle in < 1 s."""

MIN_STEPS = 10
"""Fewest time steps of a transient (fewer resolve nothing)."""

MAX_STEPS = 1_000_000
"""Most time steps of one transient (a CLI run of minutes, its histories well within memory)."""

DEFAULT_DT_S = 1e-4
"""The time step of :func:`tyremodal.solver.transient.stepping.simulate` when ``--dt`` is not given
(s)."""

_OVERRIDES = {
    "pressure": "--pressure",
    "circumferential_elements": "--circumferential-elements",
}


class UsageError(ValueError):
    """A command-line value is out of its range."""


# ------------------------------------------------------------------------ physical limits


def _tread_radius(p: RingPreset | TorusPreset) -> float:
    if isinstance(p, RingPreset):
        return p.radius + 0.5 * p.thickness
    return p.outer_radius


def wave_speed(p: RingPreset | TorusPreset) -> float:
    """Longitudinal wave speed c_L = sqrt(E/ρ) of the model's material (m/s)."""
    return math.sqrt(p.youngs_modulus / p.density)


def speed_limit(p: RingPreset | TorusPreset) -> float:
    """Largest |Ω| (rad/s): tread speed Ω R = c_L."""
    return wave_speed(p) / _tread_radius(p)


def largest_road_rise(p: RingPreset | TorusPreset) -> float:
    """The largest physical road rise (m): the section height H of
    :func:`tyremodal.solver.static.validity.section_height` (half the radius for a ring, tread to
    rim for the torus); road profiles stay within ±H."""
    return section_height(p)


def largest_deflection(p: RingPreset | TorusPreset) -> float:
    """δ_max (m): the largest valid deflection,
    :func:`tyremodal.solver.static.validity.deflection_limit` (0.4 × section height), the same limit
    the solver checks after each loaded solve."""
    return deflection_limit(p)


def load_limit(p: RingPreset | TorusPreset) -> float:
    """F_max (N): an upper bound of the force of a rigid tread pressed δ_max into the road bed.

    Ring (bed k in N/m², tread radius R, cos θ0 = 1 − δ/R):
    ``F = k R (2 R sin θ0 − 2 (R − δ) θ0)`` (the penetration R cos θ − (R − δ) integrated over
    the arc), and at most what the foundation can pass to the hub, ``2π a max(k_r, k_t) δ``
    (zero for a free ring: it cannot carry a load). These are upper bounds only: a load between
    the deformable model's real capacity and the bound reaches the solver. Torus (bed k in N/m³):
    ``F ≤ k δ L_around L_across`` with the chords of the penetrated zone
    ``L_around = 2 sqrt(2 R δ − δ²)`` and ``L_across = 2 sqrt(2 r_t δ − δ²)``
    (2 r_t once δ ≥ r_t).
    """
    d = largest_deflection(p)
    r = _tread_radius(p)
    k = p.road_stiffness
    if isinstance(p, RingPreset):
        c = max(-1.0, 1.0 - d / r)
        th = math.acos(c)
        bed = k * r * (2.0 * r * math.sin(th) - 2.0 * (r - d) * th)
        # the hub force is the foundation's (the follower pressure on the closed ring has no
        # resultant): at most 2π a max(k_r, k_t) δ for displacements up to δ
        found = 2.0 * math.pi * p.radius * max(p.foundation_radial, p.foundation_tangential) * d
        return min(bed, found)
    around = 2.0 * math.sqrt(max(2.0 * r * d - d * d, 0.0)) if d < r else 2.0 * r
    rt = p.tube_radius
    across = 2.0 * math.sqrt(2.0 * rt * d - d * d) if d < rt else 2.0 * rt
    return k * d * around * across


def free_dofs(p: RingPreset | TorusPreset) -> int:
    """Free DOFs of the model (the torus's rim nodes are clamped)."""
    if p.kind == "mesh":  # an imported mesh: all but its rim set
        return p.free_dofs()
    c = mesh_counts(p)
    if isinstance(p, RingPreset):
        return c.ndof
    n_k = 2 * p.wall_elements + 1
    return c.ndof - 3 * 2 * c.lines * n_k


# ------------------------------------------------------------------------ the checks


def _load(args: argparse.Namespace) -> RingPreset | TorusPreset:
    """``args.model``'s preset; ``explore`` names it as the explorer's catalogue does (shipped
    presets and mesh presets, ``dir: NAME`` of --user-dir) unless it is a ``.toml`` path."""
    model = str(args.model)
    prefixes = ("dir: ", "upload: ", "file: ")
    if getattr(args, "command", None) != "explore" or (
        model.endswith(".toml") and not model.startswith(prefixes)
    ):
        return load_preset(args.model)
    from ..gui.userfiles import Catalogue, UserDir

    user_dir = getattr(args, "user_dir", None)
    return Catalogue(user_dir=UserDir(user_dir) if user_dir is not None else None).preset(model)


def _preset(args: argparse.Namespace) -> RingPreset | TorusPreset:
    preset = _load(args)
    for attr, option in _OVERRIDES.items():
        value = getattr(args, attr, None)
        if value is None:
            continue
        try:
            preset = preset.with_options(**{attr: value})
        except PresetError as exc:
            text = str(exc).split(": ", 1)[-1]
            raise UsageError(f"{option} {value}: {text}") from None
    return preset


def _modes(args, preset) -> int | None:
    if not hasattr(args, "modes"):
        return None
    if args.modes is not None:
        return int(args.modes)
    from .rotating import DEFAULT_MODES

    return DEFAULT_MODES.get(preset.kind, 40)


def _check_size(args, preset) -> None:
    n_modes = _modes(args, preset)
    if n_modes is None:
        n_modes = 40
    nfree = free_dofs(preset)
    if n_modes >= nfree - 1:
        raise UsageError(
            f"--modes {n_modes} is out of range [1, {nfree - 2}] (the model has {nfree} free DOFs)"
        )
    try:
        check_fits(preset, n_modes=n_modes)
    except ModelTooLargeError as exc:
        options = "--modes"
        if getattr(args, "circumferential_elements", None) is not None:
            options = "--circumferential-elements/--modes"
        raise UsageError(f"{options}: {exc}") from None


def _check_loading(args, preset) -> None:
    dmax = largest_deflection(preset)
    fmax = load_limit(preset)
    d = getattr(args, "deflection", None)
    f = getattr(args, "load", None)
    loaded = d is not None or f is not None or any(getattr(args, "loads", None) or ())
    if loaded and fmax == 0.0:
        option = "--deflection" if d is not None else "--load" if f is not None else "--loads"
        raise UsageError(
            f"{option}: model {preset.name} has neither a rim nor a foundation, so it cannot "
            "carry a road load (use a preset with a foundation, e.g. tyre-ring)"
        )
    if getattr(args, "with_road", False) and d is None and f is None and not hasattr(args, "loads"):
        raise UsageError("--with-road needs a loaded state: give --load or --deflection")
    if d is not None and not 0.0 <= d < dmax:
        raise UsageError(
            f"--deflection {d:g} is out of range [0, {dmax:.4g}) m for {preset.name} (0.4 × its "
            "section height: the model's validity)"
        )
    if f is not None and not 0.0 < f <= fmax:
        raise UsageError(
            f"--load {f:g} is out of range (0, {fmax:.4g}] N for {preset.name} (the most its road "
            f"bed and foundation pass to the hub at the largest valid deflection, 0.4 × section "
            f"height = {dmax:.4g} m)"
        )
    for v in getattr(args, "loads", None) or ():
        if not 0.0 <= v <= fmax:
            raise UsageError(
                f"--loads {v:g} is out of range [0, {fmax:.4g}] N for {preset.name} (the most its "
                f"road bed and foundation pass to the hub at the largest valid deflection, 0.4 × "
                f"section height = {dmax:.4g} m)"
            )


def _speed_range_text(preset, kmh: bool) -> tuple[float, str]:
    c = wave_speed(preset)
    if kmh:
        lim = KMH_PER_M_S * c
        return lim, f"[-{lim:.4g}, {lim:.4g}] km/h"
    lim = speed_limit(preset)
    return lim, f"[-{lim:.4g}, {lim:.4g}] rad/s"


def _check_speed(args, preset) -> None:
    kmh = bool(getattr(args, "kmh", False))
    lim, text = _speed_range_text(preset, kmh)
    why = (
        f"(tread speed below the material's wave speed sqrt(E/ρ) = {wave_speed(preset):.4g} m/s "
        f"of {preset.name})"
    )
    speed = getattr(args, "speed", None)
    if speed is not None and not abs(speed) <= lim:
        raise UsageError(f"--speed {speed:g} is out of range {text} {why}")
    speeds = getattr(args, "speeds", None)
    if speeds is not None:
        from .rotating import parse_speeds

        values = parse_speeds(speeds)
        worst = float(max(abs(values.min()), abs(values.max())))
        if not worst <= lim:
            raise UsageError(f"--speeds {worst:g} is out of range {text} {why}")


def _check_frequencies(args) -> None:
    if not all(hasattr(args, a) for a in ("fmin", "fmax", "df")):
        return
    from .rotating import frequency_grid

    grid = frequency_grid(args.fmin, args.fmax, args.df)
    if grid.size < 2:
        raise UsageError(
            f"--df {args.df:g} is out of range (0, {args.fmax - args.fmin:g}] Hz (--fmax - --fmin, "
            "for at least two frequencies)"
        )


def _check_locations(args, preset) -> None:
    nnodes = mesh_counts(preset).ndof // (2 if isinstance(preset, RingPreset) else 3)
    for option in ("direction", "response_direction"):
        if getattr(args, option, None) == "axial" and isinstance(preset, RingPreset):
            flag = "--" + option.replace("_", "-")
            raise UsageError(f"{flag} axial: the {preset.name} model is 2D (radial or tangential)")
    for option in ("drive", "response"):
        text = getattr(args, option, None)
        if not isinstance(text, str):
            continue
        t = text.strip().lower()
        if not t.startswith("node:"):
            try:
                angle = float(t)
            except ValueError:
                continue  # the command's own parser names the option
            if not -360.0 <= angle <= 360.0:
                raise UsageError(f"--{option} {text} is out of range [-360, 360] degrees")
            continue
        if t.startswith("node:"):
            try:
                node = int(t[5:])
            except ValueError:
                raise UsageError(
                    f"--{option} {text!r}: node:N needs an integer node index"
                ) from None
            if not 0 <= node < nnodes:
                raise UsageError(
                    f"--{option} node:{node} is out of range [0, {nnodes - 1}] (the nodes of "
                    f"{preset.name})"
                )
    order = getattr(args, "max_order", None)
    if order is not None and order > preset.circumferential_elements:
        raise UsageError(
            f"--max-order {order} is out of range [1, {preset.circumferential_elements}] (half the "
            f"tread's {2 * preset.circumferential_elements} lattice lines)"
        )


def _check_transient(args, preset) -> None:
    if getattr(args, "command", None) != "simulate":
        return
    dt = args.dt if args.dt is not None else DEFAULT_DT_S
    steps = math.ceil(args.duration / dt - 1e-9)
    if not MIN_STEPS <= steps <= MAX_STEPS:
        raise UsageError(
            f"--dt {dt:g} is out of range [{args.duration / MAX_STEPS:.3g}, "
            f"{args.duration / MIN_STEPS:.3g}] s (--duration/{MAX_STEPS} to "
            f"--duration/{MIN_STEPS}: {MIN_STEPS} to {MAX_STEPS} steps; it gives {steps})"
        )
    from tyremodal.solver.transient.road_profiles import parse_road

    # before the solve δ is unknown: the road's speed uses R_e = R (it only sets its timing)
    omega = omega_from_kmh(args.speed, radius_m=_tread_radius(preset)) if args.kmh else args.speed
    try:
        road = parse_road(args.road, speed_rad_s=omega)
    except ValueError as exc:
        raise UsageError(f"--road {args.road!r}: {exc}") from None
    dmax = largest_road_rise(preset)
    height = _road_height(road)
    if height is not None and not height < dmax:
        raise UsageError(
            f"--road {args.road!r}: road heights must stay within ±{dmax:.4g} m (the largest "
            f"road rise of {preset.name}), got {height:.4g} m"
        )


def _road_height(road) -> float | None:
    """Largest |height| of a profile (m), where it is known without evaluating it in time."""
    import numpy as np

    if road.h is not None:
        return float(np.max(np.abs(road.h))) if road.h.size else 0.0
    for key in ("amplitude", "height"):
        if key in road.params:
            return abs(float(road.params[key]))
    return None


def check_args(args: argparse.Namespace) -> None:
    """Check every option of a parsed command line against its range; nothing is computed.

    Raises
    ------
    UsageError, PresetError
        One line naming the option (or the preset field) and the allowed range.
    """
    if not hasattr(args, "model") or getattr(args, "command", None) == "presets":
        return
    preset = _preset(args)
    _check_size(args, preset)
    _check_loading(args, preset)
    _check_speed(args, preset)
    _check_frequencies(args)
    _check_locations(args, preset)
    _check_transient(args, preset)
