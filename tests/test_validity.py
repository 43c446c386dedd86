"""Results the model cannot stand behind are errors (issue 10): low-pressure inflation, the
validity limits of a loaded equilibrium, unstable rolling speeds, and finite JSON."""

from __future__ import annotations

import numpy as np
import pytest
from explorer_helpers import run_cli
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, load_preset, solve_inflation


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


# --------------------------------------------------------------------------- unstable speeds


@pytest.fixture(scope="module")
def loaded20():
    from tyremodal.solver.pipeline import modal_basis

    return modal_basis("tyre-ring", n_modes=20, load=3000.0).elastic()


def test_unstable_speed_is_refused_by_simulate_and_frf(loaded20):
    """Without the centrifugal prestress (the thesis's model) the loaded tyre-ring diverges far
    below 600 rad/s: simulate and frf refuse, naming the speed, the limit and the growth rate;
    with allow_unstable they run and say so. The limit brackets the change of sign of max Re λ
    (cross-method: the eigenvalues at the limit ± 0.1 %)."""
    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.rolling.frf import frf, probe, tread_node_at
    from tyremodal.solver.rolling.rotating import rotating_model
    from tyremodal.solver.rolling.stability import UnstableSpeedError, stability_report
    from tyremodal.solver.transient.stepping import simulate

    damping = Damping.modal(0.02)
    rot = rotating_model(loaded20, 600.0, damping=damping, centrifugal=False)
    with pytest.raises(UnstableSpeedError) as err:
        simulate(rot, duration=0.05)
    rep = err.value.report
    assert not rep.stable and rep.growth_rate > 0 and 0 < rep.first_unstable_speed < 600
    msg = str(err.value)
    assert "600 rad/s" in msg and f"{rep.first_unstable_speed:.4g} rad/s" in msg
    assert f"{rep.growth_rate:.4g} 1/s" in msg
    node = tread_node_at(loaded20, -np.pi / 2)
    p = probe(loaded20, node, "radial")
    road = rotating_model(
        loaded20,
        600.0,
        damping=damping,
        extra_stiffness=loaded20.road_stiffness(),
        centrifugal=False,
    )
    with pytest.raises(UnstableSpeedError):
        frf(road, [10.0], outputs=p, inputs=p)
    res = simulate(rot, duration=0.01, allow_unstable=True)
    s = res.summary()
    assert s["unstable"] is True and s["growth_rate_1_s"] > 0 and s["centrifugal"] is False
    assert frf(road, [10.0], outputs=p, inputs=p, allow_unstable=True).stability.stable is False
    # the limit: stable just below, unstable just above (the transient's own linear system)
    lin = next(v for k, v in rot._cache.items() if k[0] == "transient-linear")
    first = stability_report(lin).first_unstable_speed
    for factor, stable in ((0.999, True), (1.001, False)):
        m = rotating_model(
            loaded20,
            factor * first,
            damping=damping,
            extra_stiffness=lin.extra_stiffness,
            centrifugal=False,
        )
        assert stability_report(m).stable is stable


def test_unstable_cli_refuses_and_allow_unstable_reports():
    """The issue's command: tyre-ring at 3000 N, 600 rad/s. With the centrifugal prestress
    (default) it is stable (measured limit 1389 rad/s with 60 modes, 719 with 20); the thesis's
    model (--no-centrifugal) is unstable there (from 275 / 213 rad/s) and is refused: exit 2,
    one line naming the speed limit, no traceback, nothing on stdout."""
    import json

    args = ("simulate", "tyre-ring", "--load", "3000", "--modes", "20", "--speed", "600")
    args += ("--duration", "0.05", "--json")
    ok = run_cli(*args)
    assert ok.returncode == 0, ok.stderr
    out = json.loads(ok.stdout)
    assert out["unstable"] is False and out["centrifugal"] is True
    assert out["growth_rate_1_s"] < 0 and out["first_unstable_speed_rad_s"] is None
    bad = run_cli(*args, "--no-centrifugal")
    assert bad.returncode == 2 and bad.stdout == "" and "Traceback" not in bad.stderr
    line = bad.stderr.strip().splitlines()[-1]
    assert "speed 600 rad/s is unstable" in line and "unstable from" in line and "1/s" in line
    forced = run_cli(*args, "--no-centrifugal", "--allow-unstable")
    assert forced.returncode == 0, forced.stderr
    out = json.loads(forced.stdout)
    assert out["unstable"] is True and out["growth_rate_1_s"] > 0
    assert 0 < out["first_unstable_speed_rad_s"] < 600 and out["first_unstable_speed_rad_s"] == (
        pytest.approx(float(line.split("unstable from ")[1].split(" rad/s")[0]), rel=1e-3)
    )
    frf = run_cli(
        "frf", "tyre-ring", "--load", "3000", "--modes", "20", "--speed", "600",
        "--no-centrifugal", "--drive", "-90", "--response", "-90",
        "--fmin", "10", "--fmax", "20", "--df", "5", "--json",
    )  # fmt: skip
    assert frf.returncode == 2 and "speed 600 rad/s is unstable" in frf.stderr
    camp = run_cli(
        "campbell", "tyre-ring", "--load", "3000", "--modes", "20", "--no-centrifugal",
        "--damping", "0.02", "--speeds", "0:600:7", "--json",
    )  # fmt: skip
    assert camp.returncode == 0, camp.stderr
    out = json.loads(camp.stdout)  # campbell sweeps on, and names the first unstable speed
    assert out["centrifugal"] is False and out["first_unstable_speed_rad_s"] in (300.0, 400.0)
    assert out["first_unstable_speed_kmh"] == pytest.approx(
        out["first_unstable_speed_rad_s"] * 3.6 * out["rolling_radius_m"], rel=1e-12
    )


# --------------------------------------------------------------------------- centrifugal default


def test_free_seed_ring_is_stable_with_the_centrifugal_default():
    """The free seed-ring (ζ = 0.02) without the prestress diverges at about 45 km/h (rotating
    damping above the speed where the n = 2 backward wave stands still; measured 42 km/h on a
    1 km/h grid); with it (the default) it is stable across 0–150 km/h."""
    import json

    args = ("campbell", "seed-ring", "--modes", "20", "--damping", "0.02", "--kmh")
    args += ("--speeds", "0:150:151", "--json")
    on = json.loads(run_cli(*args).stdout)
    assert on["centrifugal"] is True and on["first_unstable_speed_kmh"] is None
    assert all(all(b["stable"]) for b in on["branches"])
    off = run_cli(*args, "--no-centrifugal")
    assert off.returncode == 0, off.stderr
    off = json.loads(off.stdout)
    assert off["centrifugal"] is False
    assert 38 <= off["first_unstable_speed_kmh"] <= 50


# --------------------------------------------------------------------------- one speed, one Ω


def test_kmh_is_the_same_omega_for_campbell_frf_and_simulate():
    """Analytic: Ω = v / 3.6 / (R − δ/3) at 60 km/h on the loaded tyre-ring, for all three."""
    import json

    from tyremodal.solver.pipeline import modal_basis

    basis = modal_basis("tyre-ring", n_modes=20, load=3000.0)
    r = float(np.mean(np.hypot(*basis.coords[basis.tread_nodes].T)))
    omega = 60.0 / 3.6 / (r - basis.deflection / 3.0)
    common = ("tyre-ring", "--load", "3000", "--modes", "20", "--kmh")
    camp = json.loads(run_cli("campbell", *common, "--speeds", "60", "--json").stdout)
    frf = run_cli(
        "frf", *common, "--speed", "60", "--drive", "-90", "--response", "-90",
        "--fmin", "10", "--fmax", "20", "--df", "5", "--json",
    )  # fmt: skip
    frf = json.loads(frf.stdout)
    sim = run_cli("simulate", *common, "--speed", "60", "--duration", "0.01", "--json")
    sim = json.loads(sim.stdout)
    assert_allclose(camp["speeds_rad_s"], [omega], rtol=1e-12)
    assert_allclose([frf["speed_rad_s"], sim["speed_rad_s"]], omega, rtol=1e-12)
    assert_allclose([camp["speeds_kmh"][0], frf["speed_kmh"], sim["speed_kmh"]], 60.0, rtol=1e-12)
    assert camp["rolling_radius_m"] == pytest.approx(r - basis.deflection / 3.0, rel=1e-12)


# --------------------------------------------------------------------------- finite JSON


def test_non_finite_results_are_errors_not_json():
    from tyremodal.explorer.cli.json_output import NonFiniteResultError, check_finite, print_json

    with pytest.raises(NonFiniteResultError, match=r"branches\[1\]\.f\[2\]"):
        check_finite({"a": 1.0, "branches": [{"f": [1.0]}, {"f": [1.0, 2.0, float("nan")]}]})
    with pytest.raises(NonFiniteResultError, match="rms_hub_force_n"):
        print_json({"rms_hub_force_n": float("inf")})
    run = run_cli("simulate", "tyre-ring", "--load", "3000", "--modes", "20", "--speed", "30",
               "--dt", "1e308", "--json")  # fmt: skip
    assert run.returncode == 2 and run.stdout == "" and "Traceback" not in run.stderr
    # refused by the CLI's range check (or, past it, by the solver's overflow check): either way
    # one line naming dt, and no non-finite number reaches stdout
    assert "dt" in run.stderr and "1e+308" in run.stderr and "RuntimeWarning" not in run.stderr


# --------------------------------------------------------------------------- validity limits


@pytest.fixture(scope="module")
def tyre_ring():
    return build_model(load_preset("tyre-ring"))


def test_deflection_limit_of_the_loaded_state(tyre_ring):
    """Load control that heads beyond the section height stops (1e5 N reached δ = 0.19 m on a
    0.3 m ring before); deflection control beyond 0.4 × H is refused before solving; a state
    beyond the limit at a moderate overshoot is refused after it (H = R/2 = 0.15 m: 0.06 m)."""
    from tyremodal.solver.static.equilibrium import ValidityError, solve_loaded
    from tyremodal.solver.static.validity import ValidityLimits, deflection_limit, section_height

    assert section_height(tyre_ring) == pytest.approx(0.15, rel=1e-12)  # analytic: R / 2
    assert deflection_limit(tyre_ring) == pytest.approx(0.06, rel=1e-12)
    for load in (1e5, 1e6):
        with pytest.raises(ValidityError, match="section height"):
            solve_loaded(tyre_ring, load=load)
    with pytest.raises(ValueError, match=r"out of range \[0, 0\.06\]"):
        solve_loaded(tyre_ring, deflection=0.07)
    # 40 kN: δ = 0.095 m (measured) is past 0.4 H but short of H: refused after the solve,
    # the message names the deflection limit (and the patch, 0.42 m > 0.2 × 2πR = 0.38 m)
    with pytest.raises(ValidityError, match=r"deflection 0\.09\d* m exceeds 0\.4 × the section"):
        solve_loaded(tyre_ring, load=4e4)
    # the same state is valid under looser limits: the refusal is the limit, not the solve
    loose = ValidityLimits(deflection_fraction=0.9, patch_fraction=0.5)
    state = solve_loaded(tyre_ring, load=4e4, limits=loose)
    assert 0.06 < state.contact.deflection < 0.15


def test_contact_patch_limit(tyre_ring):
    """The patch limit alone (deflection limit lifted): 40 kN gives a 0.42 m patch, more than
    0.2 × 2πR (R the tread radius, 0.302 m: 0.380 m)."""
    from tyremodal.solver.static.equilibrium import ValidityError, solve_loaded
    from tyremodal.solver.static.validity import ValidityLimits

    only_patch = ValidityLimits(deflection_fraction=0.99)
    with pytest.raises(ValidityError, match="contact length") as err:
        solve_loaded(tyre_ring, load=4e4, limits=only_patch)
    assert "exceeds 0.99" not in str(err.value)  # the deflection limit holds


def test_strain_limit_and_valid_states_pass(tyre_ring):
    """Analytic: inflating the tyre-ring, hoop strain ≈ p b a / EA = 0.7 % at the preset's 2e5 Pa
    (measured 0.70 % max principal); at 2 MPa it is 7 %, beyond the 5 % of the small-strain
    material, and refused. A normal load (3000 N) is valid on every count."""
    from tyremodal.solver.static.equilibrium import ValidityError, solve_loaded
    from tyremodal.solver.static.validity import max_principal_strain, validity_report

    p = load_preset("tyre-ring")
    state = solve_inflation(tyre_ring)
    hoop = p.pressure * p.width * p.radius / p.axial_stiffness
    assert max_principal_strain(tyre_ring, state.displacement) == pytest.approx(hoop, rel=0.05)
    with pytest.raises(ValidityError, match=r"Green–Lagrange strain 0\.0[67]"):
        solve_inflation(tyre_ring, pressure=2e6)
    rep = validity_report(tyre_ring, solve_loaded(tyre_ring, load=3000.0))
    assert rep.valid and rep.deflection < 0.25 * rep.deflection_limit


def test_static_cli_refuses_invalid_states():
    for args in (("--load", "1e6"), ("--load", "1e5"), ("--deflection", "0.1")):
        run = run_cli("static", "tyre-ring", *args, "--json")
        assert run.returncode == 2 and run.stdout == "" and "Traceback" not in run.stderr
        assert "section height" in run.stderr.strip().splitlines()[-1]
    run = run_cli("modes", "tyre-ring", "--pressure", "2e6", "--no-cache")
    assert run.returncode == 2 and "strain" in run.stderr and "Traceback" not in run.stderr
