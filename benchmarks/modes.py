"""Benchmark: assembly and eigen-solve times of every preset, our shift-invert against scipy's.

    python benchmarks/modes.py            # full run (about 5 minutes on 2 cores)
    python benchmarks/modes.py --quick    # under a minute: fewer modes, no torus baseline
    python benchmarks/modes.py --ncv      # only: ARPACK's ncv for seed-torus at 200 modes

For each preset and mode count, every eigen method runs in its own subprocess so that its peak
memory can be read from the operating system (SuperLU's and CHOLMOD's C allocations are invisible
to ``tracemalloc``). A child reports

* ``assembly``: seconds of ``build_model`` (mesh, quadrature, K, M);
* ``eigen``: seconds of the ARPACK solve including the factorisation of K - σM
  (``ModalBasis.info["eigen_seconds"]``);
* ``peak``: the process's peak resident set (VmHWM, MiB), and ``eig peak``: the peak reached during
  ``compute_modes`` alone (VmHWM reset through ``/proc/self/clear_refs`` after assembly; where that
  is not allowed it is the whole-process peak).

Methods: ``auto`` (the solver's default: cyclic symmetry, one sector-sized Lanczos solve per
harmonic, when the model is axisymmetric, as every preset's unloaded state is; else ``splu``),
``splu`` (full-size shift-invert Lanczos with SuperLU, MMD on AᵀA+A, symmetric mode), ``cholespy``
(CHOLMOD sparse Cholesky) and ``scipy-default`` (``eigsh(K, k, M, sigma=σ)``: scipy factorises
K - σM by SuperLU with its default COLAMD ordering and partial pivoting). All variants of one row
run in the same invocation, one after another, so the ratios compare like with like.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
METHODS = ("auto", "splu", "cholespy", "scipy-default")


def _status_kib(field: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak() -> bool:
    """Reset VmHWM to the current RSS (Linux >= 4.0); False when not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def child(preset_name: str, method: str, n_modes: int) -> dict:
    """One measurement, in this process (run by the parent as a subprocess)."""
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from tyremodal.solver.eigen.modes import compute_modes
    from tyremodal.solver.fe.model import build_model
    from tyremodal.solver.presets import load_preset

    preset = load_preset(preset_name)
    t0 = time.perf_counter()
    model = build_model(preset)
    t_asm = time.perf_counter() - t0
    rss_after_asm = _status_kib("VmRSS")
    reset = _reset_peak()
    t0, c0 = time.perf_counter(), time.process_time()
    basis = compute_modes(model, n_modes=n_modes, method=method)
    t_modes, c_modes = time.perf_counter() - t0, time.process_time() - c0
    hwm = _status_kib("VmHWM")
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux, never reset
    return {
        "preset": preset_name,
        "method": method,
        "n_modes": n_modes,
        "dof": int(model.free_dofs.size),
        "assembly": t_asm,
        "eigen": float(basis.info["eigen_seconds"]),
        "compute_modes": t_modes,
        "compute_modes_cpu": c_modes,
        "peak_mib": maxrss / 1024,
        "eig_peak_mib": (hwm if (reset and hwm) else maxrss) / 1024,
        "rss_after_assembly_mib": (rss_after_asm or 0) / 1024,
        "frequencies_hz": np.asarray(basis.frequencies_hz).tolist(),
    }


THREADS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def run_child(preset_name: str, method: str, n_modes: int, threads: int = 1) -> dict:
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--child",
        preset_name,
        method,
        str(n_modes),
    ]
    t0 = time.perf_counter()
    env = dict(os.environ)
    if threads > 0:
        env.update({k: str(threads) for k in THREADS_ENV})
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    # cross-check of the in-child peak with the kernel's account of the finished child
    out["children_maxrss_mib"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    out["wall"] = wall
    return out


def _fmt_row(r: dict, base: dict | None) -> str:
    """One table row; ratios are base / r (how many times faster than scipy-default)."""
    import numpy as np

    if base is not None and r is not base:
        ratio = f"{base['eigen'] / r['eigen']:.1f}x"
        cpu = f"{base['compute_modes_cpu'] / r['compute_modes_cpu']:.1f}x"
        tot = f"{(base['assembly'] + base['eigen']) / (r['assembly'] + r['eigen']):.1f}x"
        fa, fb = np.asarray(r["frequencies_hz"]), np.asarray(base["frequencies_hz"])
        el = fb > 0.01  # rigid-body modes (~0 Hz) have no meaningful relative error
        dev = f"{np.max(np.abs(fa[el] - fb[el]) / fb[el]):.1e}"
    else:
        ratio = cpu = tot = dev = "-"
    return (
        f"{r['preset']:<11} {r['n_modes']:>5} {r['dof']:>7} {r['method']:<14}"
        f"{r['assembly']:>9.2f} {r['eigen']:>9.2f} {r['compute_modes_cpu']:>9.1f}"
        f" {ratio:>7} {cpu:>7} {tot:>7}{r['peak_mib']:>9.0f} {r['eig_peak_mib']:>9.0f} {dev:>9}"
    )


HEADER = (
    f"{'preset':<11} {'modes':>5} {'DOF':>7} {'method':<14}{'assembly':>9} {'eigen':>9} "
    f"{'cpu':>9} {'eig x':>7} {'cpu x':>7} {'total x':>7}{'peak MiB':>9} {'eig MiB':>9} "
    f"{'max df/f':>9}"
)
LEGEND = """\
assembly, eigen: wall seconds of build_model and of the eigen-solve (factorisation + ARPACK);
cpu: CPU seconds of compute_modes (all threads; less sensitive to a busy machine than wall time);
eig x, cpu x, total x: scipy-default's time / this method's (eigen; cpu; assembly + eigen);
peak MiB: peak RSS of the child process; eig MiB: peak RSS during compute_modes;
max df/f: largest relative frequency difference from scipy-default (elastic modes)."""


def ncv_study(n_modes: int = 200, ncvs=(None, 250, 300, 350)) -> None:
    """ARPACK's ncv for seed-torus at ``n_modes`` modes, with our operator, in this process.

    Calls ``eigsh`` exactly as ``compute_modes`` does (same K, M as CSC, σ, operator) except for
    ``ncv``, and splits the time into operator solves, products with M, and ARPACK itself.
    """
    sys.path.insert(0, str(ROOT))
    import numpy as np
    import scipy.sparse.linalg as spla

    from tyremodal.solver.eigen.eigensolvers import shift_invert_operator
    from tyremodal.solver.fe.model import build_model
    from tyremodal.solver.presets import load_preset

    model = build_model(load_preset("seed-torus"))
    K = model.restrict(model.stiffness).tocsc()
    M = model.restrict(model.mass).tocsc()
    sigma = -1e-6 * np.median(K.diagonal() / M.diagonal())  # as compute_modes
    t0 = time.perf_counter()
    op, _f = shift_invert_operator((K - sigma * M).tocsc(), "splu")
    t_fact = time.perf_counter() - t0
    cnt = {"solve": [0, 0.0], "M": [0, 0.0]}

    def timed(key, fn):
        def f(x):
            t = time.perf_counter()
            y = fn(x)
            cnt[key][0] += 1
            cnt[key][1] += time.perf_counter() - t
            return y

        return f

    cop = spla.LinearOperator(K.shape, matvec=timed("solve", op.matvec), dtype=float)
    mop = spla.LinearOperator(K.shape, matvec=timed("M", M.dot), dtype=float)
    print(
        f"\nARPACK ncv, seed-torus, {n_modes} modes, {K.shape[0]} DOF, operator splu "
        f"(factorisation {t_fact:.1f} s, not included below)"
    )
    print(
        f"{'ncv':>6} {'eigsh s':>8} {'solves':>7} {'solve s':>8} {'M x':>6} {'M s':>6} "
        f"{'ARPACK s':>9} {'max df/f':>9}"
    )
    ref = None
    for ncv in ncvs:
        for v in cnt.values():
            v[:] = [0, 0.0]
        t0 = time.perf_counter()
        vals = spla.eigsh(
            K,
            k=n_modes,
            M=mop,
            sigma=sigma,
            which="LM",
            OPinv=cop,
            ncv=ncv,
            return_eigenvectors=True,
        )[0]
        dt = time.perf_counter() - t0
        vals = np.sort(vals)
        ref = vals if ref is None else ref
        dev = np.max(np.abs(vals - ref) / ref)
        label = f"{min(2 * n_modes + 1, K.shape[0])}*" if ncv is None else str(ncv)
        rest = dt - cnt["solve"][1] - cnt["M"][1]
        print(
            f"{label:>6} {dt:>8.1f} {cnt['solve'][0]:>7} {cnt['solve'][1]:>8.1f} "
            f"{cnt['M'][0]:>6} {cnt['M'][1]:>6.1f} {rest:>9.1f} {dev:>9.1e}",
            flush=True,
        )
    print("(* scipy's default ncv = 2k + 1, what compute_modes uses; 'ARPACK s' is the rest:")
    print(" Lanczos orthogonalisation, implicit restarts and the Ritz vectors)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer modes, no torus baseline (< 1 min)")
    ap.add_argument(
        "--ncv", action="store_true", help="only the study of ARPACK's ncv (seed-torus, 200 modes)"
    )
    ap.add_argument(
        "--threads",
        type=int,
        default=1,
        help="BLAS threads of each measured process (default 1: steady timings on a shared "
        "machine, and SuperLU is serial anyway; 0 leaves the environment alone)",
    )
    ap.add_argument(
        "--child", nargs=3, metavar=("PRESET", "METHOD", "NMODES"), help=argparse.SUPPRESS
    )
    args = ap.parse_args(argv)
    if args.child:
        name, method, k = args.child
        print(json.dumps(child(name, method, int(k))))
        return 0

    if args.ncv:
        if args.threads > 0:  # before numpy is imported in this process
            os.environ.update({k: str(args.threads) for k in THREADS_ENV})
        ncv_study()
        return 0
    if args.quick:
        plan = [
            ("seed-ring", 40, METHODS),
            ("tyre-ring", 40, METHODS),
            ("seed-torus", 12, ("auto", "splu", "cholespy")),
        ]
    else:
        plan = [
            ("seed-ring", 200, METHODS),
            ("tyre-ring", 200, METHODS),
            ("seed-torus", 40, METHODS),
            ("seed-torus", 200, METHODS),
        ]
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average at start "
        f"{os.getloadavg()[0]:.1f}, BLAS threads per measured process: {args.threads or 'default'}"
    )
    print(LEGEND)
    print(HEADER)
    print("-" * len(HEADER))
    t_start = time.perf_counter()
    for name, k, methods in plan:
        # the baseline first, so that every row can be printed with its ratio as soon as it is done
        base = (
            run_child(name, "scipy-default", k, args.threads)
            if "scipy-default" in methods
            else None
        )
        for m in methods:
            if m == "cholespy" and importlib.util.find_spec("cholespy") is None:
                print(f"{name:<11} {k:>5} {'':>7} cholespy       (not installed: the bench extra)")
                continue
            r = base if m == "scipy-default" else run_child(name, m, k, args.threads)
            print(_fmt_row(r, base), flush=True)
        if base is None:
            print(f"{name:<11} {k:>5} {'':>7} scipy-default  (skipped in --quick)", flush=True)
    print(
        f"\nbenchmark wall time {time.perf_counter() - t_start:.0f} s, load average at end "
        f"{os.getloadavg()[0]:.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
