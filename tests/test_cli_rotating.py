"""The rolling-tyre commands ``tyremodal campbell | frf | dispersion`` (subprocess, tyre-ring).

Small bases (``--modes 20``) keep every run to a few seconds; the disk cache (conftest) is shared
by the subprocesses, so the basis is computed once.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from explorer_helpers import run_cli
from numpy.testing import assert_allclose

from tyremodal.solver.presets import load_preset

MODES = ("--modes", "20")


def _run(*args, ok: bool = True):
    run = run_cli(*args)
    if ok:
        assert run.returncode == 0, run.stderr
        assert "Traceback" not in run.stderr
    return run


def _tread_radius() -> float:
    # analytic: the tread line is the outer surface of the equivalent rectangle, R = a + h/2 with
    # h = sqrt(12 EI / EA) (tyre-ring.toml: a = 0.3 m, EI = 2 N m², EA = 1.3e6 N)
    p = load_preset("tyre-ring")
    return p.radius + 0.5 * np.sqrt(12 * p.bending_stiffness / p.axial_stiffness)


def _branch(out, n, direction):
    (b,) = [b for b in out["branches"] if b["n"] == n and b["direction"] == direction]
    return np.array(b["frequencies_hz"])


def test_campbell_json_schema_and_physics():
    run = _run("campbell", "tyre-ring", *MODES, "--speeds", "0:100:6", "--json")
    out = json.loads(run.stdout)  # exactly one JSON document on stdout
    assert {"speeds_rad_s", "critical_speed_rad_s", "branches"} <= set(out)
    assert_allclose(out["speeds_rad_s"], np.linspace(0, 100, 6), rtol=0, atol=1e-12)
    assert len(out["branches"]) == 20  # one per elastic mode (the foundation ring has none rigid)
    for b in out["branches"]:
        assert set(b) == {
            "n",
            "direction",
            "frequencies_hz",
            "damping_ratio",
            "stable",
            "harmonic",
            "purity",
            "label",
            "wave_direction",
        }
        assert len(b["harmonic"]) == len(b["purity"]) == len(b["label"]) == 6
        assert len(b["wave_direction"]) == 6
        assert b["direction"] in {"forward", "backward", "standing"}
        assert len(b["frequencies_hz"]) == len(b["damping_ratio"]) == len(b["stable"]) == 6
        assert all(b["stable"])  # undamped (default ζ = 0): neutrally stable below critical
        assert_allclose(b["damping_ratio"], 0.0, atol=1e-9)
    assert out["critical_speed_rad_s"] is None
    fwd, bwd = _branch(out, 2, "forward"), _branch(out, 2, "backward")
    assert np.all(np.diff(fwd) > 0) and np.all(np.diff(bwd) < 0)  # the n = 2 pair splits
    assert fwd[0] == pytest.approx(bwd[0], rel=1e-9)  # degenerate at rest
    # docs/design.md: on the foundation ring the n = 1 hub-translation pair does not split
    f1, b1 = _branch(out, 1, "forward"), _branch(out, 1, "backward")
    assert_allclose(f1, b1, rtol=1e-3)
    # cross-method: at rest, the branches are the standing tyre's modes (`tyremodal modes`)
    modes = json.loads(_run("modes", "tyre-ring", *MODES, "--json").stdout)
    at_rest = sorted(b["frequencies_hz"][0] for b in out["branches"])
    assert_allclose(at_rest, modes["frequencies_hz"], rtol=1e-8)


def test_campbell_kmh_plot_and_table(tmp_path):
    png = tmp_path / "campbell.png"
    run = _run(
        "campbell", "tyre-ring", *MODES, "--speeds", "0,36,108", "--kmh", "--json", "--plot", png
    )
    out = json.loads(run.stdout)
    radius = _tread_radius()
    # analytic: Ω = v / 3.6 / R
    assert_allclose(out["speeds_rad_s"], [0.0, 10.0 / radius, 30.0 / radius], rtol=1e-9)
    assert out["tread_radius_m"] == pytest.approx(radius, rel=1e-9)
    assert out["speeds_kmh"] == [0.0, 36.0, 108.0]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    table = _run("campbell", "tyre-ring", *MODES, "--speeds", "0:50:3").stdout
    assert "direction" in table and "stable at every speed" in table
    assert sum(1 for line in table.splitlines() if line.strip().endswith(" yes")) == 20


def test_frf_json_matches_a_direct_solve_and_csv(tmp_path):
    from tyremodal.solver.pipeline import modal_basis
    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.rolling.frf import probe, tread_node_at
    from tyremodal.solver.rolling.rotating import rotating_model

    args = ("frf", "tyre-ring", *MODES, "--speed", "30", "--drive", "-90", "--response", "45")
    args += ("--response-direction", "tangential", "--fmin", "0", "--fmax", "300", "--df", "2")
    out = json.loads(_run(*args, "--json").stdout)
    assert {"speed_rad_s", "kind", "frequencies_hz", "real", "imag", "drive", "response"} <= set(
        out
    )
    assert out["kind"] == "receptance" and out["units"] == "m/N"
    f = np.array(out["frequencies_hz"])
    assert f.size == 151 and f[0] == 0 and f[-1] == pytest.approx(300)
    h = np.array(out["real"]) + 1j * np.array(out["imag"])
    assert h.shape == (1, 1, 151)
    assert out["drive"]["angle_deg"] == pytest.approx(-90, abs=0.5)  # the patch node
    assert out["response"]["angle_deg"] == pytest.approx(45, abs=0.5)
    # cross-method: the reduced system solved per frequency, (K̃ − ω²I + iωC̃) η = Φᵀf
    basis = modal_basis("tyre-ring", n_modes=20).elastic()
    rot = rotating_model(basis, 30.0, damping=Damping.modal(0.02))
    drive = probe(basis, tread_node_at(basis, -np.pi / 2), "radial")
    resp = probe(basis, tread_node_at(basis, np.pi / 4), "tangential")
    for j in (0, 42, 77, 150):
        w = 2 * np.pi * f[j]
        a = rot.stiffness - w**2 * np.eye(rot.nmodes) + 1j * w * rot.damping_matrix
        ref = (resp @ basis.shapes) @ np.linalg.solve(a, basis.shapes.T @ drive)
        assert h[0, 0, j] == pytest.approx(ref, rel=1e-8)
    # the same FRF as CSV, with a plot
    path, png = tmp_path / "frf.csv", tmp_path / "frf.png"
    _run(*args, "--csv", path, "--plot", png)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 151 and set(rows[0]) >= {"frequency_hz", "real", "imag", "magnitude"}
    assert_allclose([float(r["real"]) for r in rows], h[0, 0].real, rtol=1e-8, atol=1e-20)
    assert png.stat().st_size > 20_000


def test_hub_frf_carries_the_static_force():
    args = ("frf", "tyre-ring", *MODES, "--speed", "0", "--drive", "-90", "--hub")
    out = json.loads(_run(*args, "--fmin", "0", "--fmax", "100", "--df", "1", "--json").stdout)
    h = np.array(out["real"]) + 1j * np.array(out["imag"])
    assert h.shape == (2, 1, 101) and out["outputs"] == ["x", "y"]
    # analytic: static equilibrium, the hub carries the applied unit force (radial at the patch:
    # -y); 20 modes leave out the n = 1 extensional family (measured 1.2 % short)
    assert h[1, 0, 0].real == pytest.approx(-1.0, rel=0.02)
    assert abs(h[0, 0, 0]) < 1e-9


def test_dispersion_json_npz_plot(tmp_path):
    png, npz = tmp_path / "map.png", tmp_path / "map.npz"
    args = ("dispersion", "tyre-ring", *MODES, "--speed", "60", "--fmax", "250", "--df", "0.5")
    out = json.loads(_run(*args, "--json", "--plot", png, "--npz", npz).stdout)
    n = np.array(out["n"])
    f = np.array(out["frequencies_hz"])
    mag = np.array(out["magnitude"])
    assert mag.shape == (n.size, f.size) and n[0] == -n[-1]
    assert_allclose(out["wavenumber_rad_m"], n / _tread_radius(), rtol=1e-9)

    def ridge(k):
        return f[np.argmax(mag[np.searchsorted(n, k)])]

    # forward waves (+n) ride above the backward ones in the fixed frame
    assert ridge(3) > ridge(-3) + 20
    # the ridge sits on the rotating model's eigenvalue of that n and direction (ζ = 0.02)
    fwd3 = [m["frequency_hz"] for m in out["modes"] if m["n"] == 3 and m["direction"] == "forward"]
    assert ridge(3) == pytest.approx(fwd3[0], abs=1.0)
    # Kim–Bolton reference: f_s + nΩ/2π exactly, f_s the standing frequencies (`modes`)
    modes = json.loads(_run("modes", "tyre-ring", *MODES, "--json").stdout)
    fs3 = next(fr for fr, k in zip(modes["frequencies_hz"], modes["n"], strict=True) if k == 3)
    kb = np.array(out["kim_bolton_hz"], dtype=float)  # null -> nan
    col = kb[:, np.searchsorted(n, 3)]
    assert np.nanmin(col) == pytest.approx(fs3 + 3 * 60 / (2 * np.pi), rel=1e-9)
    with np.load(npz) as a:
        assert_allclose(a["magnitude"], mag, rtol=1e-12)
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (("campbell", "tyre-ring", "--speeds", "0:100"), "--speeds"),
        (("campbell", "tyre-ring", "--speeds", "0,fast"), "--speeds"),
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--damping", "-0.1"), "--damping"),
        (("frf", "tyre-ring", "--speed", "nan", "--drive", "0", "--response", "0",
          "--fmin", "0", "--fmax", "10", "--df", "1"), "--speed"),
        (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
          "--fmin", "50", "--fmax", "10", "--df", "1"), "--fmax"),
        (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
          "--fmin", "0", "--fmax", "10", "--df", "0"), "--df"),
        (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
          "--fmin", "0", "--fmax", "20000", "--df", "0.05"), "200000"),
        (("frf", "tyre-ring", *MODES, "--speed", "1", "--drive", "node:100000",
          "--response", "0", "--fmin", "0", "--fmax", "10", "--df", "1"), "--drive"),
        (("dispersion", "tyre-ring", *MODES, "--speed", "1", "--max-order", "999"),
         "--max-order"),
    ],
)  # fmt: skip
def test_bad_input_names_the_field_and_exits_2(args, field):
    run = _run(*args, ok=False)
    assert run.returncode == 2, run.stderr
    assert field in run.stderr and "Traceback" not in run.stderr
    assert run.stdout == ""
