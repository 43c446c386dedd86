"""The inflated seed-torus against CalculiX 2.20, and the pressure load stiffness it hinges on.

Fast checks (no ccx): the pressure's load stiffness is the exact derivative of the follower
force (central differences), is objective (a rigid rotation of the current configuration
rotates the force: ``K_p (ω × x) = -ω × f_p``, an identity any consistent tangent obeys and a
doubled one breaks), and gives a free 3D ring (the torus code path) the pressure shift of
thin-ring theory with follower load.

Peer-code checks (skipped only where ``ccx`` is missing): the same mesh (C3D20 on our Hex27
node positions, 12 × 48 × 1), material and clamp at rest and inflated to 2e5 Pa. CalculiX
2.20's perturbation step assembles twice the load stiffness on faces whose normal is not along
a coordinate axis (shown below on a flat plate it frequencies change when the model is rotated);
with half the pressure defined in its frequency step it agrees with our consistent model, and
its default set-up agrees with ours run with ``load_stiffness=2``.
docs/validation/calculix-inflation.md has the full comparison on the preset mesh.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from numpy.testing import assert_allclose
from ring_theory import ring_frequencies
from scipy.spatial.transform import Rotation
from skfem import MeshHex2

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.assembly import SparsePattern, element_dofs, quadrature
from tyremodal.solver.fe.elasticity import Material, internal_force_and_tangent, mass_matrices
from tyremodal.solver.fe.mesh import StructuredMesh
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.fe.pressure import PressureSurface, pressure_force_and_stiffness
from tyremodal.solver.interop.calculix import (
    C3D20_LOCAL,
    CalculixError,
    c3d20_elements,
    ccx_available,
    parse_dat,
    run_ccx,
    solid_deck,
    torus_deck,
)
from tyremodal.solver.presets import load_preset
from tyremodal.solver.static.equilibrium import solve_inflation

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


def _annulus(*, radius, h, b, n_c, youngs_modulus, density):
    """A free 3D ring (radial thickness h, axial width b) of 27-node hexahedra, ν = 0, pressure on
    its inner cylindrical face: the torus model's lattice with the nodes moved onto the ring."""
    base = build_model(
        load_preset("seed-torus").with_options(
            circumferential_elements=n_c, section_elements=2, wall_elements=1
        )
    )
    grid = base.mesh.grid
    j, i, k = np.unravel_index(np.argsort(grid.ravel()), grid.shape)  # lattice of node 0, 1, ...
    beta = base.mesh.beta[j]
    r = radius - h / 2 + h * k / (grid.shape[2] - 1)
    coords = np.column_stack(
        [r * np.cos(beta), r * np.sin(beta), b * (i / (grid.shape[1] - 1) - 0.5)]
    )
    skm = MeshHex2(coords.T.copy(), base.mesh.skfem_mesh.t, validate=False)
    mesh = StructuredMesh(skfem_mesh=skm, coords=coords, grid=grid, beta=base.mesh.beta)
    quad = quadrature(mesh)
    mat = Material(youngs_modulus, 0.0, density)
    nodes = base.pressure_surface.nodes  # the inner (K = 0) face, now the inner cylinder
    trial = PressureSurface(nodes=nodes, sign=np.ones(len(nodes)))
    fe, _ = pressure_force_and_stiffness(coords, np.zeros_like(coords), trial, 1.0)
    outward = coords[nodes] * [1.0, 1.0, 0.0]
    sign = np.sign(np.einsum("eai,eai->e", fe.reshape(len(nodes), 9, 3), outward))
    return dataclasses.replace(
        base,
        mesh=mesh,
        quad=quad,
        material=mat,
        mass=base.pattern.assemble(mass_matrices(quad, mat)),
        stiffness=base.pattern.assemble(internal_force_and_tangent(quad, mat, None)[1]),
        pressure_surface=PressureSurface(nodes=nodes, sign=sign),
        fixed_dofs=np.zeros(0, dtype=np.int64),
        free_dofs=np.arange(base.ndof),
    )


def _flexural_n2(model, state):
    """ω (rad/s) of the lowest in-plane mode with two waves around (the ring's n = 2)."""
    vals, vecs = spla.eigsh(
        state.tangent.tocsc(), k=14, M=model.mass.tocsc(), sigma=-10.0, which="LM"
    )
    x = model.coords
    beta = np.arctan2(x[:, 1], x[:, 0])
    found = []
    for k in np.argsort(vals):
        u = vecs[:, k].reshape(-1, 3)
        ur = (u[:, 0] * x[:, 0] + u[:, 1] * x[:, 1]) / np.hypot(x[:, 0], x[:, 1])
        waves = [np.hypot(ur @ np.cos(n * beta), ur @ np.sin(n * beta)) for n in range(5)]
        in_plane = np.sum(u[:, 2] ** 2) < 1e-4 * np.sum(u**2)
        flexural = np.sum(ur**2) > 0.1 * np.sum(u**2)  # not the rigid rotation about the axle
        if in_plane and flexural and int(np.argmax(waves)) == 2:
            found.append(vals[k])
    assert found and found[0] > 0, "no in-plane n = 2 mode among the 14 lowest"
    return float(np.sqrt(found[0]))


@pytest.mark.slow  # 8 s CPU, 18-25 s wall on the shared machine
def test_pressurised_3d_ring_against_ring_theory():
    # the torus code path (Hex27, SVK, follower pressure on a 3D surface) on a free ring
    a, h, b, e, rho, p = 0.3, 0.01, 0.05, 4.8e8, 1200.0, 5e3
    model = _annulus(radius=a, h=h, b=b, n_c=96, youngs_modulus=e, density=rho)
    ring = dict(radius=a, ea=e * b * h, ei=e * b * h**3 / 12, rho_a=rho * b * h)
    tension = p * b * (a - h / 2)  # hoop force of the pressure on the inner face (statics)
    rest = _flexural_n2(model, solve_inflation(model, pressure=0.0))
    # analytic (thin-ring theory, inextensional n = 2: 54.43 rad/s); measured +5e-4
    assert_allclose(rest, ring_frequencies(2, **ring)[0], rtol=2e-3)
    shift = {}
    for c in (1.0, 0.0, 2.0):
        w = _flexural_n2(model, solve_inflation(model, pressure=p, load_stiffness=c))
        shift[c] = w**2 - rest**2
    right = (
        ring_frequencies(2, **ring, tension=tension)[0] ** 2 - ring_frequencies(2, **ring)[0] ** 2
    )
    # analytic: the pressure's shift of ω² with the follower load stiffness, T0 (n²-1)n²/...;
    # measured +1.7 % = h/2a (the pressure acts on the inner face, the theory on the centre line)
    assert_allclose(shift[1.0], right, rtol=0.03)
    # without the load stiffness (measured -26 %, the no-load-stiffness theory's -25 %) or with it
    # doubled as in CalculiX 2.20 (measured +30 %) the shift is far off
    assert abs(shift[0.0] / right - 1) > 0.15
    assert abs(shift[2.0] / right - 1) > 0.15


def _serendipity_jacobians(x):
    """det J of C3D20 elements at their 27 Gauss points, x of shape (nel, 20, 3)."""
    g = np.sqrt(0.6) * np.array([-1.0, 0.0, 1.0])
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    loc = C3D20_LOCAL.astype(float)
    dets = []
    for q in pts:
        grad = np.zeros((20, 3))
        for a, c in enumerate(loc):
            f = [1 + q[d] * c[d] if c[d] else 1 - q[d] ** 2 for d in range(3)]
            df = [c[d] if c[d] else -2 * q[d] for d in range(3)]
            for d in range(3):
                prod = np.prod([df[e] if e == d else f[e] for e in range(3)])
                if np.all(c != 0):  # corner: (1/8) Π(1 + ξ ξ_a) (ξ·ξ_a - 2)
                    grad[a, d] = (prod * (q @ c - 2) + np.prod(f) * c[d]) / 8
                else:  # mid-edge: (1/4) (1 - ξ²) Π(1 + ...)
                    grad[a, d] = prod / 4
        dets.append(np.linalg.det(np.einsum("ad,eai->eid", grad, x)))
    return np.array(dets)


def test_c3d20_mesh_and_deck(small_inflated):
    model, _ = small_inflated
    conn, inner = c3d20_elements(model.mesh)
    # positive Jacobian everywhere (ccx refuses the deck otherwise)
    assert _serendipity_jacobians(model.coords[conn]).min() > 0
    # the loaded faces are the K = 0 faces our pressure surface loads: same nodes
    face6 = conn[inner][:, [0, 3, 7, 4, 11, 19, 15, 16]]  # C3D20 face ξ = -1
    assert set(face6.ravel()) == set(
        model.pressure_surface.nodes[:, [0, 2, 6, 8, 1, 3, 5, 7]].ravel()
    )
    deck, _ = torus_deck(model, pressure=P, n_modes=12, frequency_pressure=P / 2)
    assert deck.count(", P6, 200000") == len(inner) and deck.count(", P6, 100000") == len(inner)
    assert "*STEP, NLGEOM" in deck and "*STEP, PERTURBATION" in deck
    # every number field fits ccx's 20 characters
    lines = deck.splitlines()
    data = [line for line in lines[lines.index("*NODE") :] if not line.startswith("*")]
    fields = [f.strip() for line in data for f in line.split(",")]
    assert max(len(f) for f in fields) <= 20
    for bad, match in (
        (dict(pressure=-1.0), r"pressure = -1.0 Pa is out of range \[0, 5e6\]"),
        (dict(n_modes=0), r"n_modes = 0 is out of range \[1, 500\]"),
        (dict(frequency_pressure=1e5), "frequency_pressure = 100000.0 Pa needs pressure > 0"),
    ):
        with pytest.raises(ValueError, match=match):
            torus_deck(model, **bad)


def test_parse_dat():
    dat = """
 displacements (vx,vy,vz) for set OUT and time  0.1000000E+01

         1  1.000000E-04  2.000000E-04 -3.000000E-04
         3  4.000000E-04  5.000000E-04  6.000000E-04

     E I G E N V A L U E   O U T P U T

 MODE NO    EIGENVALUE                       FREQUENCY
                                     REAL PART            IMAGINARY PART
                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)

      1   0.3634693E+06   0.6028842E+03   0.9595200E+02   0.0000000E+00
      2   0.6998959E+06   0.8365978E+03   0.1331487E+03   0.0000000E+00

 displacements (vx,vy,vz) for set OUT and time  0.9595200E+02

         1  1.0E+00  0.0E+00  0.0E+00
         3  0.0E+00  1.0E+00  0.0E+00

 displacements (vx,vy,vz) for set OUT and time  0.1331487E+03

         1  0.0E+00  0.0E+00  1.0E+00
         3  0.0E+00  0.0E+00 -1.0E+00
"""
    f, static, modes = parse_dat(dat, 2)
    assert_allclose(f, [95.952, 133.1487], rtol=0)  # the Hz column, as printed
    assert_allclose(static, [[1e-4, 2e-4, -3e-4], [4e-4, 5e-4, 6e-4]], rtol=0)
    assert modes.shape == (2, 3, 2) and modes[1, 2, 1] == -1.0
    with pytest.raises(CalculixError, match="rows, not 3"):
        parse_dat(dat, 3)
    with pytest.raises(CalculixError, match=r"eigenvalue -1 \(mode 1\) < 0"):
        parse_dat(dat.replace("0.3634693E+06", "-0.1000000E+01"), 2)


# ------------------------------------------------------------------ CalculiX (peer code)

MESH = dict(circumferential_elements=12, section_elements=48, wall_elements=1)
N_COMPARE = 11  # modes: n = 0, 1, 2 axial and radial, n = 0 tangential (the table)


@pytest.fixture(scope="module")
def torus_runs():
    model = build_model(load_preset("seed-torus").with_options(**MESH))
    ours = {}
    for key, p, c in (("rest", 0.0, 1.0), ("c1", P, 1.0), ("c2", P, 2.0), ("c0", P, 0.0)):
        state = solve_inflation(model, pressure=p, load_stiffness=c)
        ours[key] = compute_modes(model, state, n_modes=N_COMPARE + 3).frequencies_hz
    ours["u"] = solve_inflation(model, pressure=P).displacement
    ccx = {}
    for key, p, fp in (
        ("rest", 0.0, None),
        ("default", P, None),
        ("half", P, P / 2),
        ("zero", P, 0),
    ):
        deck, nodes = torus_deck(model, pressure=p, n_modes=N_COMPARE + 3, frequency_pressure=fp)
        ccx[key] = run_ccx(deck, nodes)
    return model, ours, ccx


def _first(f):
    return np.sort(f)[:N_COMPARE]


@needs_ccx
@pytest.mark.slow
def test_calculix_at_rest(torus_runs):
    _, ours, ccx = torus_runs
    # peer code: CalculiX 2.20, C3D20 on the same nodes (element difference, measured ≤ 0.364 %)
    assert_allclose(_first(ours["rest"]), _first(ccx["rest"].frequencies_hz), rtol=5e-3)


@needs_ccx
@pytest.mark.slow
def test_calculix_inflated_state(torus_runs):
    _, ours, ccx = torus_runs
    run = ccx["half"]
    u_ccx, u_ours = run.static_displacement, ours["u"][run.print_nodes]
    # peer code: CalculiX NLGEOM static step, inner-surface displacements (measured 0.93 % of max)
    assert_allclose(u_ours, u_ccx, rtol=0, atol=0.02 * np.abs(u_ccx).max())


@needs_ccx
@pytest.mark.slow
def test_calculix_inflated_modes(torus_runs):
    _, ours, ccx = torus_runs
    f = {k: _first(v.frequencies_hz) for k, v in ccx.items()}
    # peer code: CalculiX with half the pressure in its frequency step (= the consistent load
    # stiffness, see the plate test) against ours, the model we use (measured ≤ 0.349 %)
    assert_allclose(_first(ours["c1"]), f["half"], rtol=5e-3)
    # peer code: CalculiX's default set-up (doubled load stiffness) against ours with c = 2
    # (measured ≤ 0.407 %)
    assert_allclose(_first(ours["c2"]), f["default"], rtol=5e-3)
    # peer code: the pressure removed from CalculiX's frequency step (stress stiffness only,
    # measured ≤ 0.296 %)
    assert_allclose(_first(ours["c0"]), f["zero"], rtol=5e-3)
    # and the codes do part by more than the tolerance when the set-ups differ (the issue;
    # measured 1.98 %)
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
