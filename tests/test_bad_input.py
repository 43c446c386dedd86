"""Bad input on every subcommand: one stderr line naming the option, exit 2, nothing computed.

Run in-process (``tyremodal.explorer.cli.main``): the functions that start a computation are
replaced by ones that fail the test, so a case passes only if it is refused *before* any
computation.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

import tyremodal.solver.fe.model
import tyremodal.solver.memory
import tyremodal.solver.pipeline
import tyremodal.solver.static.equilibrium
from tyremodal.explorer.cli import build_parser, main
from tyremodal.explorer.cli.checks import (
    check_args,
    free_dofs,
    largest_deflection,
    largest_road_rise,
    load_limit,
    speed_limit,
)
from tyremodal.solver.presets import load_preset

LOAD = ("--load", "3000")
FRF = ("--drive", "0", "--response", "0", "--fmin", "0", "--fmax", "100", "--df", "1")
SIM = ("simulate", "tyre-ring", "--speed", "10", *LOAD)


class ComputationStarted(BaseException):  # not an error the CLI may catch
    """Raised when a case reaches a computation."""


@pytest.fixture
def no_computation(monkeypatch):
    def refuse(*args, **kwargs):
        raise ComputationStarted

    monkeypatch.setattr(tyremodal.solver.pipeline, "modal_basis", refuse)
    monkeypatch.setattr(tyremodal.solver.fe.model, "build_model", refuse)
    monkeypatch.setattr(tyremodal.solver.static.equilibrium, "solve_loaded", refuse)
    # the memory limit as on a 16 GiB machine, whatever this one has
    monkeypatch.setattr(tyremodal.solver.memory, "physical_memory_bytes", lambda: 16 * 2**30)


def _files(tmp_path):
    """Paths the cases refer to: a binary 'CSV', presets with a huge integer."""
    (tmp_path / "binary.csv").write_bytes(bytes(range(256)) * 4)
    text = Path(load_preset("tyre-ring").source).read_text(encoding="utf-8")
    huge = "9" * 400  # a TOML integer far beyond a float
    for name, old, new in [
        ("radius", "radius_m = 0.3", f"radius_m = {huge}"),
        ("elements", "circumferential_elements = 180", f"circumferential_elements = {huge}"),
        ("refinement", "contact_refinement = 0.0", f"contact_refinement = {huge}"),
    ]:
        assert old in text
        (tmp_path / f"huge-{name}.toml").write_text(text.replace(old, new), encoding="utf-8")


# (argv, text the one line must contain: the option or field it names); {tmp} is a temp folder
CASES = [
    # modes
    (("modes", "tyre-ring", "--load", "1e308"), "--load"),
    (("modes", "tyre-ring", "--load", "-1"), "--load"),
    (("modes", "tyre-ring", "--load", "nan"), "--load"),
    (("modes", "tyre-ring", "--deflection", "5"), "--deflection"),
    (("modes", "tyre-ring", "--load", "1", "--deflection", "0.01"), "--deflection"),
    (("modes", "tyre-ring", "--modes", "0"), "--modes"),
    (("modes", "tyre-ring", "--with-road"), "--with-road"),
    (("modes", "seed-ring", "--load", "100"), "--load"),
    (("static", "seed-ring", "--deflection", "0.01"), "--deflection"),
    (("modes", "tyre-ring", "--modes", "1.5"), "--modes"),
    (("modes", "tyre-ring", "--modes", "99999999999"), "--modes"),
    (("modes", "tyre-ring", "--pressure", "1e308"), "--pressure"),
    (("modes", "tyre-ring", "--pressure", "-1"), "--pressure"),
    (("modes", "tyre-ring", "--circumferential-elements", "99999999999"),
     "--circumferential-elements"),
    (("modes", "tyre-ring", "--circumferential-elements", "1000000"),
     "--circumferential-elements"),
    (("modes", "tyre-ring", "--circumferential-elements", "7"), "--circumferential-elements"),
    (("modes", "seed-torus", "--circumferential-elements", "3000"),
     "--circumferential-elements"),
    (("modes", "seed-torus", "--circumferential-elements", "600"),
     "--circumferential-elements"),  # does not fit in memory
    (("modes", "no-such-model"), "unknown model"),
    (("modes", "{tmp}/huge-radius.toml"), "geometry.radius_m"),
    (("modes", "{tmp}/huge-elements.toml"), "mesh.circumferential_elements"),
    (("modes", "{tmp}/huge-refinement.toml"), "mesh.contact_refinement"),
    # static, load-sweep
    (("static", "tyre-ring", "--load", "1e308"), "--load"),
    (("static", "tyre-ring", "--deflection", "-1"), "--deflection"),
    (("static", "tyre-ring", "--load", "3000", "--pressure", "1e7"), "--pressure"),
    (("load-sweep", "tyre-ring", "--loads", "0,1e308"), "--loads"),
    (("load-sweep", "tyre-ring", "--loads", "0,heavy"), "--loads"),
    (("load-sweep", "tyre-ring", "--modes", "0"), "--modes"),
    # campbell
    (("campbell", "tyre-ring", "--speeds", "0:1e308:3"), "--speeds"),
    (("campbell", "tyre-ring", "--speeds", "0:1e9:3", "--kmh"), "--speeds"),
    (("campbell", "tyre-ring", "--speeds", "0:100"), "--speeds"),
    (("campbell", "tyre-ring", "--speeds", "0,fast"), "--speeds"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--damping", "-0.1"), "--damping"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--damping", "1e308"), "--damping"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--plot", "{tmp}/missing/c.png"), "--plot"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--plot", "{tmp}"), "--plot"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--plot", "{tmp}/c.jpg"), "--plot"),
    (("campbell", "tyre-ring", "--speeds", "0:10:3", "--load", "1e308"), "--load"),
    # frf
    (("frf", "tyre-ring", "--speed", "1e308", *FRF), "--speed"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "1e308", *FRF[2:]), "--drive"),
    (("frf", "tyre-ring", "--speed", "1", *FRF, "--direction", "axial"), "--direction"),
    (("frf", "tyre-ring", "--speed", "1", *FRF, "--response-direction", "axial"),
     "--response-direction"),
    (("frf", "tyre-ring", "--speed", "nan", *FRF), "--speed"),
    (("frf", "tyre-ring", "--speed", "1", *FRF[:-2], "--df", "1e308"), "--df"),
    (("frf", "tyre-ring", "--speed", "1", *FRF[:-2], "--df", "200"), "--df"),  # one frequency
    (("frf", "tyre-ring", "--speed", "1", *FRF[:-2], "--df", "0"), "--df"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
      "--fmin", "0", "--fmax", "1e308", "--df", "1"), "--fmax"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
      "--fmin", "-1", "--fmax", "10", "--df", "1"), "--fmin"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "0",
      "--fmin", "50", "--fmax", "10", "--df", "1"), "--fmax"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "node:99999", *FRF[2:]), "--drive"),
    (("frf", "tyre-ring", "--speed", "1", "--drive", "0", "--response", "node:-1", *FRF[4:]),
     "--response"),
    (("frf", "tyre-ring", "--speed", "1", *FRF, "--csv", "{tmp}/missing/h.csv"), "--csv"),
    (("frf", "tyre-ring", "--speed", "1", *FRF, "--modes", "99999999999"), "--modes"),
    # dispersion
    (("dispersion", "tyre-ring", "--speed", "1e308"), "--speed"),
    (("dispersion", "tyre-ring", "--speed", "1", "--df", "1e308"), "--df"),
    (("dispersion", "tyre-ring", "--speed", "1", "--max-order", "999"), "--max-order"),
    (("dispersion", "tyre-ring", "--speed", "1", "--drive", "1e308"), "--drive"),
    (("dispersion", "tyre-ring", "--speed", "1", "--npz", "{tmp}"), "--npz"),
    (("dispersion", "tyre-ring", "--speed", "1", "--npz", "{tmp}/map.txt"), "--npz"),
    (("dispersion", "tyre-ring", "--speed", "1", "--plot", "{tmp}/missing/d.png"), "--plot"),
    # simulate
    (("simulate", "tyre-ring", "--speed", "1e308", *LOAD), "--speed"),
    (("simulate", "tyre-ring", "--speed", "inf", *LOAD), "--speed"),
    (("simulate", "tyre-ring", "--speed", "1e308", "--kmh", *LOAD), "--speed"),
    (("simulate", "tyre-ring", "--speed", "10", "--load", "1e308"), "--load"),
    ((*SIM, "--duration", "1e308"), "--duration"),
    ((*SIM, "--duration", "0"), "--duration"),
    ((*SIM, "--dt", "1e308"), "--dt"),
    ((*SIM, "--dt", "1"), "--dt"),  # larger than the duration
    ((*SIM, "--dt", "1e-12"), "--dt"),  # 5e11 steps
    ((*SIM, "--damping", "-1"), "--damping"),
    ((*SIM, "--damping", "1e308"), "--damping"),
    ((*SIM, "--modes", "0"), "--modes"),
    ((*SIM, "--road", "iso8608:class=C,seed=1.5"), "seed"),
    ((*SIM, "--road", "iso8608:class=C,seed=-1"), "seed"),
    ((*SIM, "--road", "iso8608:class=C,seed=nan"), "seed"),
    ((*SIM, "--road", "iso8608:class=Z"), "--road"),
    ((*SIM, "--road", "cleat:height=1e308,length=0.02"), "--road"),
    ((*SIM, "--road", "sine:amp=1e308,wavelength=0.1"), "--road"),
    ((*SIM, "--road", "bumpy"), "--road"),
    ((*SIM, "--road", "csv:{tmp}/binary.csv"), "binary.csv"),
    ((*SIM, "--road", "csv:{tmp}/missing.csv"), "missing.csv"),
    ((*SIM, "--csv", "{tmp}/missing/out.csv"), "--csv"),
    ((*SIM, "--npz", "{tmp}"), "--npz"),
    ((*SIM, "--rrd", "{tmp}/missing/out.rrd"), "--rrd"),
    # explore
    (("explore", "tyre-ring", "--modes", "0"), "--modes"),
    (("explore", "tyre-ring", "--fps", "1e308"), "--fps"),
    (("explore", "tyre-ring", "--modes", "99999999999"), "--modes"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "names"), CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_input_is_one_line_exit_2_before_any_computation(
    argv, names, tmp_path, capsys, no_computation
):
    _files(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    t0 = time.perf_counter()
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    elapsed = time.perf_counter() - t0
    out, err = capsys.readouterr()
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # one line: no usage block, no progress
    assert names in lines[0], lines[0]
    assert "error" in lines[0] and "Traceback" not in err
    assert out == ""
    assert elapsed < 3.0  # nothing was computed (and the patched solvers were not reached)


GOOD = [
    ("modes", "tyre-ring", "--load", "3000", "--modes", "30"),
    ("modes", "seed-torus", "--circumferential-elements", "64"),
    ("static", "tyre-ring", "--deflection", "0.01"),
    ("load-sweep", "tyre-ring", "--loads", "0,3000,4500"),
    ("campbell", "tyre-ring", "--speeds", "0:100:11", "--plot", "{tmp}/c.png"),
    ("campbell", "tyre-ring", "--speeds", "0:300:4", "--kmh"),
    ("frf", "tyre-ring", "--speed", "30", *FRF, "--csv", "{tmp}/h.csv"),
    ("frf", "tyre-ring", "--speed", "30", "--drive", "node:5", "--response", "node:1079",
     *FRF[4:]),
    ("dispersion", "tyre-ring", "--speed", "30", "--max-order", "180", "--npz", "{tmp}/m.npz"),
    (*SIM, "--road", "iso8608:class=C,seed=1", "--duration", "0.5", "--dt", "1e-4"),
    (*SIM, "--road", "cleat:height=0.01,length=0.02", "--csv", "{tmp}/s.csv"),
    (*SIM, "--road", "thesis", "--kmh"),
    ("explore", "tyre-ring", "--modes", "40"),
]  # fmt: skip


@pytest.mark.parametrize("argv", GOOD, ids=[" ".join(a) for a in GOOD])
def test_good_input_passes_the_checks(argv, tmp_path, no_computation):
    args = build_parser().parse_args([a.replace("{tmp}", str(tmp_path)) for a in argv])
    check_args(args)  # no exception: the ranges do not refuse ordinary runs


def test_physical_limits_of_the_presets():
    from tyremodal.solver.static.validity import deflection_limit, section_height

    ring = load_preset("tyre-ring")
    # analytic: c_L = sqrt(EA/ρA) = sqrt(1.3e6/3) m/s over the tread radius a + h/2
    assert speed_limit(ring) == pytest.approx((1.3e6 / 3.0) ** 0.5 / (0.3 + ring.thickness / 2))
    for name in ("seed-ring", "tyre-ring", "seed-torus"):
        p = load_preset(name).with_options(circumferential_elements=8)  # δ_max: geometry only
        if p.kind == "torus":
            p = p.with_options(section_elements=4)
        fe = tyremodal.solver.fe.model.build_model(p)
        # cross-method: the same limits as the solver's own checks
        # (tyremodal.solver.static.validity)
        assert largest_road_rise(p) == pytest.approx(section_height(fe), rel=1e-12)
        assert largest_deflection(p) == pytest.approx(deflection_limit(fe), rel=1e-12)
        assert free_dofs(p) == fe.free_dofs.size  # analytic count = the built model's
    # analytic: rigid circle R pressed δ_max = 0.4 × section height (R/2) = 0.06 m into
    # k = 1e7 N/m²: F = k R (2 R sin θ0 − 2 (R − δ) θ0), cos θ0 = 1 − δ/R
    r = 0.3 + ring.thickness / 2
    d = 0.4 * 0.15
    import math

    th = math.acos(1 - d / r)
    bed = 1e7 * r * (2 * r * math.sin(th) - 2 * (r - d) * th)
    # analytic: the foundation passes at most 2π a max(k_r, k_t) δ = 2π 0.3 1.2e6 0.06 N
    foundation = 2 * math.pi * 0.3 * 1.2e6 * d
    assert load_limit(ring) == pytest.approx(min(bed, foundation), rel=1e-12)
    assert load_limit(ring) > 4500.0  # the README's load sweep stays in range
    assert load_limit(load_preset("seed-ring")) == 0.0  # a free ring carries no road load


def test_preset_with_a_byte_order_mark_loads(tmp_path):
    src = load_preset("tyre-ring").source
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + open(src, "rb").read())
    assert load_preset(path).with_options(source="") == load_preset("tyre-ring").with_options(
        source=""
    )


def test_with_options_rechecks_the_schema_upper_bounds():
    from tyremodal.solver.presets import PresetError

    with pytest.raises(PresetError, match=r"mesh.circumferential_elements = 1000000 .*\[8, 4000\]"):
        load_preset("tyre-ring").with_options(circumferential_elements=1_000_000)
    with pytest.raises(PresetError, match=r"mesh.section_elements"):
        load_preset("seed-torus").with_options(section_elements=10**30)
    with pytest.raises(PresetError, match=r"inflation.pressure_pa"):
        load_preset("seed-torus").with_options(pressure=1e308)
