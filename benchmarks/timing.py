"""Timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Timing:
    """Best wall and best CPU time (``time.process_time``: this process, all its threads) of
    several calls (s), the CPU time of the process's other threads during the call with the
    least of it (``process_time − thread_time``: BLAS or worker threads that ran or spun), and
    the 1-minute load average after them."""

    wall: float
    cpu: float
    load: float
    other_threads: float = 0.0

    def __str__(self) -> str:
        return f"{self.wall:.4f} s wall / {self.cpu:.4f} s CPU"


def timed(fn, repeats: int) -> tuple[Timing, object]:
    """(Timing of the best of ``repeats`` calls, last result). Wall and CPU minima are taken
    separately: on a shared machine each is the least disturbed of its kind."""
    wall, cpu, other, out = np.inf, np.inf, np.inf, None
    for _ in range(repeats):
        h0, c0, t0 = time.thread_time(), time.process_time(), time.perf_counter()
        out = fn()
        wall = min(wall, time.perf_counter() - t0)
        c = time.process_time() - c0
        cpu = min(cpu, c)
        other = min(other, c - (time.thread_time() - h0))
    return Timing(wall, cpu, os.getloadavg()[0], max(other, 0.0)), out


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, printed."""
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


@contextlib.contextmanager
def busy_neighbour(seconds: float):
    """A bounded busy neighbour: a subprocess spinning on one core for at most ``seconds`` s
    (it stops by itself), killed when the block ends."""
    code = (
        "import time\nt = time.perf_counter()\n"
        f"while time.perf_counter() - t < {float(seconds)!r}: pass\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        time.sleep(0.2)  # let it start spinning
        yield proc
    finally:
        proc.kill()
        proc.wait()
