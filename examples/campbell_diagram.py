"""A Campbell diagram: how the tyre-ring's frequencies split with speed, 0 to 100 km/h.

    python examples/campbell_diagram.py [OUT_DIR]    (or TYREMODAL_EXAMPLES_OUT=OUT_DIR)

Writes OUT_DIR/campbell.png: forward waves solid, backward ones dashed.
"""

import os
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.campbell import campbell
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.speed import omega_from_kmh, rolling_radius_of

arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TYREMODAL_EXAMPLES_OUT")
out = Path(arg or tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)

preset = load_preset("tyre-ring").with_options(circumferential_elements=60)
basis = modal_basis(preset, n_modes=16).elastic()
kmh = np.linspace(0.0, 100.0, 11)
omega = omega_from_kmh(kmh, radius_m=rolling_radius_of(basis))  # Ω (rad/s) at R_e
res = campbell(basis, omega, damping=Damping.modal(0.02))

fig, ax = plt.subplots(figsize=(6, 4))
for b, (n, direction) in enumerate(zip(res.n, res.direction, strict=True)):
    f = res.frequencies_hz[:, b]
    ax.plot(kmh, f, "--" if direction == "backward" else "-", lw=1)
    print(f"n = {n:2d} {direction:8s}: {f[0]:7.2f} Hz at rest, {f[-1]:7.2f} Hz at 100 km/h")
ax.set(xlabel="speed (km/h)", ylabel="frequency (Hz)", title="tyre-ring: Campbell diagram")
fig.savefig(out / "campbell.png", dpi=100)
print(f"wrote {out / 'campbell.png'}")
