"""Model presets: TOML files that name every parameter with its unit, validated on load.

A preset is addressed by name (``tyre-ring``, looked up in ``assets/models``) or by a path to a
``.toml`` file. Loading checks every field's type and range and rejects unknown keys, so that a typo
never silently falls back to a default; a bad file raises :class:`PresetError` naming the file, the
field and the allowed range.

Two kinds of model exist:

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
import math
import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = [
    "PresetError",
    "RingPreset",
    "TorusPreset",
    "assets_dir",
    "has_foundation",
    "is_free_ring",
    "is_mounted",
    "list_presets",
    "load_preset",
    "preset_from_text",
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


@dataclass(frozen=True, kw_only=True)
class RingPreset:
    """A 2D in-plane ring (SI units). The section is the equivalent rectangle ``thickness × width``.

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
    radius: float
    thickness: float
    width: float
    youngs_modulus: float
    poisson_ratio: float
    density: float
    pressure: float = 0.0
    foundation_radial: float = 0.0
    foundation_tangential: float = 0.0
    road_stiffness: float = 1.0e7
    circumferential_elements: int = 180
    radial_elements: int = 1
    contact_refinement: float = 0.0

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
        """A copy with some fields changed (re-validated)."""
        new = dataclasses.replace(self, **changes)
        _validate_ring(new, self.source or self.name)
        return new


@dataclass(frozen=True, kw_only=True)
class TorusPreset:
    """A 3D toroidal tyre (SI units): tube of circular section, wall meshed with 27-node hexahedra.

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
    outer_radius: float
    tube_radius: float
    wall_thickness: float
    rim_half_angle: float
    youngs_modulus: float
    poisson_ratio: float
    density: float
    pressure: float = 0.0
    road_stiffness: float = 1.0e8
    circumferential_elements: int = 64
    section_elements: int = 24
    wall_elements: int = 1
    contact_refinement: float = 0.0

    kind = "torus"

    @property
    def tube_centre_radius(self) -> float:
        """Radius of the tube's centre circle R_c = R_o - r_t (m)."""
        return self.outer_radius - self.tube_radius

    def with_options(self, **changes: Any) -> TorusPreset:
        """A copy with some fields changed (re-validated)."""
        new = dataclasses.replace(self, **changes)
        _validate_torus(new, self.source or self.name)
        return new


Preset = RingPreset | TorusPreset


def has_foundation(preset: Preset) -> bool:
    """Whether the preset is a ring on an elastic foundation to its rim (spokes).

    A torus is clamped at its beads and has no foundation; a ring has one when either of its
    foundation stiffnesses (N/m²) is positive.
    """
    return getattr(preset, "kind", "") == "ring" and (
        getattr(preset, "foundation_radial", 0.0) > 0
        or getattr(preset, "foundation_tangential", 0.0) > 0
    )


def is_free_ring(preset: Preset) -> bool:
    """Whether the preset is a free ring: a ring without foundation, held by nothing.

    A free ring cannot carry a road load (its rigid-body translation is unrestrained), so the
    explorer drops the load of a free ring instead of failing.
    """
    return getattr(preset, "kind", "") == "ring" and not has_foundation(preset)


def is_mounted(preset: Preset) -> bool:
    """Whether the tyre sits on a rim: a torus (clamped at its beads) or a ring on a foundation."""
    return not is_free_ring(preset)


# ---------------------------------------------------------------------------------------------
# schema: section -> key -> (python type, lower bound, upper bound, bound kinds, description)
# bound kinds: "[]" closed, "()" open, "[)" ...
_Num = (int, float)


def _rng(lo: float | None, hi: float | None, kind: str = "[]") -> tuple:
    return (lo, hi, kind)


_COMMON_MODEL = {"name": (str, None), "kind": (str, None), "description": (str, None)}

_RING_SCHEMA: dict[str, dict[str, tuple]] = {
    "model": _COMMON_MODEL,
    "geometry": {
        "radius_m": (_Num, _rng(0.0, 10.0, "(]")),
        "section": (str, None),
        "section_radius_m": (_Num, _rng(0.0, 1.0, "(]")),
        "width_m": (_Num, _rng(0.0, 5.0, "(]")),
    },
    "section": {
        "axial_stiffness_n": (_Num, _rng(0.0, None, "()")),
        "bending_stiffness_n_m2": (_Num, _rng(0.0, None, "()")),
        "mass_per_length_kg_m": (_Num, _rng(0.0, None, "()")),
    },
    "material": {
        "youngs_modulus_pa": (_Num, _rng(0.0, None, "()")),
        "poisson_ratio": (_Num, _rng(0.0, 0.5, "[)")),
        "density_kg_m3": (_Num, _rng(0.0, None, "()")),
    },
    "foundation": {
        "radial_stiffness_n_m2": (_Num, _rng(0.0, None, "[)")),
        "tangential_stiffness_n_m2": (_Num, _rng(0.0, None, "[)")),
    },
    "inflation": {"pressure_pa": (_Num, _rng(0.0, 5.0e6, "[]"))},
    "road": {"bed_stiffness_n_m2": (_Num, _rng(0.0, None, "()"))},
    "mesh": {
        "circumferential_elements": (int, _rng(8, 4000, "[]")),
        "radial_elements": (int, _rng(1, 16, "[]")),
        "contact_refinement": (_Num, _rng(0.0, 0.9, "[)")),
    },
}

_TORUS_SCHEMA: dict[str, dict[str, tuple]] = {
    "model": _COMMON_MODEL,
    "geometry": {
        "outer_radius_m": (_Num, _rng(0.0, 10.0, "(]")),
        "tube_radius_m": (_Num, _rng(0.0, 10.0, "()")),
        "wall_thickness_m": (_Num, _rng(0.0, 10.0, "()")),
        "rim_half_angle_deg": (_Num, _rng(0.0, 170.0, "[]")),
    },
    "material": {
        "youngs_modulus_pa": (_Num, _rng(0.0, None, "()")),
        "poisson_ratio": (_Num, _rng(0.0, 0.5, "[)")),
        "density_kg_m3": (_Num, _rng(0.0, None, "()")),
    },
    "inflation": {"pressure_pa": (_Num, _rng(0.0, 5.0e6, "[]"))},
    "road": {"bed_stiffness_n_m3": (_Num, _rng(0.0, None, "()"))},
    "mesh": {
        "circumferential_elements": (int, _rng(8, 2000, "[]")),
        "section_elements": (int, _rng(2, 400, "[]")),
        "wall_elements": (int, _rng(1, 8, "[]")),
        "contact_refinement": (_Num, _rng(0.0, 0.9, "[)")),
    },
}


def _range_text(rng: tuple) -> str:
    lo, hi, kind = rng
    left = "-inf" if lo is None else f"{lo:g}"
    right = "inf" if hi is None else f"{hi:g}"
    return f"{kind[0]}{left}, {right}{kind[1]}"


def _in_range(v: float, rng: tuple) -> bool:
    """Whether ``v`` lies in the range; exact for integers of any size (no float conversion)."""
    lo, hi, kind = rng
    if lo is not None and (v < lo or (kind[0] == "(" and v == lo)):
        return False
    return not (hi is not None and (v > hi or (kind[1] == ")" and v == hi)))


def _check_schema(data: dict, schema: dict, where: str) -> dict[str, Any]:
    """Type- and range-check ``data`` against ``schema``; return a flat ``section.key`` dict."""
    flat: dict[str, Any] = {}
    for section, body in data.items():
        if section not in schema:
            raise PresetError(
                f"{where}: unknown section [{section}] (allowed: {', '.join(sorted(schema))})"
            )
        if not isinstance(body, dict):
            raise PresetError(f"{where}: [{section}] must be a table")
        for key, value in body.items():
            field = f"{section}.{key}"
            if key not in schema[section]:
                allowed = ", ".join(sorted(schema[section]))
                raise PresetError(
                    f"{where}: unknown field {field} (allowed in [{section}]: {allowed})"
                )
            typ, rng = schema[section][key]
            if isinstance(value, bool) or not isinstance(value, typ):
                tname = "integer" if typ is int else "number" if typ == _Num else "string"
                raise PresetError(
                    f"{where}: field {field} must be a {tname}, "
                    f"got {type(value).__name__} {value!r}"
                )
            if rng is not None:
                finite = isinstance(value, int) or math.isfinite(value)
                if not finite or not _in_range(value, rng):
                    raise PresetError(
                        f"{where}: field {field} = {value!r} is out of range {_range_text(rng)}"
                    )
            flat[field] = value
    return flat


def _require(flat: dict, field: str, where: str) -> Any:
    if field not in flat:
        raise PresetError(f"{where}: missing required field {field}")
    return flat[field]


# dataclass field -> schema field, for the fields :meth:`with_options` may change directly
_RING_FIELDS = {
    "radius": "geometry.radius_m",
    "pressure": "inflation.pressure_pa",
    "circumferential_elements": "mesh.circumferential_elements",
    "radial_elements": "mesh.radial_elements",
    "contact_refinement": "mesh.contact_refinement",
    "poisson_ratio": "material.poisson_ratio",
    "youngs_modulus": "material.youngs_modulus_pa",
    "density": "material.density_kg_m3",
    "width": "geometry.width_m",
    "foundation_radial": "foundation.radial_stiffness_n_m2",
    "foundation_tangential": "foundation.tangential_stiffness_n_m2",
    "road_stiffness": "road.bed_stiffness_n_m2",
}
_TORUS_FIELDS = {
    "outer_radius": "geometry.outer_radius_m",
    "tube_radius": "geometry.tube_radius_m",
    "wall_thickness": "geometry.wall_thickness_m",
    "pressure": "inflation.pressure_pa",
    "circumferential_elements": "mesh.circumferential_elements",
    "section_elements": "mesh.section_elements",
    "wall_elements": "mesh.wall_elements",
    "contact_refinement": "mesh.contact_refinement",
    "poisson_ratio": "material.poisson_ratio",
    "youngs_modulus": "material.youngs_modulus_pa",
    "density": "material.density_kg_m3",
    "road_stiffness": "road.bed_stiffness_n_m3",
}


def _check_fields(p: Any, fields: dict[str, str], schema: dict, where: str) -> None:
    """Type and range of a preset's dataclass fields against the file schema (the same limits a
    file gets, so an override cannot skip them)."""
    for attr, dotted in fields.items():
        section, key = dotted.split(".")
        typ, rng = schema[section][key]
        value = getattr(p, attr)
        if typ is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise PresetError(
                f"{where}: field {dotted} must be an integer, got {type(value).__name__} {value!r}"
            )
        if isinstance(value, bool) or not isinstance(value, _Num):
            raise PresetError(
                f"{where}: field {dotted} must be a number, got {type(value).__name__} {value!r}"
            )
        finite = isinstance(value, int) or math.isfinite(value)
        if rng is not None and (not finite or not _in_range(value, rng)):
            raise PresetError(
                f"{where}: field {dotted} = {value!r} is out of range {_range_text(rng)}"
            )


def _validate_ring(p: RingPreset, where: str) -> None:
    _check_fields(p, _RING_FIELDS, _RING_SCHEMA, where)
    if p.thickness >= p.radius:
        raise PresetError(
            f"{where}: section thickness h = {p.thickness:g} m must be smaller than the radius "
            f"a = {p.radius:g} m (geometry.radius_m / section)"
        )
    for name in ("radius", "thickness", "width", "youngs_modulus", "density"):
        if not getattr(p, name) > 0:
            raise PresetError(f"{where}: {name} must be > 0")
    if not 0.0 <= p.poisson_ratio < 0.5:
        raise PresetError(f"{where}: poisson_ratio = {p.poisson_ratio} is out of range [0, 0.5)")
    if p.pressure < 0:
        raise PresetError(f"{where}: pressure = {p.pressure} Pa is out of range [0, 5e6]")
    if not 0.0 <= p.contact_refinement < 0.9:
        raise PresetError(f"{where}: contact_refinement = {p.contact_refinement} not in [0, 0.9)")
    if p.circumferential_elements < 8 or p.radial_elements < 1:
        raise PresetError(
            f"{where}: mesh needs circumferential_elements >= 8, radial_elements >= 1"
        )


def _validate_torus(p: TorusPreset, where: str) -> None:
    _check_fields(p, _TORUS_FIELDS, _TORUS_SCHEMA, where)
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
    if p.pressure < 0:
        raise PresetError(f"{where}: pressure = {p.pressure} Pa is out of range [0, 5e6]")
    if not 0.0 <= p.poisson_ratio < 0.5:
        raise PresetError(f"{where}: poisson_ratio = {p.poisson_ratio} is out of range [0, 0.5)")
    if not 0.0 <= p.contact_refinement < 0.9:
        raise PresetError(f"{where}: contact_refinement = {p.contact_refinement} not in [0, 0.9)")
    if p.circumferential_elements < 8 or p.section_elements < 2 or p.wall_elements < 1:
        raise PresetError(f"{where}: mesh too coarse (need >= 8 around, >= 2 along the section)")


def _ring_from_flat(flat: dict, where: str, source: str) -> RingPreset:
    section = flat.get("geometry.section", "circular")
    common: dict[str, Any] = dict(
        name=_require(flat, "model.name", where),
        description=flat.get("model.description", ""),
        source=source,
        radius=float(_require(flat, "geometry.radius_m", where)),
        pressure=float(flat.get("inflation.pressure_pa", 0.0)),
        foundation_radial=float(flat.get("foundation.radial_stiffness_n_m2", 0.0)),
        foundation_tangential=float(flat.get("foundation.tangential_stiffness_n_m2", 0.0)),
        road_stiffness=float(flat.get("road.bed_stiffness_n_m2", 1.0e7)),
        circumferential_elements=int(flat.get("mesh.circumferential_elements", 180)),
        radial_elements=int(flat.get("mesh.radial_elements", 1)),
        contact_refinement=float(flat.get("mesh.contact_refinement", 0.0)),
        poisson_ratio=float(flat.get("material.poisson_ratio", 0.0)),
    )
    if section == "circular":
        r = float(_require(flat, "geometry.section_radius_m", where))
        e = float(_require(flat, "material.youngs_modulus_pa", where))
        rho = float(_require(flat, "material.density_kg_m3", where))
        area, inertia = math.pi * r**2, math.pi * r**4 / 4.0
        h = math.sqrt(12.0 * inertia / area)
        p = RingPreset(**common, thickness=h, width=area / h, youngs_modulus=e, density=rho)
    elif section == "resultants":
        ea = float(_require(flat, "section.axial_stiffness_n", where))
        ei = float(_require(flat, "section.bending_stiffness_n_m2", where))
        rho_a = float(_require(flat, "section.mass_per_length_kg_m", where))
        b = float(_require(flat, "geometry.width_m", where))
        for extra in ("material.youngs_modulus_pa", "material.density_kg_m3"):
            if extra in flat:
                raise PresetError(
                    f'{where}: field {extra} conflicts with section = "resultants" '
                    "(E and ρ follow from EA, EI, ρA and the width)"
                )
        h = math.sqrt(12.0 * ei / ea)
        p = RingPreset(
            **common, thickness=h, width=b, youngs_modulus=ea / (b * h), density=rho_a / (b * h)
        )
    else:
        raise PresetError(
            f'{where}: field geometry.section = {section!r} must be "circular" or "resultants"'
        )
    _validate_ring(p, where)
    return p


def _torus_from_flat(flat: dict, where: str, source: str) -> TorusPreset:
    p = TorusPreset(
        name=_require(flat, "model.name", where),
        description=flat.get("model.description", ""),
        source=source,
        outer_radius=float(_require(flat, "geometry.outer_radius_m", where)),
        tube_radius=float(_require(flat, "geometry.tube_radius_m", where)),
        wall_thickness=float(_require(flat, "geometry.wall_thickness_m", where)),
        rim_half_angle=math.radians(float(_require(flat, "geometry.rim_half_angle_deg", where))),
        youngs_modulus=float(_require(flat, "material.youngs_modulus_pa", where)),
        poisson_ratio=float(_require(flat, "material.poisson_ratio", where)),
        density=float(_require(flat, "material.density_kg_m3", where)),
        pressure=float(flat.get("inflation.pressure_pa", 0.0)),
        road_stiffness=float(flat.get("road.bed_stiffness_n_m3", 1.0e8)),
        circumferential_elements=int(flat.get("mesh.circumferential_elements", 64)),
        section_elements=int(flat.get("mesh.section_elements", 24)),
        wall_elements=int(flat.get("mesh.wall_elements", 1)),
        contact_refinement=float(flat.get("mesh.contact_refinement", 0.0)),
    )
    _validate_torus(p, where)
    return p


def resolve_preset_path(name_or_path: str | os.PathLike) -> Path:
    """The file of a preset given by name (``tyre-ring``) or by path."""
    s = str(name_or_path)
    path = Path(s)
    if path.suffix == ".toml" or os.sep in s or "/" in s:
        if not path.is_file():
            raise PresetError(f"{s}: no such preset file")
        return path
    path = assets_dir() / "models" / f"{s}.toml"
    if not path.is_file():
        raise PresetError(
            f"unknown model {s!r}: known presets are {', '.join(list_presets())}, "
            "or give a path to a .toml file"
        )
    return path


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
    if kind == "ring":
        flat = _check_schema(data, _RING_SCHEMA, where)
        return _ring_from_flat(flat, where, source)
    if kind == "torus":
        flat = _check_schema(data, _TORUS_SCHEMA, where)
        return _torus_from_flat(flat, where, source)
    raise PresetError(f'{where}: field model.kind = {kind!r} must be "ring" or "torus"')
