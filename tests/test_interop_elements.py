"""Native C3D8, C3D20 and C3D10 elements (:mod:`tyremodal.solver.fe.solid_elements`,
:mod:`tyremodal.solver.interop.native_solid`) and the mesh preset's ``element`` option.

Analytic: shape functions interpolate their nodes and sum to one, their derivatives match finite
differences, a skewed brick passes the patch test and has the exact mass, a flat face's
pressure force is p A. Cross-method: the coarse seed-torus written as C3D20 and as C3D10 decks
(the nodes of our 27-node lattice) gives modes close to the native 27-node model, the C3D20
deck completed to 27 nodes the same ones within 4.3e-4 as before, and the C3D10 mesh preset
runs inflation, the road contact and the loaded modes. Malformed decks and options are refused
with their message.
"""

from __future__ import annotations

import itertools
import shutil

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.elasticity import Material
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.fe.pressure import PressureSurface, pressure_force_and_stiffness
from tyremodal.solver.fe.solid_elements import ELEMENTS, lumped_surface_weights, surface_rule
from tyremodal.solver.interop.calculix import C3D20_LOCAL
from tyremodal.solver.interop.inp_mesh import read_inp, solid_basis, solid_model
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.interop.native_solid import native_solid_model
from tyremodal.solver.presets import PresetError, load_preset

MAT = Material(2.0e8, 0.3, 1000.0)
TET10_LOCAL = np.array(
    [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0.5, 0, 0), (0.5, 0.5, 0), (0, 0.5, 0),
     (0, 0, 0.5), (0.5, 0, 0.5), (0, 0.5, 0.5)]
)  # fmt: skip
LOCAL = {"C3D8": C3D20_LOCAL[:8], "C3D20": C3D20_LOCAL, "C3D10": TET10_LOCAL}
_TET_EDGES = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]


def lattice_cells(grid: np.ndarray, etype: str, *, periodic: bool) -> np.ndarray:
    """Elements of type ``etype`` on a 27-node lattice ``grid`` (fine indices, shape
    (2a[+1], 2b+1, 2c+1)): C3D20/C3D8 on each 2×2×2 block, C3D10 by splitting each block into
    the six tetrahedra of Kuhn's conforming triangulation (edge midpoints are lattice nodes)."""
    n0 = grid.shape[0] // 2 if periodic else (grid.shape[0] - 1) // 2
    n1, n2 = (grid.shape[1] - 1) // 2, (grid.shape[2] - 1) // 2
    out = []
    for i, j, k in itertools.product(range(n0), range(n1), range(n2)):
        base = np.array([2 * i, 2 * j, 2 * k])

        def node(fine, base=base):
            f = base + np.asarray(fine, dtype=int)
            return grid[f[0] % grid.shape[0], f[1], f[2]]

        if etype in ("C3D20", "C3D8"):
            loc = C3D20_LOCAL[: 20 if etype == "C3D20" else 8] + 1
            out.append([node(p) for p in loc])
            continue
        for perm in itertools.permutations(range(3)):
            v = [np.zeros(3, int)]
            for axis in perm:
                v.append(v[-1] + np.eye(3, dtype=int)[axis])
            sign = np.linalg.det(np.array([v[1], v[2], v[3]], dtype=float))
            if sign < 0:
                v[1], v[2] = v[2], v[1]
            fine = [2 * p for p in v] + [v[a] + v[b] for a, b in _TET_EDGES]
            out.append([node(p) for p in fine])
    return np.array(out, dtype=np.int64)


def deck_text(coords, conn, etype, *, nsets=None, elsets=None) -> str:
    """An Abaqus deck of one element type (labels = index + 1; unused nodes left out)."""
    used = np.unique(conn)
    out = ["*NODE, NSET=NALL"]
    out += [f"{n + 1}, {coords[n, 0]:.17e}, {coords[n, 1]:.17e}, {coords[n, 2]:.17e}" for n in used]
    out.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    for e, row in enumerate(conn + 1, 1):
        labels = [str(v) for v in row]
        out.append(f"{e}, " + ", ".join(labels[:15]) + ("," if len(labels) > 15 else ""))
        if len(labels) > 15:
            out.append(", ".join(labels[15:]))
    for kind, book in (("NSET", nsets or {}), ("ELSET", elsets or {})):
        for name, ids in book.items():
            ids = np.asarray(ids)
            out.append(f"*{kind}, {kind}={name}")
            out += [", ".join(str(v + 1) for v in ids[i : i + 16]) for i in range(0, ids.size, 16)]
    return "\n".join(out) + "\n"


OFFSET = np.array([1.0, 0.5, 0.0])
"""Moves the brick off the z axis (the modes' labels divide by the radius)."""


def _brick(n: int = 2):
    """A (2n+1)³ lattice on [0, 2]³, skewed by an affine map and moved by OFFSET; returns
    coords, grid, map."""
    a = np.array([[1.0, 0.2, 0.1], [0.0, 1.1, 0.3], [0.1, 0.0, 0.9]])
    g = np.linspace(0.0, 2.0, 2 * n + 1)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    grid = np.arange(x.shape[0]).reshape(2 * n + 1, 2 * n + 1, 2 * n + 1)
    return x @ a.T + OFFSET, grid, a


@pytest.mark.parametrize("etype", ["C3D8", "C3D20", "C3D10"])
def test_shape_functions(etype):
    """Analytic: N_a(x_b) = δ_ab, Σ N_a = 1, ∂N/∂ξ equal to central differences (1e-8)."""
    el = ELEMENTS[etype]
    N, _ = el.shape(LOCAL[etype].astype(float))
    assert_allclose(N, np.eye(el.nodes), atol=1e-14)
    p = np.random.default_rng(1).random((6, 3)) * 0.3
    N, dN = el.shape(p)
    assert_allclose(N.sum(axis=1), 1.0, atol=1e-14)
    h = 1e-6
    fd = np.stack(
        [(el.shape(p + h * e)[0] - el.shape(p - h * e)[0]) / (2 * h) for e in np.eye(3)], -1
    )
    assert_allclose(dN, fd, atol=1e-8)


@pytest.mark.parametrize("nodes", [4, 6, 8, 9])
def test_surface_rules_integrate_a_flat_face(nodes):
    """Analytic: on a flat face the pressure force is p A along the normal, and the lumped
    tributary areas are positive and sum to A (the consistent ones of an 8-node face are
    negative at its corners)."""
    w, N, Ns, Nt = surface_rule(nodes)
    assert_allclose(N.sum(axis=1), 1.0, atol=1e-14)
    assert_allclose(np.abs(Ns.sum(axis=1)) + np.abs(Nt.sum(axis=1)), 0.0, atol=1e-14)
    assert_allclose(w.sum(), 0.5 if nodes == 6 else 4.0, rtol=1e-14)
    if nodes == 6:
        ref = np.array([(0, 0), (1, 0), (0, 1), (0.5, 0), (0.5, 0.5), (0, 0.5)])
    elif nodes == 9:
        ref = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=float)
    else:
        ref = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0)])
        ref = ref[:nodes].astype(float)
    x = np.column_stack([0.3 * ref[:, 0] + 0.1 * ref[:, 1], 0.2 * ref[:, 1], np.zeros(nodes)])
    area = abs(np.linalg.det(np.array([[0.3, 0.1], [0.0, 0.2]]))) * (0.5 if nodes == 6 else 4)
    face = np.arange(nodes)[None]
    f, _ = pressure_force_and_stiffness(
        x, np.zeros_like(x), PressureSurface(nodes=face, sign=np.ones(1)), 1.0e5
    )
    total = f.reshape(nodes, 3).sum(axis=0)
    assert_allclose(np.abs(total), [0.0, 0.0, 1.0e5 * area], atol=1e-9 * 1.0e5 * area)
    if nodes != 9:
        wts = lumped_surface_weights(x, face, nodes)
        assert (wts > 0).all()
        assert_allclose(wts.sum(), area, rtol=1e-12)


@pytest.mark.parametrize("etype", ["C3D8", "C3D20", "C3D10"])
def test_native_brick_patch_test_and_mass(tmp_path, etype):
    """Analytic: exact mass ρ V of the skewed brick; a linear field u = A X gives zero force at
    the interior nodes (the patch test); the bottom face is clamped."""
    x, grid, a = _brick()
    conn = lattice_cells(grid, etype, periodic=False)
    bottom = np.intersect1d(grid[:, :, 0].ravel(), conn)
    path = tmp_path / "brick.inp"
    path.write_text(deck_text(x, conn, etype, nsets={"BOTTOM": bottom}), encoding="utf-8")
    sm = native_solid_model(path, materials={"EALL": MAT}, rim="BOTTOM")
    assert sm.element == etype and sm.connectivity.shape == conn.shape
    e = np.zeros(sm.mass.shape[0])
    e[0::3] = 1.0
    assert_allclose(e @ sm.mass @ e, MAT.density * 8.0 * np.linalg.det(a), rtol=1e-12)
    grad = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [0.0, 3e-4, 1.5e-3]])
    u = (sm.coords @ grad.T).ravel()
    f = (sm.stiffness @ u).reshape(-1, 3)
    lat = np.linalg.solve(a, (sm.coords - OFFSET).T).T  # back on [0, 2]³
    inner = np.all((lat > 1e-9) & (lat < 2 - 1e-9), axis=1)
    assert inner.sum() >= 1
    assert np.abs(f[inner]).max() <= 1e-9 * np.abs(f).max()
    assert sm.fixed_dofs.size == 3 * bottom.size
    # the stiffness is symmetric
    assert abs(sm.stiffness - sm.stiffness.T).max() <= 1e-12 * abs(sm.stiffness).max()
    # its modes go to ParaView as the element's own VTK cell (Abaqus's node order is VTK's)
    import meshio

    from tyremodal.solver.interop.vtk import write_mode_vtus

    basis = solid_basis(sm, n_modes=2)
    (path,) = write_mode_vtus(
        tmp_path, mesh=sm.mesh, shapes=basis.shapes[:, :1], frequencies_hz=basis.frequencies_hz[:1]
    )
    back = meshio.read(path)
    assert back.cells[0].type == sm.mesh.cell_type and back.points.shape[0] == sm.coords.shape[0]
    # the explorer's surface: outward faces enclose the brick's volume (divergence theorem)
    from types import SimpleNamespace

    from tyremodal.solver.interop.mesh_surface import model_surface

    model = SimpleNamespace(
        mesh=sm.mesh, coords=sm.coords, fixed_dofs=sm.fixed_dofs, tread_surface=None,
        tread_nodes=sm.tread_nodes,
    )  # fmt: skip
    surface = model_surface(model)
    assert_allclose(surface.volume(), 8.0 * np.linalg.det(a), rtol=1e-12)


@pytest.fixture(scope="module")
def torus_lattice():
    """The coarse seed-torus (27-node lattice) and its native modes."""
    preset = load_preset("seed-torus").with_options(
        circumferential_elements=12, section_elements=12
    )
    fe = build_model(preset)
    return fe, compute_modes(fe, n_modes=12).frequencies_hz


@pytest.mark.parametrize(("etype", "tol"), [("C3D20", 0.04), ("C3D10", 0.08)])
def test_native_torus_decks_against_the_27_node_model(tmp_path, torus_lattice, etype, tol):
    """Cross-method: the torus's nodes as C3D20 (the lattice's vertex and edge nodes) and as
    C3D10 (six Kuhn tetrahedra per block) give its modes within the element difference, the
    lower-order elements being stiffer on this coarse mesh with one element through the wall
    (first 12 modes, measured: C3D20 +0.03 … +3.49 %, C3D10 +0.04 … +6.39 %, largest for the
    n = 0 axial mode)."""
    fe, f27 = torus_lattice
    grid = fe.mesh.grid
    conn = lattice_cells(grid, etype, periodic=True)
    rim = np.intersect1d(np.unique(fe.fixed_dofs // 3), conn)
    path = tmp_path / "torus.inp"
    path.write_text(deck_text(fe.coords, conn, etype, nsets={"RIM": rim}), encoding="utf-8")
    sm = native_solid_model(path, materials={"EALL": fe.material}, rim="RIM")
    f = solid_basis(sm, n_modes=12).frequencies_hz
    rel = f / f27 - 1
    assert (rel > -1e-6).all() and rel.max() < tol


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX ccx is not installed")
def test_native_c3d10_against_calculix(tmp_path, torus_lattice):
    """Peer code, same element and 4-point rule on the same nodes: the C3D10 torus at rest
    against CalculiX's C3D10 (measured 1.5e-7 over 30 modes to 625 Hz, the .dat's digits)."""
    from tyremodal.solver.interop.calculix import run_ccx
    from tyremodal.solver.interop.calculix_section import section_deck

    fe, _ = torus_lattice
    conn = lattice_cells(fe.mesh.grid, "C3D10", periodic=True)
    rim = np.intersect1d(np.unique(fe.fixed_dofs // 3), conn)
    (tmp_path / "tet.inp").write_text(
        deck_text(fe.coords, conn, "C3D10", nsets={"RIM": rim}), encoding="utf-8"
    )
    m = fe.material
    text = TET_TOML.format(e=m.youngs_modulus, nu=m.poisson_ratio, rho=m.density)
    text = text.replace('pressure_set = "INNER"', "").replace("pressure_pa = 5.0e4", "")
    (tmp_path / "tet.toml").write_text(text, encoding="utf-8")
    model = build_model(load_preset(tmp_path / "tet.toml"))
    ours = np.sort(compute_modes(model, n_modes=30).frequencies_hz)
    deck, nodes = section_deck(model, n_modes=30)
    theirs = np.sort(run_ccx(deck, nodes).frequencies_hz)
    assert_allclose(ours, theirs, rtol=1e-5)


def test_native_c3d10_preset_pipeline(tmp_path, torus_lattice):
    """The whole pipeline on a C3D10 mesh preset: inflation (the pressure faces are the cavity's
    6-node triangles: the inflated tyre grows), the loaded state on the road (tread triangles
    with positive road springs, the patch carries the load) and its modes."""
    from tyremodal.solver.pipeline import modal_basis
    from tyremodal.solver.static.equilibrium import solve_inflation

    fe, _ = torus_lattice
    grid = fe.mesh.grid
    conn = lattice_cells(grid, "C3D10", periodic=True)
    rim = np.intersect1d(np.unique(fe.fixed_dofs // 3), conn)
    inner = np.intersect1d(grid[:, :, 0].ravel(), conn)
    (tmp_path / "tet.inp").write_text(
        deck_text(fe.coords, conn, "C3D10", nsets={"RIM": rim, "INNER": inner}), encoding="utf-8"
    )
    m = fe.material
    (tmp_path / "tet.toml").write_text(
        TET_TOML.format(e=m.youngs_modulus, nu=m.poisson_ratio, rho=m.density), encoding="utf-8"
    )
    p = load_preset(tmp_path / "tet.toml")
    model = build_model(p)
    assert model.pressure_surface.nodes.shape[1] == 6 and model.tread_surface.shape[1] == 6
    state = solve_inflation(model, pressure=p.pressure)
    r0 = np.hypot(model.coords[:, 0], model.coords[:, 1])
    crown = model.tread_nodes
    x = model.coords[crown] + state.displacement[crown]
    growth = np.hypot(x[:, 0], x[:, 1]) - r0[crown]
    assert (growth > 0).all()
    loaded = modal_basis(str(tmp_path / "tet.toml"), n_modes=8, load=1500.0, use_cache=False)
    assert loaded.frequencies_hz.size == 8 and (np.diff(loaded.frequencies_hz) >= 0).all()
    rest = modal_basis(str(tmp_path / "tet.toml"), n_modes=8, use_cache=False)
    assert not np.allclose(loaded.frequencies_hz, rest.frequencies_hz, rtol=1e-3)


TET_TOML = """
[model]
name = "torus-tet10"
kind = "mesh"

[mesh]
mesh_file = "tet.inp"
rim_set = "RIM"
pressure_set = "INNER"

[materials.EALL]
youngs_modulus_pa = {e!r}
poisson_ratio = {nu!r}
density_kg_m3 = {rho!r}

[inflation]
pressure_pa = 5.0e4
"""


def test_element_option_native_or_upgrade27(tmp_path, torus_lattice):
    """A C3D20 deck: ``element = "native"`` computes 20-node elements (20-node DOF count),
    ``"upgrade27"`` (the default) the completed 27-node ones; a bad value is refused by the
    schema with the allowed values named, from the file and from an override."""
    fe, _ = torus_lattice
    conn = lattice_cells(fe.mesh.grid, "C3D20", periodic=True)
    rim = np.intersect1d(np.unique(fe.fixed_dofs // 3), conn)
    inner = np.intersect1d(fe.mesh.grid[:, :, 0].ravel(), conn)
    (tmp_path / "tet.inp").write_text(
        deck_text(fe.coords, conn, "C3D20", nsets={"RIM": rim, "INNER": inner}), encoding="utf-8"
    )
    m = fe.material
    text = TET_TOML.format(e=m.youngs_modulus, nu=m.poisson_ratio, rho=m.density)
    (tmp_path / "a.toml").write_text(text, encoding="utf-8")
    up = load_preset(tmp_path / "a.toml")
    assert up.element == "upgrade27" and up.nodes == fe.mesh.nnodes
    nat = up.with_options(element="native")
    assert nat.nodes == np.unique(conn).size
    model = build_model(nat)
    assert model.ndof == 3 * np.unique(conn).size and model.pressure_surface.nodes.shape[1] == 8
    # the road on 8-node tread faces: positive springs everywhere (the lumped areas)
    from tyremodal.solver.static.road_contact import road_for

    road = road_for(model)
    assert model.tread_surface.shape[1] == 8 and (road.stiffness > 0).all()
    bad = text.replace('rim_set = "RIM"', 'rim_set = "RIM"\nelement = "serendipity"')
    (tmp_path / "b.toml").write_text(bad, encoding="utf-8")
    allowed = r"mesh\.element = 'serendipity' must be \"upgrade27\" or \"native\""
    with pytest.raises(PresetError, match=allowed):
        load_preset(tmp_path / "b.toml")
    with pytest.raises(PresetError, match=r"mesh\.element = 'C3D20' must be"):
        up.with_options(element="C3D20")


def _tet_deck(tmp_path, rows, etype="C3D10", extra=""):
    x, grid, _ = _brick(1)
    conn = lattice_cells(grid, "C3D10", periodic=False)
    text = deck_text(x, conn, "C3D10", nsets={"BOTTOM": grid[:, :, 0].ravel()})
    text = text.replace("TYPE=C3D10", f"TYPE={etype}")
    head, _, tail = text.partition(f"*ELEMENT, TYPE={etype}, ELSET=EALL\n")
    body = tail.split("*NSET")[0].splitlines()
    path = tmp_path / "bad.inp"
    new = body[:rows] if rows else body
    path.write_text(
        head + f"*ELEMENT, TYPE={etype}, ELSET=EALL\n" + "\n".join(new) + "\n" + extra
        + "*NSET" + tail.split("*NSET", 1)[1], encoding="utf-8",
    )  # fmt: skip
    return path, x, conn


def test_malformed_native_decks(tmp_path):
    """Each malformed case names the file, the line or element, and what is wrong."""
    path, x, conn = _tet_deck(tmp_path, 0, etype="C3D4")
    with pytest.raises(InteropError, match=r"bad\.inp, line \d+: element type C3D4 is not"):
        read_inp(path)
    path, *_ = _tet_deck(tmp_path, 0, extra="*ELEMENT, TYPE=C3D20, ELSET=EALL\n")
    with pytest.raises(InteropError, match=r"line \d+: element type C3D20 after C3D10: one type"):
        read_inp(path)
    path, *_ = _tet_deck(tmp_path, 0, etype="C3D10")
    head = "*ELEMENT, TYPE=C3D10, ELSET=EALL\n1, "
    text = path.read_text().replace(head, head + "1, ", 1)  # element 1 with 11 nodes
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InteropError, match="element 1 has 11 nodes, C3D10 needs 10"):
        read_inp(path)
    # a folded element: two corners swapped
    bad = conn.copy()
    bad[0, [0, 1]] = bad[0, [1, 0]]
    (tmp_path / "fold.inp").write_text(
        deck_text(x, bad, "C3D10", nsets={"BOTTOM": [0]}), encoding="utf-8"
    )
    with pytest.raises(InteropError, match=r"fold\.inp, line \d+: element 1: its isoparametric"):
        native_solid_model(tmp_path / "fold.inp", materials={"EALL": MAT}, rim="BOTTOM")
    # the 27-node path refuses tetrahedra with the native function named
    (tmp_path / "ok.inp").write_text(
        deck_text(x, conn, "C3D10", nsets={"BOTTOM": [0]}), encoding="utf-8"
    )
    with pytest.raises(InteropError, match="compute them natively"):
        solid_model(tmp_path / "ok.inp", materials={"EALL": MAT}, rim="BOTTOM")
    with pytest.raises(InteropError, match=r"\*NSET RIM does not exist \(the file has: BOTTOM"):
        native_solid_model(tmp_path / "ok.inp", materials={"EALL": MAT}, rim="RIM")


def test_revolved_section_reduced_to_c3d20_and_c3d8():
    """The revolved C3D27 deck as C3D20 (face and centre nodes dropped) and C3D8 (corners):
    the same elements and sets on fewer nodes, each computed natively; the node counts are
    those of the lattices (analytic: per section node of the CAX8 mesh, 2 planes per element
    around for its midside nodes, and also the half-way planes for its corners)."""
    from tyremodal.solver.interop.hex_upgrade import reduce_c3d27
    from tyremodal.solver.interop.revolve import revolve_section
    from tyremodal.solver.presets import assets_dir

    section = read_inp(assets_dir() / "sections" / "passenger-205-55r16.inp")
    around = 6
    deck27 = revolve_section(section, elements=around)
    corners = np.unique(section.connectivity[:, :4])
    mids = np.unique(section.connectivity[:, 4:8])
    for etype, nodes in (
        ("C3D20", corners.size * 2 * around + mids.size * around),
        ("C3D8", corners.size * around),
    ):
        deck = reduce_c3d27(deck27, etype)
        assert deck.element_type == etype and deck.nodes.labels.size == nodes
        assert np.array_equal(deck.element_labels, deck27.element_labels)
        assert set(deck.nsets["BEAD"]) <= set(deck.nodes.labels.tolist())
        mats = {name: MAT for name in ("TREAD", "SIDEWALL")}
        sm = native_solid_model(deck, materials=mats, rim="BEAD")
        assert sm.element == etype and sm.tread_nodes.size > 0
    with pytest.raises(ValueError, match="not a C3D27 deck"):
        reduce_c3d27(section, "C3D20")
