"""Benchmark: how fast the explorer answers, against its targets (issue 6; moved out of the tests).

    python benchmarks/explorer_latency.py                # both, best of 6 slider moves, 3 cancels
    python benchmarks/explorer_latency.py --only slider --repeats 10

* slider: a speed change on the unloaded tyre-ring (24 modes) until the new modes and table are
  published and until the animation has sent a frame of them; target 150 ms.
* cancel: Cancel pressed during a 10 s sine-road transient (100 000 steps) on the tyre-ring at
  3000 N until the worker is idle again; target 1.5 s.

Each prints the best-of-N wall time and the CPU time of the whole process over the same interval
(``time.process_time``: the worker, the animation and viser's threads), the median, the load
average and the ratio of the best wall time to the target. The tests
(``tests/test_explorer_server.py``, ``tests/test_explorer_transient.py``) check that the update
happens and that the cancel stops the run, with generous timeouts only: wall-clock limits on a
shared machine belong here.
"""

from __future__ import annotations

import argparse
import socket
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from timing import load_average  # noqa: E402

SLIDER_TARGET = 0.150  # s: slider -> eigenvalues, table and animation frame
CANCEL_TARGET = 1.5  # s: Cancel -> worker idle


def _wait(pred, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError(f"not within {timeout} s")
        time.sleep(0.002)


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _report(name: str, walls: list[float], cpus: list[float], target: float) -> None:
    best = min(walls)
    print(
        f"{name}: best {1e3 * best:.1f} ms wall / {1e3 * min(cpus):.1f} ms CPU, "
        f"median {1e3 * statistics.median(walls):.1f} ms wall, max {1e3 * max(walls):.1f} ms "
        f"(n = {len(walls)}); target {1e3 * target:.0f} ms: ratio {best / target:.2f} "
        f"({'met' if best < target else 'not met'}); {load_average()}"
    )


def slider(app, repeats: int) -> None:
    walls, cpus = [], []
    for k in range(repeats):
        v = 61.0 + 7.0 * (k % 9)
        if v == app.params.speed_kmh:
            v += 1.0
        assert app.wait_idle(60)
        time.sleep(0.05)
        c0, t0 = time.process_time(), time.perf_counter()
        app.speed.value = v
        _wait(lambda v=v: app.result.params.speed_kmh == v, 10)
        gen = app.result.generation
        _wait(lambda gen=gen: app.animation.shown_generation >= gen, 10)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    _report("slider -> modes, table and animation frame", walls, cpus, SLIDER_TARGET)


def cancel(app, repeats: int) -> None:
    from tyremodal.explorer.gui.panels.transient import TransientPanel

    panel = next(p for p in app.panels if isinstance(p, TransientPanel))
    app.load.value = 3000.0
    assert app.wait_idle(300) and app.error is None, app.error
    panel.road_dd.value = "sine"
    panel.sine_amp.value = 1.0
    panel.sine_wl.value = 0.2
    panel.dt_ms.value = 0.1
    panel.duration.value = 0.05  # a short run to its end first: one-off set-up out of the timing
    done = panel.completed
    panel.run_button.value = True  # a click
    _wait(lambda: panel.completed > done or panel.error is not None, 300)
    assert panel.error is None, panel.error
    panel.duration.value = 10.0  # 100 000 steps: several seconds
    walls, cpus = [], []
    for _ in range(repeats):
        assert app.wait_idle(60)
        panel.run_button.value = True
        _wait(lambda: panel.progress_fraction > 0.02, 120)
        c0, t0 = time.process_time(), time.perf_counter()
        panel.cancel_button.value = True
        assert app.wait_idle(60)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        assert "cancelled" in panel.status.content, panel.status.content
    _report("Cancel -> worker idle (10 s transient)", walls, cpus, CANCEL_TARGET)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("slider", "cancel"))
    ap.add_argument("--repeats", type=int, default=0, help="default: 6 slider moves, 3 cancels")
    args = ap.parse_args(argv)

    from tyremodal.explorer.gui.app import ExplorerApp

    print(load_average())
    app = ExplorerApp("tyre-ring", port=_port(), n_modes=24, light=True, speed_kmh=60.0, load_n=0.0)
    try:
        _wait(lambda: app.result is not None or app.error, 300)
        assert app.error is None, app.error
        if args.only in (None, "slider"):
            slider(app, args.repeats or 6)
        if args.only in (None, "cancel"):
            cancel(app, args.repeats or 3)
    finally:
        app.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
