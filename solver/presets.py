"""Model presets: TOML files that name every parameter with its unit, validated on load.

A preset is addressed by name (``tyre-ring``, looked up in ``assets/models``) or by a path to a
``.toml`` file. Each kind of preset has one declarative schema (pydantic models, one per TOML
table): every field's type, range, unit and default are stated once, there, and both the file
check and :meth:`RingPreset.with_options` read them from it. Unknown tables and keys are refused
(a typo never silently falls back to a default); a bad file raises one :class:`PresetError`
naming the file, the ``table.key``, the value and the allowed range with its unit.

Two kinds of model are built in (further kinds register with :func:`register_preset_kind`):

``ring``
    A 2D in-plane ring (plane stress), given either by a solid circular section
    (``section = "circular"``: radius, E, ν, ρ) or by its resultants (``section = "resultants"``:
    EA, EI, ρA and width b). Either way the FE model uses the equivalent rectangle of thickness
    ``h = sqrt(12 EI / EA)`` and width ``b = EA / (E h)`` so that EA, EI and ρA match exactly.
``torus``
    A 3D toroidal tyre: a tube of circular section whose wall is meshed with solid elements and
    clamped at the rim.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import tomllib
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import annotated_types
from pydantic import BaseModel, ConfigDict, Field, Strict, TypeAdapter, ValidationError
from pydantic.fields import FieldInfo

__all__ = [
    "Inflation",
    "ModelTable",
    "PresetError",
    "PresetKind",
    "RingPreset",
    "Table",
    "TorusPreset",
    "assets_dir",
    "checked_replace",
    "has_foundation",
    "is_free_ring",
    "is_mounted",
    "list_presets",
    "load_preset",
    "number_list",
    "preset_from_text",
    "preset_kinds",
    "quantity",
    "register_preset_kind",
    "resolve_preset_path",
]


class PresetError(ValueError):
    """A preset file is missing, malformed, or has a value out of range."""


def assets_dir() -> Path:
    """The folder holding model presets and reference data (``TYREMODAL_ASSETS`` overrides it).

    The package resource ``solver/assets``: in a checkout (and an editable install) a symlink to
    the repository's top-level ``assets/``, in a wheel a copy of ``assets/models/*.toml`` shipped
    as package data. Packages installed by pip live on the file system, so the resource is a
    folder path.
    """
    env = os.environ.get("TYREMODAL_ASSETS")
    if env:
        return Path(env)
    return Path(str(resources.files(__package__) / "assets"))


def list_presets() -> list[str]:
    """Names of the presets shipped in ``assets/models``."""
    return sorted(p.stem for p in (assets_dir() / "models").glob("*.toml"))


# ------------------------------------------------------------------------------- the schema


class Table(BaseModel):
    """Base of one TOML table: frozen, strict types (no "1.0" for a number, no true for 1),
    finite numbers only, unknown keys refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def quantity(unit: str, doc: str, **bounds: float) -> Any:
    """A numeric field's meaning, unit and bounds (``gt``, ``ge``, ``lt``, ``le``), stated once.

    Use it as the metadata of an annotation, ``Annotated[float, quantity("m", "radius", gt=0)]``,
    and give the default (if any) by assignment. ``unit`` is ``""`` for a pure number.
    """
    return Field(
        description=f"{doc} ({unit})" if unit else doc, json_schema_extra={"unit": unit}, **bounds
    )


def number_list(n: int, doc: str) -> Any:
    """The annotation of a field that is a TOML list of exactly ``n`` finite numbers (a point,
    a direction), read as a tuple of floats; ``doc`` names its meaning and unit."""
    return Annotated[
        tuple[Annotated[float, Strict()], ...],
        Field(min_length=n, max_length=n, strict=False, description=doc),
    ]


_POSITIVE_MODULUS = quantity("Pa", "Young's modulus E", gt=0)
_POISSON = quantity("", "Poisson's ratio ν", ge=0, lt=0.5)
_DENSITY = quantity("kg/m³", "density ρ", gt=0)
_GRADING = quantity(
    "", "circumferential grading a: element length ratio (1 - a)/(1 + a) at β = -π/2", ge=0, lt=0.9
)


class ModelTable(Table):
    """``[model]``: what the preset is."""

    name: str
    kind: str
    description: str = ""


class Inflation(Table):
    """``[inflation]``: the inflation pressure."""

    pressure_pa: Annotated[float, quantity("Pa", "inflation pressure p", ge=0, le=5.0e6)] = 0.0


class RingGeometry(Table):
    """``[geometry]`` of a ring."""

    radius_m: Annotated[float, quantity("m", "radius a of the centre line", gt=0, le=10)]
    section: Literal["circular", "resultants"] = "circular"
    section_radius_m: Annotated[
        float | None, quantity("m", "radius of the solid circular section", gt=0, le=1)
    ] = None
    width_m: Annotated[float | None, quantity("m", "axial width b", gt=0, le=5)] = None


class RingResultants(Table):
    """``[section]`` of a ring given by its resultants (``geometry.section = "resultants"``)."""

    axial_stiffness_n: Annotated[float, quantity("N", "axial stiffness EA", gt=0)]
    bending_stiffness_n_m2: Annotated[float, quantity("N m²", "bending stiffness EI", gt=0)]
    mass_per_length_kg_m: Annotated[float, quantity("kg/m", "mass per length ρA", gt=0)]


class RingMaterial(Table):
    """``[material]`` of a ring (E and ρ only with a circular section)."""

    youngs_modulus_pa: Annotated[float | None, _POSITIVE_MODULUS] = None
    poisson_ratio: Annotated[float, _POISSON] = 0.0
    density_kg_m3: Annotated[float | None, _DENSITY] = None


class RingFoundation(Table):
    """``[foundation]``: springs from the centre line to the fixed rim, per metre of
    circumference."""

    radial_stiffness_n_m2: Annotated[float, quantity("N/m²", "radial foundation", ge=0)] = 0.0
    tangential_stiffness_n_m2: Annotated[float, quantity("N/m²", "tangential foundation", ge=0)] = (
        0.0
    )


class RingRoad(Table):
    """``[road]`` of a ring: the Winkler bed per metre of circumference."""

    bed_stiffness_n_m2: Annotated[float, quantity("N/m²", "Winkler road bed", gt=0)] = 1.0e7


class RingMesh(Table):
    """``[mesh]`` of a ring: 9-node quadrilaterals."""

    circumferential_elements: Annotated[int, quantity("", "elements around", ge=8, le=4000)] = 180
    radial_elements: Annotated[int, quantity("", "elements through", ge=1, le=16)] = 1
    contact_refinement: Annotated[float, _GRADING] = 0.0


class RingFile(Table):
    """A ``kind = "ring"`` preset file."""

    model: ModelTable
    geometry: RingGeometry
    section: RingResultants | None = None
    material: RingMaterial = RingMaterial()
    foundation: RingFoundation = RingFoundation()
    inflation: Inflation = Inflation()
    road: RingRoad = RingRoad()
    mesh: RingMesh = RingMesh()


class TorusGeometry(Table):
    """``[geometry]`` of a torus."""

    outer_radius_m: Annotated[float, quantity("m", "outermost (tread) radius", gt=0, le=10)]
    tube_radius_m: Annotated[float, quantity("m", "outer radius of the tube", gt=0, lt=10)]
    wall_thickness_m: Annotated[float, quantity("m", "wall thickness", gt=0, lt=10)]
    rim_half_angle_deg: Annotated[
        float, quantity("deg", "clamped half-angle about the innermost point", ge=0, le=170)
    ]


class TorusMaterial(Table):
    """``[material]`` of a torus: isotropic."""

    youngs_modulus_pa: Annotated[float, _POSITIVE_MODULUS]
    poisson_ratio: Annotated[float, _POISSON]
    density_kg_m3: Annotated[float, _DENSITY]


class TorusRoad(Table):
    """``[road]`` of a torus: the Winkler bed per m² of footprint."""

    bed_stiffness_n_m3: Annotated[float, quantity("N/m³", "Winkler road bed", gt=0)] = 1.0e8


class TorusMesh(Table):
    """``[mesh]`` of a torus: 27-node hexahedra."""

    circumferential_elements: Annotated[int, quantity("", "elements around", ge=8, le=2000)] = 64
    section_elements: Annotated[int, quantity("", "elements along the arc", ge=2, le=400)] = 24
    wall_elements: Annotated[int, quantity("", "elements through the wall", ge=1, le=8)] = 1
    contact_refinement: Annotated[float, _GRADING] = 0.0


class TorusFile(Table):
    """A ``kind = "torus"`` preset file."""

    model: ModelTable
    geometry: TorusGeometry
    material: TorusMaterial
    inflation: Inflation = Inflation()
    road: TorusRoad = TorusRoad()
    mesh: TorusMesh = TorusMesh()


# ------------------------------------------------------------------------ the resolved presets


def _toml(key: str, *, scale: float = 1.0) -> Any:
    """A preset attribute that is the file's ``table.key`` times ``scale`` (checked against it)."""
    return dataclasses.field(metadata={"toml": key, "scale": scale})


@dataclass(frozen=True, kw_only=True)
class RingPreset:
    """A 2D in-plane ring (SI units). The section is the equivalent rectangle ``thickness × width``.

    The defaults and ranges are those of the file schema (:class:`RingFile`).

    Attributes
    ----------
    radius : float
        Radius of the ring's centre line a (m).
    thickness, width : float
        Radial thickness h and axial width b of the equivalent rectangle (m).
    youngs_modulus, poisson_ratio, density : float
        Material of the equivalent rectangle (Pa, -, kg/m³).
    pressure : float
        Inflation pressure p (Pa), acting on the centre line over the width: tension T0 = p b a.
    foundation_radial, foundation_tangential : float
        Elastic foundation to the (fixed) rim along the centre line, per metre of circumference
        (N/m²). Zero for a free ring.
    road_stiffness : float
        Winkler road bed, per metre of circumference per metre of penetration (N/m²).
    circumferential_elements, radial_elements : int
        Quadratic 9-node elements around and through the ring.
    contact_refinement : float
        Grading a in [0, 0.9): element length ratio (1 - a)/(1 + a) between β = -π/2 and β = π/2.
    """

    name: str
    description: str = ""
    source: str = ""
    radius: float = _toml("geometry.radius_m")
    thickness: float
    width: float = _toml("geometry.width_m")
    youngs_modulus: float = _toml("material.youngs_modulus_pa")
    poisson_ratio: float = _toml("material.poisson_ratio")
    density: float = _toml("material.density_kg_m3")
    pressure: float = _toml("inflation.pressure_pa")
    foundation_radial: float = _toml("foundation.radial_stiffness_n_m2")
    foundation_tangential: float = _toml("foundation.tangential_stiffness_n_m2")
    road_stiffness: float = _toml("road.bed_stiffness_n_m2")
    circumferential_elements: int = _toml("mesh.circumferential_elements")
    radial_elements: int = _toml("mesh.radial_elements")
    contact_refinement: float = _toml("mesh.contact_refinement")

    kind = "ring"

    @property
    def area(self) -> float:
        """Section area A = b h (m²)."""
        return self.width * self.thickness

    @property
    def axial_stiffness(self) -> float:
        """EA (N)."""
        return self.youngs_modulus * self.area

    @property
    def bending_stiffness(self) -> float:
        """EI = E b h³ / 12 (N m²)."""
        return self.youngs_modulus * self.width * self.thickness**3 / 12.0

    @property
    def mass_per_length(self) -> float:
        """ρA (kg/m)."""
        return self.density * self.area

    @property
    def tension(self) -> float:
        """Inflation hoop tension of the thin ring, T0 = p b a (N)."""
        return self.pressure * self.width * self.radius

    def with_options(self, **changes: Any) -> RingPreset:
        """A copy with some fields changed, checked against the file schema's ranges."""
        return checked_replace(self, **changes)


@dataclass(frozen=True, kw_only=True)
class TorusPreset:
    """A 3D toroidal tyre (SI units): tube of circular section, wall meshed with 27-node hexahedra.

    The defaults and ranges are those of the file schema (:class:`TorusFile`).

    Attributes
    ----------
    outer_radius : float
        Outermost (tread) radius R_o (m).
    tube_radius : float
        Outer radius of the tube section r_t (m); the tube centre circle has radius R_o - r_t.
    wall_thickness : float
        Wall thickness d, measured inwards from r_t (m).
    rim_half_angle : float
        Half-angle (rad) about the innermost point of the section within which the wall is clamped
        to the rim; only the free arc is meshed.
    youngs_modulus, poisson_ratio, density : float
        Isotropic material (Pa, -, kg/m³).
    pressure : float
        Inflation pressure on the inner wall surface (Pa).
    road_stiffness : float
        Winkler road bed per m² of footprint per m of penetration (N/m³).
    circumferential_elements, section_elements, wall_elements : int
        Elements around the axle, along the free arc of the section, and through the wall.
    contact_refinement : float
        Circumferential grading as for :class:`RingPreset`.
    """

    name: str
    description: str = ""
    source: str = ""
    outer_radius: float = _toml("geometry.outer_radius_m")
    tube_radius: float = _toml("geometry.tube_radius_m")
    wall_thickness: float = _toml("geometry.wall_thickness_m")
    rim_half_angle: float = _toml("geometry.rim_half_angle_deg", scale=math.pi / 180.0)
    youngs_modulus: float = _toml("material.youngs_modulus_pa")
    poisson_ratio: float = _toml("material.poisson_ratio")
    density: float = _toml("material.density_kg_m3")
    pressure: float = _toml("inflation.pressure_pa")
    road_stiffness: float = _toml("road.bed_stiffness_n_m3")
    circumferential_elements: int = _toml("mesh.circumferential_elements")
    section_elements: int = _toml("mesh.section_elements")
    wall_elements: int = _toml("mesh.wall_elements")
    contact_refinement: float = _toml("mesh.contact_refinement")

    kind = "torus"

    @property
    def tube_centre_radius(self) -> float:
        """Radius of the tube's centre circle R_c = R_o - r_t (m)."""
        return self.outer_radius - self.tube_radius

    def with_options(self, **changes: Any) -> TorusPreset:
        """A copy with some fields changed, checked against the file schema's ranges."""
        return checked_replace(self, **changes)


Preset = RingPreset | TorusPreset


def has_foundation(preset: Preset) -> bool:
    """Whether the preset is a ring on an elastic foundation to its rim (spokes).

    A torus is clamped at its beads and has no foundation; a ring has one when either of its
    foundation stiffnesses (N/m²) is positive (also a ring on an imported plane mesh, a
    :class:`RingPreset` of another kind).
    """
    return isinstance(preset, RingPreset) and (
        getattr(preset, "foundation_radial", 0.0) > 0
        or getattr(preset, "foundation_tangential", 0.0) > 0
    )


def is_free_ring(preset: Preset) -> bool:
    """Whether the preset is a free ring: a ring without foundation, held by nothing.

    A free ring cannot carry a road load (its rigid-body translation is unrestrained), so the
    explorer drops the load of a free ring instead of failing.
    """
    return isinstance(preset, RingPreset) and not has_foundation(preset)


def is_mounted(preset: Preset) -> bool:
    """Whether the tyre sits on a rim: a torus (clamped at its beads) or a ring on a foundation."""
    return not is_free_ring(preset)


# --------------------------------------------------------------------------- the kinds' registry


@dataclass(frozen=True, kw_only=True)
class PresetKind:
    """What a ``[model] kind`` needs: its file schema, its preset class and the rules between
    fields that no single field's range can state.

    Attributes
    ----------
    schema : type[pydantic.BaseModel]
        The file: one field per TOML table (each a :class:`Table`); must have ``model``
        (:class:`ModelTable`).
    preset : type
        The resolved preset: a frozen dataclass with a class attribute ``kind``; the attributes
        that stand for a file key say so by ``metadata={"toml": "table.key", "scale": s}``
        (value = file value × s), so that :func:`checked_replace` checks them.
    build : callable
        ``build(file, where) -> preset`` from a validated file (raises :class:`PresetError`).
    check : callable
        ``check(preset, where)``: the rules between fields (raises :class:`PresetError`).
    """

    schema: type[BaseModel]
    preset: type
    build: Callable[[Any, str], Any]
    check: Callable[[Any, str], None]


_KINDS: dict[str, PresetKind] = {}


def register_preset_kind(kind: str, entry: PresetKind) -> None:
    """Make ``[model] kind = "<kind>"`` loadable (a kind is registered once)."""
    if kind in _KINDS and _KINDS[kind] != entry:
        raise ValueError(f"preset kind {kind!r} is registered already")
    _KINDS[kind] = entry


def preset_kinds() -> dict[str, PresetKind]:
    """The registered kinds (a copy)."""
    return dict(_KINDS)


# ------------------------------------------------------------------------------------ messages


def _table_class(schema: type[BaseModel], name: str) -> type[BaseModel] | None:
    """The :class:`Table` class of the file field ``name`` (``X | None`` unwrapped)."""
    ann = schema.model_fields[name].annotation
    for t in (ann, *typing.get_args(ann)):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
    return None


def _field(schema: type[BaseModel], dotted: str) -> FieldInfo:
    """The field of ``table.key`` (also ``table.NAME.key`` in a table of tables, and
    ``table.key.i``, item i of a list)."""
    table, *rest = dotted.split(".")
    if typing.get_origin(schema.model_fields[table].annotation) is dict:
        rest = rest[1:]  # the mapping's key: a name the file chooses (an element set)
    return _table_class(schema, table).model_fields[rest[0]]


def _length_text(info: FieldInfo) -> str:
    """``3`` or ``2 to 4``: the allowed lengths of a list field."""
    lo = next((m.min_length for m in info.metadata if isinstance(m, annotated_types.MinLen)), 0)
    hi = next((m.max_length for m in info.metadata if isinstance(m, annotated_types.MaxLen)), None)
    return f"{lo}" if lo == hi else f"{lo} to {'any' if hi is None else hi}"


def _range_text(info: FieldInfo) -> str:
    """``[0, 0.5)`` and the unit, from the field's own bounds."""
    lo, hi = "(-inf", "inf)"
    for m in info.metadata:
        if isinstance(m, annotated_types.Gt):
            lo = f"({m.gt:g}"
        elif isinstance(m, annotated_types.Ge):
            lo = f"[{m.ge:g}"
        elif isinstance(m, annotated_types.Lt):
            hi = f"{m.lt:g})"
        elif isinstance(m, annotated_types.Le):
            hi = f"{m.le:g}]"
    unit = (info.json_schema_extra or {}).get("unit", "")
    return f"{lo}, {hi}" + (f" {unit}" if unit else "")


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}…{text[-8:]} ({len(text)} characters)"


def _message(err: dict, schema: type[BaseModel], where: str) -> str:
    """One line for one pydantic error: the file, the ``table.key``, the value, what is allowed."""
    loc, kind, value = tuple(str(x) for x in err["loc"]), err["type"], err.get("input")
    dotted = ".".join(loc)
    if kind == "extra_forbidden" and len(loc) == 1:
        return f"{where}: unknown section [{loc[0]}] (allowed: {', '.join(schema.model_fields)})"
    if kind == "extra_forbidden":
        allowed = ", ".join(_table_class(schema, loc[0]).model_fields)
        return f"{where}: unknown field {dotted} (allowed in [{loc[0]}]: {allowed})"
    if kind == "missing":
        what = "section" if len(loc) == 1 else "field"
        return f"{where}: missing required {what} {f'[{dotted}]' if len(loc) == 1 else dotted}"
    if len(loc) == 1 or kind in {"model_type", "dict_type"}:  # a table given as a value
        return f"{where}: [{dotted}] must be a table, got {type(value).__name__} {_show(value)}"
    info = _field(schema, dotted)
    if kind in {"too_short", "too_long"}:
        return (
            f"{where}: field {dotted} must be a list of {_length_text(info)} values, "
            f"got {_show(value)}"
        )
    if kind == "string_too_short":
        return f"{where}: field {dotted} must not be empty"
    if kind == "literal_error":
        choices = " or ".join(f'"{c}"' for c in typing.get_args(info.annotation))
        return f"{where}: field {dotted} = {_show(value)} must be {choices}"
    out_of_range = kind in {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}
    if out_of_range or kind == "finite_number" or (kind == "float_type" and _is_int(value)):
        finite = " (must be finite)" if kind == "finite_number" else ""
        return (
            f"{where}: field {dotted} = {_show(value)} is out of range {_range_text(info)}{finite}"
        )
    expected = {
        "int_type": "an integer",
        "float_type": "a number",
        "string_type": "a string",
        "tuple_type": "a list",
    }
    if kind in expected:
        return (
            f"{where}: field {dotted} must be {expected[kind]}, "
            f"got {type(value).__name__} {_show(value)}"
        )
    return f"{where}: field {dotted} = {_show(value)}: {err['msg']}"


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _first_error(exc: ValidationError, schema: type[BaseModel], where: str) -> PresetError:
    """The error to report: an unknown key first (a misspelt key also makes its intended key
    look missing), else pydantic's first."""
    errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
    return PresetError(_message(errors[0], schema, where))


# ------------------------------------------------------------------------ overrides (with_options)


@functools.cache
def _adapter(schema: type[BaseModel], dotted: str) -> TypeAdapter:
    """A validator of one value of the file field ``dotted`` (its type without None)."""
    info = _field(schema, dotted)
    base = info.annotation
    if isinstance(base, types.UnionType) or typing.get_origin(base) is typing.Union:
        base = next(t for t in typing.get_args(base) if t is not type(None))
    typ = Annotated[base, *info.metadata] if info.metadata else base  # a bare str has none
    return TypeAdapter(typ, config=Table.model_config)


def checked_replace(preset: Any, **changes: Any) -> Any:
    """A copy of ``preset`` with ``changes``, every file-backed attribute checked against its
    kind's schema (the limits a file gets, so an override cannot skip them) and the kind's rules
    between fields.

    Raises
    ------
    PresetError
        Naming the preset, the ``table.key`` and the allowed range.
    """
    entry = _KINDS[preset.kind]
    where = preset.source or preset.name
    new = dataclasses.replace(preset, **changes)
    checked = {}
    for f in dataclasses.fields(new):
        if "toml" not in f.metadata:
            continue
        dotted, scale = f.metadata["toml"], f.metadata["scale"]
        value = getattr(new, f.name)
        if value is None and f.default is None:  # an optional key, omitted (no default value)
            continue
        # a float attribute in file units; an integer one as it is (no float conversion)
        scaled = scale != 1.0 and isinstance(value, int | float) and not isinstance(value, bool)
        probe = value / scale if scaled else value
        try:
            ok = _adapter(entry.schema, dotted).validate_python(probe)
        except ValidationError as exc:
            err = {**exc.errors()[0], "loc": tuple(dotted.split("."))}
            raise PresetError(_message(err, entry.schema, where)) from None
        checked[f.name] = value if scale != 1.0 else ok
    new = dataclasses.replace(new, **checked)
    entry.check(new, where)
    return new


# ------------------------------------------------------------------------ building, per kind


def _need(value: Any, dotted: str, where: str) -> Any:
    if value is None:
        raise PresetError(f"{where}: missing required field {dotted}")
    return value


def _build_ring(f: RingFile, where: str) -> RingPreset:
    g, mat = f.geometry, f.material
    common: dict[str, Any] = dict(
        name=f.model.name,
        description=f.model.description,
        source=where,
        radius=g.radius_m,
        pressure=f.inflation.pressure_pa,
        foundation_radial=f.foundation.radial_stiffness_n_m2,
        foundation_tangential=f.foundation.tangential_stiffness_n_m2,
        road_stiffness=f.road.bed_stiffness_n_m2,
        circumferential_elements=f.mesh.circumferential_elements,
        radial_elements=f.mesh.radial_elements,
        contact_refinement=f.mesh.contact_refinement,
        poisson_ratio=mat.poisson_ratio,
    )
    if g.section == "circular":
        for given, dotted in ((g.width_m, "geometry.width_m"), (f.section, "[section]")):
            if given is not None:
                raise PresetError(
                    f'{where}: {dotted} conflicts with geometry.section = "circular" (the width '
                    "and the resultants follow from section_radius_m, E and ρ)"
                )
        r = _need(g.section_radius_m, "geometry.section_radius_m", where)
        e = _need(mat.youngs_modulus_pa, "material.youngs_modulus_pa", where)
        rho = _need(mat.density_kg_m3, "material.density_kg_m3", where)
        area, inertia = math.pi * r**2, math.pi * r**4 / 4.0
        h = math.sqrt(12.0 * inertia / area)
        return RingPreset(**common, thickness=h, width=area / h, youngs_modulus=e, density=rho)
    if f.section is None:
        raise PresetError(f'{where}: missing required section [section] (section = "resultants")')
    res = f.section
    b = _need(g.width_m, "geometry.width_m", where)
    for given, dotted in (
        (g.section_radius_m, "geometry.section_radius_m"),
        (mat.youngs_modulus_pa, "material.youngs_modulus_pa"),
        (mat.density_kg_m3, "material.density_kg_m3"),
    ):
        if given is not None:
            raise PresetError(
                f'{where}: field {dotted} conflicts with section = "resultants" '
                "(E and ρ follow from EA, EI, ρA and the width)"
            )
    ea, ei, rho_a = res.axial_stiffness_n, res.bending_stiffness_n_m2, res.mass_per_length_kg_m
    h = math.sqrt(12.0 * ei / ea)
    return RingPreset(
        **common, thickness=h, width=b, youngs_modulus=ea / (b * h), density=rho_a / (b * h)
    )


def _check_ring(p: RingPreset, where: str) -> None:
    if not 0.0 < p.thickness < p.radius:
        raise PresetError(
            f"{where}: section thickness h = {p.thickness:g} m must be positive and smaller than "
            f"the radius a = {p.radius:g} m (geometry.radius_m / section)"
        )


def _build_torus(f: TorusFile, where: str) -> TorusPreset:
    g, mat = f.geometry, f.material
    return TorusPreset(
        name=f.model.name,
        description=f.model.description,
        source=where,
        outer_radius=g.outer_radius_m,
        tube_radius=g.tube_radius_m,
        wall_thickness=g.wall_thickness_m,
        rim_half_angle=math.radians(g.rim_half_angle_deg),
        youngs_modulus=mat.youngs_modulus_pa,
        poisson_ratio=mat.poisson_ratio,
        density=mat.density_kg_m3,
        pressure=f.inflation.pressure_pa,
        road_stiffness=f.road.bed_stiffness_n_m3,
        circumferential_elements=f.mesh.circumferential_elements,
        section_elements=f.mesh.section_elements,
        wall_elements=f.mesh.wall_elements,
        contact_refinement=f.mesh.contact_refinement,
    )


def _check_torus(p: TorusPreset, where: str) -> None:
    if p.tube_radius >= p.outer_radius:
        raise PresetError(
            f"{where}: geometry.tube_radius_m = {p.tube_radius:g} must be smaller than "
            f"geometry.outer_radius_m = {p.outer_radius:g} (the tube centre circle needs R_c > 0)"
        )
    if p.wall_thickness >= p.tube_radius:
        raise PresetError(
            f"{where}: geometry.wall_thickness_m = {p.wall_thickness:g} must be smaller than "
            f"geometry.tube_radius_m = {p.tube_radius:g}"
        )


register_preset_kind(
    "ring", PresetKind(schema=RingFile, preset=RingPreset, build=_build_ring, check=_check_ring)
)
register_preset_kind(
    "torus",
    PresetKind(schema=TorusFile, preset=TorusPreset, build=_build_torus, check=_check_torus),
)


# ------------------------------------------------------------------------------------ loading


def resolve_preset_path(name_or_path: str | os.PathLike) -> Path:
    """The file of a preset given by name (``tyre-ring``, or a shipped mesh preset such as
    ``passenger-205-55r16`` from ``assets/presets``) or by path."""
    s = str(name_or_path)
    path = Path(s)
    if path.suffix == ".toml" or os.sep in s or "/" in s:
        if not path.is_file():
            raise PresetError(f"{s}: no such preset file")
        return path
    for folder in ("models", "presets"):  # the native presets, then the shipped mesh presets
        path = assets_dir() / folder / f"{s}.toml"
        if path.is_file():
            return path
    meshes = sorted(p.stem for p in (assets_dir() / "presets").glob("*.toml"))
    raise PresetError(
        f"unknown model {s!r}: known presets are {', '.join(list_presets() + meshes)}, "
        "or give a path to a .toml file"
    )


def load_preset(name_or_path: str | os.PathLike) -> Preset:
    """Load and validate a preset by name or path.

    Raises
    ------
    PresetError
        With the file, the field and the allowed range when anything is wrong.
    """
    path = resolve_preset_path(name_or_path)
    try:
        # utf-8-sig: a file saved with a byte-order mark (some Windows editors) is accepted
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise PresetError(f"{path}: cannot be read: {exc}") from None
    return preset_from_text(text, source=str(path))


def preset_from_text(text: str, *, source: str) -> Preset:
    """Parse and validate a preset held in memory (e.g. a file uploaded to the explorer).

    Parameters
    ----------
    text : str
        The TOML text.
    source : str
        What error messages call it and what the preset records as its ``source`` (no file is
        read).

    Raises
    ------
    PresetError
        With the source, the field and the allowed range when anything is wrong.
    """
    where = source
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))  # an uploaded text may carry a BOM
    except tomllib.TOMLDecodeError as exc:
        raise PresetError(f"{where}: not valid TOML: {exc}") from None
    kind = data.get("model", {}).get("kind") if isinstance(data.get("model"), dict) else None
    if not isinstance(kind, str) or kind not in _KINDS:
        choices = " or ".join(f'"{k}"' for k in sorted(_KINDS))
        raise PresetError(f"{where}: field model.kind = {kind!r} must be {choices}")
    entry = _KINDS[kind]
    try:
        validated = entry.schema.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, entry.schema, where) from None
    preset = entry.build(validated, where)
    return checked_replace(preset)
