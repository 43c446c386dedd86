"""Measured modes from UFF (dataset 55 on 2411 or 15 geometry) as a ModalBasis-like object.

Our own modes, written as UFF, stand in for a modal test: reading them back must give the same
frequencies, shapes (to pyuff's six digits), mass normalisation and labels.
"""

from __future__ import annotations

import numpy as np
import pytest
import pyuff
from numpy.testing import assert_allclose

from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.interop.measured import read_uff_modes
from tyremodal.solver.interop.uff import write_uff55
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.rotating import rotating_model

UFF_RTOL = 1e-5  # pyuff ASCII: six significant digits


@pytest.fixture(scope="module")
def torus_like():
    """The tyre-ring's modes lifted to 3D (z = 0 plane): a test article with an axle along z."""
    preset = load_preset("tyre-ring")
    basis = modal_basis(preset, n_modes=12).elastic()
    return preset, basis


def test_real_modes_read_back_as_a_basis(torus_like, tmp_path):
    preset, basis = torus_like
    path = write_uff55(
        tmp_path / "test.uff",
        coords=basis.coords,
        shapes=basis.shapes,
        frequencies_hz=basis.frequencies_hz,
        damping_ratio=np.full(basis.nmodes, 0.015),
    )
    modes = read_uff_modes(path)
    assert not modes.complex_modes and modes.nmodes == basis.nmodes
    assert_allclose(modes.frequencies_hz, basis.frequencies_hz, rtol=UFF_RTOL)
    assert_allclose(modes.damping_ratio, 0.015, rtol=UFF_RTOL)
    assert modes.info["mass_normalisation"] == ["scaled by the file's modal mass"]  # we write 1
    phi = modes.shapes.reshape(-1, 3, basis.nmodes)
    assert_allclose(phi[:, 2], 0.0, atol=0.0)
    back = phi[:, :2].reshape(-1, basis.nmodes)
    assert_allclose(back, basis.shapes, rtol=0, atol=UFF_RTOL * np.abs(basis.shapes).max())
    assert (modes.n == basis.n).all()
    b = modes.basis(name="test")
    mass = build_model(preset).mass  # cross-method: our M on the shapes read back
    assert_allclose(b.shapes.reshape(-1, 3, b.nmodes)[:, :2].reshape(-1, b.nmodes).T
                    @ (mass @ back), np.eye(b.nmodes), atol=1e-4)  # fmt: skip
    assert b.direction == basis.direction
    with pytest.raises(ValueError, match="no convective operators"):
        rotating_model(b, 1.0)


def test_modal_mass_in_the_file_rescales_and_geometry_from_dataset_15(torus_like, tmp_path):
    _, basis = torus_like
    nodes = np.arange(1, basis.coords.shape[0] + 1)
    x = basis.coords
    sets = [
        pyuff.prepare_15(node_nums=nodes, x=x[:, 0] + 1.0, y=x[:, 1], z=np.full(nodes.size, 2.0))
    ]
    for k in range(3):
        u = basis.shapes[:, k].reshape(-1, 2)
        sets.append(
            pyuff.prepare_55(
                model_type=1, analysis_type=2, data_ch=2, spec_data_type=8, data_type=2,
                n_data_per_node=3, node_nums=nodes, load_case=1, mode_n=k + 1,
                freq=basis.frequencies_hz[k], modal_m=4.0 if k == 1 else 0.0,
                modal_damp_vis=0.0, modal_damp_his=0.0,
                r1=2.0 * u[:, 0], r2=2.0 * u[:, 1], r3=np.zeros(nodes.size),
            )
        )  # fmt: skip
    pyuff.UFF(str(tmp_path / "m.uff")).write_sets(sets, mode="add")
    modes = read_uff_modes(tmp_path / "m.uff", centre=(1.0, 0.0, 2.0))
    assert_allclose(modes.coords[:, :2], basis.coords, rtol=0, atol=1e-5)  # dataset 15: E13.5
    assert modes.info["mass_normalisation"] == [
        "assumed (the file gives no modal mass)",
        "scaled by the file's modal mass",
    ]
    phi = modes.shapes.reshape(-1, 3, 3)[:, :2].reshape(-1, 3)
    scale = np.abs(basis.shapes[:, :3]).max()
    # analytic: 2φ with modal mass 4 -> φ; 2φ with no modal mass is kept (assumed normalised)
    assert_allclose(phi[:, 1], basis.shapes[:, 1], atol=UFF_RTOL * scale)
    assert_allclose(phi[:, 0], 2.0 * basis.shapes[:, 0], atol=2 * UFF_RTOL * scale)


def test_complex_modes_read_back(torus_like, tmp_path):
    _, basis = torus_like
    cm = rotating_model(basis, 40.0).modes()
    shapes = cm.physical(basis)
    write_uff55(tmp_path / "c.uff", coords=basis.coords, shapes=shapes, eigenvalues=cm.eigenvalues)
    modes = read_uff_modes(tmp_path / "c.uff")
    assert modes.complex_modes
    assert_allclose(modes.frequencies_hz, cm.frequencies_hz, rtol=UFF_RTOL)
    back = modes.shapes.reshape(-1, 3, shapes.shape[1])[:, :2].reshape(shapes.shape)
    assert_allclose(back, shapes, rtol=0, atol=UFF_RTOL * np.abs(shapes).max())
    with pytest.raises(ValueError, match="complex measured modes"):
        modes.basis()


def _sets(nodes_geo, nodes_rec, values=None, analysis=(2,)):
    n = len(nodes_geo)
    out = [pyuff.prepare_2411(node_nums=nodes_geo, def_cs=np.ones(n, int), disp_cs=np.ones(n, int),
                              color=np.ones(n, int), x=np.cos(np.arange(n)), y=np.sin(np.arange(n)),
                              z=np.zeros(n))]  # fmt: skip
    for k, a in enumerate(analysis):
        r = np.ones(len(nodes_rec)) if values is None else values
        common = dict(model_type=1, data_ch=2, spec_data_type=8, n_data_per_node=3,
                      node_nums=nodes_rec, load_case=1, mode_n=k + 1)  # fmt: skip
        if a == 2:
            out.append(pyuff.prepare_55(analysis_type=2, data_type=2, freq=10.0 + k, modal_m=0.0,
                                        modal_damp_vis=0.0, modal_damp_his=0.0, r1=r, r2=r, r3=r,
                                        **common))  # fmt: skip
        else:
            out.append(pyuff.prepare_55(analysis_type=3, data_type=5, eig=-1 + 60j, r1=r + 0j,
                                        r2=r + 0j, r3=r + 0j, **common))  # fmt: skip
    return out


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("no-geometry", "no node geometry (dataset 15 or 2411)"),
        ("unknown-node", "dataset 55 record 1 (mode 1): node 9 is not in the geometry"),
        ("nan", "dataset 55 record 1 (mode 1): node 2 has NaN or inf values"),
        ("mixed", "dataset 55 mixes real (2) and complex (3/7) modes"),
        ("no-modes", "no mode shapes (dataset 55)"),
        ("garbage", "not a readable UFF file"),
    ],
)
def test_malformed_uff(tmp_path, case, message):
    path = tmp_path / f"{case}.uff"
    geo = np.arange(1, 9)
    if case == "garbage":
        path.write_text("    -1\n    55\nthis is not a dataset\n    -1\n")
    else:
        sets = {
            "no-geometry": _sets(geo, geo)[1:],
            "unknown-node": _sets(geo, np.array([1, 9])),
            "nan": _sets(geo, geo[:3], values=np.array([1.0, np.nan, 1.0])),
            "mixed": _sets(geo, geo, analysis=(2, 3)),
            "no-modes": _sets(geo, geo)[:1],
        }[case]
        pyuff.UFF(str(path)).write_sets(sets, mode="add")
    with pytest.raises(InteropError) as exc:
        read_uff_modes(path)
    assert str(path) in str(exc.value) and message in str(exc.value)
