"""The explorer on an imported mesh (``kind = "mesh"``, issue 15): surface, engine, user files.

The test mesh is a solid annulus, r ∈ [R_I, R_O], z ∈ [−W/2, W/2], of NR × NZ CAX8 section
elements revolved into AROUND × NR × NZ 27-node hexahedra and clamped at r = R_I; it is small
(1800 DOF) so that the whole chain, the basis child process included, takes seconds.

Analytic references of its boundary (:mod:`tyremodal.solver.interop.mesh_surface`):

* faces: the revolved solid is closed around the axle, so its boundary is the outer and inner
  cylinders (AROUND · NZ faces each) and the two side walls (AROUND · NR each):
  AROUND · (2 NR + 2 NZ) faces, 8 triangles each;
* volume enclosed by the flat triangles (divergence theorem, V = (1/3) Σ (x · n) A, positive
  only when every normal points out): the nodes sit on 2·AROUND rays, the triangles span the
  inscribed polygons, so V = (m/2) sin(2π/m) (R_O² − R_I²) W with m = 2·AROUND, exact.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tyremodal.explorer.gui.engine import Engine, mode_rows
from tyremodal.explorer.gui.scene import mesh_surface
from tyremodal.explorer.gui.state import Check, Params, RequestSlot, ViewState
from tyremodal.explorer.gui.userfiles import Catalogue, UserDir, UserFileError
from tyremodal.solver.fe.model import build_model
from tyremodal.solver.interop.matrices import InteropError
from tyremodal.solver.interop.mesh_surface import (
    boundary_patches,
    model_surface,
    patch_triangles,
)
from tyremodal.solver.presets import PresetError, load_preset, preset_from_text

NR, NZ, AROUND = 2, 2, 12
R_I, R_O, W = 0.22, 0.30, 0.16
NAME = "annulus"
MODES = 12
LOAD_N = 1000.0


def write_annulus(folder: Path, *, name: str = NAME, mesh_file: str | None = None) -> Path:
    """The annulus's CAX8 section ``name.inp`` and its mesh preset ``name.toml`` in ``folder``
    (``mesh_file``: what the preset names, default the section written next to it)."""
    r = np.linspace(R_I, R_O, 2 * NR + 1)
    z = np.linspace(-W / 2, W / 2, 2 * NZ + 1)
    label = -np.ones((r.size, z.size), dtype=int)
    lines = ["*HEADING", "solid annulus section (test)", "*NODE, NSET=ALL"]
    n = 0
    for i in range(r.size):
        for k in range(z.size):
            if i % 2 == 0 or k % 2 == 0:  # CAX8: no centre node
                n += 1
                label[i, k] = n
                lines.append(f"{n}, {r[i]:.17e}, {z[k]:.17e}")
    lines.append("*ELEMENT, TYPE=CAX8, ELSET=RUBBER")
    el = 0
    for i in range(0, r.size - 1, 2):
        for k in range(0, z.size - 1, 2):
            el += 1
            c = [label[i, k], label[i + 2, k], label[i + 2, k + 2], label[i, k + 2]]
            m = [label[i + 1, k], label[i + 2, k + 1], label[i + 1, k + 2], label[i, k + 1]]
            lines.append(", ".join(str(v) for v in [el, *c, *m]))
    lines += ["*NSET, NSET=BEAD", ", ".join(str(int(v)) for v in label[0] if v > 0)]
    (folder / f"{name}.inp").write_text("\n".join(lines) + "\n", encoding="utf-8")
    toml = folder / f"{name}.toml"
    toml.write_text(
        f"""[model]
name = "{name}"
kind = "mesh"
description = "a coarse solid annulus (test)"

[mesh]
mesh_file = "{mesh_file or name + ".inp"}"
revolve_elements = {AROUND}
rim_set = "BEAD"

[materials.RUBBER]
youngs_modulus_pa = 5.0e6
poisson_ratio = 0.45
density_kg_m3 = 1100.0

[road]
bed_stiffness_n_m3 = 1.0e8
""",
        encoding="utf-8",
    )
    return toml


@pytest.fixture(scope="module")
def user_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("userdir")
    write_annulus(folder)
    return folder


@pytest.fixture(scope="module")
def surface(user_dir):
    return model_surface(build_model(load_preset(user_dir / f"{NAME}.toml")))


# ------------------------------------------------------------------------- the boundary surface


def test_boundary_faces_of_a_revolved_annulus(surface):
    """Analytic: AROUND (2 NR + 2 NZ) boundary faces, each once, 8 triangles each."""
    nf = AROUND * (2 * NR + 2 * NZ)
    assert surface.patches.shape == (nf, 9)
    assert surface.triangles.shape == (8 * nf, 3)
    faces = {tuple(sorted(p)) for p in surface.patches.tolist()}
    assert len(faces) == nf  # every boundary face once
    assert all(len(set(p)) == 9 for p in surface.patches.tolist())
    # the faces' nodes are exactly the nodes on the four boundary surfaces
    x = surface.coords
    r = np.hypot(x[:, 0], x[:, 1])
    on = np.isclose(r, R_I) | np.isclose(r, R_O) | np.isclose(np.abs(x[:, 2]), W / 2)
    assert_allclose(surface.nodes, np.flatnonzero(on))
    # the rim set (r = R_I) is clamped, the tread line lies on the outer cylinder
    assert_allclose(np.hypot(*x[surface.rim_nodes, :2].T), R_I, rtol=1e-12)
    assert_allclose(surface.radius, R_O, rtol=1e-12)
    assert surface.tread_patches.shape[0] == AROUND * NZ  # the road's candidates: the tread


def test_boundary_normals_point_out_of_the_solid(surface):
    """Every triangle's normal points away from the solid; the enclosed volume is analytic."""
    t = surface.coords[surface.triangles]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    c = t.mean(axis=1)
    r = np.hypot(c[:, 0], c[:, 1])
    er = np.column_stack([c[:, 0] / r, c[:, 1] / r, np.zeros_like(r)])
    side = np.isclose(np.abs(c[:, 2]), W / 2)
    radial = np.einsum("ti,ti->t", n, er)
    assert np.all(np.sign(n[side, 2]) == np.sign(c[side, 2]))
    outer = ~side & (r > 0.5 * (R_I + R_O))
    inner = ~side & ~outer
    assert outer.sum() == inner.sum() == 8 * AROUND * NZ
    assert np.all(radial[outer] > 0) and np.all(radial[inner] < 0)
    m = 2 * AROUND
    exact = 0.5 * m * np.sin(2 * np.pi / m) * (R_O**2 - R_I**2) * W
    assert_allclose(surface.volume(), exact, rtol=1e-12)  # analytic


def test_boundary_needs_quadratic_solids():
    from skfem import MeshHex

    skm = MeshHex()
    with pytest.raises(InteropError, match="27-node hexahedral or 10-node tetrahedral mesh"):
        boundary_patches(skm, skm.p.T)


def test_boundary_of_10_node_tetrahedra():
    """Analytic: a 2 × 3 × 4 box of cubes, each split into 6 tetrahedra, has 2 triangles per
    boundary square, 2 (2·3 + 3·4 + 2·4) = 52 squares; the triangles enclose the box's volume
    24 (divergence theorem, normals outward) and cover its surface area 2·26 = 52."""
    from skfem import MeshTet, MeshTet2

    skm = MeshTet2.from_mesh(MeshTet.init_tensor(*(np.arange(k + 1.0) for k in (2, 3, 4))))
    coords = skm.doflocs.T
    patches, facets = boundary_patches(skm, coords)
    assert patches.shape == (2 * 52, 6) and np.unique(facets).size == facets.size
    tri = patch_triangles(patches)
    assert tri.shape == (4 * 2 * 52, 3)
    t = coords[tri]
    n2a = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    assert_allclose(np.einsum("ti,ti->", t.mean(axis=1), n2a) / 6.0, 24.0, rtol=1e-12)
    assert_allclose(0.5 * np.linalg.norm(n2a, axis=1).sum(), 52.0, rtol=1e-12)
    # each triangle's normal is the outward normal of the box face it lies on
    c = t.mean(axis=1)
    lo, hi = np.isclose(c, 0.0), np.isclose(c, [2.0, 3.0, 4.0])
    assert np.all((lo | hi).sum(axis=1) == 1)
    assert np.all(np.sign(n2a[lo]) == -1) and np.all(np.sign(n2a[hi]) == 1)


def test_display_surface_of_the_mesh(surface):
    s = mesh_surface(surface)
    assert s.kind == "mesh" and s.dim == 3
    assert_allclose(s.nodes, surface.nodes)
    assert s.nvertices == surface.nodes.size and s.faces.max() < s.nvertices
    assert_allclose(s.positions(), surface.coords[surface.nodes])
    # the rim band sits just inside the clamped radius, over the tyre's width
    rr = np.hypot(s.rim_vertices[:, 0], s.rim_vertices[:, 1])
    assert rr.max() < R_I and rr.max() > 0.95 * R_I
    assert_allclose(np.ptp(s.rim_vertices[:, 2]), W, rtol=1e-12)


# ----------------------------------------------------------------------- user directory files


def test_user_dir_mesh_preset_resolves_inside_the_directory(user_dir):
    cat = Catalogue(user_dir=UserDir(user_dir))
    assert f"dir: {NAME}.toml" in cat.model_names()
    p = cat.preset(f"dir: {NAME}.toml")
    assert p.kind == "mesh" and p.source == f"dir: {NAME}.toml"
    assert Path(p.mesh_file).parent == user_dir.resolve()


@pytest.mark.parametrize(
    "mesh_file, message",
    [
        ("../../etc/passwd", r"no '\.\.'"),
        ("/etc/passwd", "relative path inside that directory"),
        ("sub/../../x.inp", r"no '\.\.'"),
        (".hidden.inp", "no '..', no hidden"),
        ("missing.inp", "no such file in the user directory"),
        ("link.inp", "is a symbolic link"),
        ("linkdir/annulus.inp", "'linkdir' is a symbolic link"),
    ],
)
def test_user_dir_mesh_preset_outside_is_refused(tmp_path, user_dir, mesh_file, message):
    folder = tmp_path / "ud"
    folder.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    write_annulus(outside)  # a real mesh, outside the user directory
    os.symlink(outside / f"{NAME}.inp", folder / "link.inp")
    os.symlink(outside, folder / "linkdir")
    write_annulus(folder, name="bad", mesh_file=mesh_file)
    cat = Catalogue(user_dir=UserDir(folder))
    with pytest.raises(UserFileError, match=message) as info:
        cat.preset("dir: bad.toml")
    assert "dir: bad.toml: field mesh.mesh_file" in str(info.value)
    assert str(tmp_path) not in str(info.value)  # no server path in a client's message


def test_uploaded_mesh_preset_cannot_name_a_mesh(user_dir):
    text = (user_dir / f"{NAME}.toml").read_text(encoding="utf-8")
    cat = Catalogue()
    with pytest.raises(PresetError, match="one held in memory cannot name a mesh file"):
        cat.add_preset_upload("mine.toml", text.encode())
    with pytest.raises(PresetError, match="one held in memory"):
        preset_from_text(text, source="upload: mine.toml")


# -------------------------------------------------------------------------- engine, recording


@pytest.fixture(scope="module")
def engine(user_dir):
    return Engine(catalogue=Catalogue(user_dir=UserDir(user_dir)))


def _fast(engine, **changes):
    slot = RequestSlot()
    params = Params(model=f"dir: {NAME}.toml", n_modes=MODES, **changes)
    gen = slot.submit(params)
    slot.take()
    return engine.fast(params, gen, Check(slot, gen))


@pytest.fixture(scope="module")
def unloaded(engine):
    return _fast(engine, speed_kmh=60.0)


@pytest.fixture(scope="module")
def loaded(engine):
    return _fast(engine, speed_kmh=60.0, load_n=LOAD_N)


def test_engine_shows_a_mesh_preset(unloaded, loaded, engine):
    """The basis (child process), surface, mode table, static shape and patch of a mesh."""
    for fast in (unloaded, loaded):
        b = fast.bundle
        assert b.surface.kind == "mesh"
        assert b.surface.faces.shape == (8 * AROUND * (2 * NR + 2 * NZ), 3)
        assert b.surface_shapes.shape == (b.surface.nodes.size, 3, b.basis.nmodes)
        assert b.static_exact  # the mesh's basis carries its equilibrium
        # computed in the child process, read here from the disk cache: the child rebuilt
        # exactly the parent's preset from its JSON (the same cache key)
        assert b.info["cache_hit"]
        rows = mode_rows(fast.modes)
        assert len(rows) == fast.modes.eigenvalues.size > 0
        assert all(r["frequency_hz"] > 0 and np.isfinite(r["frequency_hz"]) for r in rows)
    assert not unloaded.bundle.contact.loaded
    lb = loaded.bundle
    assert lb.contact.loaded and lb.contact.patch_points.shape[0] > 0
    assert lb.deflection_mm > 0
    # the static shape presses into the Winkler road (compression only: the bed's springs carry
    # the load by penetration), by less than the hub's deflection
    y = lb.surface.node_reference[:, 1] + lb.static_u[:, 1]
    assert 0 < lb.contact.road_y - y.min() < 1e-3 * lb.deflection_mm
    # the load changes the mode table (the patch splits the pairs)
    f0, f1 = unloaded.frequencies_hz, loaded.frequencies_hz
    assert np.abs(f1[: f0.size] - f0[: f1.size]).max() > 1e-3 * f0.max()
    cb = engine.campbell(loaded, Check(RequestSlot(), 0), n_speeds=5)
    assert cb.frequencies_hz.shape[0] == 5 and np.isfinite(cb.frequencies_hz).all()
    res = engine.point_frf(loaded, n=50)
    assert np.isfinite(np.asarray(res.frf)).all()


def test_transient_on_a_mesh_preset(loaded):
    """The transient tab's solver call on a mesh preset (short flat-road run)."""
    from tyremodal.solver.rolling.rotating import rotating_model
    from tyremodal.solver.transient.stepping import simulate

    rot = rotating_model(loaded.bundle.basis, loaded.speed, damping=Engine.damping(loaded.params))
    res = simulate(rot, duration=0.01, dt=2e-4)
    assert np.isfinite(res.modal).all()


def test_mode_recording_of_a_mesh_preset_opens(loaded, tmp_path):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    from tyremodal.explorer.gui.panels.rerun_folder import mode_recording
    from tyremodal.explorer.recording import MESH_PATH, read_vertex_positions

    data = mode_recording(loaded, ViewState(mode_index=2, cycles=1))
    path = tmp_path / "mode.rrd"
    path.write_bytes(data)
    assert RrdReader(path).recordings()
    t, pos = read_vertex_positions(path, MESH_PATH)
    assert pos.shape[1:] == (loaded.bundle.surface.nvertices, 3) and t.size == pos.shape[0] > 1
    assert np.isfinite(pos).all() and np.ptp(pos[:, :, 1], axis=0).max() > 0


# ---------------------------------------------------------------------------------- the browser

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parent.parent / "artifacts"


def _first_row_hz(fast) -> str:
    return f"{fast.frequencies_hz[0]:.2f}"


@pytest.mark.slow  # about 60 s wall at load 5 (two child bases, software WebGL)
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium (apt-get install)"
)
def test_mesh_preset_in_chromium(user_dir):
    """A user-directory mesh preset in a real page: the mode table shows, and a load change
    made in the page (keyboard on the Load slider) reaches the server and updates the table."""
    sync_api = pytest.importorskip("playwright.sync_api")
    from explorer_helpers import free_port, wait_for

    from tyremodal.explorer.gui.app import ExplorerApp

    app = ExplorerApp(
        f"dir: {NAME}.toml",
        port=free_port(),
        n_modes=MODES,
        light=True,
        speed_kmh=60.0,
        load_n=0.0,
        user_dir=user_dir,
    )
    try:
        assert wait_for(lambda: app.result is not None or app.error, 120), "no first result"
        assert app.error is None, app.error
        assert app.wait_idle(120)
        assert app.tyre_view.surface.kind == "mesh"
        ARTIFACTS.mkdir(exist_ok=True)
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=str(CHROMIUM),
                args=["--headless", "--no-sandbox", "--disable-gpu"],
            )
            page = browser.new_page(viewport={"width": 1600, "height": 900})
            page.goto(app.url)
            page.wait_for_selector("canvas", timeout=30_000)
            page.get_by_role("tab", name="Modes").wait_for(timeout=10_000)

            def body() -> str:
                return page.inner_text("body")

            first = _first_row_hz(app.result)
            head = f"{len(mode_rows(app.result.modes))} complex modes at 60 km/h"
            assert wait_for(lambda: head in body() and "unloaded" in body(), 30), body()[:2000]
            assert wait_for(lambda: first in body(), 30), "the mode table is not shown"
            time.sleep(1.0)
            page.screenshot(path=str(ARTIFACTS / "explorer-mesh-unloaded.png"))

            thumb = page.locator(f'[id="{app.load._impl.uuid}"] [role=slider]')
            thumb.focus()
            for _ in range(round(LOAD_N / 100.0)):  # the Load slider's step: 100 N
                thumb.press("ArrowRight")
                time.sleep(0.05)
            # the server follows the page's slider (where it stops: a result arriving while
            # the keys are pressed may move the thumb back under load, so not exactly LOAD_N)
            assert wait_for(lambda: app.result.params.load_n > 0, 120), "no load reached"
            assert wait_for(lambda: app.wait_idle(1) and app.params == app.result.params, 120)
            load = app.result.params.load_n
            assert app.result.bundle.contact.loaded and 0 < load <= LOAD_N
            loaded = _first_row_hz(app.result)
            assert loaded != first
            assert wait_for(lambda: f"load {load:.0f} N" in body() and loaded in body(), 30)
            time.sleep(1.0)
            page.screenshot(path=str(ARTIFACTS / "explorer-mesh-loaded.png"))
            browser.close()
    finally:
        app.stop()


def test_downloads_of_a_mesh_preset(loaded, tmp_path):
    """The Downloads tab's files on a mesh preset: VTU zip (27-node hexahedra), UFF 55."""
    import io
    import zipfile

    import meshio

    from tyremodal.explorer.gui.panels.downloads import complex_modes_uff55, mode_shapes_vtu_zip

    with zipfile.ZipFile(io.BytesIO(mode_shapes_vtu_zip(loaded))) as zf:
        names = zf.namelist()
        assert len(names) == loaded.modes.eigenvalues.size
        zf.extract(names[0], tmp_path)
    m = meshio.read(tmp_path / names[0])
    assert m.cells[0].type == "hexahedron27" and len(m.cells[0].data) == AROUND * NR * NZ
    assert len(complex_modes_uff55(loaded)) > 0


def test_too_large_mesh_is_refused_before_building(user_dir):
    """The server refuses a mesh preset whose estimated peak memory exceeds its limit before
    any assembly (no FE model built, no child started)."""
    from tyremodal.solver.memory import ModelTooLargeError, estimate_model_bytes

    cat = Catalogue(user_dir=UserDir(user_dir))
    need = estimate_model_bytes(cat.preset(f"dir: {NAME}.toml"), n_modes=MODES)
    eng = Engine(catalogue=cat, memory_limit_bytes=need // 2)
    with pytest.raises(ModelTooLargeError, match=f"model {NAME} .* would need about"):
        _fast(eng, speed_kmh=60.0)
    assert eng.child is None and not eng._models


@pytest.mark.parametrize("model", ["tyre-ring", "seed-torus", "mesh"])
def test_basis_child_rebuilds_the_parents_preset(model, user_dir):
    """The basis child gets the preset as JSON (tuples become lists); it rebuilds exactly the
    parent's preset, so it fills the cache entry the parent then reads."""
    import dataclasses
    import json

    from tyremodal.explorer.gui.engine import _child_preset
    from tyremodal.solver.pipeline import preset_inputs

    p = load_preset(user_dir / f"{NAME}.toml" if model == "mesh" else model)
    q = _child_preset(p.kind, json.loads(json.dumps(dataclasses.asdict(p))))
    assert q == p and preset_inputs(q) == preset_inputs(p)


def test_shipped_mesh_preset_by_name():
    """``tyremodal explore passenger-205-55r16``: the shipped mesh preset is a catalogue name
    (the GUI's Preset list offers it; the command line's check accepts it)."""
    from tyremodal.explorer.gui.app import check_model

    cat = Catalogue()
    assert "passenger-205-55r16" in cat.model_names()
    p = cat.preset("passenger-205-55r16")
    assert p.kind == "mesh" and p.revolve_elements == 12
    check_model("passenger-205-55r16")  # no error
    with pytest.raises(PresetError, match=r"refused: choose one of .*passenger-205-55r16"):
        cat.preset("passenger-205-55r17")


def test_explore_command_line_takes_the_explorers_names(user_dir):
    """``tyremodal explore "dir: NAME" --user-dir DIR`` and ``explore passenger-205-55r16`` pass
    the command line's checks (they once failed as "no such preset file" / "unknown model");
    a user-directory mesh naming a file outside is refused there with its message."""
    from tyremodal.explorer.cli import build_parser
    from tyremodal.explorer.cli.checks import check_args

    for argv in (
        ["explore", f"dir: {NAME}.toml", "--user-dir", str(user_dir)],
        ["explore", "passenger-205-55r16"],
        ["explore", str(user_dir / f"{NAME}.toml")],
    ):
        check_args(build_parser().parse_args(argv))
    write_annulus(user_dir, name="outside", mesh_file="../annulus.inp")
    try:
        argv = ["explore", "dir: outside.toml", "--user-dir", str(user_dir)]
        args = build_parser().parse_args(argv)
        with pytest.raises(UserFileError, match=re.escape("mesh_file = '../annulus.inp' refused")):
            check_args(args)
    finally:
        for suffix in (".toml", ".inp"):
            (user_dir / f"outside{suffix}").unlink()


def test_simulate_recording_of_a_mesh_preset_has_mesh_frames(user_dir, tmp_path):
    """``tyremodal simulate MESH.toml --rrd`` records the deforming boundary surface, not only
    the series (the CLI hands the recording its preset: a mesh preset is not found by name)."""
    pytest.importorskip("rerun")
    from tyremodal.explorer.cli import main
    from tyremodal.explorer.recording import MESH_PATH, read_vertex_positions

    path = tmp_path / "run.rrd"
    argv = ["simulate", str(user_dir / f"{NAME}.toml"), "--speed", "10", "--load", str(LOAD_N)]
    argv += ["--modes", str(MODES), "--duration", "0.01", "--rrd", str(path)]
    assert main(argv) == 0
    t, pos = read_vertex_positions(path, MESH_PATH)
    faces = mesh_surface(model_surface(build_model(load_preset(user_dir / f"{NAME}.toml"))))
    assert pos.shape[1:] == (faces.nvertices, 3) and t.size == pos.shape[0] > 1
    assert np.isfinite(pos).all() and np.ptp(pos, axis=0).max() > 0
