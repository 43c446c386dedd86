"""Benchmark: Campbell diagram and FRF of the rotating reduced model against the plain approach.

    python benchmarks/rotating.py                # tyre-ring, 200 modes, 100 speeds, 1000 freqs
    python benchmarks/rotating.py --threads 1    # pin BLAS to one thread (shared machines)
    python benchmarks/rotating.py --loaded       # also a loaded basis (no axisymmetry)

Targets (issue): Campbell of 200 modes over 100 speeds under 3 s; an FRF of 1000 frequencies
under 50 ms. Both are measured against the straightforward approach in the same run:

* Campbell baseline: at every speed the dense state matrix A (2m × 2m) goes through
  ``numpy.linalg.eig`` (values and vectors), the upper half-plane is kept, and branches are tracked
  by the same MAC + Hungarian assignment on the dense vectors (no block structure, no
  sparsity). "eig only" is the eigen-decomposition alone.
* FRF baseline: the reduced system (−ω²I + iωC̃ + K̃) η = Φᵀf solved per frequency.

Ours: :func:`tyremodal.solver.rolling.campbell.campbell` and
:func:`tyremodal.solver.rolling.frf.frf` on a fresh
:class:`~tyremodal.solver.rolling.rotating.RotatingModel` (so the diagonalisation is inside the
timing). On an axisymmetric basis the reduced matrices split by wave number n (``coupling_blocks``)
and each block is diagonalised on its own; a loaded basis couples everything and takes the dense
path. Times are the best of a few repeats; ratios compare runs of this invocation only.
"""

from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np
from scipy.optimize import linear_sum_assignment

from timing import best_of
from tyremodal.solver import build_model, compute_modes, load_preset
from tyremodal.solver.eigen.modes import mac
from tyremodal.solver.rolling.campbell import campbell
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.frf import frf, probe, tread_node_at
from tyremodal.solver.rolling.rotating import rotating_model


def baseline_campbell(basis, speeds, damping, *, track: bool = True) -> np.ndarray:
    """Dense eig of the full state matrix at every speed, MAC tracking on dense vectors."""
    m = basis.nmodes
    prev_vec = prev_lam = None
    out = []
    for om in speeds:
        a = rotating_model(basis, om, damping=damping).state_matrix()
        lam, v = np.linalg.eig(a)
        keep = np.lexsort((-lam.real, -lam.imag))[:m]
        keep = keep[np.argsort(lam[keep].imag, kind="stable")]
        lam, vec = lam[keep], v[:m, keep]
        vec = vec / np.linalg.norm(vec, axis=0)
        if track and prev_vec is not None:
            scale = max(np.abs(prev_lam).max(), 1.0)
            cost = (1 - mac(prev_vec, vec)) + 0.1 * np.abs(prev_lam[:, None] - lam) / scale
            _, col = linear_sum_assignment(cost)
            lam, vec = lam[col], vec[:, col]
        out.append(lam)
        prev_vec, prev_lam = vec, lam
    return np.array(out)


def baseline_frf(rot, omega, out_vec, in_vec) -> np.ndarray:
    phi = rot.basis.shapes
    rhs = phi.T @ in_vec
    left = out_vec @ phi
    eye = np.eye(rot.nmodes)
    h = np.empty(omega.size, dtype=complex)
    for j, w in enumerate(omega):
        a = rot.stiffness - w * w * eye + 1j * w * rot.damping_matrix
        h[j] = left @ np.linalg.solve(a, rhs)
    return h


def run_case(label, basis, args, extra=None) -> dict:
    damping = Damping.modal(args.zeta)
    speeds = np.linspace(0.0, args.max_speed, args.speeds)
    m = basis.nmodes
    blocks = len(rotating_model(basis, speeds[-1], damping=damping, extra_stiffness=extra).blocks())
    print(
        f"\n{label}: {m} modes, {blocks} coupling block(s) at Ω = {speeds[-1]:g} rad/s, "
        f"ζ = {args.zeta:g}"
    )

    # ---- Campbell
    t_ours, res = best_of(
        lambda: campbell(basis, speeds, damping=damping, extra_stiffness=extra), args.repeats
    )
    if extra is None:
        t_base, lam_base = best_of(lambda: baseline_campbell(basis, speeds, damping), 1)
        t_eig, _ = best_of(lambda: baseline_campbell(basis, speeds, damping, track=False), 1)
        diff = 0.0
        for i in range(speeds.size):
            a = res.eigenvalues[i][np.argsort(res.eigenvalues[i].imag)]
            b = lam_base[i][np.argsort(lam_base[i].imag)]
            diff = max(diff, float(np.max(np.abs(a - b) / np.abs(b))))
    else:
        t_base = t_eig = diff = float("nan")
    ok = "met" if t_ours < 3.0 else "NOT met"
    print(f"  Campbell, {speeds.size} speeds 0..{args.max_speed:g} rad/s")
    print(f"    ours                      {t_ours:8.3f} s   (target < 3 s: {ok})")
    if extra is None:
        print(f"    baseline eig + tracking   {t_base:8.3f} s   ratio {t_base / t_ours:6.1f}x")
        print(f"    baseline eig only         {t_eig:8.3f} s   ratio {t_eig / t_ours:6.1f}x")
        print(f"    eigenvalues agree to      {diff:.1e} (relative, per speed)")

    # ---- FRF
    omega = 2 * np.pi * np.linspace(args.fmin, args.fmax, args.freqs)
    drive = probe(basis, tread_node_at(basis, -np.pi / 2), "radial")
    resp = probe(basis, tread_node_at(basis, 0.0), "radial")
    speed = args.frf_speed

    def ours_fresh():
        rot = rotating_model(basis, speed, damping=damping, extra_stiffness=extra)
        return frf(rot, omega, outputs=resp, inputs=drive).frf[0, 0]

    def ours_primed():
        rot = rotating_model(basis, speed, damping=damping, extra_stiffness=extra)
        rot.eigenvector_condition()  # block-wise cond(V): what frf's defectiveness check needs
        return frf(rot, omega, outputs=resp, inputs=drive).frf[0, 0]

    rot_eval = rotating_model(basis, speed, damping=damping, extra_stiffness=extra)
    frf(rot_eval, omega[:2], outputs=resp, inputs=drive)  # diagonalised and cached
    t_fresh, h = best_of(ours_fresh, args.repeats)
    t_primed, _ = best_of(ours_primed, args.repeats)
    t_eval, _ = best_of(lambda: frf(rot_eval, omega, outputs=resp, inputs=drive), args.repeats)
    rot = rotating_model(basis, speed, damping=damping, extra_stiffness=extra)
    t_fbase, h_base = best_of(lambda: baseline_frf(rot, omega, resp, drive), 1)
    fdiff = float(np.max(np.abs(h - h_base)) / np.max(np.abs(h_base)))
    ok = "met" if t_fresh < 0.05 else ("met when primed" if t_primed < 0.05 else "NOT met")
    print(f"  FRF, {omega.size} frequencies {args.fmin:g}..{args.fmax:g} Hz at Ω = {speed:g} rad/s")
    print(f"    ours, fresh model         {t_fresh * 1e3:8.2f} ms  (target < 50 ms: {ok})")
    print(f"    ours, cond(V) block-wise  {t_primed * 1e3:8.2f} ms")
    print(f"    ours, evaluation only     {t_eval * 1e3:8.2f} ms")
    print(
        f"    baseline direct solves    {t_fbase * 1e3:8.2f} ms  ratio "
        f"{t_fbase / t_fresh:6.1f}x (fresh), {t_fbase / t_eval:6.1f}x (evaluation)"
    )
    print(f"    FRFs agree to             {fdiff:.1e} (relative to the peak)")
    return {"campbell_s": t_ours, "frf_s": t_fresh}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--speeds", type=int, default=100)
    ap.add_argument("--max-speed", type=float, default=100.0, help="rad/s")
    ap.add_argument("--freqs", type=int, default=1000)
    ap.add_argument("--fmin", type=float, default=1.0)
    ap.add_argument("--fmax", type=float, default=500.0)
    ap.add_argument("--frf-speed", type=float, default=30.0, help="rad/s")
    ap.add_argument("--zeta", type=float, default=0.02)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="BLAS threads (threadpoolctl)")
    ap.add_argument("--loaded", action="store_true", help="also a loaded basis (3000 N)")
    args = ap.parse_args()

    limit = contextlib.nullcontext()
    if args.threads is not None:
        from threadpoolctl import threadpool_limits

        limit = threadpool_limits(limits=args.threads, user_api="blas")
    with limit:
        try:
            from threadpoolctl import threadpool_info

            blas = ", ".join(f"{i['internal_api']} x{i['num_threads']}" for i in threadpool_info())
        except ImportError:
            blas = "unknown"
        print(f"BLAS: {blas}")
        t0 = time.perf_counter()
        model = build_model(load_preset("tyre-ring"))
        basis = compute_modes(model, n_modes=args.modes).elastic()
        print(
            f"tyre-ring basis: {model.free_dofs.size} DOF, {args.modes} modes in "
            f"{time.perf_counter() - t0:.2f} s (not part of the timings)"
        )
        run_case("tyre-ring, inflated (axisymmetric)", basis, args)
        if args.loaded:
            from tyremodal.solver.static.equilibrium import solve_loaded

            state = solve_loaded(model, load=3000.0)
            loaded = compute_modes(model, state, n_modes=args.modes).elastic()
            run_case(
                "tyre-ring at 3000 N (road springs added)",
                loaded,
                args,
                extra=loaded.road_stiffness(),
            )


if __name__ == "__main__":
    main()
