"""``--reduced``: answer ``modes``, ``static``, ``campbell`` and ``frf`` from the parametric reduced
model over load (:mod:`tyremodal.solver.eigen.reduced`) instead of a full loaded solve.

The offline stage (full solves at a few sample loads over 0 … 4500 N at the preset's pressure) is
computed once and cached; every later load is the online answer, with its error indicators in the
JSON under ``"reduced"``. A load outside the sampled range is refused before any computation, and
an answer whose indicators exceed their limits is refused with the reason (exit status 2): the
full solve (without ``--reduced``) is then the answer.
"""

from __future__ import annotations

import argparse
import sys
import time

REDUCED_MAX_LOAD = 4500.0
"""Largest sample load of the CLI's reduced models (N)."""

SAMPLE_MARGIN = 20
"""Modes per sample beyond the requested count (the top of a Ritz spectrum is least accurate)."""


def add_reduced_argument(p: argparse.ArgumentParser) -> None:
    """The ``--reduced`` flag."""
    p.add_argument(
        "--reduced",
        action="store_true",
        help=(
            f"answer from the reduced model over load (samples 0-{REDUCED_MAX_LOAD:g} N, cached "
            "once); needs --load; JSON carries its error indicators"
        ),
    )


def check_reduced_args(args) -> float:
    """The load of a ``--reduced`` request, checked before any computation (N)."""
    if getattr(args, "deflection", None) is not None:
        raise ValueError(
            "--reduced needs --load N (the reduced model is over load, not --deflection)"
        )
    load = getattr(args, "load", None)
    if load is None:
        raise ValueError("--reduced needs --load N in [0, 4500]")
    if not 0.0 <= load <= REDUCED_MAX_LOAD:
        raise ValueError(
            f"--load {load:g} N is outside the reduced model's sampled range "
            f"[0, {REDUCED_MAX_LOAD:g}] N (drop --reduced for the full solve)"
        )
    if getattr(args, "with_road", False):
        raise ValueError("--with-road is not available with --reduced (the road stays explicit)")
    return float(load)


def reduced_answer(args, preset, n_modes: int):
    """The trusted online answer of the reduced model for the command's preset and load.

    Raises
    ------
    ValueError
        Bad options (see :func:`check_reduced_args`) or an answer its indicators do not trust.
    """
    from tyremodal.solver.eigen.reduced import build_reduced, reduced_basis

    load = check_reduced_args(args)
    t0 = time.perf_counter()
    print(f"reduced model of {preset.name} (offline stage cached) ...", file=sys.stderr)
    rm = build_reduced(
        preset,
        max_load=REDUCED_MAX_LOAD,
        n_modes=n_modes + SAMPLE_MARGIN,
        use_cache=not getattr(args, "no_cache", False),
        progress=lambda msg: print(f"  {msg}", file=sys.stderr),
    )
    t1 = time.perf_counter()
    ans = reduced_basis(rm, load=load, n_modes=n_modes)
    print(
        f"done: offline {t1 - t0:.2f} s ({'cache' if rm.info['cache_hit'] else 'computed'}), "
        f"online {ans.seconds:.2f} s",
        file=sys.stderr,
    )
    if not ans.trusted:
        raise ValueError(
            f"--reduced at --load {load:g} N is not trusted: {'; '.join(ans.reasons)} "
            "(drop --reduced for the full solve)"
        )
    ans.basis.info["reduced_indicators"] = ans.indicators()
    ans.basis.info["reduced_static"] = ans.static_dict()
    return ans
