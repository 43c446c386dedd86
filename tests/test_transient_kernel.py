"""The transient's fast path: the compiled step loop against the numpy loop, the operators built
once per model, the lazily built modal history."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.damping import Damping
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.transient.excitation import PointForce, half_sine_impulse
from tyremodal.solver.transient.road_profiles import iso8608, parse_road
from tyremodal.solver.transient.stepping import JIT_MIN_STEPS, simulate, transient_operators

FIELDS = ("modal", "modal_velocity", "displacement", "contact_force", "hub_force", "patch_length")


@pytest.fixture(scope="module")
def rot():
    basis = modal_basis("tyre-ring", n_modes=60, load=3000.0).elastic()
    return rotating_model(basis, 30.0, damping=Damping.modal(0.02))


def _run(rot, road, **kw):
    return simulate(rot, duration=0.05, road=road, output_nodes=[5, 40], **kw)


def _same(a, b, tol=1e-12):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(float(np.abs(y).max()), 1e-300)
        # cross-method: the same algorithm compiled and in numpy; measured ≤ 6e-15
        assert_allclose(x, y, rtol=0, atol=tol * scale, err_msg=name)


@pytest.mark.parametrize(
    "road", ["sine:amp=0.004,wavelength=0.15", "iso8608:class=D,seed=2"], ids=["sine", "iso"]
)
def test_compiled_loop_equals_numpy_loop(rot, road, monkeypatch):
    pytest.importorskip("numba")
    road = parse_road(road)
    imp = half_sine_impulse(200.0, 5e-4)
    forces = [PointForce(beta=0.3, direction="radial", signal=imp)]
    x0 = 1e-5 * np.random.default_rng(1).standard_normal(rot.nmodes)
    monkeypatch.setenv("TYREMODAL_NUMBA", "1")
    fast = _run(rot, road, forces=forces, initial_modal=x0)
    monkeypatch.setenv("TYREMODAL_NUMBA", "0")
    slow = _run(rot, road, forces=forces, initial_modal=x0)
    assert fast.info["kernel"] == "numba" and slow.info["kernel"] == "numpy"
    # the run exercises the per-step contact: static-patch nodes leave it and others join
    ops = transient_operators(rot, candidates=_cand(rot, slow), dt=slow.dt)
    f = slow.contact_force
    assert np.any(f[ops.static_on] == 0.0) and np.any(f[~ops.static_on] > 0.0)
    _same(fast, slow)


def _cand(rot, res):
    return np.searchsorted(rot.basis.road.nodes, res.contact_nodes)


def test_without_numba_the_numpy_loop_runs(rot, monkeypatch):
    road = iso8608("C", seed=3)
    monkeypatch.setenv("TYREMODAL_NUMBA", "1")
    ref = _run(rot, road)
    monkeypatch.setitem(sys.modules, "tyremodal.solver.transient.kernel", None)  # import fails
    res = _run(rot, road)
    assert res.info["kernel"] == "numpy"
    _same(res, ref)


def test_operators_are_built_once_per_model_and_step(rot):
    road = iso8608("C", seed=1)
    a = _run(rot, road)
    cand = _cand(rot, a)
    ops = transient_operators(rot, candidates=cand, dt=a.dt)
    assert transient_operators(rot, candidates=cand, dt=a.dt) is ops
    _run(rot, road)
    assert transient_operators(rot, candidates=cand, dt=a.dt) is ops
    other = transient_operators(rot, candidates=cand, dt=a.dt / 2)
    assert other is not ops
    # analytic: e^{λΔt} at half the step is the square root of the one at the full step
    assert_allclose(other.E**2, ops.E, rtol=1e-12)
    # a new model (another speed) has its own operators
    rot2 = rotating_model(rot.basis, 20.0, damping=Damping.modal(0.02))
    assert transient_operators(rot2, candidates=cand, dt=a.dt) is not ops


def test_modal_history_is_built_on_first_access(rot):
    res = _run(rot, parse_road("sine:amp=0.002,wavelength=0.2"))
    assert not res.history.built  # nothing built by the run itself
    ops = transient_operators(rot, candidates=_cand(rot, res), dt=res.dt)
    eta = res.modal
    assert res.history.built and res.modal is eta  # built once
    # cross-method: the displacement (projected in the loop) from η built lazily
    b = rot.basis
    row = b.dim * res.output_nodes[0] + 1
    u = res.displacement[0, 1]
    assert_allclose(u, b.shapes[row] @ eta, rtol=0, atol=1e-12 * np.abs(u).max())
    # and the summary does not need η
    assert res.summary()["modes"] == rot.nmodes == ops.V1.shape[0]


def test_loop_choice(rot, monkeypatch):
    """``auto`` loads numba only for runs long enough to pay for it (or once it is loaded)."""
    pytest.importorskip("numba")
    import tyremodal.solver.transient.kernel  # noqa: F401  (numba loaded)

    monkeypatch.delenv("TYREMODAL_NUMBA", raising=False)
    kw = dict(contact=False, initial_modal=np.full(rot.nmodes, 1e-6))
    assert simulate(rot, duration=0.01, **kw).info["kernel"] == "numba"
    monkeypatch.delitem(sys.modules, "numba")  # as in a fresh process
    assert simulate(rot, duration=0.01, **kw).info["kernel"] == "numpy"
    dt = 1e-3  # JIT_MIN_STEPS steps, quickly
    long = simulate(rot, duration=JIT_MIN_STEPS * dt, dt=dt, save_every=100, **kw)
    assert long.info["kernel"] == "numba" and long.steps == JIT_MIN_STEPS
    monkeypatch.setenv("TYREMODAL_NUMBA", "fast")
    with pytest.raises(ValueError, match="TYREMODAL_NUMBA = 'fast' must be 0, 1 or auto"):
        simulate(rot, duration=0.01, **kw)


def test_simulate_runs_with_blas_at_one_thread(rot):
    """Every product of a run is small or skinny: BLAS threads only wait on a busy core."""
    from threadpoolctl import threadpool_info

    seen = []
    res = simulate(
        rot,
        duration=0.02,
        road=iso8608("C", seed=1),
        # BLAS pools only: with numba loaded threadpoolctl also lists its threading layer
        progress=lambda f: seen.extend(
            p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"
        ),
    )
    assert res.steps == 200 and seen and set(seen) == {1}
