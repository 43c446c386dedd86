"""Transient benchmark: rolling on an ISO 8608 class C road with 200 modes.

Usage: ``python benchmarks/transient.py [--duration 1.0] [--quick] [--skip-torus]``

Measured side by side in one run (the machine is shared and noisy, so the ratios matter):

* ours: exact first-order-hold stepping in complex modal coordinates, per-step contact;
* (a) the thesis's approach: the same reduced equations through ``solve_ivp`` RK45 (ode45), with
  the tolerance tightened until its error (against ours at a quarter of the step) is no larger
  than ours: equal accuracy;
* (b) the full-order Eulerian FE integration (Newmark, sparse LU) of the 2D ring.

Targets (issue): ≥ 20× faster than (a) at equal accuracy, ≥ 100× faster than (b), real-time
factor ≥ 1 for the torus. RK45 and the full order run on a shorter window when their cost would
dominate the run (``--baseline-duration``); the ratio compares equal simulated durations.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from solver import build_model, load_preset
from solver.damping import Damping
from solver.equilibrium import solve_loaded
from solver.fullorder import fullorder_transient
from solver.pipeline import modal_basis
from solver.road import iso8608
from solver.rotating import rotating_model
from solver.transient import simulate, simulate_ivp


def _err(a, ref):
    return float(np.abs(a - ref).max() / np.abs(ref).max())


def bench_ring(args):
    name, load, speed = "tyre-ring", 3000.0, 30.0
    print(f"\n== {name}: {args.modes} modes, {load:.0f} N, Ω = {speed} rad/s, ISO 8608 C")
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    rot = rotating_model(basis, speed, damping=Damping.modal(0.02))
    road = iso8608("C", seed=1)
    rot.diagonalise()
    ours = simulate(rot, duration=args.duration, road=road)
    print(
        f"ours           : {ours.wall_time:8.3f} s for {args.duration:g} s "
        f"({ours.steps} steps, dt {ours.dt:.2e} s), real-time factor "
        f"{args.duration / ours.wall_time:.2f}"
    )
    tb = min(args.baseline_duration, args.duration)
    short = simulate(rot, duration=tb, road=road)
    fine = simulate(
        rot, duration=tb, road=road, dt=short.dt / 4, save_every=4 * round(1e-4 / short.dt)
    )
    e_ours = _err(short.modal, fine.modal)
    print(f"ours error vs dt/4 reference over {tb:g} s: {e_ours:.2e}")
    best = None
    for rtol in (1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
        t0 = time.perf_counter()
        sol = simulate_ivp(rot, duration=tb, road=road, t_eval=fine.time, rtol=rtol)
        wall = time.perf_counter() - t0
        e = _err(sol.y[: rot.nmodes], fine.modal) if sol.success else np.inf
        print(f"  RK45 rtol {rtol:.0e}: {wall:8.3f} s, error {e:.2e}, {sol.nfev} evaluations")
        if e <= e_ours:
            best = (rtol, wall, e)
            break
    t_ours_short = short.wall_time
    if best is None:
        print("  RK45 did not reach our accuracy in the tolerance range: ratio is a lower bound")
        best = (rtol, wall, e)
    print(
        f"(a) RK45 at equal accuracy (rtol {best[0]:.0e}): {best[1]:.3f} s vs ours "
        f"{t_ours_short:.3f} s -> {best[1] / t_ours_short:.1f}x faster  (target >= 20x)"
    )
    # (b) full order on the same mesh
    m = build_model(load_preset(name))
    eq = solve_loaded(m, load=load)
    tf = min(args.fullorder_duration, args.duration)
    fo = fullorder_transient(m, eq, speed=speed, duration=tf, dt=ours.dt, road=road)
    ours_f = simulate(rot, duration=tf, road=road)
    print(
        f"(b) full-order Newmark ({m.free_dofs.size} DOF) over {tf:g} s: {fo.wall_time:.2f} s "
        f"vs ours {ours_f.wall_time:.3f} s -> {fo.wall_time / ours_f.wall_time:.0f}x faster  "
        "(target >= 100x)"
    )


def bench_torus(args):
    name, load, speed = "seed-torus", 4500.0, 30.0
    print(f"\n== {name}: {args.modes} modes, {load:.0f} N, Ω = {speed} rad/s, ISO 8608 C")
    t0 = time.perf_counter()
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    print(
        f"loaded basis: {time.perf_counter() - t0:.1f} s "
        f"({'cache' if basis.info.get('cache_hit') else 'computed'})"
    )
    rot = rotating_model(basis, speed, damping=Damping.modal(0.02))
    road = iso8608("C", seed=1)
    rot.diagonalise()
    ours = simulate(rot, duration=args.duration, road=road)
    rtf = args.duration / ours.wall_time
    print(
        f"ours           : {ours.wall_time:8.3f} s for {args.duration:g} s "
        f"({ours.steps} steps, {ours.info['candidates']} contact candidates), real-time factor "
        f"{rtf:.2f}  (target >= 1)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--baseline-duration", type=float, default=0.1)
    ap.add_argument("--fullorder-duration", type=float, default=0.2)
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="short runs, 60 modes, ring only")
    ap.add_argument("--skip-torus", action="store_true")
    args = ap.parse_args()
    if args.quick:
        args.duration, args.baseline_duration, args.fullorder_duration = 0.1, 0.03, 0.05
        args.modes, args.skip_torus = 60, True
    bench_ring(args)
    if not args.skip_torus:
        bench_torus(args)


if __name__ == "__main__":
    main()
