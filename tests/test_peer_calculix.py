"""The inflated seed-torus against CalculiX 2.20, and the pressure load stiffness it hinges on.

Fast checks (no ccx): the pressure's load stiffness is the exact derivative of the follower
force (central differences) and is objective (a rigid rotation of the current configuration
rotates the force: ``K_p (ω × x) = -ω × f_p``, an identity any consistent tangent obeys and a
doubled one breaks).

Peer-code checks (skipped only where ``ccx`` is missing): the same mesh (C3D20 on our Hex27
node positions, 16 × 40 × 1), material and clamp at rest and inflated to 2e5 Pa. CalculiX
2.20's perturbation step assembles twice the load stiffness on faces whose normal is not along
a coordinate axis (shown below on a flat plate it frequencies change when the model is rotated);
with half the pressure defined in its frequency step it agrees with our consistent model, and
its default set-up agrees with ours run with ``load_stiffness=2``.
docs/validation/calculix-inflation.md has the full comparison on the preset mesh.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from solver.assembly import SparsePattern, element_dofs
from solver.equilibrium import solve_inflation
from solver.interop.calculix import (
    C3D20_LOCAL,
    ccx_available,
    run_ccx,
    solid_deck,
    torus_deck,
)
from solver.model import build_model
from solver.modes import compute_modes
from solver.presets import load_preset
from solver.pressure import pressure_force_and_stiffness

P = 2e5  # Pa, the inflation of the issue
needs_ccx = pytest.mark.skipif(ccx_available() is None, reason="CalculiX ccx is not installed")


@pytest.fixture(scope="module")
def small_inflated():
    model = build_model(
        load_preset("seed-torus").with_options(circumferential_elements=8, section_elements=8)
    )
    return model, solve_inflation(model, pressure=P)


def _pressure(model, u_nodes):
    surf = model.pressure_surface
    fe, ke = pressure_force_and_stiffness(model.coords, u_nodes, surf, P)
    pat = SparsePattern(element_dofs(surf.nodes, 3), model.ndof)
    return pat.assemble_vector(fe), pat.assemble(ke)


def test_load_stiffness_is_the_derivative_of_the_pressure_force(small_inflated):
    model, state = small_inflated
    u = state.displacement
    _, K_p = _pressure(model, u)
    v = np.random.default_rng(0).standard_normal(u.shape)
    h = 1e-5  # m; f_p is quadratic in x, so central differences are exact up to round-off
    fd = -(_pressure(model, u + h * v)[0] - _pressure(model, u - h * v)[0]) / (2 * h)
    # analytic identity (exact derivative); measured 9e-13
    assert_allclose(K_p @ v.ravel(), fd, rtol=0, atol=1e-9 * np.abs(fd).max())


def test_load_stiffness_is_objective(small_inflated):
    model, state = small_inflated
    x = model.coords + state.displacement
    f_p, K_p = _pressure(model, state.displacement)
    for axis in np.eye(3):
        rot = np.cross(axis, x).ravel()  # infinitesimal rigid rotation of the current state
        expected = -np.cross(axis, f_p.reshape(-1, 3)).ravel()
        scale = np.abs(expected).max()
        # analytic identity (objectivity of the follower pressure); measured ~1e-15
        assert_allclose(K_p @ rot, expected, rtol=0, atol=1e-10 * scale)
        # the check has teeth: a doubled load stiffness (CalculiX 2.20) misses by |f_p|
        assert np.abs(2 * K_p @ rot - expected).max() > 0.5 * scale


def test_load_stiffness_factor_changes_only_the_tangent(small_inflated):
    model, state = small_inflated
    _, K_p = _pressure(model, state.displacement)
    for c in (0.0, 2.0):
        other = solve_inflation(model, pressure=P, load_stiffness=c)
        assert_allclose(other.displacement, state.displacement, rtol=0, atol=0)  # same state
        diff = (other.tangent - state.tangent).toarray()
        expected = ((c - 1.0) * 0.5 * (K_p + K_p.T)).toarray()
        assert_allclose(diff, expected, rtol=0, atol=1e-9 * np.abs(state.tangent).max())
    with pytest.raises(ValueError, match=r"load_stiffness = 3.0 is out of range \[0, 2\]"):
        solve_inflation(model, pressure=P, load_stiffness=3.0)


# ------------------------------------------------------------------ CalculiX (peer code)

MESH = dict(circumferential_elements=16, section_elements=40, wall_elements=1)
N_COMPARE = 20  # modes (below ~430 Hz on this mesh)


@pytest.fixture(scope="module")
def torus_runs():
    model = build_model(load_preset("seed-torus").with_options(**MESH))
    ours = {}
    for key, p, c in (("rest", 0.0, 1.0), ("c1", P, 1.0), ("c2", P, 2.0), ("c0", P, 0.0)):
        state = solve_inflation(model, pressure=p, load_stiffness=c)
        ours[key] = compute_modes(model, state, n_modes=N_COMPARE + 4).frequencies_hz
    ours["u"] = solve_inflation(model, pressure=P).displacement
    ccx = {}
    for key, p, fp in (
        ("rest", 0.0, None),
        ("default", P, None),
        ("half", P, P / 2),
        ("zero", P, 0),
    ):
        deck, nodes = torus_deck(model, pressure=p, n_modes=N_COMPARE + 4, frequency_pressure=fp)
        ccx[key] = run_ccx(deck, nodes)
    return model, ours, ccx


def _first(f):
    return np.sort(f)[:N_COMPARE]


@needs_ccx
@pytest.mark.slow
def test_calculix_at_rest(torus_runs):
    _, ours, ccx = torus_runs
    # peer code: CalculiX 2.20, C3D20 on the same nodes (element difference, measured ≤ 0.45 %)
    assert_allclose(_first(ours["rest"]), _first(ccx["rest"].frequencies_hz), rtol=5e-3)


@needs_ccx
@pytest.mark.slow
def test_calculix_inflated_state(torus_runs):
    _, ours, ccx = torus_runs
    run = ccx["half"]
    u_ccx, u_ours = run.static_displacement, ours["u"][run.print_nodes]
    # peer code: CalculiX NLGEOM static step, inner-surface displacements (measured 0.9 % of max)
    assert_allclose(u_ours, u_ccx, rtol=0, atol=0.02 * np.abs(u_ccx).max())


@needs_ccx
@pytest.mark.slow
def test_calculix_inflated_modes(torus_runs):
    _, ours, ccx = torus_runs
    f = {k: _first(v.frequencies_hz) for k, v in ccx.items()}
    # peer code: CalculiX with half the pressure in its frequency step (= the consistent load
    # stiffness, see the plate test) against ours, the model we use
    assert_allclose(_first(ours["c1"]), f["half"], rtol=5e-3)
    # peer code: CalculiX's default set-up (doubled load stiffness) against ours with c = 2
    assert_allclose(_first(ours["c2"]), f["default"], rtol=5e-3)
    # peer code: the pressure removed from CalculiX's frequency step (stress stiffness only)
    assert_allclose(_first(ours["c0"]), f["zero"], rtol=5e-3)
    # and the codes do part by more than the tolerance when the set-ups differ (the issue)
    assert np.abs(_first(ours["c1"]) / f["default"] - 1).max() > 0.01


def _plate(nx=6, ny=6, lx=0.2, ly=0.2, t=0.004):
    """C3D20 mesh of a flat plate in the xy-plane, its edge nodes (clamped)."""
    gx, gy = 2 * nx + 1, 2 * ny + 1
    i, j, k = np.meshgrid(np.arange(gx), np.arange(gy), np.arange(3), indexing="ij")
    keep = (i % 2 + j % 2 + k % 2) <= 1  # C3D20 has no face or centre nodes
    index = -np.ones(keep.shape, dtype=np.int64)
    index[keep] = np.arange(keep.sum())
    coords = np.column_stack([i[keep] * lx / (gx - 1), j[keep] * ly / (gy - 1), k[keep] * t / 2])
    ex, ey = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    off = C3D20_LOCAL + 1
    conn = index[2 * ex[:, None] + off[:, 0], 2 * ey[:, None] + off[:, 1], off[:, 2]]
    edge = (i[keep] % (gx - 1) == 0) | (j[keep] % (gy - 1) == 0)
    return coords, conn, np.flatnonzero(edge)


@needs_ccx
def test_calculix_load_stiffness_depends_on_the_orientation():
    coords, conn, edge = _plate()
    rot = Rotation.from_euler("xyz", [30.0, 40.0, 20.0], degrees=True).as_matrix()
    f = {}
    for name, q in (("aligned", np.eye(3)), ("rotated", rot)):
        for fp in (None, 0.0):
            deck, nodes = solid_deck(
                coords @ q.T,
                conn,
                clamped=edge,
                pressure_elements=np.arange(len(conn)),
                youngs_modulus=4.8e8,
                poisson_ratio=0.45,
                density=1200.0,
                pressure=2e4,
                n_modes=4,
                frequency_pressure=fp,
                print_nodes=conn[:1, 0],
                face="P1",
            )
            f[name, fp] = run_ccx(deck, nodes).frequencies_hz
    # peer code: without the load stiffness the rigidly rotated plate has the same modes
    assert_allclose(f["rotated", 0.0], f["aligned", 0.0], rtol=1e-5)
    # peer code: with it, the load-stiffness shift of the rotated plate (normal off every axis)
    # is twice that of the plate whose normal is the z axis (measured 1.99 on modes 1-4)
    shift = {k: f[k, None] ** 2 - f[k, 0.0] ** 2 for k in ("aligned", "rotated")}
    assert_allclose(shift["rotated"] / shift["aligned"], 2.0, rtol=0.03)
