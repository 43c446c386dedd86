"""Transient benchmark: rolling on an ISO 8608 class C road with 200 modes.

Usage: ``python benchmarks/transient.py [--duration 1.0] [--quick] [--skip-torus]
[--skip-fullorder] [--busy-rounds 2]``

Measured side by side in one run (the machine is shared and noisy, so the ratios matter; every
time is the best of several calls, as wall time beside CPU time, ``time.process_time``, with the
load average, and the CPU time that other threads of the process spent during a call: BLAS
threads that wait on a busy core and spin show there):

* ours: exact first-order-hold stepping in complex modal coordinates, per-step contact, the step
  loop compiled (numba); its fixed cost per call and its cost per step, from 0.1 s and 1 s runs;
* (a) the thesis's approach: the same reduced equations through ``solve_ivp`` RK45 (ode45), with
  the tolerance tightened until its error (against ours at a quarter of the step) is no larger
  than ours: equal accuracy, at 0.1 s and at 1 s simulated; then the same comparison again with
  a busy neighbour (a subprocess spinning on the other core, bounded in time, killed at the end);
* (b) the full-order Eulerian FE integration (Newmark, sparse LU) of the 2D ring;
* the seed-torus at 4500 N (its loaded basis comes from the project's disk cache once built);
* the first-call costs of the compiled loop (numba import, compilation, loading the cache).

Targets (issue 17, CPU time): tyre-ring 1 s with 200 modes in ≤ 50 ms; seed-torus 1 s in
≤ 0.2 s; (a) ≥ 20× RK45 at equal accuracy at 0.1 s and 1 s, the ratio with a busy neighbour
within 1.5× of the quiet one; (b) ≥ 100×.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from timing import busy_neighbour, load_average, timed
from tyremodal import solver
from tyremodal.solver import build_model, load_preset
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.static.equilibrium import solve_loaded
from tyremodal.solver.transient.full_order import fullorder_transient
from tyremodal.solver.transient.road_profiles import iso8608
from tyremodal.solver.transient.stepping import simulate, simulate_ivp

ROOT = Path(__file__).resolve().parents[1]
RTOLS = (1e-2, 5e-3, 3e-3, 2e-3, 1e-3, 3e-4, 1e-4, 1e-5, 1e-6, 1e-7)


def _err(a, ref):
    return float(np.abs(a - ref).max() / np.abs(ref).max())


def _force_err(f, ref):
    """Error of a total contact force history relative to the reference's dynamic range."""
    return float(np.abs(f - ref).max() / np.abs(ref - ref.mean()).max())


def ours_costs(rot, road, durations, repeats):
    """Best times of ``simulate`` for each duration, and the fixed cost per call and cost per
    step from the shortest and longest: t(n) = t_fixed + n t_step (wall and CPU)."""
    rows = {}
    for T in durations:
        t, res = timed(lambda T=T: simulate(rot, duration=T, road=road), repeats)
        rows[T] = (t, res)
    (t_a, r_a), (t_b, r_b) = rows[min(durations)], rows[max(durations)]
    dn = r_b.steps - r_a.steps
    step_w, step_c = (t_b.wall - t_a.wall) / dn, (t_b.cpu - t_a.cpu) / dn
    fixed_w, fixed_c = t_a.wall - r_a.steps * step_w, t_a.cpu - r_a.steps * step_c
    return rows, (fixed_w, fixed_c), (step_w, step_c)


def print_ours(label, rows, fixed, step):
    for T, (t, res) in sorted(rows.items()):
        print(
            f"{label} {T:5g} s: {t}  ({res.steps} steps; loop {res.info['stepping_seconds']:.4f} s"
            f" wall), real-time factor {T / t.cpu:.1f} (CPU), other threads' CPU "
            f"{1e3 * t.other_threads:.1f} ms  [{res.info['kernel']} loop]"
        )
    print(
        f"{label} fixed cost per call {1e3 * fixed[0]:.2f} ms wall / {1e3 * fixed[1]:.2f} ms CPU;"
        f" per step {1e6 * step[0]:.2f} µs wall / {1e6 * step[1]:.2f} µs CPU"
    )


def rk45_at_accuracy(rot, road, fine, e_target, rtols, repeats):
    """The loosest RK45 tolerance (from ``rtols``) whose modal error against ``fine`` is no
    larger than ``e_target``: (rtol, Timing, error, evaluations, reached)."""
    row = None
    for rtol in rtols:

        def rk45(rtol=rtol):
            T = float(fine.time[-1])
            return simulate_ivp(rot, duration=T, road=road, t_eval=fine.time, rtol=rtol)

        t, sol = timed(rk45, repeats)
        e = _err(sol.y[: rot.nmodes], fine.modal) if sol.success else np.inf
        print(f"  RK45 rtol {rtol:.0e}: {t}, error {e:.2e}, {sol.nfev} evaluations")
        row = (rtol, t, e, sol.nfev, e <= e_target)
        if e <= e_target:
            return row
    print("  RK45 did not reach our accuracy in the tolerance range: the ratio is a lower bound")
    return row


def bench_ring(args):
    name, load, speed = "tyre-ring", 3000.0, 30.0
    print(f"\n== {name}: {args.modes} modes, {load:.0f} N, Ω = {speed} rad/s, ISO 8608 C")
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    rot = rotating_model(basis, speed, damping=Damping.modal(0.02))
    road = iso8608("C", seed=1)
    c0, t0 = time.process_time(), time.perf_counter()
    simulate(rot, duration=1e-3, road=road)  # the model's one-off set-up: road springs, eig
    print(
        f"first call on this model (operators: eig of the {2 * rot.nmodes}-state system with "
        f"the static patch's springs): {time.perf_counter() - t0:.3f} s wall / "
        f"{time.process_time() - c0:.3f} s CPU"
    )
    T, tb = args.duration, min(args.baseline_duration, args.duration)
    durations = sorted({tb, T})
    rows, fixed, step = ours_costs(rot, road, durations, args.repeats)
    print_ours("ours", rows, fixed, step)
    os.environ["TYREMODAL_NUMBA"] = "0"
    np_rows, np_fixed, np_step = ours_costs(rot, road, durations, 2)
    os.environ["TYREMODAL_NUMBA"] = "1"
    print_ours("ours, numpy loop", np_rows, np_fixed, np_step)
    t_long = rows[T][0]
    print(
        f"target: tyre-ring {T:g} s in <= 50 ms CPU -> {1e3 * t_long.cpu:.1f} ms "
        f"({'met' if t_long.cpu <= 0.05 else 'NOT met'}; {load_average()})"
    )
    res = rows[T][1]
    t_modal, _ = timed(lambda: simulate(rot, duration=T, road=road).modal, 2)
    print(
        f"η of all modes at 10 kHz (η̇ likewise), built on first access (not in the times above): "
        f"{max(t_modal.cpu - t_long.cpu, 0.0):.3f} s CPU for {T:g} s ({res.time.size} saved steps)"
    )
    # (a) RK45 at equal accuracy, at each duration
    quiet = {}
    start = 0
    for D in durations:
        short = rows[D][1]
        fine = simulate(
            rot, duration=D, road=road, dt=short.dt / 4, save_every=4 * round(1e-4 / short.dt)
        )
        e_ours = _err(short.modal, fine.modal)
        print(f"(a) over {D:g} s: ours error vs the dt/4 reference {e_ours:.2e} (modal coords)")
        rtol, t_rk, _, nfev, reached = rk45_at_accuracy(
            rot, road, fine, e_ours, RTOLS[start:], 2 if D < 0.5 else 1
        )
        start = RTOLS.index(rtol)
        t_o = rows[D][0]
        quiet[D] = (rtol, t_rk, t_o, fine)
        print(
            f"(a) RK45 at equal accuracy over {D:g} s (rtol {rtol:.0e}, {nfev} evaluations): "
            f"{t_rk} vs ours {t_o} -> {t_rk.cpu / t_o.cpu:.1f}x CPU, "
            f"{t_rk.wall / t_o.wall:.1f}x wall{'' if reached else ' (lower bound)'}  "
            f"(target >= 20x; {load_average()})"
        )
    # the same with a busy neighbour on the other core
    for k in range(args.busy_rounds):
        spin = 30.0 + 15.0 * T
        with busy_neighbour(spin):
            b_rows, b_fixed, b_step = ours_costs(rot, road, durations, args.repeats)
            print_ours(f"busy {k + 1}: ours", b_rows, b_fixed, b_step)
            for D in durations:
                rtol, t_rk, t_o, fine = quiet[D]
                tb_rk, _ = timed(
                    lambda D=D, rtol=rtol, fine=fine: simulate_ivp(
                        rot, duration=D, road=road, t_eval=fine.time, rtol=rtol
                    ),
                    2 if D < 0.5 else 1,
                )
                tb_o = b_rows[D][0]
                r_q, r_b = t_rk.wall / t_o.wall, tb_rk.wall / tb_o.wall
                print(
                    f"busy {k + 1}: (a) over {D:g} s: RK45 {tb_rk} vs ours {tb_o} -> "
                    f"{tb_rk.cpu / tb_o.cpu:.1f}x CPU, {r_b:.1f}x wall; quiet/busy wall ratio "
                    f"{r_q / r_b:.2f} (target <= 1.5; {load_average()})"
                )
    if not args.skip_fullorder:
        bench_fullorder(args, name, load, speed, road)


def bench_fullorder(args, name, load, speed, road):
    """(b): the full-order Eulerian FE ring (Newmark) against ours, undamped on both sides (the
    full order has no modal damping), at equal time-discretisation accuracy.

    Each method's time-step error is measured against its own converged run over a window
    (``--fullorder-duration``): ours against dt/8; Newmark (second order) against the Richardson
    extrapolation of dt = 1e-4/16 and 1e-4/32. The metric is the total contact force history,
    relative to its dynamic range. Newmark's step for our accuracy follows from its measured
    e ∝ dt², and its cost from its measured cost per step (CPU).
    """
    m = build_model(load_preset(name))
    eq = solve_loaded(m, load=load)
    basis = modal_basis(name, n_modes=args.modes, load=load).elastic()
    rot = rotating_model(basis, speed)
    tw = args.fullorder_duration
    simulate(rot, duration=1e-3, road=road)
    t_w, ours = timed(lambda: simulate(rot, duration=tw, road=road), args.repeats)
    ref = simulate(rot, duration=tw, road=road, dt=ours.dt / 8, save_every=8)
    e_ours = _force_err(ours.total_contact_force, ref.total_contact_force)

    def newmark(dt):
        return fullorder_transient(m, eq, speed=speed, duration=tw, dt=dt, road=road)

    base = ours.dt
    h1, h2 = newmark(base / 16), newmark(base / 32)
    f_ref = (4 * h2.total_contact_force[::32] - h1.total_contact_force[::16]) / 3
    rows = []
    for div in (1, 2, 4, 8):
        t, fo = timed(lambda div=div: newmark(base / div), 1)
        e = _force_err(fo.total_contact_force[::div], f_ref)
        rows.append((base / div, e, t.cpu / (fo.time.size - 1)))
        print(
            f"  Newmark dt {base / div:.2e} s: error {e:.2e}, {t} ({1e6 * rows[-1][2]:.0f} µs/step)"
        )
    print(
        f"ours dt {base:.2e} s over {tw:g} s: error {e_ours:.2e}, {t_w}; ours vs the full order "
        f"(truncation + step): {_force_err(ours.total_contact_force, f_ref):.2e}"
    )
    (d1, e1, _), (d2, e2, c2) = rows[-2], rows[-1]
    order = np.log(e1 / e2) / np.log(d1 / d2)
    dt_eq = d2 * (e_ours / e2) ** (1 / order)
    T = args.duration
    t_T, _ = timed(lambda: simulate(rot, duration=T, road=road), args.repeats)
    cost_eq = T / dt_eq * c2
    t_same = rows[0][2] * T / base
    print(
        f"(b) full-order Newmark ({m.free_dofs.size} DOF), measured order {order:.2f}, for "
        f"{T:g} s (CPU): at our step {t_same:.2f} s vs ours {t_T.cpu:.3f} s -> "
        f"{t_same / t_T.cpu:.0f}x; at equal accuracy (dt {dt_eq:.1e} s) {cost_eq:.1f} s -> "
        f"{cost_eq / t_T.cpu:.0f}x faster  (target >= 100x; {load_average()})"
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
    c0, t0 = time.process_time(), time.perf_counter()
    simulate(rot, duration=1e-3, road=road)
    print(
        f"first call on this model: {time.perf_counter() - t0:.3f} s wall / "
        f"{time.process_time() - c0:.3f} s CPU"
    )
    T = args.duration
    durations = sorted({min(args.baseline_duration, T), T})
    rows, fixed, step = ours_costs(rot, road, durations, args.repeats)
    print_ours("ours", rows, fixed, step)
    t, res = rows[T]
    print(
        f"target: seed-torus {T:g} s ({res.info['candidates']} contact candidates) in <= 0.2 s "
        f"CPU -> {t.cpu:.3f} s ({'met' if t.cpu <= 0.2 else 'NOT met'}; {load_average()})"
    )


_JIT_PROBE = """
import json, time
def now():
    return time.perf_counter(), time.process_time()
t0 = now()
import numba
t1 = now()
import numpy as np
from tyremodal.solver.transient.kernel import step_chunk
t2 = now()
z = np.zeros(4)
step_chunk(1, z, z.copy(), z + 1, z, z, np.zeros((2, 4)), np.zeros((1, 1)), np.zeros((1, 4)),
           np.ones(1), np.ones(1), np.zeros((1, 1)), np.zeros((1, 4)), 1, np.zeros((1, 4)),
           np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((2, 4)), np.zeros((2, 1)),
           np.zeros((2, 1)), np.zeros((2, 1)))
t3 = now()
d = lambda a, b: [b[0] - a[0], b[1] - a[1]]
print(json.dumps({"import": d(t0, t1), "solver": d(t1, t2), "first_call": d(t2, t3)}))
"""


def bench_jit():
    """First-call costs of the compiled loop, each in a fresh process: numba's import, and the
    first call with an empty cache (compilation) and with the cache written by it (loading)."""
    print("\n== the compiled step loop: first-call costs (fresh processes)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT))
        for label in ("empty cache (compiles)", "cache written (loads)"):
            out = subprocess.run(
                [sys.executable, "-c", _JIT_PROBE],
                env=env,
                capture_output=True,
                text=True,
                check=True,
                cwd=ROOT,
            )
            d = json.loads(out.stdout.strip().splitlines()[-1])
            (iw, ic), (fw, fc) = d["import"], d["first_call"]
            print(
                f"{label:24s}: import numba {iw:.2f} s wall / {ic:.2f} s CPU; first call "
                f"(after importing solver) {fw:.2f} s wall / {fc:.2f} s CPU"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--baseline-duration", type=float, default=0.1)
    ap.add_argument("--fullorder-duration", type=float, default=0.05)
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5, help="calls per timing (best counts)")
    ap.add_argument("--busy-rounds", type=int, default=2, help="quiet/busy comparisons")
    ap.add_argument("--quick", action="store_true", help="short runs, 60 modes, ring only")
    ap.add_argument("--skip-torus", action="store_true")
    ap.add_argument("--skip-fullorder", action="store_true")
    ap.add_argument("--skip-jit", action="store_true")
    args = ap.parse_args()
    if args.quick:
        args.duration, args.baseline_duration, args.fullorder_duration = 0.1, 0.03, 0.02
        args.modes, args.skip_torus, args.busy_rounds = 60, True, 1
    os.environ.setdefault("TYREMODAL_NUMBA", "1")  # the compiled loop, also for short runs
    print(f"solver from {Path(solver.__file__).parent}; {os.cpu_count()} CPUs; {load_average()}")
    if not args.skip_jit:
        bench_jit()
    bench_ring(args)
    if not args.skip_torus:
        bench_torus(args)


if __name__ == "__main__":
    main()
