"""Results the model cannot stand behind are errors (issue 10): low-pressure inflation, the
validity limits of a loaded equilibrium, unstable rolling speeds, and finite JSON."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from solver import build_model, load_preset, solve_inflation


@pytest.mark.parametrize("name", ["seed-ring", "tyre-ring"])
def test_inflation_converges_at_low_pressure(name):
    """Inflation at 0.5 Pa .. 5 kPa converges to the solver's tolerance, and the response is
    linear in p there. Before the strain
    was evaluated as (H + Hᵀ + HᵀH)/2, (FᵀF − I)/2 left a round-off floor ε/|E| in the
    relative residual and Newton stalled below ~5 kPa."""
    model = build_model(load_preset(name).with_options(circumferential_elements=48))
    per_pa = []
    for p in (0.5, 10.0, 300.0, 1000.0, 3000.0, 5000.0):
        state = solve_inflation(model, pressure=p)
        assert state.converged and state.residual_history[-1] < 1e-10
        per_pa.append(state.max_displacement() / p)
    per_pa = np.array(per_pa) / per_pa[0] - 1.0
    # cross-method: the small-strain limit u ∝ p to 1e-6 at 10 Pa (measured 1e-7 / 2e-7) ...
    assert abs(per_pa[1]) < 1e-6
    # ... and the departure from it is the smooth geometric stiffening, linear in p (measured
    # -8.6e-9 / Pa seed-ring, -1.7e-8 / Pa tyre-ring at 0.3, 1 and 3 kPa, equal to 1 %): no
    # round-off noise left in the converged states
    slope = per_pa[2:5] / np.array([300.0, 1000.0, 3000.0])
    assert_allclose(slope, slope[-1], rtol=0.01)
