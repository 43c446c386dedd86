"""``tyremodal simulate``: the rolling, loaded tyre on a road, in the time domain.

``--kmh`` converts with the effective rolling radius R_e = R − δ/3
(:mod:`tyremodal.solver.rolling.speed`, as ``campbell`` and ``frf``); the JSON reports Ω (rad/s) and
v (km/h). An unstable speed is refused (:mod:`tyremodal.solver.rolling.stability`) unless
``--allow-unstable``; a non-finite result is an error.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .argtypes import number, output_file
from .checks import MAX_DURATION_S
from .json_output import check_finite, print_json
from .outputs import add_output_options, write_outputs
from .progress import FractionBar


def cmd_simulate(args) -> int:
    from tyremodal.solver.pipeline import modal_basis
    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.rolling.rotating import rotating_model
    from tyremodal.solver.rolling.speed import omega_from_kmh, rolling_radius_of
    from tyremodal.solver.transient.road_profiles import parse_road
    from tyremodal.solver.transient.stepping import simulate

    from .common import load_model

    preset = load_model(args)
    print(f"modal basis of {preset.name} ({args.modes} modes) ...", file=sys.stderr)
    basis = modal_basis(
        preset,
        n_modes=args.modes,
        deflection=args.deflection,
        load=args.load,
        use_cache=not args.no_cache,
    ).elastic()
    speed = (
        omega_from_kmh(args.speed, radius_m=rolling_radius_of(basis)) if args.kmh else args.speed
    )
    road = parse_road(args.road, speed_rad_s=speed)
    rot = rotating_model(
        basis, speed, damping=Damping.modal(args.damping), centrifugal=args.centrifugal
    )
    with FractionBar(f"simulating {args.duration:g} s") as bar:
        res = simulate(
            rot,
            duration=args.duration,
            dt=args.dt,
            road=road,
            progress=bar,
            allow_unstable=args.allow_unstable,
        )
    out = res.to_dict()
    check_finite(out, what="simulation")  # before any output is written
    print(
        f"done: {res.steps} steps in {res.wall_time:.2f} s "
        f"(real-time factor {args.duration / res.wall_time:.2f}); belt speed "
        f"{res.belt_speed:.2f} m/s, rolling radius {res.rolling_radius * 1e3:.1f} mm",
        file=sys.stderr,
    )
    if args.npz:
        np.savez(
            args.npz,
            time=res.time,
            modal=res.modal,
            contact_force=res.contact_force,
            contact_nodes=res.contact_nodes,
            total_contact_force=res.total_contact_force,
            hub_force=res.hub_force,
            displacement=res.displacement,
            output_nodes=res.output_nodes,
            patch_length=res.patch_length,
        )
    write_outputs(res, args, load=float(basis.load), title=preset.name)
    if args.rrd:
        from ..recording import record_transient

        record_transient(res, basis, path=args.rrd, road=road, damping=args.damping, preset=preset)
    if args.json:
        print_json(out)
        return 0
    print(
        f"model {preset.name}: Ω = {speed:.3f} rad/s ({out['speed_kmh']:.4g} km/h), road "
        f"{res.road}, load {basis.load:.0f} N, centrifugal prestress "
        f"{'on' if args.centrifugal else 'off'}"
    )
    if out.get("unstable"):
        print(f"UNSTABLE (--allow-unstable): {res.stability.message()}")
    for k, v in out.items():
        if isinstance(v, bool) or v is None:
            print(f"  {k:<26} {v}")
        else:
            print(f"  {k:<26} {v:.6g}")
    return 0


def add_transient_command(sub) -> None:
    """Register ``simulate``."""
    from .common import damping_ratio_arg, positive_int, pressure_arg
    from .loaded import add_load_arguments

    def positive(name):
        return number(name, positive=True)

    p = sub.add_parser("simulate", help="transient of the rolling tyre on a road")
    p.add_argument("model", help="preset name or path to a .toml preset")
    p.add_argument(
        "--speed", type=number("--speed"), required=True, help="rotation speed Ω in rad/s"
    )
    p.add_argument(
        "--kmh",
        action="store_true",
        help="--speed is a vehicle speed in km/h (Ω = v / 3.6 / R_e, R_e = R − δ/3)",
    )
    p.add_argument(
        "--centrifugal",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="the centrifugal prestress Ω²ΦᵀK_σΦ (default on; --no-centrifugal: the thesis's "
        "model)",
    )
    p.add_argument(
        "--allow-unstable",
        action="store_true",
        help="run even where the rolling model is unstable (the JSON then says "
        '"unstable": true with the growth rate); refused by default',
    )
    add_load_arguments(p, required=True)
    p.add_argument(
        "--road",
        default="flat",
        help="flat | sine:amp=1e-3,wavelength=0.1 | cleat:height=0.01,length=0.02 | "
        "iso8608:class=C,seed=1 | csv:PATH | thesis",
    )
    p.add_argument(
        "--duration",
        type=number("--duration", positive=True, high=MAX_DURATION_S, unit="s"),
        default=0.5,
        help=f"simulated time in s, at most {MAX_DURATION_S:g} (default 0.5)",
    )
    p.add_argument(
        "--dt",
        type=positive("--dt"),
        default=None,
        help="time step in s (default 1e-4; 10 to 1e6 steps per run)",
    )
    p.add_argument("--modes", type=positive_int("--modes"), default=100)
    p.add_argument(
        "--damping",
        type=damping_ratio_arg(),
        default=0.02,
        help="modal damping ratio ζ (default 0.02)",
    )
    p.add_argument("--pressure", type=pressure_arg(), default=None, help="Pa")
    p.add_argument(
        "--npz",
        type=output_file("--npz"),
        default=None,
        help="write the time histories to FILE.npz",
    )
    add_output_options(p, what="transient (CSV: the main time series)")
    p.add_argument(
        "--plot",
        type=output_file("--plot", suffix=".png"),
        metavar="FILE.png",
        help="write the contact force, hub force and centre displacement over time as a PNG",
    )
    p.add_argument(
        "--rrd", type=output_file("--rrd"), default=None, help="write a rerun recording FILE.rrd"
    )
    p.add_argument("--json", action="store_true", help="one JSON summary object on stdout")
    p.add_argument("--no-cache", action="store_true")
    p.set_defaults(func=cmd_simulate)
