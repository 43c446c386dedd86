"""Time of a loaded-state modal basis (equilibrium + tangent + modes), with the time split.

Usage: ``python benchmarks/static.py [--quick] [--modes K]``

Target (issue): seed-torus at 4500 N under one minute on 2 cores. The split shows where the
time goes: model assembly, the Newton iterations of the loaded equilibrium (each one assembles
the tangent and factorises it), and the shift-invert eigen-solve about the loaded state.
"""

from __future__ import annotations

import argparse
import time

from solver import build_model, compute_modes, load_preset
from solver.static.equilibrium import solve_loaded


def run(name: str, load: float, modes: int) -> dict:
    t0 = time.perf_counter()
    model = build_model(load_preset(name))
    t1 = time.perf_counter()
    state = solve_loaded(model, load=load)
    t2 = time.perf_counter()
    basis = compute_modes(model, state, n_modes=modes)
    t3 = time.perf_counter()
    return {
        "model": name,
        "dof": model.free_dofs.size,
        "load_n": load,
        "deflection_mm": state.contact.deflection * 1e3,
        "newton_iterations": state.iterations,
        "assembly_s": t1 - t0,
        "equilibrium_s": t2 - t1,
        "modes_s": t3 - t2,
        "total_s": t3 - t0,
        "lowest_hz": float(basis.frequencies_hz[0]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="ring only")
    ap.add_argument("--modes", type=int, default=200)
    args = ap.parse_args()
    cases = [("tyre-ring", 3000.0)] + ([] if args.quick else [("seed-torus", 4500.0)])
    print(
        f"{'model':<11} {'DOF':>7} {'F (N)':>7} {'δ (mm)':>7} {'Newton':>6} "
        f"{'assembly':>9} {'equilib.':>9} {'modes':>8} {'total':>8}  target"
    )
    for name, load in cases:
        r = run(name, load, args.modes)
        target = "< 60 s" if name == "seed-torus" else ""
        ok = "" if not target else ("  met" if r["total_s"] < 60 else "  NOT met")
        print(
            f"{r['model']:<11} {r['dof']:7d} {r['load_n']:7.0f} {r['deflection_mm']:7.2f} "
            f"{r['newton_iterations']:6d} {r['assembly_s']:8.2f}s {r['equilibrium_s']:8.2f}s "
            f"{r['modes_s']:7.2f}s {r['total_s']:7.2f}s  {target}{ok}"
        )


if __name__ == "__main__":
    main()
