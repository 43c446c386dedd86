"""Interactive load changes: the reduced model's online answer against the full loaded solve.

Usage: ``python benchmarks/interactive.py [--quick] [--modes K] [--samples S] [--repeat R]
[--save-offline DIR] [--offline DIR] [--no-full] [--compare-offline]``

``--compare-offline`` builds the offline stage twice in the same run, first by the previous
path (every sample's Newton from the inflated state, ``build_reduced(warm_start=False)``), then
by the default one (each loaded sample started from the previous sample's equilibrium), and
prints both with their per-sample times, Newton iterations and the largest difference of the
stored sample deflections and frequencies.

``--save-offline DIR`` stores each preset's offline arrays (``DIR/NAME.npz``); ``--offline DIR``
reads them back (where the file exists) instead of building the offline stage: the online code
can then be timed after a change to the solver, whose source hash invalidates the cache; and
``--no-full`` skips the full reference solves (online timings only).

Targets (issue 12), printed side by side in one run: seed-torus over 0–4500 N at the preset
pressure, online ≤ 2 s per new load (moonshot 0.5 s), offline ≤ 120 s once (cached); at three
loads that are not samples (700, 2300, 3900 N) the lowest 40 elastic frequencies within 0.5 %
(paired by MAC ≥ 0.98), deflection and contact force within 1 %, patch length within one element;
the ring ≤ 0.5 s per new load. Every time is the best of ``--repeat`` calls, wall and CPU
(``time.process_time``), with the load average (the machine is shared).

The offline stage runs in a private cache folder (``TYREMODAL_CACHE`` is set to a temporary
folder unless ``--keep-cache``) so that its time is measured, then is read back from the cache.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from tyremodal.solver import build_model, compute_modes, load_preset, mac
from tyremodal.solver.eigen.reduced import ReducedModel, build_reduced, reduced_basis
from tyremodal.solver.static.equilibrium import solve_loaded

TEST_LOADS = (700.0, 2300.0, 3900.0)


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _offline(pr, *, n_modes: int, samples: int, max_load: float, saved: Path | None):
    """The offline stage: built (timed, then read back from the cache) or read from ``saved``."""
    if saved is not None and (saved / f"{pr.name}.npz").exists():
        arrays = dict(np.load(saved / f"{pr.name}.npz"))
        print(f"offline: read from {saved / pr.name}.npz (not timed)")
        return ReducedModel(
            model=build_model(pr),
            loads=arrays["loads"],
            pressures=arrays["pressures"],
            arrays=arrays,
            info={"cache_hit": True},
        )
    rm, w, c = _timed(
        lambda: build_reduced(pr, max_load=max_load, samples=samples, n_modes=n_modes + 20)
    )
    target = "≤ 120 s" if pr.kind == "torus" else ""
    print(
        f"offline: {w:7.1f} s wall {c:7.1f} s CPU  (samples {np.round(rm.loads).tolist()} N; "
        f"cache hit {rm.info['cache_hit']})  target {target}  load avg {os.getloadavg()[0]:.1f}"
    )
    _, w2, c2 = _timed(
        lambda: build_reduced(pr, max_load=max_load, samples=samples, n_modes=n_modes + 20)
    )
    print(
        f"offline again (from the cache, incl. the FE model build): {w2:.1f} s wall {c2:.1f} s CPU"
    )
    return rm


def _compare_offline(pr, *, n_modes: int, samples: int, max_load: float) -> None:
    """The offline stage by the previous (cold) and the default (warm-started) path."""
    built = {}
    for warm in (False, True):
        rm, w, c = _timed(
            lambda warm=warm: build_reduced(
                pr,
                max_load=max_load,
                samples=samples,
                n_modes=n_modes + 20,
                use_cache=warm,  # the warm build is then read back by the rest of the run
                warm_start=warm,
            )
        )
        built[warm] = rm
        a = rm.arrays
        print(
            f"offline {'warm start' if warm else 'previous '}: {w:7.1f} s wall {c:7.1f} s CPU  "
            f"per sample {np.round(a['sample_seconds'], 1).tolist()} s wall, Newton iterations "
            f"{a['sample_newton_iterations'].tolist()}  load avg {os.getloadavg()[0]:.1f}"
        )
    a0, a1 = built[False].arrays, built[True].arrays
    dd = np.abs(a1["deflection"] - a0["deflection"]).max() / np.abs(a0["deflection"]).max()
    df = np.abs(a1["omega"] / a0["omega"] - 1)[:, 6:].max()  # elastic modes
    print(f"warm vs previous: sample δ within {dd:.1e} (relative), ω within {df:.1e}")


def run(
    name: str,
    *,
    n_modes: int,
    samples: int,
    repeat: int,
    max_load: float,
    offline: Path | None = None,
    save: Path | None = None,
    full: bool = True,
    compare_offline: bool = False,
) -> None:
    pr = load_preset(name)
    if compare_offline:
        _compare_offline(pr, n_modes=n_modes, samples=samples, max_load=max_load)
    print(
        f"\n== {name}: offline stage ({samples} samples over 0-{max_load:g} N, "
        f"{n_modes + 20} modes each)  load avg {os.getloadavg()[0]:.1f}"
    )
    rm = _offline(pr, n_modes=n_modes, samples=samples, max_load=max_load, saved=offline)
    if save is not None:
        save.mkdir(parents=True, exist_ok=True)
        np.savez(save / f"{name}.npz", **{k: np.asarray(v) for k, v in rm.arrays.items()})
    if not full:
        print(f"{'F (N)':>6} {'online wall':>11} {'CPU':>6} {'static r':>8} {'eig r':>6} trusted")
        for F in TEST_LOADS:
            best = (np.inf, np.inf)
            for _ in range(repeat):
                ans, w, c = _timed(lambda F=F: reduced_basis(rm, load=F, n_modes=n_modes))
                best = min(best, (w, c))
            el = ~ans.basis.rigid
            print(
                f"{F:6.0f} {best[0]:10.2f}s {best[1]:5.2f}s {ans.static_residual:8.2e} "
                f"{ans.eigen_residuals[el].max():6.2f} {ans.trusted!s:7}  "
                f"load avg {os.getloadavg()[0]:.1f}"
            )
    else:
        _compare(rm, pr, n_modes=n_modes, repeat=repeat)
    _sweep(rm, pr, n_modes=n_modes, max_load=max_load)


def _compare(rm, pr, *, n_modes: int, repeat: int) -> None:
    """Online answers against the full solve at the test loads."""
    print(
        f"{'F (N)':>6} {'online wall':>11} {'CPU':>6} {'full wall':>9} {'CPU':>6} {'ratio':>6} "
        f"{'max df/f':>9} {'min MAC':>7} {'dδ/δ':>8} {'dF/F':>8} {'dpatch/h':>8} "
        f"{'static r':>8} {'eig r':>6} trusted  load avg"
    )
    h = (
        2
        * np.pi
        * (pr.outer_radius if pr.kind == "torus" else pr.radius)
        / pr.circumferential_elements
    )
    for F in TEST_LOADS:
        best = (np.inf, np.inf)
        for _ in range(repeat):
            ans, w, c = _timed(lambda F=F: reduced_basis(rm, load=F, n_modes=n_modes))
            best = min(best, (w, c))
        (state, full), wf, cf = _timed(
            lambda F=F: (lambda s: (s, compute_modes(rm.model, s, n_modes=n_modes + 10)))(
                solve_loaded(rm.model, load=F)
            )
        )
        el = ~ans.basis.rigid
        m = mac(ans.basis.shapes[:, el], full.shapes, rm.model.mass)
        pair = m.argmax(axis=1)
        df = np.abs(ans.basis.frequencies_hz[el] / full.frequencies_hz[pair] - 1).max()
        dd = ans.deflection / state.contact.deflection - 1
        dF = ans.contact_force / state.contact.total_force - 1
        dp = (ans.patch_length - state.contact.patch_length) / h
        print(
            f"{F:6.0f} {best[0]:10.2f}s {best[1]:5.2f}s {wf:8.1f}s {cf:5.1f}s "
            f"{wf / best[0]:6.0f} {df:9.2e} {m.max(axis=1).min():7.4f} {dd:8.1e} {dF:8.1e} "
            f"{dp:8.2f} {ans.static_residual:8.2e} {ans.eigen_residuals[el].max():6.2f} "
            f"{ans.trusted!s:7}  {os.getloadavg()[0]:.1f}"
        )


def _sweep(rm, pr, *, n_modes: int, max_load: float) -> None:
    """A sweep of new loads, as a user dragging the load slider: online time of each."""
    sweep = np.linspace(100.0, max_load, 7)
    times = []
    for F in sweep:
        _, w, c = _timed(lambda F=F: reduced_basis(rm, load=F, n_modes=n_modes))
        times.append((w, c))
    t = np.array(times)
    goal = "≤ 2 s (moonshot 0.5 s)" if pr.kind == "torus" else "≤ 0.5 s"
    print(
        f"slider sweep {len(sweep)} new loads: median {np.median(t[:, 0]):.2f} s wall "
        f"({np.median(t[:, 1]):.2f} s CPU), max {t[:, 0].max():.2f} s   target {goal}   "
        f"load avg {os.getloadavg()[0]:.1f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="ring only")
    ap.add_argument("--modes", type=int, default=40, help="modes of the online answer")
    ap.add_argument("--samples", type=int, default=4, help="sample loads of the offline stage")
    ap.add_argument("--repeat", type=int, default=3, help="online calls per load (best kept)")
    ap.add_argument("--keep-cache", action="store_true", help="use $TYREMODAL_CACHE as is")
    ap.add_argument("--save-offline", type=Path, help="store the offline arrays in this folder")
    ap.add_argument("--offline", type=Path, help="read the offline arrays from this folder")
    ap.add_argument("--no-full", action="store_true", help="online timings only")
    ap.add_argument(
        "--compare-offline", action="store_true", help="offline stage: previous vs warm start"
    )
    args = ap.parse_args()
    if not args.keep_cache:
        os.environ["TYREMODAL_CACHE"] = tempfile.mkdtemp(prefix="tyremodal-bench-")
    names = ["tyre-ring"] + ([] if args.quick else ["seed-torus"])
    for name in names:
        run(
            name,
            n_modes=args.modes,
            samples=args.samples,
            repeat=args.repeat,
            max_load=4500.0,
            offline=args.offline,
            save=args.save_offline,
            full=not args.no_full,
            compare_offline=args.compare_offline,
        )


if __name__ == "__main__":
    main()
