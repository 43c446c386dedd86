"""Time of a loaded-state modal basis (equilibrium + tangent + modes), with the time split.

Usage: ``python benchmarks/static.py [--quick] [--modes K] [--repeat R] [--compare] [--verify]``

Target (issue 12): seed-torus at 4500 N with 200 modes ≤ 25 s on 2 cores (moonshot 10 s). The
split shows where the time goes: model assembly, the Newton iterations of the loaded
equilibrium (each assembles the tangent; CG preconditioned by a reused factorisation solves
with it, :mod:`tyremodal.solver.fe.reused_factor`), and the shift-invert eigen-solve about the
loaded state. Wall and CPU (``time.process_time``) of each part, the best of ``--repeat`` runs by
total CPU, and the load average (the machine is shared).

The modes use the default eigen-solver (``method="auto"``: the mirror halves by block
shift-invert Lanczos on a CHOLMOD factor, :mod:`tyremodal.solver.eigen.block`); ``--compare``
also solves the same state by the previous path (``method="mirror-arpack"``: ARPACK with single
SuperLU solves) and prints the ratio of the two, with the largest frequency difference;
``--verify`` adds the Sylvester inertia check of the halves (one factorisation per half).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.static.equilibrium import solve_loaded


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def run(name: str, load: float, modes: int, *, compare: bool = False, verify: bool = False):
    t0 = _clock()
    model = build_model(load_preset(name))
    t1 = _clock()
    state = solve_loaded(model, load=load)
    t2 = _clock()
    basis = compute_modes(model, state, n_modes=modes, verify=verify)
    t3 = _clock()
    old = None
    if compare:
        c0 = _clock()
        ref = compute_modes(model, state, n_modes=modes, method="mirror-arpack")
        c1 = _clock()
        old = {
            "modes": (c1[0] - c0[0], c1[1] - c0[1]),
            "max_rel_frequency_difference": float(
                np.max(np.abs(basis.omega / np.maximum(ref.omega, 1e-300) - 1.0))
            ),
        }

    def part(a, b):
        return b[0] - a[0], b[1] - a[1]

    return {
        "model": name,
        "dof": model.free_dofs.size,
        "load_n": load,
        "deflection_mm": state.contact.deflection * 1e3,
        "newton_iterations": state.iterations,
        "assembly": part(t0, t1),
        "equilibrium": part(t1, t2),
        "modes": part(t2, t3),
        "total": part(t0, t3),
        "lowest_hz": float(basis.frequencies_hz[0]),
        "load_average": os.getloadavg()[0],
        "old": old,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="ring only")
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=1, help="runs per case (best CPU kept)")
    ap.add_argument("--compare", action="store_true", help="also the previous eigen path")
    ap.add_argument("--verify", action="store_true", help="with the inertia check")
    args = ap.parse_args()
    cases = [("tyre-ring", 3000.0)] + ([] if args.quick else [("seed-torus", 4500.0)])
    print(
        f"{'model':<11} {'DOF':>7} {'F (N)':>7} {'δ (mm)':>7} {'Newton':>6} "
        f"{'assembly':>15} {'equilibrium':>15} {'modes':>15} {'total (wall/CPU)':>17}  "
        "load avg  target"
    )
    for name, load in cases:
        r = min(
            (
                run(name, load, args.modes, compare=args.compare, verify=args.verify)
                for _ in range(args.repeat)
            ),
            key=lambda r: r["total"][1],
        )
        target = "≤ 25 s (moonshot 10 s)" if name == "seed-torus" else ""

        def wc(key, r=r):
            return f"{r[key][0]:6.2f}/{r[key][1]:6.2f}s"

        print(
            f"{r['model']:<11} {r['dof']:7d} {r['load_n']:7.0f} {r['deflection_mm']:7.2f} "
            f"{r['newton_iterations']:6d} {wc('assembly'):>15} {wc('equilibrium'):>15} "
            f"{wc('modes'):>15} {wc('total'):>17}  {r['load_average']:8.1f}  {target}"
        )
        if r["old"] is not None:
            (w_old, c_old), (w_new, c_new) = r["old"]["modes"], r["modes"]
            print(
                f"{'':<11} modes by the previous path (mirror-arpack): {w_old:6.2f}/{c_old:6.2f}s;"
                f" ratio old/new {w_old / w_new:.2f} wall, {c_old / c_new:.2f} CPU; frequencies"
                f" within {r['old']['max_rel_frequency_difference']:.1e}"
            )


if __name__ == "__main__":
    main()
