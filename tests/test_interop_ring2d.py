"""Presets of ``kind = "plane-mesh"``: a ring's plane mesh imported from a CPS8 deck.

Cross-method: our seed-ring (and the inflated tyre-ring on its foundation, graded about the
contact patch) written as a CPS8 deck and read back as a plane-mesh preset is the native mesh
node for node, and gives the native modes and Campbell diagram through the rotating solver
(measured: 1.4e-10 relative, on the free ring's lowest
branch; asserted 1e-8). Malformed decks and presets are refused with the
file, the element or the field named.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.explorer.cli import main
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.plane_mesh import write_inp_cps8
from tyremodal.solver.memory import mesh_counts
from tyremodal.solver.pipeline import modal_basis
from tyremodal.solver.presets import PresetError, has_foundation, is_free_ring, load_preset
from tyremodal.solver.rolling.campbell import campbell

N_MODES = 20
SPEEDS = np.array([0.0, 20.0, 40.0]) * np.pi  # rad/s

RING_TOML = """
[model]
name = "ring-import"
kind = "plane-mesh"

[mesh]
mesh_file = "{deck}"
centre_m = [{cx!r}, {cy!r}]

[section]
width_m = {b!r}

[material]
youngs_modulus_pa = {e!r}
poisson_ratio = {nu!r}
density_kg_m3 = {rho!r}

[foundation]
radial_stiffness_n_m2 = {kr!r}
tangential_stiffness_n_m2 = {kt!r}

[inflation]
pressure_pa = {p!r}

[road]
bed_stiffness_n_m2 = {k!r}
"""

CENTRE = (0.25, -0.125)  # the deck's axle point (m): coordinates are shifted on import


def _shifted(path: Path, centre) -> None:
    """Move the deck's nodes by ``centre`` (so that the import must shift them back)."""
    out = []
    in_nodes = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("*"):
            in_nodes = line.startswith("*NODE")
        elif in_nodes:
            label, x, y = line.split(",")
            line = f"{label}, {float(x) + centre[0]:.17e}, {float(y) + centre[1]:.17e}"
        out.append(line)
    path.write_text("\n".join(out) + "\n", encoding="utf-8")


def _import(native, folder: Path, *, centre=(0.0, 0.0)) -> Path:
    """Write the native ring's mesh as a CPS8 deck and its plane-mesh preset; the preset path."""
    write_inp_cps8(folder / "ring.inp", mesh=build_model(native).mesh)
    if centre != (0.0, 0.0):
        _shifted(folder / "ring.inp", centre)
    text = RING_TOML.format(
        deck="ring.inp", cx=centre[0], cy=centre[1], b=native.width, e=native.youngs_modulus,
        nu=native.poisson_ratio, rho=native.density, kr=native.foundation_radial,
        kt=native.foundation_tangential, p=native.pressure, k=native.road_stiffness,
    )  # fmt: skip
    (folder / "ring.toml").write_text(text, encoding="utf-8")
    return folder / "ring.toml"


CASES = {
    "seed-ring": lambda: load_preset("seed-ring"),
    # inflated, on a foundation, graded about the patch, off-centre in its file
    "tyre-ring-graded": lambda: load_preset("tyre-ring").with_options(
        circumferential_elements=60, contact_refinement=0.3
    ),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def pair(request, tmp_path_factory):
    native = CASES[request.param]()
    centre = CENTRE if request.param != "seed-ring" else (0.0, 0.0)
    path = _import(native, tmp_path_factory.mktemp(request.param), centre=centre)
    return native, load_preset(path)


def test_plane_mesh_preset_is_the_native_ring(pair):
    """Cross-method: the imported lattice is the native mesh node for node (coordinates to
    1e-15 m, same grid, angles, tread and centre lines) and the preset's derived radius,
    thickness and element counts are the native ones."""
    native, imported = pair
    assert imported.kind == "plane-mesh"
    assert (is_free_ring(imported), has_foundation(imported)) == (
        is_free_ring(native),
        has_foundation(native),
    )
    assert_allclose(imported.radius, native.radius, rtol=1e-13)
    assert_allclose(imported.thickness, native.thickness, rtol=1e-12)
    assert imported.circumferential_elements == native.circumferential_elements
    assert imported.radial_elements == native.radial_elements
    fn, fi = build_model(native), build_model(imported)
    assert (fi.mesh.grid == fn.mesh.grid).all()
    assert_allclose(fi.coords, fn.coords, rtol=0, atol=1e-15)
    assert_allclose(fi.mesh.beta, fn.mesh.beta, rtol=0, atol=1e-14)
    assert (fi.tread_nodes == fn.tread_nodes).all() and (fi.centre_nodes == fn.centre_nodes).all()
    for a, b in ((fi.stiffness, fn.stiffness), (fi.mass, fn.mass), (fi.foundation, fn.foundation)):
        scale = max(abs(b).max(), 1e-300)
        assert abs(a - b).max() <= 1e-12 * scale
    assert mesh_counts(imported) == mesh_counts(native)


def test_plane_mesh_preset_gives_the_native_campbell(pair):
    """Cross-method (1e-8; measured 1.4e-10): the rotating solver on the imported ring gives the
    native Campbell diagram (branches, wave numbers, directions, stability), and the same
    elastic modes about the inflated state."""
    native, imported = pair
    nb = modal_basis(native, n_modes=N_MODES).elastic()
    ib = modal_basis(imported, n_modes=N_MODES).elastic()
    assert_allclose(ib.omega, nb.omega, rtol=1e-8)
    cn, ci = campbell(nb, SPEEDS), campbell(ib, SPEEDS)
    # the branches of a degenerate pair may be tracked in either order: compare per speed
    assert_allclose(
        np.sort(ci.frequencies_hz, axis=1), np.sort(cn.frequencies_hz, axis=1), rtol=1e-8
    )
    assert sorted(ci.n.tolist()) == sorted(cn.n.tolist())
    assert sorted(ci.direction) == sorted(cn.direction)
    assert ci.critical_speed == cn.critical_speed


def test_plane_mesh_preset_campbell_from_the_command_line(tmp_path, capsys):
    """Cross-method (1e-8): ``tyremodal campbell`` on the imported seed-ring gives the native
    preset's JSON with the defaults of a ring (60 modes; the free ring's linear prestress)."""
    path = _import(load_preset("seed-ring"), tmp_path)
    args = ["--speeds", "0:100:3", "--json"]
    out = {}
    for model in ("seed-ring", str(path)):
        assert main(["campbell", model, *args]) == 0
        out[model] = json.loads(capsys.readouterr().out)
    nat, imp = out["seed-ring"]["branches"], out[str(path)]["branches"]
    assert len(imp) == len(nat) == 60 - 3  # the free ring's 3 rigid-body modes removed
    key = lambda b: (b["frequencies_hz"][0], b["frequencies_hz"][-1])  # noqa: E731
    for a, b in zip(sorted(imp, key=key), sorted(nat, key=key), strict=True):
        assert (a["n"], a["direction"]) == (b["n"], b["direction"])
        assert_allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-8)


def test_plane_mesh_preset_refuses_mesh_overrides(pair):
    """The deck fixes the mesh: overriding it is an error naming the field; the rest is checked
    against the schema's range."""
    _, imported = pair
    with pytest.raises(PresetError, match=r"circumferential_elements: fixed by the plane mesh"):
        imported.with_options(circumferential_elements=32)
    with pytest.raises(PresetError, match=r"inflation\.pressure_pa"):
        imported.with_options(pressure=-1.0)
    assert imported.with_options(pressure=1.0e5).pressure == 1.0e5


def _as_users_write_it(text: str) -> str:
    """The deck rewritten as another program might: coordinates to 9 significant digits, node
    labels offset by 1000, elements clockwise (corners 1-4-3-2) and in reverse order."""
    out, elements = [], []
    mode = None
    for line in text.splitlines():
        if line.startswith("*"):
            if mode == "element":
                out += elements[::-1]
                elements = []
            mode = "node" if line.startswith("*NODE") else "element" if "CPS8" in line else None
            out.append(line)
            continue
        f = [v.strip() for v in line.split(",")]
        if mode == "node":
            out.append(f"{int(f[0]) + 1000}, {float(f[1]):.8e}, {float(f[2]):.8e}")
        elif mode == "element":
            n = [int(v) + 1000 for v in f[1:]]
            cw = [n[0], n[3], n[2], n[1], n[7], n[6], n[5], n[4]]
            elements.append(f"{f[0]}, " + ", ".join(map(str, cw)))
        else:
            out.append(line)
    out += elements[::-1]
    return "\n".join(out) + "\n"


def test_plane_mesh_deck_as_another_program_writes_it(tmp_path):
    """Cross-method: 9 significant digits, other labels, clockwise elements in another order:
    the same lattice (coordinates to 3e-9 m, the digits kept) and the same elastic modes
    (1e-6; measured 5e-8 from the rounded coordinates, which moved by 4.9e-10 m)."""
    native = load_preset("seed-ring").with_options(circumferential_elements=24)
    path = _import(native, tmp_path)
    deck = tmp_path / "ring.inp"
    deck.write_text(_as_users_write_it(deck.read_text(encoding="utf-8")), encoding="utf-8")
    imported = load_preset(path)
    fn, fi = build_model(native), build_model(imported)
    assert (fi.mesh.grid == fn.mesh.grid).all()
    assert_allclose(fi.coords, fn.coords, rtol=0, atol=3e-9)
    nb = modal_basis(native, n_modes=N_MODES).elastic()
    ib = modal_basis(imported, n_modes=N_MODES).elastic()
    assert_allclose(ib.omega, nb.omega, rtol=1e-6)


# ------------------------------------------------------------------------------ malformed input


@pytest.fixture(scope="module")
def deck_lines(tmp_path_factory):
    """The coarse seed-ring's CPS8 deck (lines) and its folder."""
    native = load_preset("seed-ring").with_options(circumferential_elements=8)
    folder = tmp_path_factory.mktemp("ring-bad")
    path = _import(native, folder)
    return folder, path.read_text(encoding="utf-8"), (folder / "ring.inp").read_text("utf-8")


def _bad(folder: Path, toml: str, deck: str) -> PresetError:
    (folder / "ring.inp").write_text(deck, encoding="utf-8")
    (folder / "bad.toml").write_text(toml, encoding="utf-8")
    with pytest.raises(PresetError) as info:
        load_preset(folder / "bad.toml")
    return info.value


def _plate() -> str:
    """A CPS8 deck of 8 × 1 square elements on a flat strip (no ring)."""
    nx, lines = 8, ["*NODE"]
    label = {}
    for i in range(2 * nx + 1):
        for k in range(3):
            if i % 2 and k % 2:
                continue
            label[i, k] = len(label) + 1
            lines.append(f"{label[i, k]}, {0.01 * i:.6f}, {0.2 + 0.01 * k:.6f}")
    lines.append("*ELEMENT, TYPE=CPS8, ELSET=RING")
    for e in range(nx):
        i = 2 * e
        c = [(i, 0), (i + 2, 0), (i + 2, 2), (i, 2), (i + 1, 0), (i + 2, 1), (i + 1, 2), (i, 1)]
        lines.append(f"{e + 1}, " + ", ".join(str(label[p]) for p in c))
    return "\n".join(lines) + "\n"


def test_plane_mesh_malformed_decks(deck_lines):
    """Each refused deck names the file and what is wrong: plane strain, an unsupported
    element, a non-ring mesh, a node off the circles, a wrong node order, a stray node."""
    folder, toml, deck = deck_lines
    msg = str(_bad(folder, toml, deck.replace("TYPE=CPS8", "TYPE=CPE8")))
    assert "ring.inp" in msg and "CPE8 elements are plane strain" in msg
    msg = str(_bad(folder, toml, deck.replace("TYPE=CPS8", "TYPE=CPS4")))
    assert "element type CPS4 is not supported" in msg
    msg = str(_bad(folder, toml, _plate()))
    assert "not a ring lattice" in msg and "circles" in msg
    lines = deck.splitlines()
    i = lines.index("*NODE, NSET=NALL") + 1  # move the first node off its circle
    label, x, y = lines[i].split(",")
    lines_off = [
        *lines[:i],
        f"{label}, {float(x) * 1.001!r}, {float(y) * 1.001!r}",
        *lines[i + 1 :],
    ]
    msg = str(_bad(folder, toml, "\n".join(lines_off) + "\n"))
    assert "not a ring lattice" in msg
    e = lines.index("*ELEMENT, TYPE=CPS8, ELSET=RING") + 1  # corners 2 and 3 swapped
    f = [s.strip() for s in lines[e].split(",")]
    f[2], f[3] = f[3], f[2]
    lines_swap = [*lines[:e], ", ".join(f), *lines[e + 1 :]]
    msg = str(_bad(folder, toml, "\n".join(lines_swap) + "\n"))
    assert f"line {e + 1}: element 1 is not one cell of the ring lattice" in msg
    stray = deck.replace("*ELEMENT", "99999, 0.1, 0.1\n*ELEMENT")
    assert "node 99999 belongs to no element" in str(_bad(folder, toml, stray))


def test_plane_mesh_malformed_presets(deck_lines):
    """A plane deck loaded as a 3D mesh preset, and a plane-mesh preset without its width or
    with a 3-number centre: one message naming the kind or the field."""
    folder, toml, deck = deck_lines
    solid = (
        '[model]\nname = "x"\nkind = "mesh"\n[mesh]\nmesh_file = "ring.inp"\nrim_set = "NALL"\n'
        "[materials.RING]\nyoungs_modulus_pa = 1e9\npoisson_ratio = 0.3\ndensity_kg_m3 = 1e3\n"
    )
    msg = str(_bad(folder, solid, deck))
    assert "plane (2D) mesh" in msg and 'kind = "plane-mesh"' in msg
    no_width = toml.replace("[section]\nwidth_m", "[section]\n# width_m")
    assert "section.width_m" in str(_bad(folder, no_width, deck))
    three = toml.replace("centre_m = [0.0, 0.0]", "centre_m = [0.0, 0.0, 0.0]")
    assert "mesh.centre_m" in str(_bad(folder, three, deck))


def test_explorer_shows_a_plane_mesh_ring_of_the_user_directory(tmp_path):
    """The explorer on ``dir: ring.toml`` (a plane-mesh preset next to its deck): the ring's
    surface on the imported lattice, the same mode table as the native ring at the same
    operating point (cross-method, 1e-8), the download of its mode shapes; an upload of the
    same text cannot name the deck (an upload is held in memory, it has no folder)."""
    from tyremodal.explorer.gui.engine import Engine, mode_rows
    from tyremodal.explorer.gui.panels.downloads import mode_shapes_vtu_zip
    from tyremodal.explorer.gui.state import Check, Params, RequestSlot
    from tyremodal.explorer.gui.userfiles import Catalogue, UserDir

    native = load_preset("seed-ring")
    path = _import(native, tmp_path)
    catalogue = Catalogue(user_dir=UserDir(tmp_path))
    assert "dir: ring.toml" in catalogue.model_names()
    engine = Engine(catalogue=catalogue)

    def fast(model):
        slot = RequestSlot()
        params = Params(model=model, n_modes=N_MODES, speed_kmh=30.0)
        gen = slot.submit(params)
        slot.take()
        return engine.fast(params, gen, Check(slot, gen))

    imported, reference = fast("dir: ring.toml"), fast("seed-ring")
    assert imported.bundle.surface.kind == reference.bundle.surface.kind == "ring"
    assert_allclose(imported.bundle.surface.reference, reference.bundle.surface.reference,
                    rtol=0, atol=1e-12)  # fmt: skip
    rows, ref_rows = mode_rows(imported.modes), mode_rows(reference.modes)
    assert len(rows) == len(ref_rows) > 0
    assert_allclose([r["frequency_hz"] for r in rows], [r["frequency_hz"] for r in ref_rows],
                    rtol=1e-8)  # fmt: skip
    assert len(mode_shapes_vtu_zip(imported)) > 0
    with pytest.raises(PresetError, match="held in memory cannot name a mesh file"):
        catalogue.add_preset_upload("ring.toml", path.read_bytes())
