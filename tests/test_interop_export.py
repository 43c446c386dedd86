"""Export to other tools: UFF 55/58 (pyuff), VTU and XDMF (meshio), and ``tyremodal export``.

Files are read back by the same libraries a user's tool chain would use. pyuff's ASCII records
keep about six significant digits (E13.5), so shapes, eigenvalues and FRFs are compared to 1e-5
of their largest magnitude; VTU/XDMF keep doubles and are compared exactly.
"""

from __future__ import annotations

import json

import meshio
import numpy as np
import pytest
import pyuff
from numpy.testing import assert_allclose

import tyremodal.solver.fe.model
import tyremodal.solver.pipeline
import tyremodal.solver.static.equilibrium
from tyremodal.explorer.cli import main
from tyremodal.solver.fe.mesh import ring_mesh, torus_mesh
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.uff import write_uff55, write_uff58
from tyremodal.solver.interop.vtk import (
    complex_mode_frames,
    mesh_cells,
    modal_frames,
    write_mode_vtus,
    write_xdmf_series,
)
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import load_preset
from tyremodal.solver.rolling.frf import frf, probe, tread_node_at
from tyremodal.solver.rolling.rotating import rotating_model

UFF_RTOL = 1e-5  # pyuff ASCII: E13.5, six significant digits


@pytest.fixture(scope="module")
def ring():
    preset = load_preset("tyre-ring")
    basis = modal_basis(preset, n_modes=16).elastic()
    return preset, basis


def _read(path):
    return pyuff.UFF(str(path)).read_sets()


def _shape_from_record(rec, nnodes, dim):
    return np.column_stack([rec["r1"], rec["r2"], rec["r3"]])[:, :dim].reshape(nnodes * dim)


def test_uff55_complex_modes_read_back(ring, tmp_path):
    _, basis = ring
    cm = rotating_model(basis, 30.0).modes()
    shapes = cm.physical(basis)
    path = write_uff55(
        tmp_path / "modes.uff", coords=basis.coords, shapes=shapes, eigenvalues=cm.eigenvalues
    )
    sets = _read(path)
    assert [s["type"] for s in sets] == [2411] + [55] * shapes.shape[1]
    geo = sets[0]
    assert_allclose(geo["node_nums"], np.arange(1, basis.coords.shape[0] + 1))
    assert_allclose(geo["x"], basis.coords[:, 0], rtol=1e-12, atol=1e-15)  # 2411: doubles
    assert_allclose(geo["z"], 0.0, atol=0.0)  # the 2D ring is written at z = 0
    nnodes = basis.coords.shape[0]
    for k, rec in enumerate(sets[1:]):
        assert rec["analysis_type"] == 3 and rec["mode_n"] == k + 1
        # golden: what we wrote, to pyuff's six digits
        assert_allclose(rec["eig"], cm.eigenvalues[k], rtol=UFF_RTOL)
        back = _shape_from_record(rec, nnodes, 2)
        scale = np.abs(shapes[:, k]).max()
        assert_allclose(back, shapes[:, k], rtol=0, atol=UFF_RTOL * scale)
        assert_allclose(rec["r3"], 0.0, atol=0.0)


def test_uff55_real_modes_are_mass_normalised(ring, tmp_path):
    preset, basis = ring
    path = write_uff55(
        tmp_path / "real.uff",
        coords=basis.coords,
        shapes=basis.shapes,
        frequencies_hz=basis.frequencies_hz,
        damping_ratio=np.full(basis.nmodes, 0.02),
    )
    recs = _read(path)[1:]
    nnodes = basis.coords.shape[0]
    phi = np.column_stack([_shape_from_record(r, nnodes, 2) for r in recs])
    assert_allclose([r["freq"] for r in recs], basis.frequencies_hz, rtol=UFF_RTOL)
    assert_allclose([r["modal_m"] for r in recs], 1.0, rtol=0)
    assert_allclose([r["modal_damp_vis"] for r in recs], 0.02, rtol=UFF_RTOL)
    # cross-method: the modal mass 1 the file states holds for the shapes read back, with our M
    mass = build_model(preset).mass
    assert_allclose(phi.T @ (mass @ phi), np.eye(basis.nmodes), atol=1e-4)


def test_uff58_frf_read_back(ring, tmp_path):
    _, basis = ring
    rot = rotating_model(basis, 30.0)
    node = tread_node_at(basis, -np.pi / 2)
    f = np.arange(20.0, 200.0, 0.5)
    res = frf(rot, 2 * np.pi * f, outputs=probe(basis, node, "y"), inputs=probe(basis, node, "y"))
    path = write_uff58(
        tmp_path / "frf.uff",
        frequencies_hz=f,
        frf=res.frf[:, 0, :],
        response_nodes=[node],
        response_directions=["y"],
        reference_node=node,
        reference_direction="y",
        coords=basis.coords,
    )
    sets = _read(path)
    assert [s["type"] for s in sets] == [2411, 58]
    rec = sets[1]
    assert rec["func_type"] == 4 and rec["rsp_node"] == node + 1 and rec["rsp_dir"] == 2
    assert rec["ref_node"] == node + 1 and rec["ref_dir"] == 2
    assert_allclose(rec["x"], f, rtol=1e-6)
    h = res.frf[0, 0]
    assert_allclose(rec["data"], h, rtol=0, atol=UFF_RTOL * np.abs(h).max())  # golden


def test_uff_refuses_bad_data_and_writes_nothing(ring, tmp_path):
    _, basis = ring
    bad = basis.shapes.copy()
    bad[3, 1] = np.nan
    path = tmp_path / "nan.uff"
    with pytest.raises(ValueError, match="shapes has non-finite entries"):
        write_uff55(path, coords=basis.coords, shapes=bad, frequencies_hz=basis.frequencies_hz)
    assert not path.exists()
    with pytest.raises(ValueError, match=r"rows; .* need"):
        write_uff55(path, coords=basis.coords, shapes=bad[:-1], frequencies_hz=basis.frequencies_hz)
    with pytest.raises(ValueError, match="evenly spaced"):
        write_uff58(
            path,
            frequencies_hz=np.array([1.0, 2.0, 4.0]),
            frf=np.ones((1, 3), complex),
            response_nodes=[0],
            response_directions=["x"],
            reference_node=0,
            reference_direction="x",
        )
    assert not path.exists()


def test_vtu_modes_read_back_with_their_point_data(ring, tmp_path):
    preset, basis = ring
    mesh = ring_mesh(preset)
    cm = rotating_model(basis, 30.0).modes()
    shapes = cm.physical(basis)[:, :3]
    paths = write_mode_vtus(
        tmp_path, mesh=mesh, shapes=shapes, frequencies_hz=cm.frequencies_hz[:3]
    )
    assert [p.name for p in paths] == ["mode_001.vtu", "mode_002.vtu", "mode_003.vtu"]
    for k, p in enumerate(paths):
        m = meshio.read(p)
        assert m.cells[0].type == "quad9" and m.cells[0].data.shape == (
            mesh.skfem_mesh.nelements,
            9,
        )
        assert_allclose(m.points[:, :2], mesh.coords, rtol=0, atol=0)
        phi = shapes[:, k].reshape(-1, 2)
        assert_allclose(m.point_data["mode_real"][:, :2], phi.real, rtol=0, atol=0)
        assert_allclose(m.point_data["mode_imag"][:, :2], phi.imag, rtol=0, atol=0)
        assert_allclose(m.point_data["magnitude"], np.abs(phi).__pow__(2).sum(1) ** 0.5, rtol=1e-14)


def test_torus_cells_are_vtk_hexahedron27():
    """VTK node order: corners right-handed, edge/face/centre nodes where VTK expects them."""
    mesh = torus_mesh(load_preset("seed-torus"))  # its mesh only: no matrices
    cell_type, cells = mesh_cells(mesh)
    assert cell_type == "hexahedron27"
    x = mesh.coords[cells]
    jac = np.stack([x[:, 1] - x[:, 0], x[:, 3] - x[:, 0], x[:, 4] - x[:, 0]], axis=1)
    assert (np.linalg.det(jac) > 0).all()
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4)]
    edges += [(0, 4), (1, 5), (2, 6), (3, 7)]
    faces = [(0, 3, 7, 4), (1, 2, 6, 5), (0, 1, 5, 4), (3, 2, 6, 7), (0, 1, 2, 3), (4, 5, 6, 7)]
    # analytic: each edge (face) node is nearer the mean of its own edge's (face's) corners than
    # that of any other edge (face) of the element; the centre node nearest the corners' mean
    for first, groups in ((8, edges), (20, faces)):
        means = np.stack([x[:, list(g)].mean(1) for g in groups], axis=1)  # (nel, ng, 3)
        nodes = x[:, first : first + len(groups)]
        dist = np.linalg.norm(nodes[:, :, None] - means[:, None], axis=-1)
        assert (dist.argmin(axis=2) == np.arange(len(groups))).all()
    centre = np.linalg.norm(x[:, 26] - x[:, :8].mean(1), axis=1)
    assert (centre < np.linalg.norm(x[:, 20:26] - x[:, :8].mean(1)[:, None], axis=-1).min(1)).all()


def test_xdmf_series_of_a_complex_mode_and_of_modal_frames(ring, tmp_path):
    preset, basis = ring
    mesh = ring_mesh(preset)
    cm = rotating_model(basis, 30.0).modes()
    phi = cm.physical(basis)[:, 0]
    times, frames = complex_mode_frames(phi, cm.eigenvalues[0].imag, frames=8)
    assert_allclose(frames[0], phi.real, rtol=0, atol=0)  # analytic: Re(φ e^0)
    assert_allclose(frames[2], -phi.imag, rtol=0, atol=1e-12 * np.abs(phi).max())  # quarter
    path = write_xdmf_series(tmp_path / "mode.xdmf", mesh=mesh, times=times, displacements=frames)
    with meshio.xdmf.TimeSeriesReader(str(path)) as reader:
        _, cells = reader.read_points_cells()
        assert cells[0].type == "quad9" and reader.num_steps == 8
        for k in (0, 5):
            t, pd, _ = reader.read_data(k)
            assert_allclose(t, times[k], rtol=1e-15)
            assert_allclose(pd["displacement"][:, :2], frames[k].reshape(-1, 2), rtol=0, atol=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mode.xdmf"]  # no side files
    eta = np.random.default_rng(1).normal(size=(basis.nmodes, 10))
    t2, u2 = modal_frames(basis.shapes, eta, np.arange(10) * 1e-3, every=3)
    assert_allclose(t2, [0.0, 3e-3, 6e-3, 9e-3])
    assert_allclose(u2[1], basis.shapes @ eta[:, 3], rtol=0, atol=1e-14)  # round-off of Φη
    with pytest.raises(ValueError, match=r"must end in \.xdmf"):
        write_xdmf_series(tmp_path / "m.h5", mesh=mesh, times=times, displacements=frames)
    with pytest.raises(ValueError, match="times must increase"):
        write_xdmf_series(tmp_path / "b.xdmf", mesh=mesh, times=times[::-1], displacements=frames)


def test_cli_export_writes_every_format(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    argv = [
        "export", "tyre-ring", "--load", "3000", "--speed", "30", "--modes", "20",
        "--uff55", str(out / "modes.uff"), "--vtu-dir", str(out / "vtu"),
        "--xdmf", str(out / "m.xdmf"), "--frames", "6",
        "--frf-uff58", str(out / "frf.uff"), "--drive", "-90", "--response", "-90",
        "--fmin", "20", "--fmax", "200", "--df", "1", "--json",
    ]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["shapes"] == "complex" and summary["speed_rad_s"] == 30.0
    assert_allclose(summary["load_n"], 3000.0, rtol=1e-6)
    n = summary["modes"]
    assert len(summary["written"]["vtu"]) == n
    sets = _read(out / "modes.uff")
    assert [s["type"] for s in sets] == [2411] + [55] * n
    assert_allclose(
        [s["eig"].imag / (2 * np.pi) for s in sets[1:]], summary["frequencies_hz"], rtol=UFF_RTOL
    )
    frf_sets = _read(out / "frf.uff")
    assert frf_sets[1]["num_pts"] == 181 == summary["frf"]["frequencies"]
    assert frf_sets[1]["rsp_dir"] == 0  # radial: no global UFF axis
    assert meshio.read(out / "vtu" / "mode_001.vtu").point_data["mode_real"].shape[1] == 3


@pytest.fixture
def no_computation(monkeypatch):
    class ComputationStarted(BaseException):
        pass

    def refuse(*args, **kwargs):
        raise ComputationStarted

    monkeypatch.setattr(tyremodal.solver.pipeline, "modal_basis", refuse)
    monkeypatch.setattr(tyremodal.solver.fe.model, "build_model", refuse)
    monkeypatch.setattr(tyremodal.solver.static.equilibrium, "solve_loaded", refuse)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ((), "nothing to export"),
        (("--vtu-dir", "/nonexistent-h15/x/y"), "--vtu-dir '/nonexistent-h15/x/y': folder"),
        (("--xdmf", "TMP/a.h5"), "--xdmf 'TMP/a.h5': the file name must end in .xdmf"),
        (("--uff55", "TMP"), "is a folder: give a file name"),
        (("--uff55", "TMP/a.uff", "--fmin", "10"), "--fmin only apply to --frf-uff58"),
        (("--frf-uff58", "TMP/f.uff", "--drive", "0"), "--frf-uff58 needs --fmin, --fmax, --df"),
        (
            (
                "--frf-uff58",
                "TMP/f.uff",
                "--drive",
                "0",
                "--response",
                "0",
                "--fmin",
                "5",
                "--fmax",
                "5",
                "--df",
                "1",
            ),
            "--fmax (5 Hz) must be greater than --fmin",
        ),
        (
            (
                "--frf-uff58",
                "TMP/f.uff",
                "--drive",
                "0",
                "--response",
                "0",
                "--fmin",
                "1",
                "--fmax",
                "5",
                "--df",
                "1",
                "--direction",
                "axial",
            ),
            "axial",
        ),
        (("--uff55", "TMP/a.uff", "--speed", "1e9"), "--speed 1e+09 is out of range"),
        (("--uff55", "TMP/a.uff", "--xdmf-mode", "3"), "--xdmf-mode only applies to --xdmf"),
        (
            ("--xdmf", "TMP/a.xdmf", "--modes", "10", "--xdmf-mode", "11"),
            "--xdmf-mode 11 is out of range [1, 10] (--modes)",
        ),
    ],
)
def test_cli_export_bad_input(no_computation, tmp_path, capsys, extra, message):
    argv = ["export", "tyre-ring", *[a.replace("TMP", str(tmp_path)) for a in extra]]
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert message.replace("TMP", str(tmp_path)) in err
