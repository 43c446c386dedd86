"""A point FRF of the rolling tyre-ring: radial force and response at the contact point.

    python examples/frf.py [OUT_DIR]                 (or TYREMODAL_EXAMPLES_OUT=OUT_DIR)

At Ω = 30 rad/s from 20 to 400 Hz; writes OUT_DIR/frf.csv and OUT_DIR/frf.png.
"""

import os
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.frf import frf, probe, tread_node_at
from tyremodal.solver.rolling.rotating import rotating_model

arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TYREMODAL_EXAMPLES_OUT")
out = Path(arg or tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)

preset = load_preset("tyre-ring").with_options(circumferential_elements=60)
basis = modal_basis(preset, n_modes=16).elastic()
rot = rotating_model(basis, 30.0, damping=Damping.modal(0.02))
radial = probe(basis, tread_node_at(basis, np.radians(-90.0)), "radial")  # the contact point
hz = np.arange(20.0, 400.0, 0.5)
h = np.abs(frf(rot, 2 * np.pi * hz, outputs=radial, inputs=radial).frf[0, 0])  # m/N

np.savetxt(out / "frf.csv", np.column_stack([hz, h]), delimiter=",", header="hz,receptance_m_n")
fig, ax = plt.subplots(figsize=(6, 4))
ax.semilogy(hz, h)
ax.set(xlabel="frequency (Hz)", ylabel="|receptance| (m/N)", title="tyre-ring, 30 rad/s")
fig.savefig(out / "frf.png", dpi=100)
print(f"peak {h.max():.3e} m/N at {hz[np.argmax(h)]:.1f} Hz; wrote frf.csv, frf.png in {out}")
