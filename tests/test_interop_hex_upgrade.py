"""8- and 20-node hexahedral decks completed to 27 nodes
(:mod:`tyremodal.solver.interop.hex_upgrade`).

A C3D8 brick passes the patch test (a linear displacement field gives zero force at its interior
nodes) and has the exact mass; the C3D20 deck of our coarse seed-torus (its face and centre nodes
dropped) completed again gives modes close to the native model's (the face centres come back on
the serendipity map instead of the exact circle: O(h³) geometry); malformed decks are refused.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.elasticity import Material
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.hex_upgrade import upgrade_to_c3d27
from tyremodal.solver.interop.inp_mesh import read_inp, solid_basis, solid_model, write_inp_hex27
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.presets import load_preset

MAT = Material(2.0e8, 0.3, 1000.0)


def _deck_text(coords, conn, etype, *, nsets=None):
    used = np.unique(conn)
    out = ["*NODE, NSET=NALL"]
    out += [f"{n + 1}, {coords[n, 0]:.17e}, {coords[n, 1]:.17e}, {coords[n, 2]:.17e}" for n in used]
    out.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    for e, row in enumerate(conn + 1, 1):
        labels = [str(v) for v in row]
        out.append(f"{e}, " + ", ".join(labels[:15]) + ("," if len(labels) > 15 else ""))
        if len(labels) > 15:
            out.append(", ".join(labels[15:]))
    for name, nodes in (nsets or {}).items():
        out.append(f"*NSET, NSET={name}")
        out += [", ".join(str(v + 1) for v in nodes[i : i + 16]) for i in range(0, len(nodes), 16)]
    return "\n".join(out) + "\n"


def _brick():
    """2 × 2 × 2 C3D8 elements on [0, 2]³, the centre node moved off the lattice."""
    g = np.arange(3.0)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    idx = np.arange(27).reshape(3, 3, 3)
    x[idx[1, 1, 1]] += [0.13, -0.07, 0.05]
    conn = []
    for i in range(2):
        for j in range(2):
            for k in range(2):
                c = idx[i : i + 2, j : j + 2, k : k + 2]
                conn.append([c[0, 0, 0], c[1, 0, 0], c[1, 1, 0], c[0, 1, 0],
                             c[0, 0, 1], c[1, 0, 1], c[1, 1, 1], c[0, 1, 1]])  # fmt: skip
    bottom = idx[:, :, 0].ravel()
    return x, np.array(conn), bottom


def test_c3d8_brick_patch_test_and_mass(tmp_path):
    x, conn, bottom = _brick()
    path = tmp_path / "brick.inp"
    path.write_text(_deck_text(x, conn, "C3D8", nsets={"BOTTOM": bottom}), encoding="utf-8")
    deck = upgrade_to_c3d27(read_inp(path))
    assert deck.element_type == "C3D27" and deck.connectivity.shape == (8, 27)
    assert deck.nodes.labels.size == 5**3  # the 27-node lattice of 2 × 2 × 2 elements
    sm = solid_model(deck, materials={"EALL": MAT}, rim="BOTTOM")
    # analytic: mass = ρ V (the trilinear map keeps the volume, 8 m³)
    e = np.zeros(sm.mass.shape[0])
    e[0::3] = 1.0
    assert_allclose(e @ sm.mass @ e, MAT.density * 8.0, rtol=1e-12)
    # analytic (patch test): a linear field u = A X has zero internal force at interior nodes
    a = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [0.0, 3e-4, 1.5e-3]])
    u = (sm.coords @ a.T).ravel()
    f = (sm.stiffness @ u).reshape(-1, 3)
    inner = np.all((sm.coords > 1e-9) & (sm.coords < 2 - 1e-9), axis=1)
    assert inner.sum() == 27
    assert np.abs(f[inner]).max() <= 1e-9 * np.abs(f).max()
    # the bottom set gained its mid-edge and face nodes (whole 9-node faces clamped)
    assert sm.fixed_dofs.size == 3 * 25


def test_c3d20_torus_deck_completed_gives_the_native_modes(tmp_path):
    preset = load_preset("seed-torus").with_options(
        circumferential_elements=12, section_elements=12
    )
    fe = build_model(preset)
    native = compute_modes(fe, n_modes=16)
    p27 = tmp_path / "torus27.inp"
    write_inp_hex27(p27, mesh=fe.mesh, elsets={}, nsets={"RIM": np.unique(fe.fixed_dofs // 3)})
    d27 = read_inp(p27)
    pos = d27.nodes.positions()
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(d27.connectivity)[:, :20]
    rim = np.intersect1d(np.unique(fe.fixed_dofs // 3), conn)
    p20 = tmp_path / "torus20.inp"
    p20.write_text(_deck_text(fe.coords, conn, "C3D20", nsets={"RIM": rim}), encoding="utf-8")
    deck = upgrade_to_c3d27(read_inp(p20))
    sm = solid_model(deck, materials={"EALL": fe.material}, rim="RIM")
    assert sm.coords.shape == fe.coords.shape and sm.fixed_dofs.size == fe.fixed_dofs.size
    f = solid_basis(sm, n_modes=16).frequencies_hz
    # cross-method: the native 27-node mesh vs its C3D20 nodes completed on the serendipity map
    # (face centres O(h³) off the circle; measured 4.3e-4)
    assert_allclose(f, native.frequencies_hz, rtol=2e-3)


@pytest.mark.parametrize(
    ("etype", "nodes", "message"),
    [
        ("C3D20", 19, "element 1 has 19 nodes, C3D20 needs 20"),
        ("C3D8", 9, "element 1 has 9 nodes, C3D8 needs 8"),
    ],
)
def test_malformed_hex_decks(tmp_path, etype, nodes, message):
    x, conn, _ = _brick()
    row = np.resize(conn[0], nodes)
    path = tmp_path / "bad.inp"
    path.write_text(_deck_text(x, row[None, :], etype), encoding="utf-8")
    with pytest.raises(InteropError, match=message):
        read_inp(path)


def test_solid_model_asks_for_the_completion(tmp_path):
    x, conn, bottom = _brick()
    path = tmp_path / "brick.inp"
    path.write_text(_deck_text(x, conn, "C3D8", nsets={"BOTTOM": bottom}), encoding="utf-8")
    with pytest.raises(InteropError, match="complete them to C3D27 first"):
        solid_model(read_inp(path), materials={"EALL": MAT}, rim="BOTTOM")
