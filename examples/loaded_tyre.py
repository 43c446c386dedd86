"""The tyre-ring pressed onto the road: a 3000 N load splits the n = 2 radial pair.

    python examples/loaded_tyre.py [OUT_DIR]         (or TYREMODAL_EXAMPLES_OUT=OUT_DIR)

Unloaded, the cos 2β and sin 2β modes have one frequency; the contact patch breaks that
symmetry. Prints the deflection and the pair, writes OUT_DIR/loaded.json.
"""

import json
import os
import sys
import tempfile
from pathlib import Path

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset

arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TYREMODAL_EXAMPLES_OUT")
out = Path(arg or tempfile.mkdtemp())
out.mkdir(parents=True, exist_ok=True)

preset = load_preset("tyre-ring").with_options(circumferential_elements=120)
result = {}
for load in (0.0, 3000.0):
    basis = modal_basis(preset, n_modes=16, load=load or None).elastic()
    modes = zip(basis.frequencies_hz, basis.n, basis.direction, strict=True)
    pair = [float(hz) for hz, n, d in modes if n == 2 and d == "radial"][:2]
    result[f"{load:g} N"] = {"deflection_mm": 1e3 * basis.deflection, "n2_radial_hz": pair}
    text = " / ".join(f"{hz:.2f}" for hz in pair)
    print(f"{load:4.0f} N: δ = {1e3 * basis.deflection:5.2f} mm, n = 2 radial pair {text} Hz")
(out / "loaded.json").write_text(json.dumps(result, indent=1))
print(f"wrote {out / 'loaded.json'}")
