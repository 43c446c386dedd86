"""Thread use of the solver: BLAS limited to one thread, and element loops split over cores.

Two shared cores are the design point. Small dense products (a time step, an element chunk)
only thrash when BLAS spreads them over threads, while independent element chunks run well in
parallel Python threads (numpy releases the GIL inside its loops).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence

from threadpoolctl import ThreadpoolController

__all__ = ["map_chunks", "one_blas_thread"]

_CONTROLLER: ThreadpoolController | None = None


def one_blas_thread():
    """Context manager limiting BLAS/OpenMP to one thread (the controller is built once:
    building it scans the loaded libraries, which costs more than a short simulation)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1)


def workers() -> int:
    """Worker threads for element loops: the usable cores, at most 2 (``TYREMODAL_THREADS``
    overrides)."""
    env = os.environ.get("TYREMODAL_THREADS")
    if env:
        return max(1, int(env))
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        n = os.cpu_count() or 1
    return max(1, min(2, n))


def map_chunks(fn: Callable, chunks: Sequence) -> list:
    """``[fn(c) for c in chunks]`` over the worker threads, BLAS at one thread each.

    The caller works too; the helpers are daemon threads started per call (a few tens of µs),
    so that no pool outlives the call or holds up the interpreter's exit. An exception in any
    chunk is raised here.
    """
    n = workers()
    with one_blas_thread():
        if n == 1 or len(chunks) < 2:
            return [fn(c) for c in chunks]
        out: list = [None] * len(chunks)
        errors: list[BaseException] = []
        todo = iter(range(len(chunks)))
        lock = threading.Lock()

        def work() -> None:
            while not errors:
                with lock:
                    i = next(todo, None)
                if i is None:
                    return
                try:
                    out[i] = fn(chunks[i])
                except BaseException as exc:  # handed to the caller below
                    errors.append(exc)
                    return

        helpers = [threading.Thread(target=work, daemon=True) for _ in range(n - 1)]
        for h in helpers:
            h.start()
        work()
        for h in helpers:
            h.join()
        if errors:
            raise errors[0]
        return out
