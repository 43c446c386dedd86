"""seed-torus spinning at the speeds of the thesis's table 6.1 (literature), Coriolis included."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.campbell import campbell

# literature: thesis table 6.1, imag(λ)/2π in Hz at Ω = 0, 20π, ..., 100π rad/s
THESIS_SPEEDS = np.arange(6) * 20 * np.pi
THESIS = {
    # (n, at Ω = 0): (lower branch, upper branch) over the speeds
    (1, 111.0): (
        [111.0, 101.0, 91.0, 81.0, 71.0, 61.0],
        [111.0, 121.0, 131.0, 141.0, 151.0, 161.0],
    ),
    (1, 230.1): (
        [230.1, 220.1, 210.1, 200.1, 190.1, 180.1],
        [230.1, 240.1, 250.1, 260.1, 270.1, 280.1],
    ),
    (2, 254.5): (
        [254.5, 234.5, 214.6, 194.6, 174.7, 154.7],
        [254.5, 274.5, 294.4, 314.4, 334.3, 354.3],
    ),
    (2, 305.1): (
        [305.1, 285.2, 265.2, 245.2, 225.3, 205.3],
        [305.1, 325.1, 345.1, 365.0, 385.0, 405.0],
    ),
}


GOLDEN_KAPPA = {(1, 111.0): 0.978, (1, 230.1): 0.347, (2, 254.5): 1.957, (2, 305.1): 1.597}


@pytest.mark.slow
def test_torus_split_factors_at_table_6_1_speeds():
    basis = modal_basis("seed-torus", n_modes=24).elastic()
    camp = campbell(basis, THESIS_SPEEDS, centrifugal=False)
    f = camp.frequencies_hz
    f0 = f[0]
    print("\npair (thesis)  n  branch    ours at Ω = 0, 20π, ..., 100π (Hz)      thesis")
    factors = {}
    for (n, f_thesis), (lo, hi) in THESIS.items():
        # our pair: the two branches of wave number n starting nearest the thesis's frequency
        cands = [b for b in range(f.shape[1]) if camp.n[b] == n]
        cands.sort(key=lambda b: abs(f0[b] - f_thesis))
        pair = sorted(cands[:2], key=lambda b: f[-1, b])
        split = f[:, pair[1]] - f[:, pair[0]]
        # effective split factor: split = 2 κ Ω/2π; the thesis's model gives exactly κ = n
        kappa = split[1:] / (2 * THESIS_SPEEDS[1:] / (2 * np.pi))
        factors[(n, f_thesis)] = kappa
        for b, ref in zip(pair, (lo, hi), strict=True):
            print(
                f"{f_thesis:7.1f}       {n}  {camp.direction[b]:<9} "
                + " ".join(f"{x:6.1f}" for x in f[:, b])
                + "   "
                + " ".join(f"{x:6.1f}" for x in ref)
            )
        print(f"{'':23}effective split factor κ = {np.round(kappa, 3)} (thesis: {n})")
        # each pair is degenerate at rest and splits, forward branch up
        assert abs(f0[pair[0]] - f0[pair[1]]) < 1e-6 * f0[pair[0]]
        assert np.all(np.diff(split) > 0)
        assert camp.direction[pair[1]] == "forward" and camp.direction[pair[0]] == "backward"
        # Coriolis coupling makes the split smaller than the thesis's pure ±nΩ
        assert np.all(kappa < n) and np.all(kappa > 0.1 * n)
        # golden (this mesh): axial n = 1, 2 pairs split almost as nΩ; the radial ones much less
        assert_allclose(kappa.mean(), GOLDEN_KAPPA[(n, f_thesis)], rtol=0.02)
    assert camp.critical_speed is None  # stable up to 100π rad/s
