"""The ``tyremodal`` command line.

Every subcommand prints a readable table by default and, with ``--json``, exactly one JSON object on
stdout; progress and logs go to stderr. Bad input (an unknown model, a malformed preset, an
out-of-range option) ends with a one-line message naming the field and exit status 2, never a
traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence

from tyremodal.solver.presets import PresetError, list_presets, load_preset
from tyremodal.solver.static.equilibrium import ConvergenceError

from .argtypes import OneLineParser
from .checks import UsageError, check_args
from .common import add_model_overrides, load_model, positive_int
from .explore import add_explore_command
from .export import add_export_command
from .json_output import print_json
from .loaded import add_load_arguments, add_loaded_commands
from .reduced import add_reduced_argument
from .rotating import add_rotating_commands
from .transient import add_transient_command

log = logging.getLogger("tyremodal")


def cmd_presets(args) -> int:
    rows = []
    for name in list_presets():
        p = load_preset(name)
        rows.append({"name": name, "kind": p.kind, "description": p.description})
    if args.json:
        print_json({"presets": rows})
    else:
        for r in rows:
            print(f"{r['name']:<14} {r['kind']:<6} {r['description']}")
    return 0


def cmd_modes(args) -> int:
    from tyremodal.solver.pipeline import modal_basis

    preset = load_model(args)
    t0 = time.perf_counter()
    if args.reduced:
        from .reduced import reduced_answer

        basis = reduced_answer(args, preset, args.modes).basis
    else:
        print(f"computing {args.modes} modes of {preset.name} ...", file=sys.stderr)
        basis = modal_basis(
            preset,
            n_modes=args.modes,
            deflection=args.deflection,
            load=args.load,
            with_road=args.with_road,
            use_cache=not args.no_cache,
        )
    dt = time.perf_counter() - t0
    src = "cache" if basis.info.get("cache_hit") else "computed"
    print(f"done in {dt:.2f} s ({src})", file=sys.stderr)
    out = basis.to_dict()
    if args.reduced:
        out["reduced"] = basis.info["reduced_indicators"]
        out["static"] = basis.info["reduced_static"]
    if args.json:
        print_json(out)
        return 0
    if args.reduced:
        print(
            f"reduced model: trusted, static residual {out['reduced']['static_residual']:.2e}, "
            f"largest eigen-residual {out['reduced']['eigen_residual_max']:.2e}"
        )
    if basis.load:
        road = ", road springs included" if basis.includes_road else ""
        print(f"loaded state: {basis.load:.1f} N, deflection {basis.deflection * 1e3:.3f} mm{road}")
    print(
        f"model {out['model']}: {out['dof']} DOF, pressure {basis.pressure:g} Pa, "
        f"{out['rigid_body_modes']} rigid-body modes (not listed)"
    )
    print(f"{'mode':>4} {'f (Hz)':>10} {'n':>3}  direction")
    for i, (f, n, d) in enumerate(
        zip(out["frequencies_hz"], out["n"], out["direction"], strict=True), start=1
    ):
        print(f"{i:4d} {f:10.3f} {n:3d}  {d}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="tyremodal",
        description="The open tyre-vibration explorer: modes of loaded, rolling tyres.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("presets", help="list the shipped model presets")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("modes", help="natural frequencies and labelled modes of a model")
    p.add_argument("model", help="preset name (e.g. tyre-ring) or path to a .toml preset")
    p.add_argument(
        "--modes",
        type=positive_int("--modes"),
        default=30,
        help="number of modes to compute, rigid-body modes included (default 30)",
    )
    add_model_overrides(p)
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    add_load_arguments(p, required=False)
    add_reduced_argument(p)
    p.add_argument(
        "--with-road",
        action="store_true",
        help="loaded state: include the road springs in the eigenproblem",
    )
    p.set_defaults(func=cmd_modes)
    add_loaded_commands(sub)
    add_transient_command(sub)
    add_explore_command(sub)
    add_rotating_commands(sub)
    add_export_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        stream=sys.stderr,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        check_args(args)  # every range, before any computation
        return int(args.func(args) or 0)
    except (PresetError, UsageError, ConvergenceError, ValueError) as exc:
        print(f"tyremodal {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
