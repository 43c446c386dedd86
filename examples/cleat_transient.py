"""The loaded tyre-ring rolling over a cleat, written as a rerun recording.

    python examples/cleat_transient.py [OUT_DIR]     (or TYREMODAL_EXAMPLES_OUT=OUT_DIR)

3000 N, 30 km/h, a 10 mm x 20 mm cleat, 0.15 s: writes OUT_DIR/cleat.rrd (view it with
``rerun OUT_DIR/cleat.rrd``). Needs the ``gui`` extra (rerun-sdk, trimesh).
"""

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from tyremodal.explorer.recording import record_transient
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.rolling.speed import omega_from_kmh, rolling_radius_of
from tyremodal.solver.transient.road_profiles import cleat
from tyremodal.solver.transient.stepping import simulate

arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TYREMODAL_EXAMPLES_OUT")
out = Path(arg or tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)

preset = load_preset("tyre-ring").with_options(circumferential_elements=120)
basis = modal_basis(preset, n_modes=40, load=3000.0).elastic()
speed = omega_from_kmh(30.0, radius_m=rolling_radius_of(basis))  # Ω (rad/s)
rot = rotating_model(basis, speed, damping=Damping.modal(0.02))
road = cleat(0.010, 0.020, start=0.3)  # height, length (m); starts 0.3 m ahead of the patch
res = simulate(rot, duration=0.15, road=road)

dynamic = res.hub_force - res.hub_force.mean(axis=1, keepdims=True)
print(f"{res.steps} steps; dynamic hub force peak {np.abs(dynamic).max():.1f} N")
record_transient(res, basis, path=out / "cleat.rrd", road=road, damping=0.02)
print(f"wrote {out / 'cleat.rrd'}")
