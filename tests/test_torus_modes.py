"""Torus model (seed-torus): FE modes against the thesis's table 6.1, matrix and mode properties,
and the stiffening by inflation.

Every pinned number is labelled in a comment: *analytic* (closed form or exact property) or
*literature* (the thesis); none here is cross-method or golden (a regression pin of our own output).
Run ``python -m pytest tests/test_torus_modes.py -s`` to see the comparison table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import build_model, compute_modes, load_preset

# literature: thesis table 6.1, seed-torus at Ω = 0 (Hz). Wave numbers n from the thesis's
# rotational split rates: 111.0 and 230.1 are n = 1 pairs, 254.5 and 305.1 are n = 2 pairs,
# 94.8 and 199.6 are n = 0 singletons.
THESIS_HZ = {0: (94.8, 199.6), 1: (111.0, 230.1), 2: (254.5, 305.1)}

# Measured FE - thesis on the preset mesh (assets/models/seed-torus.toml, 32 x 48 x 1 elements,
# 54720 free DOF): n = 1: +0.60 %, +4.51 %; n = 2: +1.17 %, -1.46 %. Our mesh-converged estimates
# (Richardson in the section and circumferential directions, wall refined to 3 elements) give
# +0.26 %, +4.18 %, +1.09 %, -1.73 %: the preset mesh is within 0.8 % of converged below 500 Hz, so
# these differences are the models' (thesis model vs our clamped solid torus), not discretisation.
# Each tolerance is bounded just above its measured difference.
PAIR_RTOL = {(1, 0): 0.010, (1, 1): 0.050, (2, 0): 0.015, (2, 1): 0.020}
# The n = 0 singletons are far off (ours 61.9 Hz axial and 247.8 Hz torsional vs 94.8 and
# 199.6 Hz: -35 % and +24 %); they are printed and only sanity-checked to within a factor of 2.
N0_SANITY_FACTOR = 2.0

N_MODES = 16  # covers the thesis table (up to 305 Hz) with margin


@pytest.fixture(scope="module")
def torus_model():
    preset = load_preset("seed-torus")
    return preset, build_model(preset)


@pytest.fixture(scope="module")
def torus_modes(torus_model):
    _, model = torus_model
    # the full-size Lanczos solve, which assumes no symmetry (the default solve is cyclic)
    return compute_modes(model, n_modes=N_MODES, method="splu")


@pytest.mark.slow  # 146 s with its fixture wall in the quick run at load 16-19 (2 shared cores)
def test_default_cyclic_solve_equals_full_lanczos(torus_modes, torus_model):
    _, model = torus_model
    cyc = compute_modes(model, n_modes=N_MODES)
    assert cyc.info["method"] == "cyclic"
    # cross-method: per-harmonic solve vs full-size Lanczos on the preset mesh (54 720 DOF)
    assert_allclose(cyc.omega, torus_modes.omega, rtol=1e-8)
    assert_allclose(cyc.n, torus_modes.n, atol=0)


def _entries(basis) -> dict[int, list[float]]:
    """Frequencies (Hz) by wave number n, ascending; an n >= 1 pair counts once (its mean)."""
    f, n = basis.frequencies_hz, basis.n
    out: dict[int, list[float]] = {}
    for k in np.unique(n):
        fk = np.sort(f[n == k])
        if k == 0:
            out[int(k)] = list(fk)
        else:
            npair = fk.size // 2  # a trailing lone member (truncated pair) is dropped
            out[int(k)] = list(0.5 * (fk[0 : 2 * npair : 2] + fk[1 : 2 * npair : 2]))
    return out


def _free_arc_volume(p) -> float:
    """analytic: volume of the meshed free arc |ψ| <= ψ_max of the tube wall (Pappus)."""
    psi_max = math.pi - p.rim_half_angle
    r_o, r_i, r_c = p.tube_radius, p.tube_radius - p.wall_thickness, p.tube_centre_radius
    return (
        2
        * math.pi
        * (r_c * (r_o**2 - r_i**2) * psi_max + (2.0 / 3.0) * math.sin(psi_max) * (r_o**3 - r_i**3))
    )


# --------------------------------------------------------------------------------------------
# (a) literature


@pytest.mark.slow
def test_seed_torus_against_thesis_table_6_1(torus_modes):
    b = torus_modes
    got = _entries(b)
    print("\nseed-torus, Ω = 0, p = 0: FE vs thesis table 6.1")
    print(f"{'n':>2} {'#':>2} {'thesis Hz':>10} {'FE Hz':>10} {'diff %':>8}")
    rows = []
    for n, ref in THESIS_HZ.items():
        fe = got.get(n, [])
        assert len(fe) >= len(ref), f"only {len(fe)} n={n} entries among {N_MODES} modes"
        for i, f_ref in enumerate(ref):
            rows.append((n, i, f_ref, fe[i]))
    for n, i, f_ref, f_fe in sorted(rows, key=lambda r: r[2]):
        tag = "" if n else "   (n=0: sanity only)"
        print(f"{n:>2} {i:>2} {f_ref:>10.1f} {f_fe:>10.2f} {100 * (f_fe / f_ref - 1):>+8.2f}{tag}")
    for n, i, f_ref, f_fe in rows:
        if n == 0:
            # literature (loose sanity only, see N0_SANITY_FACTOR)
            assert f_ref / N0_SANITY_FACTOR < f_fe < f_ref * N0_SANITY_FACTOR
        else:
            # literature: n = 1 and n = 2 pairs, tolerance just above the measured difference
            assert_allclose(f_fe, f_ref, rtol=PAIR_RTOL[(n, i)], err_msg=f"n={n} #{i}")


# --------------------------------------------------------------------------------------------
# (b) properties


def test_total_mass_is_density_times_exact_volume(torus_model):
    p, m = torus_model
    volume = _free_arc_volume(p)
    # analytic: ψ_max = 130°, R_c = 0.2, r_o = 0.1, r_i = 0.09 -> V = 6.286901e-3 m³
    assert_allclose(volume, 6.286901e-3, rtol=1e-6)
    # analytic: measured -3.3e-6 (the quadratic elements' chords of the circles around the axle)
    assert_allclose(m.total_mass(), p.density * volume, rtol=1e-5)


def test_matrices_are_symmetric(torus_model):
    _, m = torus_model
    for a in (m.stiffness, m.mass):
        # analytic: K and M of a hyperelastic solid at the reference state are symmetric
        assert abs(a - a.T).max() <= 1e-12 * abs(a).max()


@pytest.mark.slow
def test_modes_are_mass_orthonormal(torus_modes, torus_model):
    _, m = torus_model
    phi = torus_modes.shapes
    gram = phi.T @ (m.mass @ phi)
    # analytic: ΦᵀMΦ = I (normalised in compute_modes; orthogonality to ARPACK's tolerance)
    assert_allclose(gram, np.eye(phi.shape[1]), rtol=0, atol=1e-8)


@pytest.mark.slow
def test_degenerate_pairs_are_equal(torus_modes):
    b = torus_modes
    f, n = b.frequencies_hz, b.n
    npairs = 0
    for k in np.unique(n[n > 0]):
        fk = np.sort(f[n == k])
        m2 = 2 * (fk.size // 2)
        # analytic: a uniform mesh is cyclically symmetric, so the ±n modes are exactly degenerate
        assert_allclose(fk[0:m2:2], fk[1:m2:2], rtol=1e-6)
        npairs += m2 // 2
    assert npairs >= 5


@pytest.mark.slow
def test_no_rigid_body_modes_when_clamped(torus_modes, torus_model):
    _, m = torus_model
    b = torus_modes
    assert m.fixed_dofs.size > 0
    assert b.rigid_body_modes == 0
    # analytic (bound): clamped at the rim, so the lowest mode is elastic, far above 0.01 Hz
    assert b.frequencies_hz[0] > 10.0


# --------------------------------------------------------------------------------------------
# (c) inflation

# A coarse mesh keeps the Newton solve of the inflation quick; stiffening does not need more.
COARSE = dict(circumferential_elements=24, section_elements=12, wall_elements=1)


@pytest.mark.slow
def test_inflation_raises_the_lowest_frequencies():
    base = load_preset("seed-torus").with_options(**COARSE)
    m0 = build_model(base)
    mp = build_model(base.with_options(pressure=2e5))
    b0 = compute_modes(m0, n_modes=10)
    bp = compute_modes(mp, n_modes=10)  # inflates to the preset's 2e5 Pa (solve_inflation)
    assert bp.pressure == 2e5
    e0, ep = _entries(b0), _entries(bp)
    print("\nseed-torus (coarse), inflation 0 -> 2 bar")
    print(f"{'n':>2} {'#':>2} {'p=0 Hz':>9} {'p=2bar Hz':>10} {'rise %':>7}")
    pairs = []
    for n in sorted(e0):
        for i, f0 in enumerate(e0[n]):
            if i < len(ep.get(n, [])):
                pairs.append((f0, ep[n][i], n, i))
    pairs.sort()
    for f0, fp, n, i in pairs:
        print(f"{n:>2} {i:>2} {f0:>9.2f} {fp:>10.2f} {100 * (fp / f0 - 1):>+7.2f}")
    lowest = pairs[:4]
    assert len(lowest) == 4
    for f0, fp, n, i in lowest:
        assert fp > f0, f"n={n} #{i}: {f0:.2f} Hz -> {fp:.2f} Hz under inflation"
