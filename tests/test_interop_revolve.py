"""An axisymmetric CAX8 section revolved into C3D27 solids.

The seed-torus's own section (its wall as 8-node quadrilaterals at β = 0) revolved with the
same number of elements around must give the native torus: the revolved node positions are the
native ones (the serendipity centre of a section element whose wall edges are straight is the
native centre node), so the modes agree to solver precision.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.inp_mesh import read_inp, solid_basis, solid_model
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.interop.revolve import revolve_section
from tyremodal.solver.presets import load_preset

N_C, N_S = 12, 8


def _section_deck(path, fe, *, element_type="CAX8"):
    grid = fe.mesh.grid[0]  # (nI, nK) at β = 0: x = r, z = axial
    nI, nK = grid.shape
    label = -np.ones((nI, nK), dtype=int)
    lines = ["*HEADING", "seed-torus section", "*NODE, NSET=ALL"]
    n = 0
    for i in range(nI):
        for k in range(nK):
            x = fe.coords[grid[i, k]]
            corner = i % 2 == 0 and k % 2 == 0
            if corner or (element_type == "CAX8" and (i % 2 == 0 or k % 2 == 0)):
                n += 1
                label[i, k] = n
                lines.append(f"{n}, {x[0]:.17e}, {x[2]:.17e}")
    lines.append(f"*ELEMENT, TYPE={element_type}, ELSET=TYRE")
    e = 0
    for i in range(0, nI - 1, 2):
        for k in range(0, nK - 1, 2):
            e += 1
            c = [label[i, k], label[i + 2, k], label[i + 2, k + 2], label[i, k + 2]]
            m = [label[i + 1, k], label[i + 2, k + 1], label[i + 1, k + 2], label[i, k + 1]]
            lines.append(", ".join(str(v) for v in [e, *c, *(m if element_type == "CAX8" else [])]))
    rim = sorted({int(v) for v in np.r_[label[0], label[-1]] if v > 0})
    lines.append("*NSET, NSET=RIM")
    lines += [", ".join(str(v) for v in rim[i : i + 16]) for i in range(0, len(rim), 16)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def torus():
    preset = load_preset("seed-torus").with_options(
        circumferential_elements=N_C, section_elements=N_S
    )
    return build_model(preset)


def test_revolved_section_is_the_torus(torus, tmp_path):
    fe = torus
    section = read_inp(_section_deck(tmp_path / "section.inp", fe))
    deck = revolve_section(section, elements=N_C)
    sm = solid_model(deck, materials={"TYRE": fe.material}, rim="RIM")
    assert sm.coords.shape == fe.coords.shape
    # the same node cloud (order differs)
    key = np.lexsort(np.round(sm.coords, 12).T)
    ref = np.lexsort(np.round(fe.coords, 12).T)
    assert_allclose(sm.coords[key], fe.coords[ref], rtol=0, atol=1e-14)
    assert sm.fixed_dofs.size == fe.fixed_dofs.size
    native = compute_modes(fe, n_modes=16)
    basis = solid_basis(sm, n_modes=16)
    assert_allclose(basis.omega, native.omega, rtol=1e-8)  # cross-method: native cyclic solver
    assert (basis.n == native.n).all()


def test_cax4_section_revolves_with_straight_edges(torus, tmp_path):
    """CAX4: straight-sided section elements (midsides and centres on the bilinear map)."""
    section = read_inp(_section_deck(tmp_path / "s4.inp", torus, element_type="CAX4"))
    deck = revolve_section(section, elements=N_C)
    sm = solid_model(deck, materials={"TYRE": torus.material}, rim="RIM")
    assert sm.coords.shape == torus.coords.shape  # one 9-node section quad per CAX4
    e = np.zeros(sm.mass.shape[0])
    e[0::3] = 1.0
    ratio = (e @ (sm.mass @ e)) / torus.total_mass()
    # analytic (Pappus): volume of the revolved polygonal section over that of the curved one;
    # both solids share the quadratic interpolation around the axle, hence rtol 1e-3
    p = torus.preset
    rc, ro = p.tube_centre_radius, p.tube_radius
    ri, psi_m = ro - p.wall_thickness, np.pi - p.rim_half_angle
    psi = np.linspace(-psi_m, psi_m, N_S + 1)
    polygon = 0.0
    for a, b in itertools.pairwise(psi):
        q = np.array([(ri, a), (ri, b), (ro, b), (ro, a)])
        x, y = rc + q[:, 0] * np.cos(q[:, 1]), q[:, 0] * np.sin(q[:, 1])
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        area = 0.5 * cross.sum()
        polygon += 2 * np.pi * abs(area) * ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    exact = 2 * np.pi * (rc * (ro**2 - ri**2) * psi_m + 2 * (ro**3 - ri**3) / 3 * np.sin(psi_m))
    assert_allclose(ratio, polygon / exact, rtol=1e-3)


def test_bad_sections(torus, tmp_path):
    path = _section_deck(tmp_path / "s.inp", torus)
    text = path.read_text().splitlines()
    text[3] = "1, -0.01, 0.0"
    (tmp_path / "axis.inp").write_text("\n".join(text) + "\n")
    with pytest.raises(InteropError, match=r"axis\.inp: node 1 lies at r = -0\.01 m"):
        revolve_section(read_inp(tmp_path / "axis.inp"), elements=N_C)
    with pytest.raises(InteropError, match="CAX8 elements are an axisymmetric section"):
        solid_model(path, materials={"TYRE": torus.material}, rim="RIM")
    with pytest.raises(ValueError, match=r"elements 2 is out of range \[3, 2000\]"):
        revolve_section(read_inp(path), elements=2)


@pytest.mark.slow
def test_shipped_passenger_section():
    """The 205/55 R16 section asset revolves into a clamped solid with axisymmetric modes."""
    from pathlib import Path

    from tyremodal.solver.fe.elasticity import Material

    path = Path(__file__).parents[1] / "assets" / "sections" / "passenger-205-55r16.inp"
    section = read_inp(path)
    r = section.nodes.coords[:, 0]
    assert_allclose([r.min(), r.max()], [0.2119, 0.3170], atol=1e-4)  # golden: the asset
    deck = revolve_section(section, elements=12)
    sm = solid_model(
        deck,
        materials={
            "TREAD": Material(2.0e8, 0.45, 1200.0),
            "SIDEWALL": Material(3.0e7, 0.45, 1100.0),
        },
        rim="BEAD",
    )
    assert sm.tread_nodes.size == 24 and sm.materials == ("TREAD", "SIDEWALL")
    assert_allclose(np.hypot(*sm.coords[sm.tread_nodes, :2].T), 0.3170, atol=1e-4)
    basis = solid_basis(sm, n_modes=8)
    f = basis.frequencies_hz
    assert (f > 1.0).all()  # clamped at the bead: no rigid-body modes
    # analytic: an axisymmetric solid has its n ≥ 1 modes in degenerate pairs
    pairs, i = [], 0
    while i < len(f) - 1:
        if basis.n[i] == basis.n[i + 1] > 0:
            pairs.append((i, i + 1))
            i += 2
        else:
            i += 1
    assert len(pairs) >= 3
    for i, j in pairs:
        assert_allclose(f[i], f[j], rtol=1e-8)
