"""Benchmark: what ``tyremodal simulate --rrd`` adds to a run, in CPU time and file size.

    python benchmarks/recording.py                 # tyre-ring, 0.5 s, iso8608 class C, 100 modes
    python benchmarks/recording.py --duration 1.0

The transient runs once; then, in the same process, the recording is written three times
(``tyremodal.explorer.recording.record_transient`` with the road and damping, as the CLI calls it).
Printed: the CPU time (``time.process_time``, best of 3) and wall time of the recording, the one-off
CPU of importing rerun and of the first recording's imports (display surface, road), the file size
and its size per second of simulated time, and the load average (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="tyre-ring")
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--modes", type=int, default=100)
    ap.add_argument("--road", default="iso8608:class=C,seed=1")
    args = ap.parse_args(argv)

    from tyremodal.solver.pipeline import modal_basis
    from tyremodal.solver.presets import load_preset
    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.rolling.rotating import rotating_model
    from tyremodal.solver.transient.road_profiles import parse_road
    from tyremodal.solver.transient.stepping import simulate

    basis = modal_basis(load_preset(args.model), n_modes=args.modes, load=3000.0).elastic()
    road = parse_road(args.road, speed_rad_s=30.0)
    rot = rotating_model(basis, 30.0, damping=Damping.modal(0.02))
    c0 = time.process_time()
    res = simulate(rot, duration=args.duration, road=road)
    c_sim = time.process_time() - c0

    c0 = time.process_time()
    from tyremodal.explorer import recording

    c_import = time.process_time() - c0
    rows = []
    with tempfile.TemporaryDirectory(prefix="tyremodal-bench-rrd-") as tmp:
        for k in range(4):
            path = Path(tmp) / f"run{k}.rrd"
            w0, c0 = time.perf_counter(), time.process_time()
            recording.record_transient(res, basis, path=path, road=road, damping=0.02)
            rows.append((time.process_time() - c0, time.perf_counter() - w0, path.stat().st_size))
    first, rest = rows[0], rows[1:]
    cpu = min(r[0] for r in rest)
    wall = min(r[1] for r in rest)
    size = rest[0][2]
    dur = float(res.time[-1] - res.time[0])
    print(f"{args.model}, {dur:g} s on {args.road}, {basis.nmodes} modes")
    print(f"  simulate                     CPU {c_sim:6.3f} s")
    print(
        f"  import tyremodal.explorer.recording    CPU {c_import:6.3f} s  (rerun, once per process)"
    )
    print(f"  first recording              CPU {first[0]:6.3f} s  (with its one-off imports)")
    print(f"  recording, best of 3         CPU {cpu:6.3f} s, wall {wall:6.3f} s")
    print(f"  file                         {size / 1e6:6.2f} MB = {size / 1e6 / dur:.1f} MB per s")
    print(f"  load average                 {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
