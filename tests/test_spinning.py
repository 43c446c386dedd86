"""The consistent spinning state (tyremodal.solver.rolling.spinning) and the certified prestress
model ("auto").

The default prestress model is "linear" (unchecked, no range computed); "auto" is asked for
explicitly here."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from explorer_helpers import run_cli
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset, solve_inflation
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.rolling.campbell import campbell
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.rolling.speed import omega_from_kmh
from tyremodal.solver.rolling.spinning import (
    LINEAR_TOLERANCE,
    certify_linear,
    frequency_error,
    solve_spinning,
    with_certified_range,
)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _hoop_tension(model, state, radius):
    """T = ∫ S_θθ dV / (2π a) (N): the ring's mean hoop force from the 2nd P-K stress."""
    q = model.quad
    x = q.X
    r = np.hypot(x[..., 0], x[..., 1])
    tx, ty = -x[..., 1] / r, x[..., 0] / r
    s = state.stress
    s_tt = tx**2 * s[..., 0] + ty**2 * s[..., 1] + 2 * tx * ty * s[..., 2]
    return float((s_tt * q.weight * model.material.thickness).sum() / (2 * np.pi * radius))


def _consistent(model, inflated, speed, nmodes):
    """The consistent model at one speed: modes re-solved about the spinning state."""
    st = solve_spinning(model, speed=speed, inflated=inflated)
    return rotating_model(compute_modes(model, st, n_modes=nmodes).elastic(), speed)


def _errors(basis, model, inflated, speeds):
    _, err, _ = certify_linear(basis, model, inflated, speeds, tolerance=np.inf)
    return err


@pytest.fixture(scope="module")
def seed_ring():
    p = load_preset("seed-ring")
    m = build_model(p)
    inf = solve_inflation(m)
    return p, m, inf, compute_modes(m, inf, n_modes=30).elastic()


@pytest.fixture(scope="module")
def tyre_ring():
    p = load_preset("tyre-ring")
    m = build_model(p)
    inf = solve_inflation(m)
    basis = compute_modes(m, inf, n_modes=40)
    return p, m, inf, with_certified_range(basis, m, inf, top_speed=300.0)


def test_spinning_ring_carries_the_thin_ring_hoop_tension(seed_ring):
    p, m, inf, _ = seed_ring
    for speed in (2.5, 10.0):
        st = solve_spinning(m, speed=speed, inflated=inf)
        tension = _hoop_tension(m, st, p.radius)
        # analytic: T = ρAΩ²a² (thin ring); measured -2.08e-5 (continuum section vs thin ring)
        assert_allclose(tension, p.mass_per_length * speed**2 * p.radius**2, rtol=1e-4)
    # analytic (St Venant–Kirchhoff thin ring, nominal hoop force EA λ(λ²−1)/2 balancing the
    # centrifugal load on the *displaced* radius aλ, ρAΩ²a²λ): λ² = 1 + 2ρAΩ²a²/EA. Both the
    # −Ω²W̃u load and the nonlinear strain are in it: measured −1.0e-4 (leaving out −Ω²W̃u: −0.36 %)
    speed = 100.0
    st = solve_spinning(m, speed=speed, inflated=inf)
    c = m.coords[m.centre_nodes]
    w = np.mean(np.einsum("ij,ij->i", st.displacement[m.centre_nodes], c) / np.hypot(*c.T))
    a = p.radius
    lam = np.sqrt(1 + 2 * p.mass_per_length * speed**2 * a**2 / p.axial_stiffness)
    assert_allclose(w, a * (lam - 1), rtol=1e-3)
    assert st.speed == speed and st.iterations <= 8


def test_consistent_model_converges_to_the_linear_one_as_speed_falls(seed_ring):
    _, m, inf, basis = seed_ring
    errors = _errors(basis, m, inf, [5.0, 10.0, 20.0])
    # analytic order: the linear model is the consistent one's first-order expansion in Ω² of
    # the stress (not of the material stiffness's dependence on u), so they part as Ω²
    # (measured ratios 0.245, 0.244 per halving of Ω; 2.8e-6 at 5 rad/s)
    assert_allclose(errors[:-1] / errors[1:], 0.25, rtol=0.05)
    assert errors[0] < 2e-5
    # and at Ω = 0 the spinning state is the inflated one
    st = solve_spinning(m, speed=0.0, inflated=inf)
    assert np.abs(st.displacement - inf.displacement).max() == 0.0


def test_auto_stays_within_half_a_percent_of_the_consistent_state_over_a_sweep(tyre_ring):
    _, m, inf, basis = tyre_ring
    el = basis.elastic()
    lo, hi = basis.rotating.spin_range
    # measured: 0 … 143.4 rad/s (156 km/h) for tyre-ring, 40 modes
    assert lo == 0.0 and 100.0 < hi < 300.0
    speeds = np.linspace(0.0, hi, 7)
    camp = campbell(el, speeds, prestress="auto")
    assert set(camp.prestress) == {"linear"}
    worst = 0.0
    for i, om in enumerate(speeds):
        ref = _consistent(m, inf, om, basis.nmodes).modes().frequencies_hz
        worst = max(worst, frequency_error(ref, camp.frequencies_hz[i], count=ref.size // 2))
    # cross-method: re-solved modes about the spinning state at every speed of the sweep
    assert worst <= 1.02 * LINEAR_TOLERANCE
    # and past the range the linear model is more than 0.5 % off (so the range is not timid)
    assert _errors(el, m, inf, [1.15 * hi])[0] > LINEAR_TOLERANCE


def test_a_basis_about_the_spinning_state_is_valid_around_its_speed(tyre_ring):
    _, m, inf, _ = tyre_ring
    st = solve_spinning(m, speed=200.0, inflated=inf)
    spun = compute_modes(m, st, n_modes=40)
    spun = with_certified_range(spun, m, st, top_speed=300.0)
    lo, hi = spun.rotating.spin_range
    assert spun.rotating.state_speed == 200.0 and lo < 200.0 < hi
    # measured 189 … 216 rad/s (checks every 37.5 rad/s, then bisection to the 0.5 % point)
    for om in (lo, 0.5 * (lo + hi), hi):
        ref = _consistent(m, inf, om, 40).modes().frequencies_hz
        f = rotating_model(spun.elastic(), om).modes().frequencies_hz
        assert frequency_error(ref, f, count=ref.size // 2) <= 1.02 * LINEAR_TOLERANCE


def test_auto_refuses_outside_the_certified_range(tyre_ring):
    basis = tyre_ring[3].elastic()
    hi = basis.rotating.spin_range[1]
    with pytest.raises(ValueError, match="outside the spinning model's range"):
        rotating_model(basis, 1.01 * hi, prestress="auto")
    with pytest.raises(ValueError, match="outside the spinning model's range"):
        campbell(basis, [0.0, 0.5 * hi, 1.01 * hi], prestress="auto")  # before the sweep
    # the default (linear, unchecked) and the explicit models still answer there
    assert rotating_model(basis, 1.01 * hi).prestress == "linear"
    assert rotating_model(basis, 1.01 * hi, prestress="linear").prestress == "linear"
    assert rotating_model(basis, 1.01 * hi, centrifugal=False).prestress == "none"


def test_pipeline_basis_carries_its_range_through_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    # the default measures no range: the linear model, and "auto" refuses to guess one
    plain = modal_basis("tyre-ring", n_modes=12)
    assert plain.rotating.spin_range is None and "spinning_seconds" not in plain.info
    assert rotating_model(plain.elastic(), 100.0).prestress == "linear"
    with pytest.raises(ValueError, match="was not measured"):
        rotating_model(plain.elastic(), 100.0, prestress="auto")
    a = modal_basis("tyre-ring", n_modes=12, spin_checks=8)
    b = modal_basis("tyre-ring", n_modes=12, spin_checks=8)
    assert b.info["cache_hit"] and not a.info["cache_hit"] and "spinning_seconds" in a.info
    assert (
        b.rotating.spin_range == a.rotating.spin_range
        and b.rotating.state_speed == a.rotating.state_speed == 0.0
    )
    # the range is measured on the cached plain basis, not on a second eigen-solve
    assert a.rotating.spin_range[1] > 100.0
    assert_allclose(a.omega, plain.omega, rtol=0, atol=0)  # the same arrays
    # a loaded basis has no range: the linear model, said so
    loaded = modal_basis("tyre-ring", n_modes=12, load=3000.0, spin_checks=8)
    assert loaded.rotating.spin_range is None
    assert rotating_model(loaded.elastic(), 200.0, prestress="auto").prestress == "linear"


def test_cli_says_which_model_and_refuses_outside_its_range(tmp_path):
    env = dict(os.environ, TYREMODAL_CACHE=str(tmp_path), PYTHONPATH=ROOT)
    cmd = ["campbell", "tyre-ring", "--modes", "12"]
    # the linear model (no longer the default): at every speed, no range measured, nothing
    # refused
    plain = run_cli(
        *cmd, "--speeds", "0:400:3", "--json", "--prestress", "linear", cwd=ROOT, env=env
    )
    assert plain.returncode == 0, plain.stderr
    out = json.loads(plain.stdout)
    assert out["prestress_model"] == ["linear"] * 3 and out["prestress_range_rad_s"] is None
    run = run_cli(*cmd, "--speeds", "0:100:5", "--json", "--prestress", "auto", cwd=ROOT, env=env)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["prestress_model"] == ["linear"] * 5
    lo, hi = out["prestress_range_rad_s"]
    assert out["prestress_state_speed_rad_s"] == 0.0 and lo == 0.0 and hi > 100.0
    bad = run_cli(*cmd, "--speeds", "0:400:3", "--prestress", "auto", cwd=ROOT, env=env)
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr and "--speeds" in bad.stderr.splitlines()[-1]


def test_loaded_solver_at_speed_is_the_same_spinning_state(tyre_ring):
    from tyremodal.solver.static.equilibrium import solve_loaded

    _, m, inf, _ = tyre_ring
    a = solve_loaded(m, deflection=0.0, speed=150.0, contact=False)
    b = solve_spinning(m, speed=150.0, inflated=inf)
    # cross-method: the road-contact Newton with its centrifugal terms and the spinning Newton
    # (measured 1e-16 of the 3.4 mm growth)
    assert_allclose(
        a.displacement, b.displacement, rtol=0, atol=1e-9 * np.abs(b.displacement).max()
    )


@pytest.mark.slow
def test_seed_torus_at_100pi_matches_the_calculix_spinning_state():
    """Peer code: issue 18's CalculiX model of the seed-torus (C3D20, same clamp; *STATIC,
    NLGEOM under *DLOAD CENTRIF, then *FREQUENCY, PERTURBATION and a full-order solve with
    Coriolis): the tread grows 5.6 mm at Ω = 100π rad/s and the backward n = 2 wave is at
    163.7 Hz, where the linear Ω²K_σ model gives 176.0 Hz. (The numbers are the report's; ccx
    was not re-run here.)"""
    m = build_model(load_preset("seed-torus"))
    inf = solve_inflation(m)
    speed = 100 * np.pi
    st = solve_spinning(m, speed=speed, inflated=inf)
    x = m.coords[m.tread_nodes, :2]
    grown = x + st.displacement[m.tread_nodes, :2]
    growth = np.mean(np.hypot(*grown.T) - np.hypot(*x.T))
    # peer code: 5.6 mm (rounded to 0.1 mm); measured 5.58 mm
    assert_allclose(growth, 5.6e-3, atol=0.06e-3)
    cons = rotating_model(compute_modes(m, st, n_modes=40).elastic(), speed).modes()
    lin = rotating_model(compute_modes(m, inf, n_modes=40).elastic(), speed, prestress="linear")
    lin = lin.modes()

    def backward_n2(cm):
        k = [i for i in range(cm.n.size) if cm.n[i] == 2 and cm.direction[i] == "backward"]
        return cm.frequencies_hz[k[0]]

    # peer code: 163.7 Hz (CalculiX, nonlinear spinning state); measured 163.8 Hz
    assert_allclose(backward_n2(cons), 163.7, rtol=0.01)
    # golden (the report's "ours"): 176.0 Hz from the linear model; measured 176.0 Hz
    assert_allclose(backward_n2(lin), 176.0, rtol=0.005)


# --------------------------------------------------------------------------- consistent default


def _resolved(preset, speed, nmodes, load=None) -> np.ndarray:
    """Frequencies (Hz) of the consistent model at ``speed``: modes re-solved about the
    spinning state there (loaded: solve_loaded(speed=), with that state's road springs)."""
    from tyremodal.solver.pipeline import modal_basis

    ref = modal_basis(preset, n_modes=nmodes, load=load, centrifugal_speed=float(speed)).elastic()
    rot = rotating_model(ref, speed, extra_stiffness=ref.road_stiffness(), prestress="linear")
    f = rot.modes().frequencies_hz
    return f[f > 0.01]


def _sweep_error(preset, camp, nmodes, load=None) -> np.ndarray:
    out = []
    for i, om in enumerate(camp.speeds):
        ref = _resolved(preset, om, nmodes, load)
        f = camp.frequencies_hz[i]
        out.append(frequency_error(ref, f[f > 0.01], count=ref.size // 2))
    return np.array(out)


@pytest.mark.parametrize(
    ("preset", "top", "spread"),
    [("tyre-ring", 330.0, 4.0), ("seed-ring", 150.0, 1.5)],  # about 360 and 160 km/h
)
def test_consistent_default_stays_within_half_a_percent_over_a_campbell_sweep(
    preset, top, spread, tmp_path, monkeypatch
):
    from tyremodal.solver.pipeline import spinning_states

    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    states = spinning_states(preset, top_speed=top, n_modes=40)
    # measured with 60 modes: tyre-ring 0, 110, 175, 259, 311, 364 rad/s; the free seed-ring
    # needs a state every 5…10 rad/s above 100 rad/s (its backward n = 2 wave nears standstill,
    # a few Hz, where 0.5 % of the 1 Hz floor is 5 mHz)
    assert states.speeds[0] == 0.0 and states.top_speed >= top and states.speeds.size >= 3
    assert np.all(states.bounds <= LINEAR_TOLERANCE) and np.all(states.back <= LINEAR_TOLERANCE)
    rest = modal_basis(preset, n_modes=40).elastic()
    speeds = np.linspace(0.0, top, 12)
    camp = campbell(rest, speeds, prestress="consistent", states=states)
    lin = campbell(rest, speeds, prestress="linear")
    err = _sweep_error(preset, camp, 40)
    # cross-method: modes re-solved about the consistent spinning state at every speed
    # (measured worst 0.32 % on tyre-ring, 60 modes), against the certified bound of each speed
    assert err.max() <= LINEAR_TOLERANCE
    bound = np.array([states.describe(om)["prestress_error_bound"] for om in speeds])
    assert np.all(err <= bound + 1e-4)
    # the linear model alone is off by more than that at the top (measured 6.2 % on tyre-ring)
    assert _sweep_error(preset, lin, 40)[-1] > spread * LINEAR_TOLERANCE
    # the low speeds are the linear model about the rest state, unchanged
    assert camp.prestress[0] == camp.prestress[1] == "linear"
    assert_allclose(camp.frequencies_hz[:2], lin.frequencies_hz[:2], rtol=1e-12)
    assert camp.prestress[-1].startswith("spinning state at Ω_s = ")


def test_branches_continue_across_a_state_change(tmp_path, monkeypatch):
    from tyremodal.solver.pipeline import spinning_states

    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    states = spinning_states("tyre-ring", top_speed=200.0, n_modes=40)
    s1 = states.speeds[1]
    speeds = np.linspace(0.8 * s1, 1.2 * s1, 9)  # the rest state, then the state at s1
    rest = modal_basis("tyre-ring", n_modes=40).elastic()
    camp = campbell(rest, speeds, prestress="consistent", states=states)
    change = [i for i in range(8) if camp.prestress[i] != camp.prestress[i + 1]]
    assert change == [3]  # speeds[4] = s1: served by its own state
    # every branch of the unloaded ring is a pure wave: it keeps its signed harmonic across
    # the change, and its frequency moves as on the steps around it, give or take the two
    # models' certified errors (no jump to another branch)
    assert np.array_equal(camp.harmonic[3], camp.harmonic[4])
    assert np.all(camp.purity > 0.99)
    f = camp.frequencies_hz
    step = np.abs(np.diff(f, axis=0))
    assert np.all(step[3] <= 1.5 * np.maximum(step[2], step[4]) + 2 * LINEAR_TOLERANCE * f[4])
    # and the same branches as the tracking of a sweep on the linear model (no state change)
    lin = campbell(rest, speeds, prestress="linear")
    assert np.array_equal(camp.harmonic, lin.harmonic)


def test_loaded_tyre_is_certified_and_switched_the_same_way(tmp_path, monkeypatch):
    """Item 3 of issue 18: a loaded basis (the rolling tyre at 3000 N) has its states too: the
    consistent model at each speed is the basis about solve_loaded(speed=) with its own road
    springs (the contact patch moves as the tyre grows)."""
    from tyremodal.solver.pipeline import spinning_states

    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    top = 200.0
    states = spinning_states("tyre-ring", top_speed=top, n_modes=20, load=3000.0)
    assert states.speeds.size >= 2 and states.top_speed >= top
    assert all(
        b.road is not None and b.load == pytest.approx(3000.0, rel=1e-6) for b in states.bases
    )
    rest = modal_basis("tyre-ring", n_modes=20, load=3000.0).elastic()
    speeds = np.linspace(0.0, top, 6)
    camp = campbell(rest, speeds, prestress="consistent", states=states)
    err = _sweep_error("tyre-ring", camp, 20, load=3000.0)
    # cross-method: modes re-solved about the loaded spinning state at every speed
    assert err.max() <= LINEAR_TOLERANCE
    rot = rotating_model(rest, top, prestress="consistent", states=states)
    assert rot.basis is states.basis_at(top) and rot.basis.rotating.state_speed > 0.0
    assert rot.extra_stiffness is not None
    with pytest.raises(ValueError, match="do not pass extra_stiffness"):
        rotating_model(
            rest, top, prestress="consistent", states=states, extra_stiffness=rest.road_stiffness()
        )
    with pytest.raises(ValueError, match="outside the consistent spinning model"):
        rotating_model(rest, 1.01 * states.top_speed, prestress="consistent", states=states)


def test_explorer_shows_the_consistent_state_on_the_rest_basis(tmp_path, monkeypatch):
    from tyremodal.explorer.gui.engine import Engine, prestress_text
    from tyremodal.explorer.gui.state import Check, Params, RequestSlot

    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    params = Params(n_modes=24, speed_kmh=300.0, max_speed_kmh=320.0)
    slot = RequestSlot()
    gen = slot.submit(params)
    slot.take()
    eng = Engine()
    fast = eng.fast(params, gen, Check(slot, gen))
    rot = fast.rot
    assert rot.states is not None and rot.basis is not fast.bundle.basis
    line = prestress_text(fast)
    assert line.startswith("Prestress: spinning state at Ω_s = ") and " % of the spinning" in line
    # the frequencies are the consistent model's; the shapes, carried to the rest basis for the
    # display, are the state's physical shapes (least squares: measured 1e-3 of their norm)
    assert_allclose(fast.modes.frequencies_hz, rot.modes().frequencies_hz, rtol=1e-12)
    phys = rot.basis.shapes @ rot.modes().vectors
    shown = fast.bundle.basis.shapes @ fast.modes.vectors
    rel = np.linalg.norm(shown - phys, axis=0) / np.linalg.norm(phys, axis=0)
    assert np.median(rel) < 0.05
    camp = eng.campbell(fast, Check(slot, gen), n_speeds=9)
    assert camp.prestress[0] == "linear" and camp.prestress[-1].startswith("spinning state")


def test_cli_default_names_the_state_and_its_bound_per_speed(tmp_path):
    env = dict(os.environ, TYREMODAL_CACHE=str(tmp_path), PYTHONPATH=ROOT)
    cmd = ["--modes", "40", "--json"]
    run = run_cli("campbell", "tyre-ring", "--speeds", "0:300:4", *cmd, cwd=ROOT, env=env)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    model = out["prestress_model"]
    assert model[0] == model[1] == "linear"  # 0 and 100 rad/s: the rest state's Ω²K_σ
    assert model[-1].startswith("spinning state at Ω_s = ") and model[-1].endswith(" rad/s")
    served = out["prestress_state_speeds_rad_s"]
    assert served[0] == 0.0 and 0.0 < served[-1] <= 300.0
    assert float(model[-1].split("= ")[1].split(" rad/s")[0]) == pytest.approx(served[-1])
    assert out["prestress_error_bound"][0] == 0.0
    assert all(0.0 <= b <= LINEAR_TOLERANCE for b in out["prestress_error_bound"])
    assert out["prestress_states_rad_s"][0] == 0.0 and out["n2_pair"]["tracked"]
    frf = run_cli(
        "frf", "tyre-ring", "--speed", "300", "--drive", "-90", "--response", "-90",
        "--fmin", "10", "--fmax", "100", "--df", "5", *cmd, cwd=ROOT, env=env,
    )  # fmt: skip
    assert frf.returncode == 0, frf.stderr
    f = json.loads(frf.stdout)
    assert f["prestress_model"] == model[-1]
    assert f["prestress_error_bound"] == pytest.approx(out["prestress_error_bound"][-1])


@pytest.mark.slow  # 134 s wall (the ladder and the re-solves of a 3D model)
def test_coarse_torus_consistent_sweep_stays_within_half_a_percent(tmp_path, monkeypatch):
    """The torus's ladder (what the explorer's background child computes) on a coarse
    seed-torus, 0 … 200 km/h: the Campbell sweep of the consistent default against modes
    re-solved about the spinning state at every speed; the linear Ω²K_σ model leaves 0.5 %."""
    from tyremodal.solver.pipeline import spinning_states

    monkeypatch.setenv("TYREMODAL_CACHE", str(tmp_path))
    preset = load_preset("seed-torus").with_options(
        circumferential_elements=16, section_elements=16
    )
    top = omega_from_kmh(200.0, radius_m=0.3)
    states = spinning_states(preset, top_speed=top, n_modes=24)
    assert states.speeds.size >= 3 and states.top_speed >= top
    assert np.all(states.bounds <= LINEAR_TOLERANCE) and np.all(states.back <= LINEAR_TOLERANCE)
    rest = modal_basis(preset, n_modes=24).elastic()
    speeds = np.linspace(0.0, top, 4)  # passed on 7 speeds too
    camp = campbell(rest, speeds, prestress="consistent", states=states)
    lin = campbell(rest, speeds, prestress="linear")
    err = _sweep_error(preset, camp, 24)
    lin_err = _sweep_error(preset, lin, 24)
    print("\nconsistent", np.round(100 * err, 3), "linear", np.round(100 * lin_err, 3), "%")
    # cross-method: re-solved modes at every speed of the sweep
    assert err.max() <= LINEAR_TOLERANCE
    # measured: consistent ≤ 0.20 %, linear 2.04 % at 200 km/h (0.83 % at 133 km/h)
    assert lin_err[-1] > LINEAR_TOLERANCE  # the cheap model does not hold to 200 km/h
