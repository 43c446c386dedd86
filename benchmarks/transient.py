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
from timing import best_of


def _err(a, ref):
    return float(np.abs(a - ref).max() / np.abs(ref).max())


def _force_err(f, ref):
    """Error of a total contact force history relative to the reference's dynamic range."""
    return float(np.abs(f - ref).max() / np.abs(ref - ref.mean()).max())


def _best(fn, repeat):
    """(result, best wall time of ``repeat`` calls)."""
    wall, out = best_of(fn, repeat)
    return out, wall


def bench_ring(args):
    name, load, speed = "tyre-ring", 3000.0, 30.0
    print(f"\n== {name}: {args.modes} modes, {load:.0f} N, Ω = {speed} rad/s, ISO 8608 C")
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    rot = rotating_model(basis, speed, damping=Damping.modal(0.02))
    road = iso8608("C", seed=1)
    rot.diagonalise()
    simulate(rot, duration=1e-3, road=road)  # the model's one-off set-up (road springs, eig)
    ours, t_ours = _best(lambda: simulate(rot, duration=args.duration, road=road), 3)
    print(
        f"ours           : {t_ours:8.3f} s for {args.duration:g} s "
        f"({ours.steps} steps, dt {ours.dt:.2e} s; stepping {ours.info['stepping_seconds']:.3f} s"
        f"), real-time factor {args.duration / t_ours:.2f}"
    )
    tb = min(args.baseline_duration, args.duration)
    short, t_ours_short = _best(lambda: simulate(rot, duration=tb, road=road), 5)
    fine = simulate(
        rot, duration=tb, road=road, dt=short.dt / 4, save_every=4 * round(1e-4 / short.dt)
    )
    e_ours = _err(short.modal, fine.modal)
    print(f"ours error vs dt/4 reference over {tb:g} s: {e_ours:.2e} (modal coordinates)")
    best = None
    for rtol in (1e-2, 5e-3, 3e-3, 2e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7):

        def rk45(rtol=rtol):
            return simulate_ivp(rot, duration=tb, road=road, t_eval=fine.time, rtol=rtol)

        sol, wall = _best(rk45, 2)
        e = _err(sol.y[: rot.nmodes], fine.modal) if sol.success else np.inf
        print(f"  RK45 rtol {rtol:.0e}: {wall:8.3f} s, error {e:.2e}, {sol.nfev} evaluations")
        if e <= e_ours:
            best = (rtol, wall, e)
            break
    if best is None:
        print("  RK45 did not reach our accuracy in the tolerance range: ratio is a lower bound")
        best = (rtol, wall, e)
    print(
        f"(a) RK45 at equal accuracy (rtol {best[0]:.0e}): {best[1]:.3f} s vs ours "
        f"{t_ours_short:.3f} s -> {best[1] / t_ours_short:.1f}x faster  (target >= 20x)"
    )
    bench_fullorder(args, name, load, speed, road)


def bench_fullorder(args, name, load, speed, road):
    """(b): the full-order Eulerian FE ring (Newmark) against ours, undamped on both sides (the
    full order has no modal damping), at equal time-discretisation accuracy.

    Each method's time-step error is measured against its own converged run over a window
    (``--fullorder-duration``): ours against dt/8; Newmark (second order) against the Richardson
    extrapolation of dt = 1e-4/16 and 1e-4/32. The metric is the total contact force history,
    relative to its dynamic range. Newmark's step for our accuracy follows from its measured
    e ∝ dt², and its cost from its measured cost per step.
    """
    m = build_model(load_preset(name))
    eq = solve_loaded(m, load=load)
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    rot = rotating_model(basis, speed)
    tw = args.fullorder_duration
    simulate(rot, duration=1e-3, road=road)
    ours, t_ours = _best(lambda: simulate(rot, duration=tw, road=road), 5)
    ref = simulate(rot, duration=tw, road=road, dt=ours.dt / 8, save_every=8)
    e_ours = _force_err(ours.total_contact_force, ref.total_contact_force)

    def newmark(dt):
        return fullorder_transient(m, eq, speed=speed, duration=tw, dt=dt, road=road)

    base = ours.dt
    h1, h2 = newmark(base / 16), newmark(base / 32)
    f_ref = (4 * h2.total_contact_force[::32] - h1.total_contact_force[::16]) / 3
    rows = []
    for div in (1, 2, 4, 8):
        fo = newmark(base / div)
        e = _force_err(fo.total_contact_force[::div], f_ref)
        rows.append((base / div, e, fo.wall_time / (fo.time.size - 1)))
        print(
            f"  Newmark dt {base / div:.2e} s: error {e:.2e}, {fo.wall_time:.3f} s "
            f"({1e6 * rows[-1][2]:.0f} µs/step)"
        )
    print(
        f"ours dt {base:.2e} s: error {e_ours:.2e}, {t_ours:.3f} s "
        f"({1e6 * t_ours / ours.steps:.0f} µs/step); "
        f"ours vs the full order (truncation + step): "
        f"{_force_err(ours.total_contact_force, f_ref):.2e}"
    )
    # Newmark's step for e_ours, from its finest measured step with e ∝ dt^p (p fitted on the
    # last two steps); costs per simulated `--duration`: ours measured, Newmark's from its
    # measured cost per step
    (d1, e1, _), (d2, e2, c2) = rows[-2], rows[-1]
    order = np.log(e1 / e2) / np.log(d1 / d2)
    dt_eq = d2 * (e_ours / e2) ** (1 / order)
    T = args.duration
    _, t_ours_T = _best(lambda: simulate(rot, duration=T, road=road), 3)
    cost_eq = T / dt_eq * c2
    t_same = rows[0][2] * T / base
    print(
        f"(b) full-order Newmark ({m.free_dofs.size} DOF), measured order {order:.2f}, for "
        f"{T:g} s: at our step {t_same:.2f} s vs ours {t_ours_T:.3f} s -> "
        f"{t_same / t_ours_T:.0f}x; at equal accuracy (dt {dt_eq:.1e} s) {cost_eq:.1f} s -> "
        f"{cost_eq / t_ours_T:.0f}x faster  (target >= 100x)"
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
    ap.add_argument("--fullorder-duration", type=float, default=0.05)
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="short runs, 60 modes, ring only")
    ap.add_argument("--skip-torus", action="store_true")
    args = ap.parse_args()
    if args.quick:
        args.duration, args.baseline_duration, args.fullorder_duration = 0.1, 0.03, 0.02
        args.modes, args.skip_torus = 60, True
    bench_ring(args)
    if not args.skip_torus:
        bench_torus(args)


if __name__ == "__main__":
    main()
