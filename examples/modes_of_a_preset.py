"""Natural frequencies of a shipped preset: the inflated tyre-ring on its foundation.

    python examples/modes_of_a_preset.py [OUT_DIR]   (or TYREMODAL_EXAMPLES_OUT=OUT_DIR)

Prints the lowest elastic modes (frequency, wave number n, dominant direction) and writes them
to OUT_DIR/modes.csv (default: a new temporary folder, never the repository).
"""

import csv
import os
import sys
import tempfile
from pathlib import Path

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset

arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TYREMODAL_EXAMPLES_OUT")
out = Path(arg or tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)

# 60 elements instead of the preset's 180 keep it quick; the low modes barely move
preset = load_preset("tyre-ring").with_options(circumferential_elements=60)
basis = modal_basis(preset, n_modes=16).elastic()

with open(out / "modes.csv", "w", newline="") as f:
    writer = csv.writer(f)
    writer.writerow(["mode", "frequency_hz", "n", "direction"])
    modes = zip(basis.frequencies_hz, basis.n, basis.direction, strict=True)
    for k, (hz, n, d) in enumerate(modes):
        writer.writerow([k, f"{hz:.3f}", int(n), d])
        print(f"mode {k:2d}: {hz:8.2f} Hz  n = {int(n):2d}  {d}")
print(f"wrote {out / 'modes.csv'}")
