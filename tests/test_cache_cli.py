"""The modal-basis cache (hit, corruption recovery) and the ``tyremodal modes`` command."""

from __future__ import annotations

import json

import numpy as np
from explorer_helpers import run_cli
from numpy.testing import assert_allclose

from tyremodal.solver.cache import cache_dir, cache_key
from tyremodal.solver.pipeline import modal_basis, preset_inputs
from tyremodal.solver.presets import load_preset


def test_second_call_hits_the_cache_with_identical_results():
    a = modal_basis("seed-ring", n_modes=10)
    b = modal_basis("seed-ring", n_modes=10)
    assert not a.info["cache_hit"] and b.info["cache_hit"]
    assert_allclose(b.omega, a.omega, rtol=0, atol=0)  # golden: bit-identical round trip
    assert_allclose(b.shapes, a.shapes, rtol=0, atol=0)
    assert b.direction == a.direction


def test_key_depends_on_every_input():
    p = load_preset("seed-ring")
    k0 = cache_key(preset=preset_inputs(p), n_modes=10)
    assert k0 == cache_key(preset=preset_inputs(p), n_modes=10)
    assert k0 != cache_key(preset=preset_inputs(p), n_modes=11)
    assert k0 != cache_key(preset=preset_inputs(p.with_options(pressure=1.0)), n_modes=10)


def test_corrupt_entry_is_detected_and_recomputed():
    a = modal_basis("tyre-ring", n_modes=6)
    entries = sorted(cache_dir().glob("*.npz"), key=lambda f: f.stat().st_mtime)
    target = entries[-1]
    raw = bytearray(target.read_bytes())
    raw[len(raw) // 2 : len(raw) // 2 + 64] = b"\x00" * 64  # damage the payload
    target.write_bytes(bytes(raw))
    b = modal_basis("tyre-ring", n_modes=6)
    assert not b.info["cache_hit"]
    assert_allclose(b.omega, a.omega, rtol=1e-10)
    assert modal_basis("tyre-ring", n_modes=6).info["cache_hit"]


def test_modes_json_is_one_object_with_the_documented_fields():
    run = run_cli("modes", "seed-ring", "--modes", "12", "--json")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)  # exactly one JSON document on stdout
    assert set(out) == {"model", "dof", "rigid_body_modes", "frequencies_hz", "n", "direction"}
    assert out["model"] == "seed-ring" and out["rigid_body_modes"] == 3
    f = np.array(out["frequencies_hz"])
    assert len(f) == len(out["n"]) == len(out["direction"]) == 9
    assert np.all(np.diff(f) >= 0)
    assert out["n"][:2] == [2, 2]
    assert_allclose(f[0] * 2 * np.pi, 37.74, rtol=1e-3)  # analytic (thin ring, n = 2)


def test_modes_table_and_help():
    run = run_cli("modes", "tyre-ring", "--modes", "6")
    assert run.returncode == 0, run.stderr
    assert "f (Hz)" in run.stdout and "tangential" in run.stdout
    assert "computing" in run.stderr  # progress goes to stderr
    helptext = run_cli("--help").stdout
    assert "modes" in helptext and "presets" in helptext
