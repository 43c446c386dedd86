"""The memory estimate: exact mesh counts, the calibration band, and the refusal of huge models."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tyremodal.solver.fe.model import build_model
from tyremodal.solver.memory import (
    DEFAULT_MEMORY_FRACTION,
    ModelTooLargeError,
    check_fits,
    estimate_model_bytes,
    mesh_counts,
    physical_memory_bytes,
)
from tyremodal.solver.presets import load_preset

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    ("name", "changes"),
    [
        ("seed-ring", {}),
        ("tyre-ring", {"circumferential_elements": 40, "radial_elements": 3}),
        ("seed-torus", {"circumferential_elements": 8, "section_elements": 4}),
        ("seed-torus", {"circumferential_elements": 8, "section_elements": 3, "wall_elements": 2}),
    ],
)
def test_mesh_counts_are_exact(name, changes):
    p = load_preset(name).with_options(**changes)
    c = mesh_counts(p)
    fe = build_model(p)
    # analytic: the lattice formulas give the built model's DOFs and CSR pattern exactly
    assert c.ndof == fe.ndof
    assert c.nnz == fe.pattern.nnz
    assert c.lines == fe.mesh.grid.shape[0]
    assert c.station_dofs * c.lines == c.ndof


# measured (golden): peak RSS growth of modal_basis(use_cache=False) in a fresh process, after the
# imports (resource.getrusage), on this project's 2-core reference machine; bytes
_MEASURED = [
    ("seed-ring", {}, 30, None, 20_140_032),
    ("tyre-ring", {}, 30, 3000.0, 24_088_576),
    ("seed-torus", {}, 30, None, 1_257_426_944),
    ("seed-torus", {}, 30, 500.0, 1_377_378_304),
    ("tyre-ring", {"circumferential_elements": 2000}, 30, 3000.0, 379_576_320),
    (
        "seed-ring",
        {"circumferential_elements": 2000, "radial_elements": 8},
        30,
        None,
        1_681_436_672,
    ),
    ("seed-torus", {"section_elements": 24}, 30, None, 635_555_840),
    (
        "seed-torus",
        {"circumferential_elements": 64, "section_elements": 24},
        30,
        None,
        1_243_369_472,
    ),
    ("tyre-ring", {"circumferential_elements": 1000}, 200, 3000.0, 279_379_968),
    ("seed-ring", {"circumferential_elements": 1000, "radial_elements": 2}, 300, None, 373_248_000),
    (
        "seed-torus",
        {"circumferential_elements": 16, "section_elements": 24, "wall_elements": 2},
        30,
        None,
        586_313_728,
    ),
    ("tyre-ring", {"circumferential_elements": 720, "radial_elements": 4}, 30, 3000.0, 194_019_328),
]


@pytest.mark.parametrize(("name", "changes", "n_modes", "load", "peak"), _MEASURED)
def test_estimate_within_the_stated_band_of_measured_peaks(name, changes, n_modes, load, peak):
    est = estimate_model_bytes(load_preset(name).with_options(**changes), n_modes=n_modes)
    # the band the module docstring states: -25 % / +16 %
    assert 0.74 * peak <= est <= 1.17 * peak


@pytest.mark.slow
def test_estimate_against_a_live_measurement():
    """One refined ring measured now, in a fresh process (peak RSS growth of the loaded basis)."""
    # /proc/self/status: VmRSS now and VmHWM (the peak since this process's exec). ru_maxrss
    # would start at the parent's size (it survives fork), reading 0 under a large pytest
    code = (
        "import json\n"
        "def kb(key):\n"
        "    for line in open('/proc/self/status'):\n"
        "        if line.startswith(key):\n"
        "            return int(line.split()[1])\n"
        "from tyremodal.solver.presets import load_preset\n"
        "from tyremodal.solver.pipeline import modal_basis\n"
        "import tyremodal.solver.fe.model\n"
        "import tyremodal.solver.static.equilibrium\n"
        "import tyremodal.solver.eigen.modes\n"
        "p = load_preset('tyre-ring').with_options(circumferential_elements=1000)\n"
        "b0 = kb('VmRSS:')\n"
        "modal_basis(p, n_modes=30, load=3000.0, use_cache=False)\n"
        "b1 = kb('VmHWM:')\n"
        "print(json.dumps((b1 - b0) * 1024))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "TYREMODAL_THREADS": "1"},  # one element-loop thread: less spread
    )
    peak = json.loads(out.stdout.strip().splitlines()[-1])
    est = estimate_model_bytes(
        load_preset("tyre-ring").with_options(circumferential_elements=1000), n_modes=30
    )
    # a live peak varies from run to run (144-171 MB measured for this case: the two element-loop
    # threads and the allocator's reuse; on a busy machine more), so the live band is wider than
    # the calibration's: the estimate exists to refuse models that do not fit, not to the byte
    assert 0.5 * peak <= est <= 1.6 * peak, (est, peak)


def test_estimate_grows_with_mesh_and_modes():
    p = load_preset("tyre-ring")
    finer = p.with_options(circumferential_elements=360)
    assert estimate_model_bytes(finer) > estimate_model_bytes(p)
    assert estimate_model_bytes(p, n_modes=200) > estimate_model_bytes(p, n_modes=30)


def test_huge_mesh_is_refused_without_allocating():
    p = load_preset("tyre-ring")
    # dataclasses.replace skips the preset validation: check_fits alone must refuse it
    huge = dataclasses.replace(p, circumferential_elements=99_999_999_999)
    t0 = time.process_time()
    with pytest.raises(ModelTooLargeError) as exc:
        check_fits(huge)
    assert time.process_time() - t0 < 0.5
    msg = str(exc.value)
    assert "mesh.circumferential_elements = 99999999999" in msg
    assert "would need about" in msg
    assert f"{DEFAULT_MEMORY_FRACTION:.0%} of" in msg
    assert isinstance(exc.value, ValueError)


def test_limit_bytes_decides():
    p = load_preset("tyre-ring")
    need = estimate_model_bytes(p, n_modes=30)
    assert check_fits(p, n_modes=30, limit_bytes=need) == need
    with pytest.raises(ModelTooLargeError, match="the limit is"):
        check_fits(p, n_modes=30, limit_bytes=need - 1)


def test_shipped_presets_fit_by_default():
    assert physical_memory_bytes() > 0
    for name in ("seed-ring", "tyre-ring", "seed-torus"):
        p = load_preset(name)
        if estimate_model_bytes(p) > DEFAULT_MEMORY_FRACTION * physical_memory_bytes():
            pytest.skip(f"this machine has only {physical_memory_bytes() / 2**30:.1f} GiB")
        check_fits(p)
