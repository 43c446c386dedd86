"""Imported K and M (Abaqus ``.mtx`` in both formats, Matrix Market) and their modal basis.

The round trip writes our own tyre-ring tangent stiffness and mass as files, reads them back
with a node table, and computes the modes from them: they must be ours (cross-method: the same
eigenproblem through two code paths). Each malformed file has its message checked.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.matrices import (
    InteropError,
    NodeTable,
    basis_from_matrices,
    read_abaqus_mtx,
    read_inp_nodes,
    read_matrix_market,
    read_node_csv,
    write_abaqus_mtx,
)
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.rotating import rotating_model
from tyremodal.solver.static.equilibrium import solve_inflation

N_MODES = 21  # the tyre-ring's n = 0 singleton and ten complete pairs n = 1..10


@pytest.fixture(scope="module")
def ring():
    fe = build_model(load_preset("tyre-ring"))
    state = solve_inflation(fe)
    basis = compute_modes(fe, state, n_modes=N_MODES, method="splu")
    return fe, state, basis


def _write_csv(path, labels, coords):
    lines = ["label,x,y" + (",z" if coords.shape[1] == 3 else "")]
    lines += [
        ",".join([str(k), *(f"{v:.17e}" for v in x)]) for k, x in zip(labels, coords, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("fmt", ["matrix input", "coordinate"])
def test_mtx_round_trip_gives_our_modes(ring, tmp_path, fmt):
    fe, state, native = ring
    labels = 10 + 3 * np.arange(fe.coords.shape[0])  # labels need not be 1..n
    _write_csv(tmp_path / "nodes.csv", labels, fe.coords)
    nodes = read_node_csv(tmp_path / "nodes.csv")
    assert_allclose(nodes.coords, fe.coords, rtol=0, atol=0)
    write_abaqus_mtx(tmp_path / "K.mtx", state.tangent, nodes=nodes, fmt=fmt)
    write_abaqus_mtx(tmp_path / "M.mtx", fe.mass, nodes=nodes, fmt=fmt)
    K = read_abaqus_mtx(tmp_path / "K.mtx", nodes=nodes)
    M = read_abaqus_mtx(tmp_path / "M.mtx", nodes=nodes)
    # golden: 17 digits are exact; our M is symmetric to round-off only (the lower triangle wins)
    assert abs(K - state.tangent).max() <= 1e-15 * abs(state.tangent).max()
    assert abs(M - fe.mass).max() <= 1e-15 * abs(fe.mass).max()
    basis = basis_from_matrices(K, M, nodes=nodes, n_modes=N_MODES, name="file")
    assert_allclose(basis.omega, native.omega, rtol=1e-10)  # cross-method
    # shapes: the same subspace per frequency (pairs may come out rotated within themselves)
    q = native.shapes.T @ (fe.mass @ basis.shapes)
    assert_allclose(q.T @ q, np.eye(N_MODES), atol=1e-9)
    assert_allclose(basis.shapes.T @ (fe.mass @ basis.shapes), np.eye(N_MODES), atol=1e-10)
    assert (basis.n == native.n).all() and basis.direction == native.direction
    assert_allclose(
        basis.rotating.spin, q.T @ native.rotating.spin @ q, atol=1e-9
    )  # spin operator, same frame
    with pytest.raises(ValueError, match="no convective operators"):
        rotating_model(basis, 10.0)


def test_matrix_market_and_inp_nodes(ring, tmp_path):
    fe, state, native = ring
    inp = ["*HEADING", "ring", "*NODE, NSET=ALL"]
    inp += [f"{i + 1}, {x:.17e}, {y:.17e}" for i, (x, y) in enumerate(fe.coords)]
    inp += ["*ELEMENT, TYPE=CPS8, ELSET=E", "1, 1, 2, 3, 4, 5, 6, 7, 8"]
    (tmp_path / "ring.inp").write_text("\n".join(inp) + "\n")
    nodes = read_inp_nodes(tmp_path / "ring.inp")
    assert nodes.labels.size == fe.coords.shape[0]
    scipy.io.mmwrite(str(tmp_path / "K.mtx"), state.tangent, symmetry="symmetric")
    scipy.io.mmwrite(str(tmp_path / "M.mtx"), fe.mass)  # general storage: checked symmetric
    K = read_matrix_market(tmp_path / "K.mtx")
    M = read_matrix_market(tmp_path / "M.mtx")
    basis = basis_from_matrices(K, M, nodes=nodes, n_modes=N_MODES)
    assert_allclose(basis.omega, native.omega, rtol=1e-10)  # cross-method
    asym = sp.csr_matrix(fe.mass, copy=True)
    asym[0, 2] += 1e-3 * abs(asym).max()
    scipy.io.mmwrite(str(tmp_path / "A.mtx"), asym)
    with pytest.raises(InteropError, match=r"A\.mtx, entry \(1, 3\): the matrix is not symmetric"):
        read_matrix_market(tmp_path / "A.mtx")


def test_axle_frame_and_clamp():
    """A 3D spring-mass wheel turned so its axle is along x: labels are in the axle frame."""
    rng = np.random.default_rng(3)
    n = 24
    beta = 2 * np.pi * np.arange(n) / n
    coords = np.column_stack([np.zeros(n), 0.3 * np.cos(beta), 0.3 * np.sin(beta)])  # axle x
    nodes = NodeTable(labels=np.arange(1, n + 1), coords=coords)
    k = sp.random(3 * n, 3 * n, density=0.05, random_state=rng)
    K = (k @ k.T + sp.identity(3 * n) * 10.0).tocsr()
    M = sp.identity(3 * n, format="csr")
    basis = basis_from_matrices(
        K, M, nodes=nodes, n_modes=6, axis=(2.0, 0, 0), centre=(5.0, 0, 0), fixed_dofs=[0, 1, 2]
    )
    assert_allclose(basis.coords[:, 2], -5.0, rtol=1e-15)  # axial position from the centre
    assert_allclose(np.hypot(basis.coords[:, 0], basis.coords[:, 1]), 0.3, rtol=1e-14)
    assert basis.tread_nodes.size == n
    assert_allclose(basis.shapes[:3], 0.0, atol=0.0)  # clamped
    with pytest.raises(ValueError, match="axis must be a non-zero vector"):
        basis_from_matrices(K, M, nodes=nodes, n_modes=6, axis=(0, 0, 0))
    with pytest.raises(ValueError, match=r"n_modes 80 is out of range \[1, 70\]"):
        basis_from_matrices(K, M, nodes=nodes, n_modes=80)


NODES3 = NodeTable(labels=np.array([1, 2, 7]), coords=np.eye(3), source="nodes.csv")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1,1, 1,1, 2.0\n99,1, 1,1, 1.0\n", "m.mtx, line 2: node 99 is not in the node table"),
        ("1,1, 1,1, 2.0\n2,4, 1,1, 1.0\n", "m.mtx, line 2: DOF 4 of node 2 is out of range [1, 3]"),
        ("1,1, 1,1, nan\n", "m.mtx, line 1: matrix entry: NaN or inf"),
        ("1,1, 1,1, 2.0\n1,2,3,4\n", "m.mtx, line 2: expected 5 fields"),
        ("1,1, 1,1, 2.0\n1, 1, 2.0\n", "m.mtx, line 2: a coordinate line in a matrix input file"),
        ("** c\n1,1, 1,1, 2.0\n1,1, 1,1, 3.0\n", "m.mtx, line 3: entry (1, 1) is stored twice"),
        (
            "1,1, 1,1, 2.0\n2,1, 1,1, 1.0\n1,1, 2,1, 1.5\n",
            "m.mtx, line 3: the matrix is not symmetric: entries (1, 4) and (4, 1) differ by 0.5",
        ),
        ("1, 1, 2.0\n10, 1, 1.0\n", "m.mtx, line 2: equation (10, 1) is out of range [1, 9]"),
        ("** nothing\n", "m.mtx: no matrix entries found"),
    ],
)
def test_malformed_mtx(tmp_path, text, message):
    (tmp_path / "m.mtx").write_text(text)
    with pytest.raises(InteropError) as exc:
        read_abaqus_mtx(tmp_path / "m.mtx", nodes=NODES3)
    assert message in str(exc.value)
    assert str(tmp_path / "m.mtx") in str(exc.value)


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("n.csv", "label,x,y\n1,0,0\n2,1\n", "n.csv, line 3: expected label, x, y[, z], got 2"),
        ("n.csv", "1,0,0\n1,1,0\n", "n.csv: node 1 is defined twice (line 1 and line 2)"),
        ("n.csv", "1,0,0\n2,nan,0\n", "n.csv, line 2: node 2: NaN or inf"),
        ("n.csv", "1,0,0\n2.5,1,0\n", "n.csv, line 2: node label '2.5' is not an integer"),
        ("n.inp", "*NODE\n1, 0, 0, 0\n2, 1, 0\n", "n.inp: nodes have different numbers of coord"),
        ("n.inp", "*NODE\n1, 0\n", "n.inp, line 2: a node needs a label and 2 or 3 coordinates"),
        ("n.inp", "*ELEMENT\n1, 2, 3\n", "n.inp: no nodes found"),
        ("n.inp", "*NODE, SYSTEM=C\n1, 0, 0\n", "n.inp, line 1: *NODE with a non-rectangular"),
    ],
)
def test_malformed_node_tables(tmp_path, name, text, message):
    (tmp_path / name).write_text(text)
    reader = read_node_csv if name.endswith(".csv") else read_inp_nodes
    with pytest.raises(InteropError) as exc:
        reader(tmp_path / name)
    assert message in str(exc.value)
