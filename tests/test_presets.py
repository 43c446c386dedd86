"""Presets: loading by name or path, derived section values, and clear errors for bad files."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from numpy.testing import assert_allclose

from solver.presets import PresetError, list_presets, load_preset, resolve_preset_path


def test_shipped_presets_load():
    assert {"seed-ring", "tyre-ring", "seed-torus"} <= set(list_presets())
    for name in list_presets():
        p = load_preset(name)
        assert p.name == name
        assert load_preset(resolve_preset_path(name)) == p  # by path gives the same preset


def test_ring_sections_match_the_preset():
    seed = load_preset("seed-ring")
    # analytic: solid circle r = 5 mm: A = πr², I = πr⁴/4; E = 2e9, ρ = 7800
    assert_allclose(seed.axial_stiffness, 2e9 * math.pi * 0.005**2, rtol=1e-12)
    assert_allclose(seed.bending_stiffness, 2e9 * math.pi * 0.005**4 / 4, rtol=1e-12)
    assert_allclose(seed.mass_per_length, 7800 * math.pi * 0.005**2, rtol=1e-12)
    tyre = load_preset("tyre-ring")
    # literature values of the preset (issue): EA, EI, ρA, T0 = p b a
    assert_allclose(
        [tyre.axial_stiffness, tyre.bending_stiffness, tyre.mass_per_length, tyre.tension],
        [1.3e6, 2.0, 3.0, 2e5 * 0.15 * 0.3],
        rtol=1e-12,
    )
    torus = load_preset("seed-torus")
    assert_allclose(torus.tube_centre_radius, 0.2, rtol=1e-12)


BASE = """
[model]
name = "bad"
kind = "ring"
[geometry]
radius_m = 0.3
section = "circular"
section_radius_m = 0.005
[material]
youngs_modulus_pa = 2.0e9
poisson_ratio = 0.3
density_kg_m3 = 7800.0
"""


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "poisson_ratio = 0.3",
            "poisson_ratio = 0.5",
            "material.poisson_ratio = 0.5 is out of range [0, 0.5)",
        ),
        ("youngs_modulus_pa = 2.0e9", "youngs_modulus_pa = -1.0", "material.youngs_modulus_pa"),
        ("youngs_modulus_pa = 2.0e9", 'youngs_modulus_pa = "stiff"', "must be a number"),
        ("radius_m = 0.3", "radious_m = 0.3", "unknown field geometry.radious_m"),
        ("section_radius_m = 0.005", "section_radius_m = 0.5", "smaller than the radius"),
        ('kind = "ring"', 'kind = "blob"', "model.kind"),
        ("density_kg_m3 = 7800.0", "", "missing required field material.density_kg_m3"),
        ("[material]", "[materials]", "unknown section [materials]"),
        ("radius_m = 0.3", "radius_m = ", "not valid TOML"),
    ],
)
def test_bad_preset_names_file_field_and_range(tmp_path, old, new, expected):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(old, new))
    with pytest.raises(PresetError) as err:
        load_preset(path)
    assert str(path) in str(err.value)
    assert expected in str(err.value)


def test_torus_radii_must_be_consistent(tmp_path):
    text = load_preset("seed-torus").source and open(load_preset("seed-torus").source).read()
    path = tmp_path / "torus.toml"
    path.write_text(text.replace("wall_thickness_m = 0.01", "wall_thickness_m = 0.2"))
    with pytest.raises(PresetError, match=r"wall_thickness_m = 0\.2 must be smaller than"):
        load_preset(path)


def test_override_is_validated():
    with pytest.raises(PresetError, match="pressure"):
        load_preset("tyre-ring").with_options(pressure=-1.0)


def test_cli_reports_bad_preset_without_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace("poisson_ratio = 0.3", "poisson_ratio = 0.7"))
    run = subprocess.run(
        [sys.executable, "-m", "explorer.cli", "modes", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2
    assert "material.poisson_ratio = 0.7 is out of range" in run.stderr
    assert "Traceback" not in run.stderr
