"""Presets: loading by name or path, derived section values, and clear errors for bad files."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
import tomllib

import pytest
from numpy.testing import assert_allclose

from tyremodal.solver import presets
from tyremodal.solver.presets import (
    PresetError,
    list_presets,
    load_preset,
    preset_from_text,
    resolve_preset_path,
)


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
        [sys.executable, "-m", "tyremodal.explorer.cli", "modes", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2
    assert "material.poisson_ratio = 0.7 is out of range" in run.stderr
    assert "Traceback" not in run.stderr


# ------------------------------------------------------------- the declarative schema (issue 11)
# The expected ranges and units below are written out by hand (the and the README's
# limits), not read from the schema, so a changed bound or unit fails here.

RESULTANTS = """
[model]
name = "res"
kind = "ring"
[geometry]
radius_m = 0.3
section = "resultants"
width_m = 0.15
[section]
axial_stiffness_n = 1.3e6
bending_stiffness_n_m2 = 2.0
mass_per_length_kg_m = 3.0
"""

TORUS = """
[model]
name = "tor"
kind = "torus"
[geometry]
outer_radius_m = 0.3
tube_radius_m = 0.1
wall_thickness_m = 0.01
rim_half_angle_deg = 50.0
[material]
youngs_modulus_pa = 4.8e8
poisson_ratio = 0.45
density_kg_m3 = 1200.0
"""

BASES = {"ring": BASE, "resultants": RESULTANTS, "torus": TORUS}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return repr(v)


def _dump(data: dict) -> str:
    """A TOML text of tables of scalars (all a preset has); top-level scalars first."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for table, body in data.items():
        if isinstance(body, dict):
            lines += [f"[{table}]", *(f"{k} = {_toml_value(v)}" for k, v in body.items())]
    return "\n".join(lines) + "\n"


def _edited(base: str, dotted: str, value=None, *, delete: bool = False) -> str:
    data = tomllib.loads(BASES[base])
    table, _, key = dotted.partition(".")
    if delete:
        if key:
            del data[table][key]
        else:
            del data[table]
    elif key:
        data.setdefault(table, {})[key] = value
    else:
        data[table] = value
    return _dump(data)


def _error(text: str) -> str:
    with pytest.raises(PresetError) as err:
        preset_from_text(text, source="case.toml")
    message = str(err.value)
    assert message.startswith("case.toml: ") and "\n" not in message
    return message


# (base, table.key, a value out of range, the message's range and unit)
RANGES = [
    ("ring", "geometry.radius_m", 0.0, "(0, 10] m"),
    ("ring", "geometry.radius_m", 10.5, "(0, 10] m"),
    ("ring", "geometry.section_radius_m", 0.0, "(0, 1] m"),
    ("ring", "geometry.section_radius_m", 1.5, "(0, 1] m"),
    ("resultants", "geometry.width_m", 0.0, "(0, 5] m"),
    ("resultants", "geometry.width_m", 6.0, "(0, 5] m"),
    ("resultants", "section.axial_stiffness_n", 0.0, "(0, inf) N"),
    ("resultants", "section.bending_stiffness_n_m2", -2.0, "(0, inf) N m²"),
    ("resultants", "section.mass_per_length_kg_m", 0.0, "(0, inf) kg/m"),
    ("ring", "material.youngs_modulus_pa", -1.0, "(0, inf) Pa"),
    ("ring", "material.youngs_modulus_pa", math.inf, "(0, inf) Pa (must be finite)"),
    ("ring", "material.poisson_ratio", 0.5, "[0, 0.5)"),
    ("ring", "material.poisson_ratio", -0.1, "[0, 0.5)"),
    ("ring", "material.density_kg_m3", 0.0, "(0, inf) kg/m³"),
    ("ring", "foundation.radial_stiffness_n_m2", -1.0, "[0, inf) N/m²"),
    ("ring", "foundation.tangential_stiffness_n_m2", math.nan, "[0, inf) N/m² (must be finite)"),
    ("ring", "inflation.pressure_pa", -1.0, "[0, 5e+06] Pa"),
    ("ring", "inflation.pressure_pa", 5.1e6, "[0, 5e+06] Pa"),
    ("ring", "road.bed_stiffness_n_m2", 0.0, "(0, inf) N/m²"),
    ("ring", "mesh.circumferential_elements", 7, "[8, 4000]"),
    ("ring", "mesh.circumferential_elements", 4001, "[8, 4000]"),
    ("ring", "mesh.radial_elements", 0, "[1, 16]"),
    ("ring", "mesh.radial_elements", 17, "[1, 16]"),
    ("ring", "mesh.contact_refinement", 0.9, "[0, 0.9)"),
    ("torus", "geometry.outer_radius_m", 0.0, "(0, 10] m"),
    ("torus", "geometry.outer_radius_m", 11.0, "(0, 10] m"),
    ("torus", "geometry.tube_radius_m", 0.0, "(0, 10) m"),
    ("torus", "geometry.wall_thickness_m", -0.01, "(0, 10) m"),
    ("torus", "geometry.rim_half_angle_deg", 171.0, "[0, 170] deg"),
    ("torus", "geometry.rim_half_angle_deg", -1.0, "[0, 170] deg"),
    ("torus", "material.youngs_modulus_pa", 0.0, "(0, inf) Pa"),
    ("torus", "material.poisson_ratio", 0.5, "[0, 0.5)"),
    ("torus", "material.density_kg_m3", -1.0, "(0, inf) kg/m³"),
    ("torus", "inflation.pressure_pa", -1.0, "[0, 5e+06] Pa"),
    ("torus", "road.bed_stiffness_n_m3", 0.0, "(0, inf) N/m³"),
    ("torus", "mesh.circumferential_elements", 2001, "[8, 2000]"),
    ("torus", "mesh.section_elements", 1, "[2, 400]"),
    ("torus", "mesh.section_elements", 401, "[2, 400]"),
    ("torus", "mesh.wall_elements", 0, "[1, 8]"),
    ("torus", "mesh.wall_elements", 9, "[1, 8]"),
    ("torus", "mesh.contact_refinement", -0.1, "[0, 0.9)"),
]


@pytest.mark.parametrize(("base", "dotted", "value", "allowed"), RANGES)
def test_each_field_out_of_range_is_named_with_its_range_and_unit(base, dotted, value, allowed):
    message = _error(_edited(base, dotted, value))
    assert f"field {dotted} = {value!r} is out of range {allowed}" in message


def test_the_range_table_covers_every_numeric_field_of_the_schema():
    kinds = {"ring": presets.RingFile, "resultants": presets.RingFile, "torus": presets.TorusFile}
    for kind, schema in (("ring", presets.RingFile), ("torus", presets.TorusFile)):
        numeric = set()
        for table in schema.model_fields:
            cls = presets._table_class(schema, table)
            for key, f in cls.model_fields.items():
                if f.metadata:  # bounded numbers; name, kind, description, section are not
                    numeric.add(f"{table}.{key}")
        tested = {d for b, d, _, _ in RANGES if kinds[b] is schema}
        assert tested == numeric, kind


# values on the allowed side of each closed bound load
@pytest.mark.parametrize(
    ("base", "dotted", "value"),
    [
        ("ring", "geometry.radius_m", 10.0),
        ("ring", "material.poisson_ratio", 0.0),
        ("ring", "material.poisson_ratio", 0.4999),
        ("ring", "inflation.pressure_pa", 5.0e6),
        ("ring", "mesh.circumferential_elements", 8),
        ("ring", "mesh.circumferential_elements", 4000),
        ("ring", "mesh.contact_refinement", 0.899),
        ("ring", "foundation.radial_stiffness_n_m2", 0.0),
        ("torus", "geometry.rim_half_angle_deg", 170.0),
        ("torus", "geometry.rim_half_angle_deg", 0),  # an integer for a float key
        ("torus", "mesh.wall_elements", 8),
    ],
)
def test_values_on_the_bounds_load(base, dotted, value):
    preset_from_text(_edited(base, dotted, value), source="case.toml")


@pytest.mark.parametrize(
    ("base", "dotted", "value", "delete", "expected"),
    [
        ("ring", "geometry.radius_m", None, True, "missing required field geometry.radius_m"),
        ("ring", "geometry", None, True, "missing required section [geometry]"),
        (
            "ring",
            "geometry.section_radius_m",
            None,
            True,
            "missing required field geometry.section_radius_m",
        ),
        (
            "ring",
            "material.youngs_modulus_pa",
            None,
            True,
            "missing required field material.youngs_modulus_pa",
        ),
        ("resultants", "geometry.width_m", None, True, "missing required field geometry.width_m"),
        ("resultants", "section", None, True, "missing required section [section]"),
        (
            "resultants",
            "section.axial_stiffness_n",
            None,
            True,
            "missing required field section.axial_stiffness_n",
        ),
        (
            "torus",
            "material.poisson_ratio",
            None,
            True,
            "missing required field material.poisson_ratio",
        ),
        ("torus", "material", None, True, "missing required section [material]"),
        ("ring", "model.name", None, True, "missing required field model.name"),
        (
            "ring",
            "geometry.radious_m",
            0.3,
            False,
            "unknown field geometry.radious_m (allowed in [geometry]: radius_m, section, "
            "section_radius_m, width_m)",
        ),
        ("torus", "mesh.radial_elements", 2, False, "unknown field mesh.radial_elements"),
        (
            "torus",
            "foundation",
            {"radial_stiffness_n_m2": 1.0},
            False,
            "unknown section [foundation] (allowed: model, geometry, material, inflation, road, "
            "mesh)",
        ),
        (
            "ring",
            "material.youngs_modulus_pa",
            "stiff",
            False,
            "field material.youngs_modulus_pa must be a number, got str 'stiff'",
        ),
        (
            "ring",
            "inflation.pressure_pa",
            "2e5",
            False,
            "field inflation.pressure_pa must be a number, got str '2e5'",
        ),
        (
            "ring",
            "mesh.circumferential_elements",
            8.0,
            False,
            "field mesh.circumferential_elements must be an integer, got float 8.0",
        ),
        (
            "ring",
            "mesh.radial_elements",
            True,
            False,
            "field mesh.radial_elements must be an integer, got bool True",
        ),
        ("ring", "model.name", 3, False, "field model.name must be a string, got int 3"),
        (
            "ring",
            "geometry.section",
            "square",
            False,
            'field geometry.section = \'square\' must be "circular" or "resultants"',
        ),
        ("ring", "mesh", 3, False, "[mesh] must be a table, got int 3"),
        (
            "ring",
            "geometry.width_m",
            0.1,
            False,
            'geometry.width_m conflicts with geometry.section = "circular"',
        ),
        (
            "resultants",
            "material.density_kg_m3",
            1000.0,
            False,
            'field material.density_kg_m3 conflicts with section = "resultants"',
        ),
        ("ring", "geometry.radius_m", 9**300, False, "field geometry.radius_m = 1"),
    ],
)
def test_missing_extra_and_mistyped_keys_are_named(base, dotted, value, delete, expected):
    assert expected in _error(_edited(base, dotted, value, delete=delete))


def test_a_huge_integer_is_shown_shortened():
    message = _error(_edited("ring", "geometry.radius_m", 9**300))
    assert "(287 characters) is out of range (0, 10] m" in message and len(message) < 200


def test_defaults_apply_when_keys_are_left_out():
    ring = preset_from_text(BASE, source="case.toml")
    # the documented defaults (README, preset comments): no pressure, no foundation, 1e7 N/m² bed
    assert (ring.pressure, ring.foundation_radial, ring.foundation_tangential) == (0.0, 0.0, 0.0)
    assert (ring.road_stiffness, ring.circumferential_elements, ring.radial_elements) == (
        1.0e7,
        180,
        1,
    )
    assert ring.contact_refinement == 0.0 and ring.description == ""
    res = preset_from_text(RESULTANTS, source="case.toml")
    assert res.poisson_ratio == 0.0
    torus = preset_from_text(TORUS, source="case.toml")
    assert (torus.pressure, torus.road_stiffness) == (0.0, 1.0e8)
    assert (torus.circumferential_elements, torus.section_elements, torus.wall_elements) == (
        64,
        24,
        1,
    )
    assert isinstance(torus.circumferential_elements, int) and isinstance(torus.pressure, float)


# golden: the values the three shipped presets gave before the schema was declarative
# (dataclasses.asdict of main at 89cb4d5, source left out): they are the disk cache's key
SHIPPED = {
    "seed-ring": {
        "name": "seed-ring",
        "description": "Thesis 2D ring (appendix B): free ring, circular section, no foundation,"
        " no pressure",
        "radius": 0.3,
        "thickness": 0.008660254037844387,
        "width": 0.009068996821171089,
        "youngs_modulus": 2000000000.0,
        "poisson_ratio": 0.3,
        "density": 7800.0,
        "pressure": 0.0,
        "foundation_radial": 0.0,
        "foundation_tangential": 0.0,
        "road_stiffness": 10000000.0,
        "circumferential_elements": 180,
        "radial_elements": 1,
        "contact_refinement": 0.0,
    },
    "seed-torus": {
        "name": "seed-torus",
        "description": "Thesis 3D model (appendix B): toroidal shell of solid elements, clamped"
        " at the rim",
        "outer_radius": 0.3,
        "tube_radius": 0.1,
        "wall_thickness": 0.01,
        "rim_half_angle": 0.8726646259971648,
        "youngs_modulus": 480000000.0,
        "poisson_ratio": 0.45,
        "density": 1200.0,
        "pressure": 0.0,
        "road_stiffness": 100000000.0,
        "circumferential_elements": 32,
        "section_elements": 48,
        "wall_elements": 1,
        "contact_refinement": 0.0,
    },
    "tyre-ring": {
        "name": "tyre-ring",
        "description": "Passenger-car tyre belt as an inflated ring on a radial + tangential"
        " foundation",
        "radius": 0.3,
        "thickness": 0.004296689244236597,
        "width": 0.15,
        "youngs_modulus": 2017056895.211069,
        "poisson_ratio": 0.0,
        "density": 4654.746681256313,
        "pressure": 200000.0,
        "foundation_radial": 1200000.0,
        "foundation_tangential": 500000.0,
        "road_stiffness": 10000000.0,
        "circumferential_elements": 180,
        "radial_elements": 1,
        "contact_refinement": 0.0,
    },
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_presets_load_unchanged(name):
    d = dataclasses.asdict(load_preset(name))
    d.pop("source")
    assert list(d) == list(SHIPPED[name])  # the same fields in the same order (the cache key)
    assert d == SHIPPED[name]  # exactly: no float re-rounding
    assert {k: type(v) for k, v in d.items()} == {k: type(v) for k, v in SHIPPED[name].items()}


def test_with_options_checks_every_file_backed_attribute():
    ring, torus = load_preset("tyre-ring"), load_preset("seed-torus")
    with pytest.raises(
        PresetError, match=r"material\.poisson_ratio = 0\.5 is out of range \[0, 0\.5\)"
    ):
        ring.with_options(poisson_ratio=0.5)
    with pytest.raises(
        PresetError, match=r"foundation\.radial_stiffness_n_m2 = -1\.0 .*\[0, inf\) N/m²"
    ):
        ring.with_options(foundation_radial=-1.0)
    with pytest.raises(PresetError, match=r"mesh\.radial_elements must be an integer, got float"):
        ring.with_options(radial_elements=2.0)
    with pytest.raises(
        PresetError, match=r"section thickness h = 0\.5 m must be positive and smaller"
    ):
        ring.with_options(thickness=0.5)
    # the angle is in radians on the preset, in degrees in the file (and the message)
    with pytest.raises(
        PresetError,
        match=r"geometry\.rim_half_angle_deg = 180\.0\d* is out of range \[0, 170\] deg",
    ):
        torus.with_options(rim_half_angle=math.pi)
    assert torus.with_options(rim_half_angle=1.0).rim_half_angle == 1.0
    assert ring.with_options(pressure=0).pressure == 0.0  # stored as the schema's float
    assert isinstance(ring.with_options(pressure=0).pressure, float)
    assert ring.with_options(pressure=ring.pressure) == ring


def test_a_new_kind_registers_locally(monkeypatch):
    """A kind is one schema, one preset class and its rules, registered in one call: it loads,
    is refused with named fields, and its overrides are checked (the ``mesh`` kind's route)."""
    from typing import Annotated

    class ToyGeometry(presets.Table):
        size_m: Annotated[float, presets.quantity("m", "size", gt=0, le=2)] = 1.0

    class ToyFile(presets.Table):
        model: presets.ModelTable
        geometry: ToyGeometry = ToyGeometry()

    @dataclasses.dataclass(frozen=True, kw_only=True)
    class Toy:
        name: str
        source: str = ""
        size: float = dataclasses.field(metadata={"toml": "geometry.size_m", "scale": 1.0})
        kind = "toy"

    entry = presets.PresetKind(
        schema=ToyFile,
        preset=Toy,
        build=lambda f, where: Toy(name=f.model.name, source=where, size=f.geometry.size_m),
        check=lambda p, where: None,
    )
    monkeypatch.setitem(presets._KINDS, "toy", entry)
    toy = preset_from_text('[model]\nname = "t"\nkind = "toy"\n', source="toy.toml")
    assert toy == Toy(name="t", source="toy.toml", size=1.0)
    bad = '[model]\nname = "t"\nkind = "toy"\n[geometry]\nsize_m = 3.0\n'
    with pytest.raises(
        PresetError, match=r"toy.toml: field geometry.size_m = 3.0 is out of range \(0, 2\] m"
    ):
        preset_from_text(bad, source="toy.toml")
    with pytest.raises(PresetError, match=r"geometry.size_m = -1.0"):
        presets.checked_replace(toy, size=-1.0)
    with pytest.raises(
        PresetError,
        match=r'model.kind = \'blob\' must be "mesh" or "plane-mesh" or "ring" or "torus" or '
        r'"toy"',
    ):
        preset_from_text('[model]\nname = "t"\nkind = "blob"\n', source="toy.toml")
    with pytest.raises(ValueError, match="registered already"):
        presets.register_preset_kind("ring", entry)


def test_shipped_mesh_preset_by_name():
    """The commands take the shipped mesh preset by name, as the explorer does (a user cannot
    be expected to find its path inside site-packages); an unknown name lists it."""
    preset = load_preset("passenger-205-55r16")
    assert preset.kind == "mesh" and preset.name == "passenger-205-55r16"
    with pytest.raises(PresetError, match=r"known presets are .*passenger-205-55r16"):
        load_preset("no-such-tyre")
