"""``tyremodal campbell``, ``tyremodal frf`` and ``tyremodal dispersion``: the rolling tyre.

Each command builds the modal basis of a preset (:func:`tyremodal.solver.pipeline.modal_basis`,
cached on disk), removes its rigid-body modes and evaluates the rotating reduced model at the
requested speed(s). Speeds are in rad/s (Ω about the axle, positive counter-clockwise about +z)
unless ``--kmh`` says they are vehicle speeds in km/h, converted with the effective rolling radius
R_e = R − δ/3 (R the tread radius, δ the static deflection; :mod:`tyremodal.solver.rolling.speed`,
the same conversion as ``simulate`` and the explorer): Ω = v / 3.6 / R_e. The JSON of every command
reports both Ω (rad/s) and v (km/h). The centrifugal prestress is on by default, and by default
consistent (``--prestress consistent``): at each speed the model of the consistent spinning state
serving it (:func:`tyremodal.solver.pipeline.spinning_states`, bases cached on disk), the linear
Ω²ΦᵀK_σΦ model about the rest state at low speed, each certified within 0.5 %; the JSON says per
speed which state gave it and its error bound. ``--prestress linear`` is the Ω²K_σ model at every
speed, unchecked; ``--prestress auto`` measures, once per basis (cached), the speed range where it
is within 0.5 % of the consistent spinning state (:mod:`tyremodal.solver.rolling.spinning`) and
refuses speeds outside it; ``--spinning-state Ω`` expands it about the spinning state at Ω;
``--no-centrifugal`` gives the thesis's model. ``frf`` refuses a speed at which the model is
unstable (:mod:`tyremodal.solver.rolling.stability`) unless ``--allow-unstable``; ``campbell``
sweeps through such speeds and names the first one. Angles are in degrees about the axle from +x,
counter- clockwise; the contact patch is at -90.

As for every subcommand: a readable table by default, exactly one JSON object on stdout with
``--json``, progress on stderr, and bad values end with a message naming the option and exit 2
(a ``ValueError``, caught by :func:`tyremodal.explorer.cli.main`).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from .argtypes import count, number, output_file
from .common import MAX_FREQUENCY_HZ, add_model_overrides, damping_ratio_arg
from .json_output import print_json
from .outputs import add_output_options, write_outputs
from .progress import StepBar

__all__ = ["add_rotating_commands", "parse_speeds"]

MAX_FREQUENCIES = 200_000
"""Upper limit on the number of frequencies of one FRF / dispersion run."""

MAX_SPEEDS = 100_000
"""Upper limit on the number of speeds of one Campbell run."""

DEFAULT_MODES = {"ring": 60, "plane-mesh": 60, "torus": 40}
"""Default number of modes (rigid-body modes included) by preset kind."""


# --------------------------------------------------------------------------- argument parsing


_number = number
_count = count


def hz_text(name: str):
    """A frequency in [0, MAX_FREQUENCY_HZ] Hz."""
    return number(name, nonneg=True, high=MAX_FREQUENCY_HZ, unit="Hz")


def parse_speeds(text: str) -> np.ndarray:
    """``start:stop:count`` (evenly spaced, both ends included) or a comma list ``0,5,10``.

    Raises ``ValueError`` naming ``--speeds`` for malformed or non-finite input.
    """
    text = text.strip()
    if not text:
        raise ValueError("--speeds is empty: give start:stop:count or a comma list")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"--speeds {text!r}: expected start:stop:count, e.g. 0:100:11")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"--speeds {text!r}: start and stop must be numbers") from None
        try:
            count = int(parts[2])
        except ValueError:
            raise ValueError(f"--speeds {text!r}: count must be an integer") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ValueError(f"--speeds {text!r}: start and stop must be finite")
        if not 1 <= count <= MAX_SPEEDS:
            raise ValueError(f"--speeds {text!r}: count must be between 1 and {MAX_SPEEDS}")
        if count == 1 and start != stop:
            raise ValueError(f"--speeds {text!r}: count 1 needs start == stop")
        return np.linspace(start, stop, count)
    try:
        vals = np.array([float(t) for t in text.split(",")])
    except ValueError:
        raise ValueError(
            f"--speeds {text!r}: expected start:stop:count or a comma list of numbers"
        ) from None
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"--speeds {text!r}: every speed must be finite")
    if vals.size > MAX_SPEEDS:
        raise ValueError(f"--speeds: at most {MAX_SPEEDS} speeds, got {vals.size}")
    return vals


def frequency_grid(fmin: float, fmax: float, df: float) -> np.ndarray:
    """fmin, fmin + df, ... ≤ fmax (Hz), validated."""
    if not fmin >= 0:
        raise ValueError(f"--fmin must be >= 0 Hz, got {fmin:g}")
    if not fmax > fmin:
        raise ValueError(f"--fmax ({fmax:g} Hz) must be greater than --fmin ({fmin:g} Hz)")
    if not df > 0:
        raise ValueError(f"--df must be > 0 Hz, got {df:g}")
    count = math.floor((fmax - fmin) / df * (1 + 1e-12)) + 1
    if count > MAX_FREQUENCIES:
        raise ValueError(
            f"--fmin/--fmax/--df give {count} frequencies; at most {MAX_FREQUENCIES} "
            f"(use a larger --df)"
        )
    return fmin + df * np.arange(count)


# --------------------------------------------------------------------------- shared steps


def _radii(basis) -> tuple[float, float]:
    """(R, R_e): tread radius and effective rolling radius R − δ/3 of the basis (m)."""
    from tyremodal.solver.rolling.speed import rolling_radius_of, tread_radius

    return tread_radius(basis.coords, basis.tread_nodes), rolling_radius_of(basis)


def _speed_fields(omega: float, rolling: float) -> dict:
    """``speed_rad_s`` and ``speed_kmh`` (v = 3.6 Ω R_e) of one speed."""
    from tyremodal.solver.rolling.speed import kmh_from_omega

    return {
        "speed_rad_s": float(omega),
        "speed_kmh": float(kmh_from_omega(float(omega), radius_m=rolling)),
    }


def command_preset(args):
    from .common import load_model

    return load_model(args)


def _spin_checks(args) -> int:
    """Checks of the prestress model's certified range: only for ``--prestress auto``."""
    from tyremodal.solver.rolling.spinning import CHECK_STEPS

    wants = getattr(args, "prestress", "linear") == "auto" and getattr(args, "centrifugal", True)
    return CHECK_STEPS if wants else 0


def command_basis(args):
    """The elastic modal basis of the command's preset, with progress on stderr."""
    from tyremodal.solver.pipeline import modal_basis

    preset = command_preset(args)
    n_modes = args.modes if args.modes is not None else DEFAULT_MODES.get(preset.kind, 40)
    t0 = time.perf_counter()
    if getattr(args, "reduced", False):
        from .reduced import reduced_answer

        if _spin_checks(args):
            raise ValueError(
                "--prestress auto: not with --reduced (the reduced model's bases have no "
                "certified prestress range); use the default --prestress linear"
            )

        return preset, reduced_answer(args, preset, n_modes).basis.elastic()
    print(f"computing {n_modes} modes of {preset.name} ...", file=sys.stderr)
    basis = modal_basis(
        preset,
        n_modes=n_modes,
        deflection=getattr(args, "deflection", None),
        load=getattr(args, "load", None),
        centrifugal_speed=float(getattr(args, "spinning_state", 0.0) or 0.0),
        spin_checks=_spin_checks(args),
        use_cache=not args.no_cache,
    )
    src = "cache" if basis.info.get("cache_hit") else "computed"
    print(f"done in {time.perf_counter() - t0:.2f} s ({src})", file=sys.stderr)
    elastic = basis.elastic()
    if elastic.nmodes == 0:
        raise ValueError(f"--modes {n_modes}: no elastic modes left (all are rigid-body modes)")
    return preset, elastic


def damping_arg(zeta: float):
    from tyremodal.solver.rolling.damping import Damping

    return Damping.modal(zeta) if zeta else None


def speed_from_args(args, rolling: float) -> float:
    """Ω (rad/s) of ``--speed``: as given, or with ``--kmh`` v / 3.6 / R_e."""
    from tyremodal.solver.rolling.speed import omega_from_kmh

    om = omega_from_kmh(args.speed, radius_m=rolling) if args.kmh else args.speed
    if not math.isfinite(om):
        raise ValueError(f"--speed {args.speed!r} must be finite")
    return float(om)


def _prime(rot) -> None:
    """Diagonalise once; the block-wise eigenvector condition number is cached with it, so
    :mod:`tyremodal.solver.rolling.frf` does not recompute it by an SVD of the full eigenvector
    matrix."""
    rot.diagonalise()
    rot.eigenvector_condition()


def add_common_options(p: argparse.ArgumentParser, *, damping_default: float) -> None:
    p.add_argument("model", help="preset name (e.g. tyre-ring) or path to a .toml preset")
    p.add_argument(
        "--modes",
        type=_count("--modes"),
        default=None,
        help="modes of the basis, rigid-body modes included (default 60 for rings, 40 for tori)",
    )
    p.add_argument(
        "--damping",
        type=damping_ratio_arg(),
        default=damping_default,
        metavar="ZETA",
        help=f"modal damping ratio ζ of every mode (default {damping_default:g})",
    )
    add_model_overrides(p)
    p.add_argument(
        "--centrifugal",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="the centrifugal prestress stiffness Ω²ΦᵀK_σΦ at each speed (default on; "
        "--no-centrifugal: the thesis's model, under which a free ring diverges at low speed)",
    )
    p.add_argument(
        "--prestress",
        choices=("consistent", "linear", "auto"),
        default="consistent",
        help="consistent (default): at each speed the model of the consistent spinning state "
        "serving it (a few bases about spinning states, computed once and cached; the linear "
        "model about rest at low speed), each within 0.5 %% of the consistent state (a free "
        "ring keeps the linear model, which matches Bryan's split); linear: "
        "the Ω²K_σ model at every speed, unchecked; auto: measure (once, then cached; minutes "
        "on a torus) the speed range where the linear model is within 0.5 %% of the consistent "
        "spinning state, and refuse speeds outside it",
    )
    p.add_argument(
        "--spinning-state",
        type=number("--spinning-state", nonneg=True),
        default=0.0,
        metavar="RAD_S",
        help="compute the modes about the consistent spinning state at this Ω (rad/s): the "
        "linear prestress model is then expanded about that speed (and, with --prestress "
        "auto, certified around it) (default 0)",
    )
    from .loaded import add_load_arguments

    add_load_arguments(p, required=False)  # a loaded basis: the road springs join the model


# --------------------------------------------------------------------------- campbell


def _prestress_limits(basis) -> dict:
    """The basis's own spinning speed and the speed range (rad/s) where its linear prestress
    model is within 0.5 % of the consistent spinning state (None: not checked, e.g. a loaded
    basis)."""
    ops = basis.rotating
    rng = None if ops is None else ops.spin_range
    return {
        "prestress_state_speed_rad_s": 0.0 if ops is None else float(ops.state_speed),
        "prestress_range_rad_s": None if rng is None else list(rng),
    }


def _context(preset, basis, args, **more) -> dict:
    """The provenance a rolling result prints in its JSON (``result.with_context``): the model,
    the prestress switch and limits, ``more``, and the reduced model's indicators under
    ``reduced`` when ``basis`` is a reduced answer."""
    out = {"model": preset.name, "centrifugal": bool(args.centrifugal), **_prestress_limits(basis)}
    out.update(more)
    if "reduced_indicators" in basis.info:
        out["reduced"] = basis.info["reduced_indicators"]
    return out


def _consistent_wanted(args) -> bool:
    """``--prestress consistent`` on a basis it applies to: centrifugal prestress on, an FE
    basis (not ``--reduced``: no spinning states of a reduced model) about the rest state (not
    ``--spinning-state``: the user chose the state), and not a free ring: its backward n = 2
    wave passes standstill, where 0.5 % of a near-zero frequency needs a state every few rad/s
    (16 states reach 124 rad/s on seed-ring), while the linear model there reproduces thin-ring
    theory (Bryan's split); the JSON then names "linear" at every speed."""
    from tyremodal.solver.presets import is_free_ring

    return (
        getattr(args, "prestress", "linear") == "consistent"
        and getattr(args, "centrifugal", True)
        and not getattr(args, "reduced", False)
        and not getattr(args, "spinning_state", 0.0)
        and not is_free_ring(command_preset(args))
    )


def _states(args, omega):
    """The consistent spinning states covering |Ω| ≤ max |omega| (None when not asked for)."""
    from tyremodal.solver.pipeline import spinning_states

    if not _consistent_wanted(args):
        return None
    preset = command_preset(args)
    n_modes = args.modes if args.modes is not None else DEFAULT_MODES.get(preset.kind, 40)
    top = float(np.max(np.abs(np.asarray(omega, dtype=float)), initial=0.0))
    t0 = time.perf_counter()
    states = spinning_states(
        preset,
        top_speed=top,
        n_modes=n_modes,
        deflection=getattr(args, "deflection", None),
        load=getattr(args, "load", None),
        use_cache=not args.no_cache,
    )
    print(
        f"consistent spinning states at {', '.join(f'{s:.4g}' for s in states.speeds)} rad/s "
        f"in {time.perf_counter() - t0:.2f} s",
        file=sys.stderr,
    )
    return states


def _model_options(basis, args, states=None) -> dict:
    """The rotating model's options from the command line, as ``campbell`` and
    ``rotating_model`` take them: modal damping ζ, the basis's road springs (N/m, none when
    unloaded; with consistent states each state brings its own), the centrifugal prestress
    switch and the prestress model ("consistent" falls back to "linear" where
    :func:`_consistent_wanted` says it does not apply)."""
    if states is not None:
        return {
            "damping": damping_arg(args.damping),
            "centrifugal": True,
            "prestress": "consistent",
            "states": states,
        }
    prestress = "linear" if args.prestress == "consistent" else args.prestress
    return {
        "damping": damping_arg(args.damping),
        "extra_stiffness": basis.road_stiffness(),
        "centrifugal": args.centrifugal,
        "prestress": prestress,
    }


def _state_fields(states, omega) -> dict:
    """Per speed: the prestress model's certified error bound and the state speed (rad/s);
    None without consistent states."""
    if states is None:
        return {"prestress_error_bound": None, "prestress_states_rad_s": None}
    rows = [states.describe(float(om)) for om in np.atleast_1d(omega)]
    return {
        "prestress_error_bound": [r["prestress_error_bound"] for r in rows],
        "prestress_state_speeds_rad_s": [r["prestress_state_speed_rad_s"] for r in rows],
        "prestress_states_rad_s": [float(s) for s in states.speeds],
    }


def _check_prestress_range(basis, omega, args) -> None:
    """With ``--prestress auto``, refuse before the sweep a speed outside the basis's certified
    prestress range (measured by :func:`_basis` for that option)."""
    from tyremodal.solver.rolling.speed import kmh_from_omega, rolling_radius_of

    if not args.centrifugal or getattr(args, "prestress", "linear") != "auto":
        return
    rng = None if basis.rotating is None else basis.rotating.spin_range
    if rng is None or not np.size(omega):  # a loaded basis: no range to measure
        return
    lo, hi = rng
    mag = np.abs(np.asarray(omega, dtype=float))
    bad = mag[(mag < lo * (1 - 1e-12)) | (mag > hi * (1 + 1e-12))]
    if bad.size:
        opt = "--speed" if hasattr(args, "speed") else "--speeds"
        r = rolling_radius_of(basis)
        raise ValueError(
            f"{opt}: {bad[0]:.5g} rad/s is outside the range of the centrifugal prestress model "
            f"of this basis: {lo:.5g} ≤ |Ω| ≤ {hi:.5g} rad/s "
            f"({kmh_from_omega(lo, radius_m=r):.4g} … {kmh_from_omega(hi, radius_m=r):.4g} km/h), "
            "where it is within 0.5 % of the consistent spinning state "
            "(tyremodal.solver.rolling.spinning); use --spinning-state near that speed, "
            "or leave out --prestress auto for the unchecked linear model"
        )


def _state_at(states, speed: float) -> dict:
    """:func:`_state_fields` of one speed: the state that served it (rad/s), its error bound."""
    if states is None:
        return {"prestress_error_bound": None, "prestress_states_rad_s": None}
    d = states.describe(speed)
    return {
        "prestress_error_bound": d["prestress_error_bound"],
        "prestress_state_speed_rad_s": d["prestress_state_speed_rad_s"],
        "prestress_states_rad_s": [float(s) for s in states.speeds],
    }


def _signed(harmonic, direction: str) -> str:
    """+n / -n for a travelling dominant part, n for a standing one."""
    h = int(harmonic)
    return f"{h:d}" if direction == "standing" or h == 0 else f"{h:+d}"


def _n2_pair(basis, speed: float, args, states=None) -> dict:
    """The n = 2 pair of the tyre at rest, continued to ``speed`` (:func:`track_pair`)."""
    from tyremodal.solver.rolling.campbell import TrackingError, track_pair

    opts = _model_options(basis, args, states)
    opts.setdefault("extra_stiffness", basis.road_stiffness())
    try:
        pair = track_pair(basis, speed, n=2, **opts)
    except (TrackingError, ValueError) as exc:  # ValueError: rest is outside the "auto" range
        return {"tracked": False, "speed_rad_s": speed, "reason": str(exc)}
    problem = pair.problem()
    if problem is not None:
        return {"tracked": False, "speed_rad_s": speed, "reason": problem}
    f = pair.frequencies_hz
    return {
        "tracked": True,
        "speed_rad_s": speed,
        "backward_hz": float(f[0]),
        "forward_hz": float(f[1]),
        "split_hz": pair.split_hz,
        "harmonic": [int(h) for h in pair.modes.harmonic],
        "purity": [float(p) for p in pair.modes.purity],
        "label": list(pair.modes.labels),
    }


def cmd_campbell(args) -> int:
    from tyremodal.solver.rolling.campbell import campbell
    from tyremodal.solver.rolling.rotating import PURITY_THRESHOLD

    speeds = parse_speeds(args.speeds)
    from tyremodal.solver.rolling.speed import kmh_from_omega, omega_from_kmh

    preset, basis = command_basis(args)
    radius, rolling = _radii(basis)
    omega = omega_from_kmh(speeds, radius_m=rolling) if args.kmh else speeds
    _check_prestress_range(basis, omega, args)
    states = _states(args, omega)
    t0 = time.perf_counter()
    print(
        f"Campbell diagram: {basis.nmodes} modes, {omega.size} speeds "
        f"{omega.min():.4g}..{omega.max():.4g} rad/s ...",
        file=sys.stderr,
    )
    with StepBar("Campbell", unit="speed") as bar:
        res = campbell(basis, omega, **_model_options(basis, args, states), progress=bar)
    print(f"done in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    pair = _n2_pair(basis, float(omega[-1]), args, states)
    res = res.with_context(
        **_context(
            preset,
            basis,
            args,
            tread_radius_m=radius,
            rolling_radius_m=rolling,
            n2_pair=pair,
            **_state_fields(states, omega),
        )
    )
    write_outputs(
        res,
        args,
        standing=(basis.n, basis.frequencies_hz),
        title=f"{preset.name}, {basis.nmodes} modes, ζ = {args.damping:g}",
    )
    if args.json:
        print_json(res.to_dict())
        return 0
    crit = res.critical_speed
    crit_kmh = None if crit is None else float(kmh_from_omega(crit, radius_m=rolling))
    f = res.frequencies_hz
    unit = "km/h" if args.kmh else "rad/s"
    first, last = (speeds[0], speeds[-1])
    print(
        f"model {preset.name}: {basis.nmodes} elastic modes, tread radius {radius * 1e3:.2f} mm, "
        f"rolling radius {rolling * 1e3:.2f} mm, damping ζ = {args.damping:g}, centrifugal "
        f"prestress {'on' if args.centrifugal else 'off'}"
    )
    print(f"speeds {first:g} .. {last:g} {unit} ({omega[0]:.4g} .. {omega[-1]:.4g} rad/s)")
    head_a = f"f @ {first:g} {unit}"
    head_b = f"f @ {last:g} {unit}"
    print(
        f"signed n: +n forward (with the rotation), -n backward; 'mixed' when the dominant wave "
        f"carries < {100 * PURITY_THRESHOLD:.0f} % of the tread energy (purity)"
    )
    print(
        f"{'branch':>6} {'n':>3} {'direction':>9} {'n @ last':>8} {'wave @ last':>11} "
        f"{'purity':>6} {head_a:>16} {head_b:>16}  stable"
    )
    for b in range(f.shape[1]):
        stable = "yes" if res.stable[:, b].all() else "NO"
        print(
            f"{b + 1:6d} {int(res.n[b]):3d} {res.direction[b]:>9} "
            f"{_signed(res.harmonic[-1, b], res.directions[-1][b]):>8} {res.labels[-1][b]:>11} "
            f"{100 * res.purity[-1, b]:5.0f}% {f[0, b]:13.3f} Hz {f[-1, b]:13.3f} Hz  {stable}"
        )
    if pair["tracked"]:
        print(
            f"n = 2 pair continued from rest, at {last:g} {unit}: {pair['backward_hz']:.3f} / "
            f"{pair['forward_hz']:.3f} Hz (split {pair['split_hz']:.3f} Hz; purity "
            f"{100 * pair['purity'][0]:.0f} / {100 * pair['purity'][1]:.0f} %)"
        )
    else:
        print(pair["reason"])
    if crit is None:
        print("stable at every speed")
    else:
        print(f"first unstable speed: {crit:.4g} rad/s ({crit_kmh:.4g} km/h)")
    return 0


# --------------------------------------------------------------------------- frf


def location_arg(text: str, option: str) -> tuple[str, float]:
    """("angle", degrees) or ("node", index) from ``ANGLE_DEG`` or ``node:N``."""
    t = text.strip()
    if t.lower().startswith("node:"):
        try:
            return "node", int(t[5:])
        except ValueError:
            raise ValueError(f"{option} {text!r}: node:N needs an integer node index") from None
    try:
        deg = float(t)
    except ValueError:
        raise ValueError(
            f"{option} {text!r}: give an angle in degrees (contact patch at -90) or node:N"
        ) from None
    if not math.isfinite(deg):
        raise ValueError(f"{option} {text!r}: the angle must be finite")
    return "angle", deg


def resolve_location(basis, loc: tuple[str, float], option: str) -> dict:
    from tyremodal.solver.rolling.frf import tread_node_at

    kind, value = loc
    if kind == "node":
        nnodes = basis.coords.shape[0]
        if not 0 <= value < nnodes:
            raise ValueError(f"{option} node:{value}: the model has nodes 0..{nnodes - 1}")
        node = int(value)
    else:
        node = tread_node_at(basis, math.radians(value))
    x = basis.coords[node]
    return {
        "node": node,
        "angle_deg": float(np.degrees(np.arctan2(x[1], x[0]))),
        "radius_m": float(np.hypot(x[0], x[1])),
    }


def probe_vector(basis, node: int, direction: str, option: str) -> np.ndarray:
    from tyremodal.solver.rolling.frf import probe

    if direction == "axial" and basis.dim != 3:
        raise ValueError(f"{option} axial: the {basis.model} model is 2D (radial or tangential)")
    return probe(basis, node, direction)


def _peaks(freq: np.ndarray, mag: np.ndarray, count: int = 12) -> list[int]:
    """Indices of the largest local maxima of |H|, in frequency order."""
    if mag.size < 3:
        return [int(np.argmax(mag))]
    inner = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
    if inner.size == 0:
        return [int(np.argmax(mag))]
    top = inner[np.argsort(mag[inner])[::-1][:count]]
    return sorted(int(i) for i in top)


def cmd_frf(args) -> int:
    from tyremodal.solver.rolling.frf import frf, hub_frf
    from tyremodal.solver.rolling.rotating import rotating_model

    if not math.isfinite(args.speed):
        raise ValueError(f"--speed {args.speed!r} must be finite")
    freqs = frequency_grid(args.fmin, args.fmax, args.df)
    drive_loc = location_arg(args.drive, "--drive")
    if args.hub:
        if args.response is not None or args.response_direction is not None:
            raise ValueError("--hub gives the hub force: leave out --response/--response-direction")
        if args.kind is not None:
            raise ValueError("--kind does not apply to --hub (the hub FRF is force per force)")
    elif args.response is None:
        raise ValueError("--response is required (an angle in degrees or node:N), or use --hub")
    resp_loc = None if args.hub else location_arg(args.response, "--response")

    preset, basis = command_basis(args)
    _, rolling = _radii(basis)
    speed = speed_from_args(args, rolling)
    drive = resolve_location(basis, drive_loc, "--drive")
    drive["direction"] = args.direction
    f_in = probe_vector(basis, drive["node"], args.direction, "--direction")
    _check_prestress_range(basis, [speed], args)
    states = _states(args, [speed])
    rot = rotating_model(basis, speed, **_model_options(basis, args, states))
    omega = 2 * np.pi * freqs
    t0 = time.perf_counter()
    _prime(rot)
    if args.hub:
        res = hub_frf(rot, omega, inputs=f_in, allow_unstable=args.allow_unstable)
        outputs = ["x", "y", "z"][: basis.dim]
        response = {"hub": True, "components": outputs}
        what = f"hub force per unit {args.direction} force at node {drive['node']}"
    else:
        kind = args.kind or "receptance"
        response = resolve_location(basis, resp_loc, "--response")
        response["direction"] = args.response_direction or args.direction
        f_out = probe_vector(basis, response["node"], response["direction"], "--response-direction")
        res = frf(
            rot, omega, outputs=f_out, inputs=f_in, kind=kind, allow_unstable=args.allow_unstable
        )
        outputs = [response["direction"]]
        what = (
            f"{kind}: {response['direction']} at node {response['node']} "
            f"({response['angle_deg']:.1f}°) per {args.direction} force at node {drive['node']} "
            f"({drive['angle_deg']:.1f}°)"
        )
    print(
        f"FRF at Ω = {speed:.4g} rad/s, {freqs.size} frequencies: {time.perf_counter() - t0:.3f} s",
        file=sys.stderr,
    )
    h = res.frf[:, 0, :]  # (nout, nf): one input
    res = res.with_context(
        **_context(
            preset,
            basis,
            args,
            rolling_radius_m=rolling,
            prestress_model=rot.prestress,
            **_state_at(states, speed),
            drive=drive,
            response=response,
            outputs=outputs,
        )
    )
    write_outputs(
        res,
        args,
        labels=[f"F_{c}" for c in outputs] if args.hub else None,
        title=f"{preset.name}, ζ = {args.damping:g}",
    )
    if args.json:
        print_json(res.to_dict())
        return 0
    unit = res.units
    kmh = _speed_fields(speed, rolling)["speed_kmh"]
    print(
        f"model {preset.name}: {basis.nmodes} elastic modes, Ω = {speed:.4g} rad/s "
        f"({kmh:.4g} km/h), centrifugal prestress {'on' if args.centrifugal else 'off'}"
    )
    if res.stability is not None and not res.stability.stable:
        print(f"UNSTABLE (--allow-unstable): {res.stability.message()}")
    print(what)
    for o, name in enumerate(outputs):
        mag = np.abs(h[o])
        label = f"F_{name}" if args.hub else "|H|"
        print(f"peaks of {label} ({unit}):")
        print(f"{'f (Hz)':>10} {'magnitude':>12} {'phase (°)':>10}")
        for i in _peaks(freqs, mag):
            print(f"{freqs[i]:10.2f} {mag[i]:12.4e} {np.degrees(np.angle(h[o, i])):10.1f}")
    return 0


# --------------------------------------------------------------------------- dispersion


def cmd_dispersion(args) -> int:
    from tyremodal.solver.rolling.frf import dispersion
    from tyremodal.solver.rolling.rotating import rotating_model

    if not math.isfinite(args.speed):
        raise ValueError(f"--speed {args.speed!r} must be finite")
    freqs = frequency_grid(args.fmin, args.fmax, args.df)
    preset, basis = command_basis(args)
    radius, rolling = _radii(basis)
    speed = speed_from_args(args, rolling)
    nbeta = basis.tread_beta.size
    max_order = args.max_order
    if max_order is None:  # the orders with a standing-tyre mode in (or near) the band, + 3
        near = basis.n[basis.frequencies_hz <= 1.5 * freqs[-1]]
        max_order = min(nbeta // 2, int(near.max() if near.size else basis.n.max()) + 3)
    elif max_order > nbeta // 2:
        raise ValueError(
            f"--max-order {max_order}: the tread line has {nbeta} nodes, so at most {nbeta // 2}"
        )
    _check_prestress_range(basis, [speed], args)
    states = _states(args, [speed])
    rot = rotating_model(basis, speed, **_model_options(basis, args, states))
    t0 = time.perf_counter()
    _prime(rot)
    res = dispersion(
        rot, 2 * np.pi * freqs, drive_beta=math.radians(args.drive), max_order=max_order
    )
    modes = rot.modes()
    print(
        f"dispersion map at Ω = {speed:.4g} rad/s: {res.n.size} orders × {freqs.size} "
        f"frequencies in {time.perf_counter() - t0:.2f} s",
        file=sys.stderr,
    )
    res = dataclasses.replace(res, modes=modes).with_context(
        **_context(
            preset,
            basis,
            args,
            prestress_model=rot.prestress,
            **_state_at(states, speed),
            tread_radius_m=radius,
            rolling_radius_m=rolling,
        )
    )
    write_outputs(res, args, title=f"{preset.name}, ζ = {args.damping:g}, drive at {args.drive:g}°")
    if args.json:
        print_json(res.to_dict())
        return 0
    print(
        f"model {preset.name}: {basis.nmodes} elastic modes, Ω = {speed:.4g} rad/s, "
        f"tread radius {radius * 1e3:.2f} mm; ridge of |Ĥ(n, f)| per order n "
        f"(+n: with the rotation)"
    )
    print(f"{'n':>4} {'k (rad/m)':>10} {'ridge f (Hz)':>13} {'mode f (Hz)':>12} {'Kim–Bolton':>11}")
    show = min(max_order, 12)
    for k in range(-show, show + 1):
        ridge = res.ridge_frequency(k)
        j = np.searchsorted(res.n, k)
        kb = res.kim_bolton[:, j]
        kb = kb[np.isfinite(kb)]
        kb_txt = f"{kb.min():11.2f}" if kb.size else f"{'-':>11}"
        standing = np.array([d == "standing" for d in modes.direction])
        sel = (modes.harmonic == k) | ((modes.n == abs(k)) & standing)  # signed: +k forward
        mf = modes.frequencies_hz[sel]
        mf_txt = f"{mf.min():12.2f}" if mf.size else f"{'-':>12}"
        print(f"{k:4d} {res.wavenumber[j]:10.3f} {ridge:13.2f} {mf_txt} {kb_txt}")
    return 0


# --------------------------------------------------------------------------- registration


def add_rotating_commands(sub) -> None:
    """Register ``campbell``, ``frf`` and ``dispersion`` on the ``tyremodal`` subparsers."""
    from .reduced import add_reduced_argument

    p = sub.add_parser(
        "campbell",
        help="complex eigenfrequencies of the rolling tyre over speed (Campbell diagram)",
        description="Eigenvalues of the rotating reduced model over a speed grid, tracked into "
        "branches (n, forward/backward); stability from the real parts.",
    )
    add_common_options(p, damping_default=0.0)
    add_reduced_argument(p)
    p.add_argument(
        "--speeds",
        required=True,
        help="speeds as start:stop:count (e.g. 0:100:11) or a comma list (0,5,10); rad/s "
        "unless --kmh",
    )
    p.add_argument(
        "--kmh",
        action="store_true",
        help="the speeds are vehicle speeds in km/h (Ω = v / 3.6 / R_e, R_e = R − δ/3 the "
        "effective rolling radius)",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument(
        "--plot",
        type=output_file("--plot", suffix=".png"),
        metavar="FILE.png",
        help="write the Campbell diagram as a PNG",
    )
    add_output_options(p, what="Campbell diagram (speed × branch frequencies)")
    p.set_defaults(func=cmd_campbell)

    p = sub.add_parser(
        "frf",
        help="frequency response of the rolling tyre between two points, or to the hub",
        description="FRF of the rotating reduced model. Locations are angles in degrees about "
        "the axle (from +x, counter-clockwise; the contact patch is at -90), mapped to the "
        "nearest tread node, or node:N for any node of the mesh.",
    )
    add_common_options(p, damping_default=0.02)
    add_reduced_argument(p)
    p.add_argument("--speed", type=_number("--speed"), required=True, help="Ω in rad/s (or --kmh)")
    p.add_argument("--kmh", action="store_true", help="--speed is a vehicle speed in km/h")
    p.add_argument(
        "--allow-unstable",
        action="store_true",
        help="compute the FRF even where the rolling model is unstable (then the JSON says "
        '"unstable": true with the growth rate); refused by default',
    )
    p.add_argument("--drive", required=True, metavar="ANGLE_DEG|node:N", help="force location")
    p.add_argument("--response", metavar="ANGLE_DEG|node:N", help="response location")
    dirs = ("radial", "tangential", "axial")
    p.add_argument("--direction", choices=dirs, default="radial", help="force direction")
    p.add_argument(
        "--response-direction",
        choices=dirs,
        default=None,
        help="response direction (default: the force direction)",
    )
    p.add_argument(
        "--kind",
        choices=("receptance", "mobility", "accelerance"),
        default=None,
        help="displacement, velocity or acceleration per force (default receptance)",
    )
    p.add_argument(
        "--hub", action="store_true", help="force on the hub (x, y[, z]) per unit drive force"
    )
    p.add_argument("--fmin", type=hz_text("--fmin"), required=True, help="lowest frequency, Hz")
    p.add_argument("--fmax", type=hz_text("--fmax"), required=True, help="highest frequency, Hz")
    p.add_argument("--df", type=hz_text("--df"), required=True, help="frequency step, Hz")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="one JSON object on stdout")
    out.add_argument(
        "--csv",
        type=output_file("--csv", suffix=".csv"),
        metavar="FILE.csv",
        help="write the FRF as CSV (frequency × real, imag, magnitude, phase)",
    )
    add_output_options(p, csv=False, what="FRF")
    p.add_argument(
        "--plot",
        type=output_file("--plot", suffix=".png"),
        metavar="FILE.png",
        help="write magnitude and phase as a PNG",
    )
    p.set_defaults(func=cmd_frf)

    p = sub.add_parser(
        "dispersion",
        help="dispersion map |Ĥ(n, f)| of the rolling tyre's tread (spatial FFT of FRFs)",
        description="FRFs from a radial drive to the radial response of every tread node, "
        "Fourier-transformed around the circumference; +n are waves travelling with the "
        "rotation. The Kim–Bolton lines f_s + nΩ/2π are a pure-transport reference.",
    )
    add_common_options(p, damping_default=0.02)
    p.add_argument("--speed", type=_number("--speed"), required=True, help="Ω in rad/s (or --kmh)")
    p.add_argument("--kmh", action="store_true", help="--speed is a vehicle speed in km/h")
    p.add_argument("--fmin", type=hz_text("--fmin"), default=0.0, help="Hz (default 0)")
    p.add_argument("--fmax", type=hz_text("--fmax"), default=400.0, help="Hz (default 400)")
    p.add_argument("--df", type=hz_text("--df"), default=1.0, help="Hz (default 1)")
    p.add_argument(
        "--drive",
        type=_number("--drive", low=-360.0, high=360.0, unit="degrees"),
        default=0.0,
        metavar="ANGLE_DEG",
        help="angle of the radial drive in degrees (default 0)",
    )
    p.add_argument(
        "--max-order",
        type=_count("--max-order"),
        default=None,
        help="largest |n| of the map (default: the largest n of the basis's modes below "
        "1.5 fmax, + 3)",
    )
    add_output_options(p, what="dispersion map (frequency × order; the complex modes too)")
    p.add_argument(
        "--npz",
        dest="save",
        type=output_file("--npz", suffix=".npz"),
        metavar="FILE.npz",
        help="the same as --save",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument(
        "--plot",
        type=output_file("--plot", suffix=".png"),
        metavar="FILE.png",
        help="write the map as a PNG",
    )
    p.set_defaults(func=cmd_dispersion)
