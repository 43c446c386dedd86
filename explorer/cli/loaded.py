"""``tyremodal static`` and ``tyremodal load-sweep``: the loaded tyre from the command line."""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from .argtypes import number
from .json_output import print_json
from .outputs import add_output_options, write_outputs
from .progress import NewtonBar


def _float(name: str, *, positive: bool = False):
    return number(name, positive=positive, nonneg=True)


def _loads(text: str) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--loads must be a comma list of N, got {text!r}"
        ) from None
    if not vals or any(not np.isfinite(v) or v < 0 for v in vals):
        raise argparse.ArgumentTypeError("--loads must be non-negative numbers (N)")
    return vals


def add_load_arguments(p: argparse.ArgumentParser, *, required: bool) -> None:
    """--deflection / --load (mutually exclusive) and --pressure."""
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument(
        "--deflection",
        type=_float("--deflection"),  # its upper bound depends on the model (cli_checks)
        default=None,
        help="road rise above first touch of the inflated tyre, in m",
    )
    g.add_argument(
        "--load",
        type=_float("--load", positive=True),
        default=None,
        help="vertical hub load in N (the road rise is found)",
    )


def cmd_static(args) -> int:
    from tyremodal.solver.fe.model import build_model
    from tyremodal.solver.static.equilibrium import solve_loaded

    from .common import load_model

    preset = load_model(args)
    if args.reduced:
        if args.save or args.csv:
            raise ValueError(
                f"{'--save' if args.save else '--csv'}: not with --reduced (the reduced model's "
                "answer is not a full equilibrium); leave out --reduced to write the state"
            )
        return _static_reduced(args, preset)
    t0 = time.perf_counter()
    print(f"solving the loaded state of {preset.name} ...", file=sys.stderr)
    model = build_model(preset)
    with NewtonBar("loaded state") as bar:
        eq = solve_loaded(model, deflection=args.deflection, load=args.load, progress=bar)
    print(f"done in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    c = eq.contact
    write_outputs(eq, args)
    if args.json:
        print_json(eq.to_dict())
        return 0
    print(f"model {preset.name}: pressure {eq.pressure:g} Pa")
    print(f"  road rise (deflection)   {c.deflection * 1e3:10.3f} mm")
    print(f"  contact force            {c.total_force:10.1f} N")
    print(f"  hub force (x, y)         {eq.hub_force[0]:10.2f} {eq.hub_force[1]:10.2f} N")
    print(f"  contact length           {c.patch_length * 1e3:10.2f} mm")
    if model.dim == 3:
        print(f"  footprint area           {c.footprint_area * 1e4:10.2f} cm²")
    print(f"  max contact pressure     {c.max_pressure / 1e3:10.1f} kPa")
    print(f"  active contact nodes     {int(c.active.sum()):10d}")
    print(f"  Newton iterations        {eq.iterations:10d} (converged)")
    return 0


def _static_reduced(args, preset) -> int:
    """``static --reduced``: the reduced model's equilibrium with its error indicators."""
    from .reduced import reduced_answer

    ans = reduced_answer(args, preset, 1)
    out = {**ans.static_dict(), "reduced": ans.indicators()}
    if args.json:
        print_json(out)
        return 0
    c = ans.contact
    print(f"model {preset.name} (reduced model, trusted): pressure {ans.pressure:g} Pa")
    print(f"  road rise (deflection)   {c.deflection * 1e3:10.3f} mm")
    print(f"  contact force            {c.total_force:10.1f} N")
    print(f"  hub force (x, y)         {ans.hub_force[0]:10.2f} {ans.hub_force[1]:10.2f} N")
    print(f"  contact length           {c.patch_length * 1e3:10.2f} mm")
    print(f"  active contact nodes     {int(c.active.sum()):10d}")
    print(f"  static residual          {ans.static_residual:10.2e} (full operators)")
    return 0


def cmd_load_sweep(args) -> int:
    from tyremodal.solver.eigen.modes import mac
    from tyremodal.solver.pipeline import modal_basis

    from .common import load_model

    preset = load_model(args)
    rows = []
    ref = None
    for F in args.loads:
        print(f"load {F:g} N ...", file=sys.stderr)
        b = modal_basis(
            preset,
            n_modes=args.modes,
            load=F if F > 0 else None,
            with_road=args.with_road,
            use_cache=not args.no_cache,
        ).elastic()
        if ref is None:
            ref = b
        # match to the first load's modes by MAC on the tread line (pairs: summed over the pair)
        m = mac(ref.shapes, b.shapes)
        rows.append({"load_n": F, "deflection_m": b.deflection, "basis": b, "mac": m})
    nm = ref.nmodes
    table = []
    for i in range(nm):
        fs, macs = [], []
        for r in rows:
            j = int(np.argmax(r["mac"][i]))
            fs.append(float(r["basis"].frequencies_hz[j]))
            macs.append(float(r["mac"][i, j]))
        table.append(
            {
                "mode": i + 1,
                "n": int(ref.n[i]),
                "direction": ref.direction[i],
                "frequencies_hz": fs,
                "mac": macs,
            }
        )
    out = {
        "model": preset.name,
        "loads_n": args.loads,
        "deflections_m": [r["deflection_m"] for r in rows],
        "modes": table,
        "with_road": bool(args.with_road),
    }
    if args.json:
        print_json(out)
        return 0
    head = " ".join(f"{F:>9g}N" for F in args.loads)
    print(
        f"model {preset.name}: frequencies (Hz) of the unloaded modes as the load rises"
        f"{' (road springs included)' if args.with_road else ''}"
    )
    print(f"{'mode':>4} {'n':>3} {'dir':>10} {head}   trend")
    for row in table:
        f = row["frequencies_hz"]
        trend = "rising" if f[-1] > f[0] * 1.001 else "falling" if f[-1] < f[0] * 0.999 else "flat"
        print(
            f"{row['mode']:4d} {row['n']:3d} {row['direction']:>10} "
            + " ".join(f"{x:10.2f}" for x in f)
            + f"   {trend}"
        )
    return 0


def add_loaded_commands(sub) -> None:
    """Register ``static`` and ``load-sweep``."""
    from .common import positive_int, pressure_arg
    from .reduced import add_reduced_argument

    p = sub.add_parser("static", help="loaded equilibrium: inflation and road contact")
    p.add_argument("model", help="preset name or path to a .toml preset")
    add_load_arguments(p, required=True)
    p.add_argument(
        "--pressure",
        type=pressure_arg(),
        default=None,
        help="inflation pressure in Pa (default: the preset's)",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    add_output_options(p, what="loaded state (CSV: displacement and contact force per node)")
    add_reduced_argument(p)
    p.set_defaults(func=cmd_static)

    p = sub.add_parser("load-sweep", help="how each mode's frequency moves with the load")
    p.add_argument("model", help="preset name or path to a .toml preset")
    p.add_argument(
        "--loads",
        type=_loads,
        default=[0.0, 300.0, 2000.0, 3300.0, 4500.0],
        help="comma list of hub loads in N (default 0,300,2000,3300,4500)",
    )
    p.add_argument("--modes", type=positive_int("--modes"), default=20)
    p.add_argument("--pressure", type=pressure_arg(), default=None, help="Pa")
    p.add_argument(
        "--with-road",
        action="store_true",
        help="include the road springs in the eigenproblem (tyre-on-road modes)",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--no-cache", action="store_true")
    p.set_defaults(func=cmd_load_sweep)
