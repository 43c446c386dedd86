"""Presets of ``kind = "plane-mesh"``: a ring whose plane mesh is an imported CPS8 deck.

The deck gives the geometry (a ring lattice, :mod:`tyremodal.solver.interop.plane_mesh`: radius,
radial thickness, elements around and through, their grading); the file gives what a plane mesh
does not say, with the keys of a ``kind = "ring"`` preset::

    [model]
    name = "my-ring"
    kind = "plane-mesh"

    [mesh]
    mesh_file = "ring.inp"      # CPS8, relative to this file's folder
    centre_m = [0.0, 0.0]       # the axle's point in the deck's x-y plane (m)

    [section]
    width_m = 0.0080            # axial width b: the plane-stress thickness

    [material]
    youngs_modulus_pa = 2.0e9
    poisson_ratio = 0.3
    density_kg_m3 = 7800.0

    [inflation]                 # optional, as a ring's: [foundation], [road]
    pressure_pa = 0.0

The preset is a :class:`tyremodal.solver.presets.RingPreset` whose radius a (mean of the inner
and outer circles), thickness h and element counts are the mesh's; its FE model is the ring's
(:func:`tyremodal.solver.fe.model.ring_model`, plane stress over b) on the imported lattice, so
inflation, modes, the rotating model and Campbell run on it as on a native ring. The mesh's own
fields cannot be overridden (``with_options`` refuses them); ``contact_refinement`` is 0 and not
used (the deck's spacing is). The deck's SHA-256 is part of the preset (the cache sees an edit).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from ..fe.mesh import StructuredMesh
from ..fe.model import FEModel, ring_model
from ..presets import (
    Inflation,
    ModelTable,
    PresetError,
    PresetKind,
    RingFoundation,
    RingPreset,
    RingRoad,
    Table,
    checked_replace,
    number_list,
    quantity,
    register_preset_kind,
)
from .inp_mesh import read_inp
from .matrices import InteropError
from .mesh_preset import mesh_file_path
from .plane_mesh import ring_lattice_mesh

__all__ = ["PlaneMeshFile", "PlaneMeshPreset"]

MESH_FIELDS = ("radius", "thickness", "circumferential_elements", "radial_elements")
"""Preset fields that the deck fixes (refused by ``with_options``)."""


class PlaneMeshTable(Table):
    """``[mesh]`` of a plane-mesh preset: the CPS8 deck and the axle's point."""

    mesh_file: Annotated[
        str, Field(min_length=1, description="the CPS8 .inp deck, relative to the preset's folder")
    ]
    centre_m: number_list(2, "the axle's point in the deck's x-y plane (m)") = (0.0, 0.0)


class PlaneSection(Table):
    """``[section]``: the axial width, the plane-stress thickness of the ring's elements."""

    width_m: Annotated[float, quantity("m", "axial width b", gt=0, le=5)]


class PlaneMaterial(Table):
    """``[material]``: the ring's isotropic material."""

    youngs_modulus_pa: Annotated[float, quantity("Pa", "Young's modulus E", gt=0)]
    poisson_ratio: Annotated[float, quantity("", "Poisson's ratio ν", ge=0, lt=0.5)]
    density_kg_m3: Annotated[float, quantity("kg/m³", "density ρ", gt=0)]


class PlaneMeshFile(Table):
    """A ``kind = "plane-mesh"`` preset file."""

    model: ModelTable
    mesh: PlaneMeshTable
    section: PlaneSection
    material: PlaneMaterial
    foundation: RingFoundation = RingFoundation()
    inflation: Inflation = Inflation()
    road: RingRoad = RingRoad()


def _toml(key: str, *, default: Any = dataclasses.MISSING) -> Any:
    return dataclasses.field(default=default, metadata={"toml": key, "scale": 1.0})


@dataclass(frozen=True, kw_only=True)
class PlaneMeshPreset(RingPreset):
    """A ring on an imported plane mesh (SI units; see the module docstring).

    Attributes
    ----------
    mesh_file : str
        Absolute path of the CPS8 deck.
    mesh_sha256 : str
        SHA-256 of the deck's bytes (part of the cache key).
    centre : tuple of float
        The axle's point in the deck's plane (m).
    radius, thickness : float
        Derived: mean radius of the inner and outer circles a, and their distance h (m).
    circumferential_elements, radial_elements : int
        Derived: the deck's elements around and through.
    """

    radius: float = 0.0
    thickness: float = 0.0
    width: float = _toml("section.width_m")
    circumferential_elements: int = 0
    radial_elements: int = 0
    contact_refinement: float = 0.0
    mesh_file: str = ""
    mesh_sha256: str = ""
    centre: tuple = _toml("mesh.centre_m", default=(0.0, 0.0))

    kind = "plane-mesh"

    def with_options(self, **changes: Any) -> PlaneMeshPreset:
        """A copy with some fields changed (checked); the mesh's own fields are refused."""
        fixed = sorted(set(changes) & {*MESH_FIELDS, "contact_refinement", "mesh_file"})
        if fixed:
            raise PresetError(
                f"{self.source or self.name}: {', '.join(fixed)}: fixed by the plane mesh "
                f"{self.mesh_file} (edit the deck instead)"
            )
        new = checked_replace(self, **changes)
        if new.centre != self.centre:
            new = _derive(new, self.source or self.name)
        return new

    def lattice(self) -> StructuredMesh:
        """The deck's ring lattice (read once per file content)."""
        return _lattice(self.mesh_file, self.mesh_sha256, self.centre)

    def build_fe_model(self) -> FEModel:
        """The ring's FE model on the imported lattice."""
        return ring_model(self, mesh=self.lattice())


@functools.lru_cache(maxsize=8)
def _lattice(path: str, sha: str, centre: tuple) -> StructuredMesh:
    """The deck's ring lattice; cached by the file's hash, so an edited file is read again."""
    return ring_lattice_mesh(read_inp(path), centre=centre)[0]


def _derive(p: PlaneMeshPreset, where: str) -> PlaneMeshPreset:
    """Read the deck (checking it is a ring lattice) and fill the mesh's fields."""
    try:
        mesh = _lattice(p.mesh_file, p.mesh_sha256, tuple(p.centre))
    except InteropError as exc:
        raise PresetError(f"{where}: mesh.mesh_file: {exc}") from None
    r = np.hypot(mesh.coords[:, 0], mesh.coords[:, 1])
    inner, outer = float(r[mesh.grid[:, 0]].mean()), float(r[mesh.grid[:, -1]].mean())
    nJ, nK = mesh.grid.shape
    return dataclasses.replace(
        p,
        radius=0.5 * (inner + outer),
        thickness=outer - inner,
        circumferential_elements=nJ // 2,
        radial_elements=(nK - 1) // 2,
    )


def _check(p: PlaneMeshPreset, where: str) -> None:
    """The rules between fields (the ranges are the schema's)."""
    if not p.name:
        raise PresetError(f"{where}: missing required field model.name")


def _build(f: PlaneMeshFile, where: str) -> PlaneMeshPreset:
    """The preset of a validated file: the deck resolved against the preset's folder and read."""
    path, sha = mesh_file_path(f.mesh.mesh_file, where, where)
    p = PlaneMeshPreset(
        name=f.model.name,
        description=f.model.description,
        source=where,
        mesh_file=path,
        mesh_sha256=sha,
        centre=tuple(f.mesh.centre_m),
        width=f.section.width_m,
        youngs_modulus=f.material.youngs_modulus_pa,
        poisson_ratio=f.material.poisson_ratio,
        density=f.material.density_kg_m3,
        pressure=f.inflation.pressure_pa,
        foundation_radial=f.foundation.radial_stiffness_n_m2,
        foundation_tangential=f.foundation.tangential_stiffness_n_m2,
        road_stiffness=f.road.bed_stiffness_n_m2,
    )
    _check(p, where)
    return _derive(p, where)


register_preset_kind(
    "plane-mesh",
    PresetKind(schema=PlaneMeshFile, preset=PlaneMeshPreset, build=_build, check=_check),
)
