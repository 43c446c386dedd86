"""Timing helper shared by the benchmark scripts."""

from __future__ import annotations

import time

import numpy as np


def best_of(fn, repeats: int) -> tuple[float, object]:
    """(best wall time of ``repeats`` calls, last result): the least disturbed run counts on a
    shared, noisy machine."""
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
