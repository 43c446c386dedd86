"""Peer code: the shipped passenger section, revolved, against CalculiX on the same nodes.

Our model is the mesh preset ``assets/presets/passenger-205-55r16.toml`` (two materials by
element set, clamped at the bead). On 27-node Lagrange hexahedra (the default,
``element = "upgrade27"``) at rest, against CalculiX's C3D20 on the same nodes (the face and
centre nodes dropped, :func:`tyremodal.solver.interop.calculix.c3d20_of_c3d27`): the element
difference, circumferential, 3.5 % and 1.8 % below 250 Hz with 8 and 12 elements around.

With ``element = "native"`` our model is the same C3D20 mesh (the revolved CAX8 section's own
family, the 27-point Gauss rule of CalculiX's C3D20), and the codes agree to solver level:
at rest 2.6e-7, inflated (NLGEOM ``*STATIC`` under the cavity pressure, ``*FREQUENCY,
PERTURBATION``, CalculiX's doubled load stiffness halved by p/2 in its frequency step) 1.3e-5
below 400 Hz, and CalculiX's default against ours with the load stiffness doubled 3.4e-5
(12 around, measured; docs/validation/calculix-section.md). The tests run 8 around.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.solver.eigen.modes import compute_modes
from tyremodal.solver.fe.elasticity import Material
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.calculix import c3d20_of_c3d27, ccx_available, run_ccx, solid_deck
from tyremodal.solver.interop.calculix_section import pressure_faces, section_deck
from tyremodal.solver.interop.inp_mesh import read_inp, solid_model
from tyremodal.solver.interop.revolve import revolve_section
from tyremodal.solver.presets import assets_dir, load_preset
from tyremodal.solver.static.equilibrium import solve_inflation

needs_ccx = pytest.mark.skipif(ccx_available() is None, reason="CalculiX ccx is not installed")
N_MODES = 30
F_MAX_HZ = 250.0
PRESET = assets_dir() / "presets" / "passenger-205-55r16.toml"
N_REST = 60
N_INFLATED = 60
INFLATED_RTOL = 1e-4


def _compare(elements: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted frequencies (Hz) of ours and CalculiX's, below F_MAX_HZ."""
    p = load_preset(PRESET).with_options(pressure=0.0, revolve_elements=elements)
    fe = build_model(p)
    ours = np.sort(compute_modes(fe, n_modes=N_MODES).frequencies_hz)
    deck = revolve_section(read_inp(p.mesh_file), elements=elements)
    sm = solid_model(
        deck, materials={n: Material(e, nu, r) for n, e, nu, r in p.materials}, rim=p.rim_set
    )
    assert np.array_equal(sm.coords, fe.coords)  # the same nodes in the same order
    materials = [
        (np.flatnonzero(sm.material_of_element == m), e, nu, r)
        for m, (_, e, nu, r) in enumerate(p.materials)
    ]
    text, nodes = solid_deck(
        sm.coords,
        c3d20_of_c3d27(sm.coords, sm.connectivity),
        clamped=np.unique(sm.fixed_dofs // 3),
        pressure_elements=np.zeros(0, dtype=np.int64),
        materials=materials,
        n_modes=N_MODES,
        print_nodes=fe.tread_nodes,
    )
    theirs = np.sort(run_ccx(text, nodes).frequencies_hz)
    keep = theirs < F_MAX_HZ
    return ours[keep], theirs[keep]


@needs_ccx
@pytest.mark.slow
def test_revolved_section_against_calculix():
    diff = {}
    for elements in (8, 12):
        ours, theirs = _compare(elements)
        assert ours.size >= 20
        rel = ours / theirs - 1
        # peer code: the Lagrange element is the softer one (it has more nodes)
        assert (rel < 1e-4).all()
        diff[elements] = np.abs(rel).max()
    # peer code, first ten modes (to 83 Hz) at 12 around: measured ≤ 0.25 %
    assert np.abs(rel[:10]).max() < 5e-3
    # peer code below 250 Hz: measured 3.47 % (8 around) and 1.75 % (12 around)
    assert diff[12] < 0.02
    # the element difference converges: h² would give (8/12)² = 0.44, measured 0.50
    assert diff[12] < 0.6 * diff[8]


# ------------------------------------------------------------ the native 20-node element


def _native(elements: int, pressure: float):
    p = load_preset(PRESET).with_options(
        pressure=pressure, revolve_elements=elements, element="native"
    )
    return build_model(p)


def _ours(fe, pressure: float, n_modes: int, load_stiffness: float = 1.0):
    state = solve_inflation(fe, pressure=pressure, load_stiffness=load_stiffness)
    return state, np.sort(compute_modes(fe, state, n_modes=n_modes).frequencies_hz)


def test_section_deck_faces_and_refusals():
    """The deck's pressure loads are the model's cavity faces, each on its own element with
    the face number whose nodes it has (after the mirroring CalculiX's Jacobian needs); a
    model on 27-node elements is refused."""
    fe = _native(4, 1.0e5)
    element, face = pressure_faces(fe)
    assert element.size == fe.pressure_surface.nodes.shape[0] and set(face) <= set(range(1, 7))
    deck, printed = section_deck(fe, pressure=1.0e5, frequency_pressure=5.0e4, n_modes=5)
    conn = c3d20_of_c3d27(fe.coords, fe.mesh.cells)
    corners = {1: [0, 1, 2, 3], 2: [4, 7, 6, 5], 3: [0, 4, 5, 1], 4: [1, 5, 6, 2],
               5: [2, 6, 7, 3], 6: [3, 7, 4, 0]}  # fmt: skip
    for e, f, nodes in zip(element, face, fe.pressure_surface.nodes, strict=True):
        assert sorted(conn[e, corners[f]]) == sorted(nodes[:4])
    loads = re.findall(r"^\d+, P[1-6], (\S+)$", deck, flags=re.M)
    assert sorted(set(loads)) == ["100000", "50000"]  # the static step's p, then p/2
    assert len(loads) == 2 * element.size
    assert "*STEP, NLGEOM" in deck and "*STEP, PERTURBATION" in deck
    assert np.array_equal(printed, np.unique(fe.tread_nodes))
    with pytest.raises(ValueError, match="writes native C3D20 and C3D10 models"):
        torus = load_preset("seed-torus").with_options(
            circumferential_elements=8, section_elements=8
        )
        section_deck(build_model(torus))


@needs_ccx
@pytest.mark.slow
def test_native_c3d20_section_against_calculix_at_rest():
    """Peer code, same element and Gauss rule on the same nodes: the revolved section at rest
    (8 around; measured 2.6e-7 at 12 around, the .dat's printed digits)."""
    fe = _native(8, 0.0)
    ours = np.sort(compute_modes(fe, n_modes=N_REST).frequencies_hz)
    deck, nodes = section_deck(fe, n_modes=N_REST)
    theirs = np.sort(run_ccx(deck, nodes).frequencies_hz)
    keep = theirs < 400.0
    assert keep.sum() >= 30
    # peer code: solver-level agreement, ≪ the 0.5 %
    assert_allclose(ours[keep], theirs[keep], rtol=1e-5)


@needs_ccx
@pytest.mark.slow
def test_native_c3d20_section_inflated_against_calculix():
    """Peer code, the inflated section: NLGEOM *STATIC under the cavity pressure, then
    *FREQUENCY, PERTURBATION, on the same C3D20 mesh. With CalculiX's doubled load stiffness
    halved (p/2 in its frequency step) it gives our modes (consistent tangent); with its
    default, ours with the load stiffness doubled (docs/validation/calculix-inflation.md)."""
    p = 1.0e5
    fe = _native(8, p)
    state, ours = _ours(fe, p, N_INFLATED)
    deck, nodes = section_deck(fe, pressure=p, n_modes=N_INFLATED, frequency_pressure=p / 2)
    res = run_ccx(deck, nodes)
    theirs = np.sort(res.frequencies_hz)
    keep = theirs < 400.0
    assert keep.sum() >= 30
    # peer code below 400 Hz (48 modes): measured 1.30e-5, far inside the 0.5 %
    assert_allclose(ours[keep], theirs[keep], rtol=INFLATED_RTOL)
    # peer code: the inflated state itself (tread line), measured 1.0e-5 of the largest
    u = state.displacement[nodes]
    assert np.abs(res.static_displacement - u).max() < 1e-4 * np.abs(u).max()
    _, ours2 = _ours(fe, p, N_INFLATED, load_stiffness=2.0)
    deck, nodes = section_deck(fe, pressure=p, n_modes=N_INFLATED)
    default = np.sort(run_ccx(deck, nodes).frequencies_hz)
    keep = default < 400.0
    # peer code: CalculiX's default is ours with the load stiffness doubled (measured 3.4e-5);
    # against ours as it is (c = 1) it differs by up to 54 %
    assert_allclose(ours2[keep], default[keep], rtol=INFLATED_RTOL)
    assert np.abs(ours[keep] / default[keep] - 1).max() > 0.1


@pytest.mark.slow
def test_element_difference_27_vs_20_nodes():
    """Cross-method, ours against ours on the same nodes: the 27-node Lagrange element (the
    completed C3D20, ``element = "upgrade27"``) against the native 20-node one. The Lagrange
    element is the softer (more nodes, more modes of deformation); the difference shrinks with
    refinement around (docs/validation/calculix-section.md: below 100 Hz 0.55 %, 0.51 %, 0.27 %
    at 8, 12, 16 around; below 250 Hz 3.5 %, 3.2 %, 2.5 %)."""
    worst = {}
    for elements in (8, 16):
        f = {}
        for kind in ("upgrade27", "native"):
            p = load_preset(PRESET).with_options(
                pressure=0.0, revolve_elements=elements, element=kind
            )
            f[kind] = np.sort(compute_modes(build_model(p), n_modes=12).frequencies_hz)
        rel = f["upgrade27"] / f["native"] - 1
        assert (rel < 1e-6).all()
        worst[elements] = np.abs(rel).max()
    # measured 0.955 % (8 around, the 12 lowest modes reach 120 Hz) and 0.269 % (16 around)
    assert worst[8] < 0.015 and worst[16] < 0.4 * worst[8]
