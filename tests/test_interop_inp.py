"""A 3D solid from an Abaqus/CalculiX deck of C3D27 elements: sets, rim, tread, modes.

The deck of our own (coarse) seed-torus mesh, read back, must give the native model's matrices
and modes; each malformed deck has its message checked.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.inp_mesh import read_inp, solid_basis, solid_model, write_inp_hex27
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.presets import load_preset

N_MODES = 20


@pytest.fixture(scope="module")
def torus(tmp_path_factory):
    preset = load_preset("seed-torus").with_options(
        circumferential_elements=12, section_elements=12
    )
    fe = build_model(preset)
    nel = fe.mesh.skfem_mesh.nelements
    rim = np.unique(fe.fixed_dofs // 3)
    path = tmp_path_factory.mktemp("inp") / "torus.inp"
    half = np.arange(nel) < nel // 2
    write_inp_hex27(
        path,
        mesh=fe.mesh,
        elsets={"TREADSIDE": np.flatnonzero(half), "OTHER": np.flatnonzero(~half)},
        nsets={"RIM": rim},
    )
    return fe, path


@pytest.mark.slow  # 48 s wall in the quick run at load 16-19 (2 shared cores)
def test_deck_of_our_torus_gives_our_modes(torus):
    fe, path = torus
    native = compute_modes(fe, n_modes=N_MODES)  # its own pipeline (cyclic solver)
    mat = fe.material
    sm = solid_model(path, materials={"treadside": mat, "other": mat}, rim="rim")
    ours = sm.node_labels - 1  # labels were native index + 1
    assert sorted(ours.tolist()) == list(range(fe.coords.shape[0]))
    assert_allclose(sm.coords, fe.coords[ours], rtol=0, atol=1e-15)
    dof = (3 * ours[:, None] + np.arange(3)).ravel()
    Kn = fe.stiffness[dof][:, dof]
    assert abs(sm.stiffness - Kn).max() <= 1e-12 * abs(Kn).max()  # same element code
    assert abs(sm.mass - fe.mass[dof][:, dof]).max() <= 1e-12 * abs(fe.mass).max()
    assert_allclose(np.sort(dof[sm.fixed_dofs]), fe.fixed_dofs)
    basis = solid_basis(sm, n_modes=N_MODES)
    assert_allclose(basis.omega, native.omega, rtol=1e-8)  # cross-method: cyclic vs full splu
    assert (basis.n == native.n).all() and basis.direction == native.direction
    assert sorted(ours[sm.tread_nodes].tolist()) == sorted(fe.tread_nodes.tolist())


def test_materials_by_element_set(torus):
    fe, path = torus
    soft = dataclasses.replace(fe.material, density=2 * fe.material.density)
    sm = solid_model(path, materials={"TREADSIDE": fe.material, "OTHER": soft}, rim="RIM")
    deck = read_inp(path)
    other = np.isin(deck.element_labels, deck.elsets["OTHER"])
    assert other.sum() == deck.element_labels.size // 2
    # analytic: the x-translation mass is Σ ρ V, the OTHER half at twice the density
    e = np.zeros(sm.mass.shape[0])
    e[0::3] = 1.0
    m_native = fe.total_mass()
    assert_allclose(e @ (sm.mass @ e), 1.5 * m_native, rtol=1e-12)  # the halves are congruent
    assert (sm.material_of_element == other.astype(int)).all()


def _deck(torus, tmp_path, edit):
    _, path = torus
    lines = path.read_text().splitlines()
    lines = edit(lines)
    out = tmp_path / "bad.inp"
    out.write_text("\n".join(lines) + "\n")
    return out


def _line_of(lines, prefix):
    return next(i for i, s in enumerate(lines) if s.startswith(prefix))


def _first_element(lines):
    return _line_of(lines, "*ELEMENT") + 1


def _set(lines, i, text):
    lines[i] = text
    return lines


def _swap_corners(lines):
    i = _first_element(lines)
    f = lines[i].split(", ")
    f[1], f[7] = f[7], f[1]  # corners 1 and 7 of element 1
    lines[i] = ", ".join(f)
    return lines


def _element_row(lines, i):
    return [f.strip() for f in (lines[i] + lines[i + 1]).split(",") if f.strip()]


def _unshare_edge_node(lines):
    """Element 2 gets its own copy (node 99999) of a mid-edge node it shares with element 1."""
    i1 = _first_element(lines)
    i2 = i1 + 2
    shared = set(_element_row(lines, i1)[9:21])
    row = _element_row(lines, i2)
    k = next(j for j in range(9, 21) if row[j] in shared)
    node = next(s for s in lines if s.startswith(f"{row[k]}, "))
    row[k] = "99999"
    lines[i2], lines[i2 + 1] = ", ".join(row[:16]) + ",", ", ".join(row[16:])
    lines.insert(_line_of(lines, "*ELEMENT"), "99999, " + node.split(", ", 1)[1])
    return lines


CASES = [
    (
        lambda L: _set(L, _line_of(L, "*ELEMENT"), "*ELEMENT, TYPE=C3D8R, ELSET=EALL"),
        "line {el}: element type C3D8R is not supported (supported: C3D27, CAX8, CAX8R, CAX4",
    ),
    (
        lambda L: _set(L, _first_element(L), L[_first_element(L)].replace("1, ", "1, 99999, ", 1)),
        "line {first}: element 1 has 28 nodes, C3D27 needs 27",
    ),
    (
        lambda L: _set(L, _first_element(L), "1, 99999, " + L[_first_element(L)].split(", ", 2)[2]),
        "line {first}: element 1 refers to node 99999, which no *NODE defines",
    ),
    (
        lambda L: _set(L, 3, "1, nan, 0.0, 0.0"),
        "line 4: node 1: NaN or inf",
    ),
    (_swap_corners, "line {first}: element 1: its isoparametric map folds"),
    (_unshare_edge_node, "element 2 does not share its edge node 99999"),
]


@pytest.mark.parametrize(("edit", "message"), CASES)
def test_malformed_decks(torus, tmp_path, edit, message):
    _, path = torus
    lines = path.read_text().splitlines()
    el = _line_of(lines, "*ELEMENT") + 1
    bad = _deck(torus, tmp_path, edit)
    mat = torus[0].material
    with pytest.raises(InteropError) as exc:
        solid_model(bad, materials={"TREADSIDE": mat, "OTHER": mat}, rim="RIM")
    text = str(exc.value)
    assert str(bad) in text
    assert message.format(el=el, first=el + 1) in text


@pytest.mark.parametrize(
    ("materials", "rim", "message"),
    [
        (("TREADSIDE", "RUBBER"), "RIM", "*ELSET RUBBER does not exist (the file has: EALL, "),
        (("TREADSIDE", "OTHER"), "BEAD", "*NSET BEAD does not exist (the file has: NALL, RIM)"),
        (("TREADSIDE",), "RIM", "is in none of the material sets TREADSIDE"),
        (("EALL", "OTHER"), "RIM", "is in material sets EALL and OTHER"),
    ],
)
def test_bad_sets(torus, materials, rim, message):
    fe, path = torus
    with pytest.raises(InteropError) as exc:
        solid_model(path, materials={m: fe.material for m in materials}, rim=rim)
    assert str(path) in str(exc.value) and message in str(exc.value)
