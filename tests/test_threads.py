"""Element loops over threads (tyremodal.solver.threads): order, errors, and chunked = one-pass
results."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, load_preset
from tyremodal.solver.fe import elasticity
from tyremodal.solver.threads import map_chunks


def test_map_chunks_keeps_order_and_raises():
    assert map_chunks(lambda c: 2 * c, list(range(25))) == [2 * c for c in range(25)]

    def bad(c):
        if c == 7:
            raise ArithmeticError("chunk 7")
        return c

    with pytest.raises(ArithmeticError, match="chunk 7"):
        map_chunks(bad, list(range(25)))


def test_chunked_tangent_equals_one_pass(monkeypatch):
    model = build_model(
        load_preset("seed-torus").with_options(circumferential_elements=8, section_elements=8)
    )
    rng = np.random.default_rng(1)
    u = 1e-3 * rng.standard_normal((model.mesh.nnodes, 3))
    chunked = elasticity.internal_force_and_tangent(model.quad, model.material, u)
    monkeypatch.setattr(elasticity, "CHUNK", 10**9)  # all elements at once, one thread
    whole = elasticity.internal_force_and_tangent(model.quad, model.material, u)
    # cross-method: the same element integrals, chunked over threads or in one pass
    for a, b in zip(chunked, whole, strict=True):
        assert_allclose(a, b, rtol=1e-13, atol=1e-13 * np.abs(b).max())
