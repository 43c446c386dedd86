"""The seed-torus spinning at Ω = 100π rad/s against CalculiX 2.20 (issue 18).

CalculiX: ``*STATIC, NLGEOM`` under ``CENTRIF`` (follower centrifugal load on the deformed
position), then ``*FREQUENCY`` in a perturbation step, which solves the co-rotating frame's
``(K_T(u_s) − Ω² M_c) φ = ω² M φ`` (no Coriolis). Ours: the consistent spinning state
(:func:`tyremodal.solver.rolling.spinning.solve_spinning`) and the same eigenproblem with our
matrices (:func:`tyremodal.solver.interop.calculix_spin.rotating_frame_frequencies`), and the
cheap model ``K_T(u_inf) + Ω² K_σ − Ω² M_c``. Same mesh (C3D20 on our Hex27 node positions,
16 × 32 × 2), material and clamp. docs/validation/calculix-spin.md has the tables.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import centrifugal_geometric
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.calculix import ccx_available, run_ccx, torus_deck
from tyremodal.solver.interop.calculix_spin import (
    centrifugal_mass,
    rotating_frame_frequencies,
    spin_deck,
)
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.spinning import centrifugal_load, frequency_error, solve_spinning
from tyremodal.solver.static.equilibrium import solve_inflation

OMEGA = 100 * np.pi  # rad/s, the top speed
N_MODES = 20
needs_ccx = pytest.mark.skipif(ccx_available() is None, reason="CalculiX ccx is not installed")


def _model(wall: int = 2):
    return build_model(
        load_preset("seed-torus").with_options(
            circumferential_elements=16, section_elements=32, wall_elements=wall
        )
    )


def test_spin_deck_has_the_centrifugal_static_and_perturbation_steps():
    model = build_model(
        load_preset("seed-torus").with_options(circumferential_elements=8, section_elements=8)
    )
    deck, printed = spin_deck(model, speed=OMEGA, pressure=2e5, n_modes=12)
    static, freq = deck.split("*STEP, PERTURBATION")
    centrif = f"EALL, CENTRIF, {OMEGA**2:.13g}, 0., 0., 0., 0., 0., 1."
    assert "*STEP, NLGEOM" in static and centrif in static and ", P6, 200000" in static
    # the frequency step: CENTRIF kept (spin softening), p / 2 (CalculiX doubles K_p)
    assert "*FREQUENCY\n12\n*DLOAD, OP=NEW" in freq and centrif in freq
    assert ", P6, 100000" in freq and ", P6, 200000" not in freq
    plain, _ = spin_deck(model, speed=OMEGA, pressure=0.0, centrifugal_in_frequency=False)
    assert "CENTRIF" not in plain.split("*STEP, PERTURBATION")[1] and "P6" not in plain
    assert printed.size and np.all(np.diff(printed) > 0)
    with pytest.raises(ValueError, match="speed"):
        spin_deck(model, speed=0.0, pressure=0.0)


def test_centrifugal_mass_carries_the_centrifugal_load():
    model = build_model(
        load_preset("seed-torus").with_options(circumferential_elements=8, section_elements=8)
    )
    mc = centrifugal_mass(model)
    # analytic: M_c X = M X_⊥, and M_c leaves the axial components out
    assert_allclose(mc @ model.coords.ravel(), centrifugal_load(model), rtol=1e-12, atol=1e-15)
    assert mc[2::3].nnz == 0 and abs(mc - mc.T).max() <= 1e-12 * abs(mc).max()


@needs_ccx
@pytest.mark.slow
def test_spinning_torus_at_100pi_matches_calculix(tmp_path):
    model = _model()
    inflated = solve_inflation(model)
    state = solve_spinning(model, speed=OMEGA, inflated=inflated)
    ours = rotating_frame_frequencies(model, state, speed=OMEGA, n_modes=N_MODES)
    k_sigma = centrifugal_geometric(model, inflated)
    linear = rotating_frame_frequencies(
        model, inflated, speed=OMEGA, n_modes=N_MODES, extra=OMEGA**2 * k_sigma
    )
    deck, printed = spin_deck(model, speed=OMEGA, pressure=0.0, n_modes=N_MODES)
    ccx = run_ccx(deck, printed, workdir=tmp_path / "spin", timeout=1800)
    rest_deck, rest_printed = torus_deck(model, n_modes=N_MODES)
    ccx_rest = run_ccx(rest_deck, rest_printed, workdir=tmp_path / "rest", timeout=1800)
    rest = rotating_frame_frequencies(
        model, inflated, speed=0.0, n_modes=N_MODES, spin_softening=False
    )
    f_c = ccx.frequencies_hz
    print("\nccx  ", np.round(f_c, 2))
    print("ours ", np.round(100 * (ours / f_c - 1), 2), "%")
    print("lin  ", np.round(100 * (linear / f_c - 1), 2), "%")
    print("rest ", np.round(100 * (rest / ccx_rest.frequencies_hz - 1), 2), "%")
    # calibration: the C3D20/Hex27 element difference at rest, measured 0.26 %
    assert frequency_error(ccx_rest.frequencies_hz, rest) < 0.004
    # peer code (the target 1 %): consistent state, measured 0.54 %
    assert frequency_error(f_c, ours) < 0.01
    # the cheap Ω²K_σ model leaves the spun state: measured 4.3 % off (the issue: 7.6 %)
    assert frequency_error(f_c, linear) > 0.03
    # the spun states agree: radial growth 5.66 mm, inner-surface nodes within 0.8 % of it
    u_ours = state.displacement[printed]
    scale = np.abs(ccx.static_displacement).max()
    assert 5.0e-3 < scale < 6.5e-3
    assert np.abs(u_ours - ccx.static_displacement).max() < 0.015 * scale


@needs_ccx
@pytest.mark.slow
def test_calculix_perturbation_step_includes_spin_softening_only_with_centrif(tmp_path):
    """What CalculiX's frequency step includes: with CENTRIF kept, −Ω² M_c; redefined without,
    the tangent alone. Its shift of ω² is ours to the element difference."""
    model = _model(wall=1)
    state = solve_spinning(model, speed=OMEGA)
    runs = {}
    for keep in (True, False):
        deck, printed = spin_deck(
            model, speed=OMEGA, pressure=0.0, n_modes=12, centrifugal_in_frequency=keep
        )
        runs[keep] = run_ccx(deck, printed, workdir=tmp_path / str(keep)).frequencies_hz
    ours = {
        keep: rotating_frame_frequencies(model, state, speed=OMEGA, n_modes=12, spin_softening=keep)
        for keep in (True, False)
    }
    # the shift of Σf² over the lowest 12 modes (order-free: two pairs cross between the runs)
    shift_ccx = np.sum(runs[False] ** 2 - runs[True] ** 2)
    shift_ours = np.sum(ours[False] ** 2 - ours[True] ** 2)
    print(f"\nΣ f² shift of −Ω²M_c: CalculiX {shift_ccx:.1f} Hz², ours {shift_ours:.1f} Hz²")
    assert shift_ccx > 0.0  # spin softening lowers the spectrum
    # cross-method: measured 0.19 % apart
    assert shift_ccx == pytest.approx(shift_ours, rel=0.02)


@needs_ccx
@pytest.mark.slow
def test_inflated_spinning_torus_matches_calculix_with_half_the_pressure_in_its_frequency_step(
    tmp_path,
):
    """Inflation (2e5 Pa) and spin together: CalculiX 2.20's doubled pressure load stiffness
    (docs/validation/calculix-inflation.md) is undone by p / 2 in its frequency step, the
    default of ``spin_deck``; with p kept (CalculiX's usual set-up) it was 1.68 % off."""
    pressure = 2e5
    model = build_model(
        load_preset("seed-torus").with_options(
            circumferential_elements=16, section_elements=32, wall_elements=2, pressure=pressure
        )
    )
    state = solve_spinning(model, speed=OMEGA)
    ours = rotating_frame_frequencies(model, state, speed=OMEGA, n_modes=N_MODES)
    deck, printed = spin_deck(model, speed=OMEGA, pressure=pressure, n_modes=N_MODES)
    ccx = run_ccx(deck, printed, workdir=tmp_path, timeout=1800)
    print("\nours vs ccx", np.round(100 * (ours / ccx.frequencies_hz - 1), 2), "%")
    # peer code: measured 0.44 % (element difference of the inflated torus at rest: 0.25 %)
    assert frequency_error(ccx.frequencies_hz, ours) < 0.01
    scale = np.abs(ccx.static_displacement).max()
    # measured: within 0.68 % of the largest displacement (5.31 mm)
    assert np.abs(state.displacement[printed] - ccx.static_displacement).max() < 0.015 * scale
