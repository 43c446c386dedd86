"""Presets of ``kind = "mesh"``: an imported mesh through the whole pipeline.

Cross-method: the C3D27 deck of our own (coarse, inflated) seed-torus, imported as a mesh preset,
gives the native preset's modes about the inflated state (1e-8) and its Campbell diagram. The
shipped passenger section (revolved, coarsened) runs ``modes``, ``static --load``, ``campbell``
and ``simulate`` from the command line. Malformed mesh presets are refused with the field named.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import tyremodal.solver.presets
from tyremodal.explorer.cli import main
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.inp_mesh import write_inp_hex27
from tyremodal.solver.interop.mesh_preset import MeshFile
from tyremodal.solver.memory import mesh_counts
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import (
    PresetError,
    assets_dir,
    load_preset,
    preset_from_text,
    preset_kinds,
)
from tyremodal.solver.rolling.campbell import campbell
from tyremodal.solver.static.validity import section_height

N_MODES = 20
PRESSURE_PA = 5.0e4
SPEEDS = np.array([0.0, 20.0, 40.0]) * np.pi  # rad/s

TORUS_TOML = """
[model]
name = "torus-import"
kind = "mesh"

[mesh]
mesh_file = "torus.inp"
rim_set = "RIM"
pressure_set = "INNER"

[materials.TREADSIDE]
youngs_modulus_pa = {e!r}
poisson_ratio = {nu!r}
density_kg_m3 = {rho!r}

[materials.OTHER]
youngs_modulus_pa = {e!r}
poisson_ratio = {nu!r}
density_kg_m3 = {rho!r}

[inflation]
pressure_pa = {p!r}

[road]
bed_stiffness_n_m3 = {k!r}
"""


@pytest.fixture(scope="module")
def torus(tmp_path_factory):
    """The native coarse, inflated seed-torus and the folder of its deck and mesh preset."""
    native = load_preset("seed-torus").with_options(
        circumferential_elements=12, section_elements=12, pressure=PRESSURE_PA
    )
    fe = build_model(native)
    folder = tmp_path_factory.mktemp("mesh-preset")
    nel = fe.mesh.skfem_mesh.nelements
    half = np.arange(nel) < nel // 2
    write_inp_hex27(
        folder / "torus.inp",
        mesh=fe.mesh,
        elsets={"TREADSIDE": np.flatnonzero(half), "OTHER": np.flatnonzero(~half)},
        nsets={"RIM": np.unique(fe.fixed_dofs // 3), "INNER": fe.mesh.grid[:, :, 0].ravel()},
    )
    m = fe.material
    text = TORUS_TOML.format(
        e=m.youngs_modulus, nu=m.poisson_ratio, rho=m.density, p=PRESSURE_PA,
        k=native.road_stiffness,
    )  # fmt: skip
    (folder / "torus.toml").write_text(text, encoding="utf-8")
    return native, fe, folder


def test_mesh_preset_of_our_torus_is_the_native_model(torus):
    """Cross-method: the imported deck's FE model has the native one's mass, rim, pressure
    faces and tread line (labels were native index + 1, so the node order is the same)."""
    _, fe, folder = torus
    imported = load_preset(folder / "torus.toml")
    assert imported.kind == "mesh" and imported.pressure == PRESSURE_PA
    fm = build_model(imported)
    assert fm.ndof == fe.ndof
    assert_allclose(fm.total_mass(), fe.total_mass(), rtol=1e-12)
    assert fm.pressure_surface.nodes.shape == fe.pressure_surface.nodes.shape
    assert fm.tread_nodes.size == fe.tread_nodes.size
    assert_allclose(fm.tread_beta, fe.tread_beta, atol=1e-12)


def test_mesh_counts_of_a_mesh_preset(torus):
    """The sizes counted when the preset is loaded (the CLI's memory and DOF checks) are the
    built model's, and the native torus's exact counts."""
    native, fe, folder = torus
    p = load_preset(folder / "torus.toml")
    fm = build_model(p)
    c = mesh_counts(p)
    assert c.ndof == fm.ndof == mesh_counts(native).ndof
    assert c.nnz == fm.stiffness.nnz == mesh_counts(native).nnz
    assert p.free_dofs() == fm.free_dofs.size == fe.free_dofs.size
    r = np.hypot(fe.coords[:, 0], fe.coords[:, 1])
    rim = np.unique(fe.fixed_dofs // 3)
    assert_allclose(p.section_height, r.max() - r[rim].mean(), rtol=1e-12)  # its definition
    # the native torus measures to the clamp's outer edge, the mesh preset to the rim set's
    # mean radius (through the wall): measured 2.0 % apart
    assert_allclose(p.section_height, section_height(fe), rtol=0.03)


def test_mesh_preset_of_our_torus_gives_its_modes_and_campbell(torus):
    """Cross-method (1e-8): modes about the inflated state, and the Campbell diagram."""
    native, _, folder = torus
    nb = modal_basis(native, n_modes=N_MODES)  # native pipeline (cyclic solver)
    ib = modal_basis(str(folder / "torus.toml"), n_modes=N_MODES)  # imported (full solver)
    assert_allclose(ib.omega, nb.omega, rtol=1e-8)
    assert (ib.n == nb.n).all() and ib.direction == nb.direction
    cn = campbell(nb.elastic(), SPEEDS)
    ci = campbell(ib.elastic(), SPEEDS)
    # the branches of a degenerate pair may be tracked in either order: compare per speed
    assert_allclose(
        np.sort(ci.frequencies_hz, axis=1), np.sort(cn.frequencies_hz, axis=1), rtol=1e-7
    )
    assert sorted(ci.n.tolist()) == sorted(cn.n.tolist())
    assert ci.critical_speed == cn.critical_speed


def _write(folder: Path, text: str) -> Path:
    path = folder / "bad.toml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = TORUS_TOML.format(e=4.8e8, nu=0.45, rho=1200.0, p=0.0, k=1e8)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('rim_set = "RIM"', 'rim_set = "HUB"'), r"mesh.rim_set: \*NSET HUB does not exist"),
        (("[materials.OTHER]", "[materials.WALL]"), r"\*ELSET WALL does not exist"),
        (('mesh_file = "torus.inp"', 'mesh_file = "../x.inp"'), "leaves the preset's folder"),
        (('mesh_file = "torus.inp"', 'mesh_file = "/etc/passwd"'), "must be a relative path"),
        (('mesh_file = "torus.inp"', 'mesh_file = "none.inp"'), "does not exist"),
        (('pressure_set = "INNER"', "revolve_elements = 8"), "revolve_elements is for CAX4"),
        (("pressure_pa = 0.0", "pressure_pa = 1.0e5\n[mesh2]"), r"unknown section \[mesh2\]"),
        (("rim_set", "rims_set"), "unknown field mesh.rims_set"),
        (("poisson_ratio = 0.45", "poisson_ratio = 0.5"), r"poisson_ratio = 0.5 is out of range"),
        (('pressure_set = "INNER"', "axis = [0.0, 1.0]"), "mesh.axis must be a list of 3"),
    ],
)
def test_bad_mesh_presets(torus, edit, message):
    _, _, folder = torus
    old, new = edit
    assert old in GOOD
    with pytest.raises(PresetError, match=message):
        load_preset(_write(folder, GOOD.replace(old, new, 1)))


def test_mesh_preset_needs_its_pressure_set_and_a_file(torus):
    _, _, folder = torus
    # every element in exactly one material set, checked when loaded (before any assembly)
    one = GOOD[: GOOD.index("[materials.OTHER]")] + GOOD[GOOD.index("[inflation]") :]
    with pytest.raises(PresetError, match=r"is in 0 of the material sets \(TREADSIDE\)"):
        load_preset(_write(folder, one))
    text = GOOD.replace('pressure_set = "INNER"\n', "").replace(
        "pressure_pa = 0.0", "pressure_pa = 1e5"
    )
    with pytest.raises(PresetError, match=r"needs mesh\.pressure_set"):
        load_preset(_write(folder, text))
    # an uploaded (in-memory) preset cannot name a server file
    with pytest.raises(PresetError, match="one held in memory cannot name a mesh file"):
        preset_from_text(GOOD, source="upload.toml")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('pressure_set = "INNER"', "revolve_elements = 0"),
            r"revolve_elements = 0 is out of range \[3, 720\]",
        ),
        (
            ('pressure_set = "INNER"', 'axis = ["a", 0.0, 1.0]'),
            r"field mesh\.axis\.0 must be a number",
        ),
        (('pressure_set = "INNER"', "axis = 1.0"), r"field mesh\.axis must be a list, got float"),
        (('rim_set = "RIM"', 'rim_set = ""'), r"field mesh\.rim_set must not be empty"),
        (('rim_set = "RIM"\n', ""), r"missing required field mesh\.rim_set"),
        (
            ("poisson_ratio = 0.45\n", ""),
            r"missing required field materials\.TREADSIDE\.poisson_ratio",
        ),
        (
            ("poisson_ratio = 0.45", "poisson_ratio = 0.45\ncolour = 1"),
            r"unknown field materials\.TREADSIDE\.colour",
        ),
        (
            ("[materials.OTHER]", "[materials]\nOTHER = 5\n[materials.X]"),
            r"\[materials\.OTHER\] must be a table, got int 5",
        ),
        (
            ("density_kg_m3 = 1200.0", "density_kg_m3 = 0.0"),
            r"materials\.TREADSIDE\.density_kg_m3 = 0\.0 is out of range \(0, inf\) kg/m³",
        ),
        (
            ("bed_stiffness_n_m3 = 100000000.0", "bed_stiffness_n_m3 = 0.0"),
            r"road\.bed_stiffness_n_m3 = 0\.0 is out of range \(0, inf\) N/m³",
        ),
        (
            ("pressure_pa = 0.0", "pressure_pa = 6e6"),
            r"inflation\.pressure_pa = 6000000\.0 is out of range \[0, 5e\+06\] Pa",
        ),
        (('name = "torus-import"', 'name = ""'), r"missing required field model\.name"),
    ],
)
def test_mesh_preset_file_schema_names_field_and_range(torus, edit, message):
    """The declarative schema's messages: the file, the table.key (with the element set) and the
    range with its unit."""
    _, _, folder = torus
    old, new = edit
    assert old in GOOD
    with pytest.raises(PresetError, match=message) as info:
        load_preset(_write(folder, GOOD.replace(old, new, 1)))
    assert str(folder / "bad.toml") in str(info.value)


def test_mesh_kind_has_one_declarative_validator():
    """The mesh kind is registered like ring and torus (schema, build, check); the second,
    hand-written hook is gone."""
    assert preset_kinds()["mesh"].schema is MeshFile
    assert set(MeshFile.model_fields) == {"model", "mesh", "materials", "inflation", "road"}
    assert not hasattr(tyremodal.solver.presets, "register_kind")


def test_mesh_with_options_checks_the_file_schema(torus):
    """Overrides meet the file's ranges and the rules between fields; the mesh is re-read."""
    _, _, folder = torus
    p = load_preset(_write(folder, GOOD))
    assert p.revolve_elements is None  # a 3D deck
    q = p.with_options(pressure=1.0e4, road_stiffness=2.0e8)
    assert (q.pressure, q.road_stiffness, q.nodes, q.nnz) == (1.0e4, 2.0e8, p.nodes, p.nnz)
    with pytest.raises(PresetError, match=r"inflation\.pressure_pa = -1\.0 is out of range"):
        p.with_options(pressure=-1.0)
    with pytest.raises(PresetError, match=r"road\.bed_stiffness_n_m3 = nan is out of range"):
        p.with_options(road_stiffness=float("nan"))
    with pytest.raises(PresetError, match=r"field mesh\.axis must be a list of 3 values"):
        p.with_options(axis=(0.0, 1.0))
    with pytest.raises(PresetError, match=r"needs mesh\.pressure_set"):
        p.with_options(pressure=1.0e4, pressure_set="")
    rows = tuple((n, e, 0.5, rho) for n, e, _, rho in p.materials)
    with pytest.raises(PresetError, match=r"materials\.TREADSIDE\.poisson_ratio = 0\.5: .*0\.5"):
        p.with_options(materials=rows)
    with pytest.raises(PresetError, match=r"missing \[materials\.SETNAME\]"):
        p.with_options(materials=())
    with pytest.raises(PresetError, match="a 3D deck's mesh is fixed by its file"):
        p.with_options(circumferential_elements=16)
    with pytest.raises(PresetError, match="revolve_elements is for CAX4"):
        p.with_options(revolve_elements=8)


@pytest.fixture(scope="module")
def passenger(tmp_path_factory):
    """The shipped passenger preset with 8 elements around (a copy next to its section)."""
    folder = tmp_path_factory.mktemp("passenger")
    models = assets_dir() / "presets"
    shutil.copy(assets_dir() / "sections" / "passenger-205-55r16.inp", folder)
    text = (models / "passenger-205-55r16.toml").read_text(encoding="utf-8")
    text = text.replace("../sections/", "").replace("revolve_elements = 12", "revolve_elements = 8")
    assert "revolve_elements = 8" in text
    path = folder / "passenger.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow
def test_passenger_mesh_preset_runs_the_pipeline(passenger, capsys):
    """modes, static --load, campbell and simulate on the revolved section."""
    p = str(passenger)
    assert main(["modes", p, "--modes", "16", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert (np.array(modes["frequencies_hz"]) > 1.0).all()  # clamped at the bead: no rigid body
    assert main(["static", p, "--load", "2000", "--json"]) == 0
    static = json.loads(capsys.readouterr().out)
    assert_allclose(static["force_n"], 2000.0, rtol=1e-6)
    # the linear prestress: this checks that the pipeline runs on a mesh preset; the consistent
    # spinning states (a nonlinear solve and modes per state, minutes here) are tested on rings
    campbell = ["campbell", p, "--speeds", "0:40:3", "--modes", "16", "--prestress", "linear"]
    assert main([*campbell, "--json"]) == 0
    camp = json.loads(capsys.readouterr().out)
    assert len(camp["speeds_rad_s"]) == 3
    argv = ["simulate", p, "--speed", "20", "--load", "2000", "--duration", "0.02",
            "--road", "iso8608:class=C,seed=1", "--modes", "16", "--json"]  # fmt: skip
    assert main(argv) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["steps"] > 0


def test_passenger_with_options_revolves_again(passenger):
    """``circumferential_elements`` sets ``revolve_elements`` (range [3, 720] from the schema)
    and the derived sizes follow the new mesh: nodes = 2n (sweep angles) x section points."""
    p = load_preset(passenger)
    assert p.revolve_elements == 8 and p.circumferential_elements == 8
    q = p.with_options(circumferential_elements=12)
    assert q.revolve_elements == 12
    assert q.nodes * 8 == p.nodes * 12  # nodes per sweep angle: the section's points
    with pytest.raises(PresetError, match=r"mesh\.revolve_elements = 2 is out of range \[3, 720\]"):
        p.with_options(circumferential_elements=2)
