"""Results own their output (:mod:`tyremodal.solver.results_io`): npz round trips, the CLI's JSON,
CSV tables, and the output paths of the commands.

Round trips are exact (golden: the saved file must give back every field bit for bit, rtol 0);
``to_dict`` must be byte for byte what the command printed (the command saves its result with
``--save``, so the loaded result's JSON is compared with the command's stdout). Small bases
(tyre-ring, 20 or 40 modes) keep each run to seconds; the session's private disk cache
(conftest) is shared with the CLI subprocesses.
"""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest
import scipy.sparse as sp
from explorer_helpers import run_cli
from numpy.testing import assert_allclose, assert_array_equal

from tyremodal.solver.results_io import ResultFileError, SavedResult, write_csv
from tyremodal.solver.rolling.campbell import CampbellResult, campbell
from tyremodal.solver.rolling.frf import (
    DispersionResult,
    FRFResult,
    dispersion,
    frf,
    hub_frf,
    probe,
)
from tyremodal.solver.rolling.rotating import ComplexModes, rotating_model
from tyremodal.solver.static.equilibrium import Equilibrium
from tyremodal.solver.transient.stepping import ModalHistory, TransientResult

MODES = ("--modes", "20")


# --------------------------------------------------------------------------- helpers


def assert_same(a, b, where: str = "result") -> None:
    """Exact equality of two saved values, recursively (arrays: same dtype, shape, values)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        if a.dtype.kind in "fc":
            assert_allclose(a, b, rtol=0, atol=0, equal_nan=True, err_msg=where)
        else:
            assert_array_equal(a, b, err_msg=where)
    elif sp.issparse(a):
        assert a.format == b.format and a.shape == b.shape, where
        assert (a != b).nnz == 0, where
    elif dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, ModalHistory):
        assert_same(vars(a), vars(b), f"{where}.__dict__")
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def round_trip(result, tmp_path, name="r.npz"):
    path = tmp_path / name
    result.save(path)
    back = type(result).load(path)
    assert_same(result, back, type(result).__name__)
    return back


def header(path) -> list[str]:
    with open(path, newline="", encoding="utf-8") as fh:
        return next(csv.reader(fh))


def rows(path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def basis():
    from tyremodal.solver.pipeline import modal_basis

    return modal_basis("tyre-ring", n_modes=20).elastic()


@pytest.fixture(scope="module")
def rot(basis):
    from tyremodal.solver.rolling.damping import Damping

    return rotating_model(basis, 30.0, damping=Damping.modal(0.02))


@pytest.fixture(scope="module")
def campbell_result(basis):
    return campbell(basis, np.linspace(0.0, 60.0, 4)).with_context(
        model="tyre-ring", rolling_radius_m=0.3, n2_pair={"tracked": False, "reason": "test"}
    )


# --------------------------------------------------------------------------- round trips


def test_every_result_class_is_a_saved_result():
    for cls in (CampbellResult, FRFResult, DispersionResult, TransientResult, ComplexModes,
                Equilibrium):  # fmt: skip
        assert issubclass(cls, SavedResult) and dataclasses.is_dataclass(cls)
        assert "context" in {f.name for f in dataclasses.fields(cls)}


def test_campbell_round_trip_is_exact(campbell_result, tmp_path):
    back = round_trip(campbell_result, tmp_path)
    assert isinstance(back.direction, tuple) and isinstance(back.labels[0], tuple)
    assert back.eigenvalues.dtype == np.complex128
    assert back.to_dict() == campbell_result.to_dict()


def test_frf_and_hub_frf_round_trips_are_exact(basis, rot, tmp_path):
    omega = 2 * np.pi * np.linspace(0.0, 200.0, 51)
    drive = probe(basis, 0, "radial")
    res = frf(rot, omega, outputs=probe(basis, 5, "radial"), inputs=drive)
    back = round_trip(res.with_context(model="tyre-ring", outputs=["radial"]), tmp_path)
    assert back.stability is not None and back.stability.speed == rot.speed
    round_trip(hub_frf(rot, omega, inputs=drive), tmp_path, "hub.npz")


def test_dispersion_with_modes_round_trip_is_exact(rot, tmp_path):
    res = dataclasses.replace(
        dispersion(rot, 2 * np.pi * np.arange(0, 150.0, 2.0)), modes=rot.modes()
    )
    assert np.isnan(res.kim_bolton).any()  # NaN outside each mode's order survives too
    back = round_trip(res, tmp_path)
    with np.load(tmp_path / "r.npz") as raw:  # top-level arrays under their own names
        assert_allclose(raw["magnitude"], res.magnitude, rtol=0)
    assert isinstance(back.modes, ComplexModes)


def test_complex_modes_round_trip_is_exact(rot, tmp_path):
    round_trip(rot.modes().with_context(model="tyre-ring"), tmp_path)


def test_equilibrium_round_trip_is_exact(tmp_path):
    from tyremodal.solver.fe.model import build_model
    from tyremodal.solver.presets import load_preset
    from tyremodal.solver.static.equilibrium import solve_loaded

    eq = solve_loaded(build_model(load_preset("tyre-ring")), deflection=0.01)
    back = round_trip(eq, tmp_path)
    assert sp.issparse(back.tangent) and back.contact.road.dim == 2
    assert back.to_dict() == eq.to_dict()


def test_transient_round_trip_rebuilds_the_modal_history_exactly(tmp_path):
    from tyremodal.solver.pipeline import modal_basis
    from tyremodal.solver.rolling.damping import Damping
    from tyremodal.solver.transient.road_profiles import parse_road
    from tyremodal.solver.transient.stepping import simulate

    basis = modal_basis("tyre-ring", n_modes=40, load=3000.0).elastic()
    rot = rotating_model(basis, 30.0, damping=Damping.modal(0.02))
    road = parse_road("cleat:height=0.01,length=0.02", speed_rad_s=30.0)
    res = simulate(rot, duration=0.02, road=road)
    back = round_trip(res, tmp_path)
    assert not back.history.built  # η is rebuilt from the saved stepped state on first use
    assert_allclose(back.modal, res.modal, rtol=0, atol=0)
    assert_allclose(back.modal_velocity, res.modal_velocity, rtol=0, atol=0)
    assert back.to_dict() == res.to_dict()


def test_a_file_naming_the_module_a_result_moved_out_of_still_loads(tmp_path):
    """Files saved before ``TransientResult`` and ``ModalHistory`` moved from ``stepping`` to
    ``transient.result`` name them ``transient.stepping:...``, which re-exports them: they load
    (exact, rtol 0); a name that resolves to another class is still refused."""
    history = ModalHistory(
        np.arange(12.0).reshape(3, 4), np.zeros((3, 0)), np.eye(4), np.zeros((4, 0))
    )
    res = TransientResult(
        time=np.arange(3.0),
        history=history,
        displacement=np.zeros((1, 2, 3)),
        output_nodes=np.array([0]),
        contact_nodes=np.zeros(0, dtype=int),
        contact_force=np.zeros((0, 3)),
        total_contact_force=np.zeros(3),
        patch_length=np.zeros(3),
        hub_force=np.zeros((2, 3)),
        speed=1.0,
        belt_speed=0.3,
        rolling_radius=0.3,
        dt=1e-4,
        steps=2,
        wall_time=0.1,
        road="flat",
    )
    path = tmp_path / "old.npz"
    res.save(path)
    with np.load(path) as raw:
        arrays = {k: raw[k] for k in raw.files}
    manifest = json.loads(str(arrays.pop("__manifest__")[()]))
    assert manifest["type"] == "transient.result:TransientResult"
    manifest["type"] = "transient.stepping:TransientResult"
    manifest["fields"]["history"]["__object__"] = "transient.stepping:ModalHistory"
    np.savez(path, **arrays, __manifest__=np.array(json.dumps(manifest)))
    back = TransientResult.load(path)
    assert_allclose(back.modal, res.modal, rtol=0, atol=0)
    assert back.to_dict() == res.to_dict()
    manifest["type"] = "transient.stepping:TransientOperators"
    np.savez(path, **arrays, __manifest__=np.array(json.dumps(manifest)))
    with pytest.raises(ResultFileError, match=r"holds a TransientOperators"):
        TransientResult.load(path)


def test_a_file_of_another_type_is_refused(campbell_result, tmp_path):
    path = tmp_path / "c.npz"
    campbell_result.save(path)
    with pytest.raises(ResultFileError, match=r"holds a CampbellResult .* not a FRFResult"):
        FRFResult.load(path)
    plain = tmp_path / "plain.npz"
    np.savez(plain, magnitude=np.ones(3))
    with pytest.raises(ResultFileError, match="not a saved result"):
        CampbellResult.load(plain)
    single = tmp_path / "single.npy"
    np.save(single, np.ones(3))
    with pytest.raises(ResultFileError, match="not a saved result"):
        CampbellResult.load(single)
    text = tmp_path / "text.npz"
    text.write_text("not a zip file")
    with pytest.raises(ResultFileError, match="not an npz file"):
        CampbellResult.load(text)


def test_a_manifest_naming_a_class_outside_the_solver_is_refused(campbell_result, tmp_path):
    path = tmp_path / "c.npz"
    campbell_result.save(path)
    with np.load(path) as raw:
        arrays = {k: raw[k] for k in raw.files}
    manifest = json.loads(str(arrays.pop("__manifest__")[()]))
    assert manifest["type"] == "rolling.campbell:CampbellResult"  # relative to the solver
    for name, message in (
        ("..os:system", "not a class of the solver"),
        ("os:system", "does not have"),  # solver.os: there is none
        ("rolling.campbell:campbell", "not a class"),
    ):
        manifest["fields"]["context"] = {"__object__": name, "state": {"__dict__": []}}
        np.savez(path, **arrays, __manifest__=np.array(json.dumps(manifest)))
        with pytest.raises(ResultFileError, match=message):
            CampbellResult.load(path)


# --------------------------------------------------------------------------- CSV tables


def test_campbell_csv_is_speed_by_branch_with_units(campbell_result, tmp_path):
    path = tmp_path / "c.csv"
    campbell_result.to_csv(path)
    head = header(path)
    assert head[:2] == ["speed_rad_s", "speed_kmh"]
    assert len(head) == 2 + campbell_result.eigenvalues.shape[1]
    assert all(h.startswith("b") and h.endswith("_hz") for h in head[2:])
    table = rows(path)
    assert len(table) == 4
    # analytic: v = 3.6 Ω R_e with the context's R_e = 0.3 m
    assert_allclose([float(r["speed_kmh"]) for r in table], 3.6 * 0.3 * np.linspace(0, 60, 4))
    f = campbell_result.frequencies_hz
    assert_allclose([float(r[head[2]]) for r in table], f[:, 0], rtol=1e-9)


def test_frf_dispersion_modes_csv_columns(basis, rot, tmp_path):
    omega = 2 * np.pi * np.linspace(0.0, 200.0, 11)
    drive = probe(basis, 0, "radial")
    hub = hub_frf(rot, omega, inputs=drive).with_context(outputs=["x", "y"])
    hub.to_csv(tmp_path / "hub.csv")
    assert header(tmp_path / "hub.csv") == ["frequency_hz"] + [
        f"{c}_{q}" for c in "xy" for q in ("real", "imag", "magnitude", "phase_deg")
    ]
    assert_allclose(
        [float(r["y_real"]) for r in rows(tmp_path / "hub.csv")], hub.frf[1, 0].real, rtol=1e-9
    )
    disp = dispersion(rot, omega, max_order=3)
    disp.to_csv(tmp_path / "d.csv")
    assert header(tmp_path / "d.csv") == ["frequency_hz"] + [
        f"n{k:+d}_magnitude_m_per_n" for k in range(-3, 4)
    ]
    modes = rot.modes()
    modes.to_csv(tmp_path / "m.csv")
    table = rows(tmp_path / "m.csv")
    assert list(table[0]) == [
        "mode", "n", "direction", "harmonic", "purity", "label", "frequency_hz",
        "damping_ratio", "growth_rate_1_s", "stable",
    ]  # fmt: skip
    assert len(table) == modes.n.size
    assert {r["direction"] for r in table} <= {"forward", "backward", "standing"}
    assert_allclose([float(r["frequency_hz"]) for r in table], modes.frequencies_hz, rtol=1e-9)


def test_write_csv_refuses_complex_and_ragged_columns(tmp_path):
    with pytest.raises(ValueError, match="complex"):
        write_csv(tmp_path / "a.csv", [("h", np.ones(2) * 1j)])
    with pytest.raises(ValueError, match="equally long"):
        write_csv(tmp_path / "a.csv", [("a", np.ones(2)), ("b", np.ones(3))])


# --------------------------------------------------------------------------- the CLI's JSON


def _cli(*args):
    run = run_cli(*args)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    return run


@pytest.mark.parametrize(
    ("cls", "args"),
    [
        (CampbellResult, ("campbell", "tyre-ring", *MODES, "--speeds", "0,36,108", "--kmh")),
        (
            FRFResult,
            ("frf", "tyre-ring", *MODES, "--speed", "30", "--drive", "-90", "--response", "45",
             "--fmin", "0", "--fmax", "200", "--df", "4"),
        ),
        (
            FRFResult,
            ("frf", "tyre-ring", *MODES, "--speed", "0", "--drive", "-90", "--hub", "--fmin", "0",
             "--fmax", "100", "--df", "5"),
        ),
        (
            DispersionResult,
            ("dispersion", "tyre-ring", *MODES, "--speed", "60", "--fmax", "150", "--df", "2"),
        ),
        (Equilibrium, ("static", "tyre-ring", "--deflection", "0.01")),
        (
            TransientResult,
            ("simulate", "tyre-ring", "--speed", "30", "--load", "3000", "--modes", "40",
             "--road", "cleat:height=0.01,length=0.02", "--duration", "0.02"),
        ),
    ],
    ids=["campbell", "frf", "hub-frf", "dispersion", "static", "simulate"],
)  # fmt: skip
def test_to_dict_is_the_cli_json_byte_for_byte(cls, args, tmp_path):
    saved, table = tmp_path / "r.npz", tmp_path / "r.csv"
    run = _cli(*args, "--json", "--save", str(saved))
    res = cls.load(saved)
    assert json.dumps(res.to_dict(), allow_nan=False) == run.stdout.strip()
    # and the CSV the command writes is the result's own table
    if cls is not FRFResult:  # frf: --csv and --json are exclusive
        _cli(*args, "--csv", str(table))
        assert header(table) == [name for name, _ in res.csv_columns()]


def test_dispersion_npz_is_the_saved_result(tmp_path):
    path = tmp_path / "m.npz"
    _cli("dispersion", "tyre-ring", *MODES, "--speed", "60", "--fmax", "100", "--npz", str(path))
    res = DispersionResult.load(path)
    assert res.modes is not None and res.context["model"] == "tyre-ring"


# --------------------------------------------------------------------------- output paths


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--save", "{tmp}/c.txt"), "--save"),
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--save", "{tmp}/no/c.npz"), "--save"),
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--save", "{tmp}"), "--save"),
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--csv", "{tmp}/c.npz"), "--csv"),
        (("campbell", "tyre-ring", "--speeds", "0:10:3", "--csv", ""), "--csv"),
        (("dispersion", "tyre-ring", "--speed", "1", "--csv", "{tmp}/no/d.csv"), "--csv"),
        (
            (
                "frf",
                "tyre-ring",
                "--speed",
                "1",
                "--drive",
                "0",
                "--response",
                "0",
                "--fmin",
                "0",
                "--fmax",
                "10",
                "--df",
                "1",
                "--save",
                "{tmp}/h.csv",
            ),
            "--save",
        ),
        (("static", "tyre-ring", "--deflection", "0.01", "--save", "{tmp}/s"), "--save"),
        (
            ("static", "tyre-ring", "--deflection", "0.01", "--csv", "{tmp}/s.csv", "--reduced"),
            "--csv",
        ),
        (
            ("simulate", "tyre-ring", "--speed", "30", "--load", "3000", "--save", "{tmp}/x/s.npz"),
            "--save",
        ),
        (
            ("simulate", "tyre-ring", "--speed", "30", "--load", "3000", "--plot", "{tmp}/s.jpg"),
            "--plot",
        ),
    ],
)
def test_a_malformed_output_path_is_refused_before_any_computation(args, field, tmp_path):
    run = run_cli(*(a.replace("{tmp}", str(tmp_path)) for a in args))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], run.stderr  # one line naming the option
    assert "computing" not in run.stderr and "solving" not in run.stderr
    assert not list(tmp_path.glob("*.npz")) and not list(tmp_path.glob("*.csv"))
