"""Presets of ``kind = "mesh"``: an imported solid tyre as a full FE model (bring your own tyre).

The preset names a C3D27 deck (C3D8 and C3D20 decks are completed to 27 nodes on their own
geometry, :mod:`tyremodal.solver.interop.hex_upgrade`, or with ``element = "native"`` computed on
their own element, :mod:`tyremodal.solver.interop.native_solid`; C3D10 tetrahedra always are), or
a CAX4/CAX8 axisymmetric section revolved into one (:mod:`tyremodal.solver.interop.revolve`; native:
C3D8/C3D20), and what the mesh alone does not say::

    [model]
    name = "passenger-205-55r16"
    kind = "mesh"

    [mesh]
    mesh_file = "../sections/passenger-205-55r16.inp"  # relative to this file's folder
    revolve_elements = 16       # a 2D section: elements around; omit for a 3D deck
    element = "upgrade27"       # or "native": C3D8/C3D20 (revolved: CAX4/CAX8) kept as they are
    rim_set = "BEAD"            # node set clamped to the rim (all components)
    pressure_set = "INNER"      # node set of the cavity wall: its boundary faces carry p
    tread_set = "TREAD_NODES"   # optional: node set of the tread faces (default: found)
    axis = [0.0, 0.0, 1.0]      # axle direction in the file's coordinates
    centre_m = [0.0, 0.0, 0.0]  # a point on the axle (m)

    [materials.TREAD]           # one table per element set; every element in exactly one
    youngs_modulus_pa = 2.0e8
    poisson_ratio = 0.45
    density_kg_m3 = 1200.0

    [inflation]
    pressure_pa = 2.0e5

    [road]
    bed_stiffness_n_m3 = 1.0e8

:meth:`MeshPreset.build_fe_model` gives an :class:`tyremodal.solver.fe.model.FEModel` like the
native torus's: element sets -> materials (:class:`tyremodal.solver.fe.elasticity.MaterialSet`), the
rim set clamped, the pressure faces (boundary faces whose nodes, nine of a C3D27 face, are all
in ``pressure_set``, the force pointing into the wall), the tread faces (given, or the boundary
faces facing away from the axle outside the mid radius) as the road's candidates, the tread
line, the node coordinates in the axle frame (axle +z through the origin). Inflation, the
loaded state, modes, the rotating operators, Campbell, FRF and the transient then run on it
unchanged.

The file is checked by one declarative schema, :class:`MeshFile` (pydantic tables: every key's
type, range and unit stated once, unknown keys refused), registered with
:func:`tyremodal.solver.presets.register_preset_kind`; :meth:`MeshPreset.with_options` checks an
override against the same schema (:func:`tyremodal.solver.presets.checked_replace`).

The mesh file is read when the preset is loaded (the sets are checked and the sizes the CLI
checks need are counted before anything is assembled); it must lie in the preset's folder tree
or the package's assets (a preset held only in memory, e.g. uploaded to the explorer, cannot
name one). The file's SHA-256 is part of the preset, so the cache sees an edited mesh.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import scipy.sparse as sp
from pydantic import Field, ValidationError

from ..fe.elasticity import Material
from ..fe.model import FEModel
from ..fe.pressure import PressureSurface
from ..fe.solid_elements import ELEMENTS
from ..presets import (
    Inflation,
    ModelTable,
    PresetError,
    PresetKind,
    Table,
    assets_dir,
    checked_replace,
    number_list,
    quantity,
    register_preset_kind,
)
from .hex_upgrade import UPGRADABLE, reduce_c3d27, upgrade_to_c3d27
from .inp_mesh import (
    PLANE_TYPES,
    InpDeck,
    boundary_facets_within,
    facet_patches,
    read_inp,
    solid_model,
)
from .matrices import InteropError, axle_frame, tread_line
from .native_solid import NATIVE, native_solid_model, pressure_sign
from .revolve import revolve_section

__all__ = ["MeshFile", "MeshPreset", "mesh_file_path"]


class MeshTable(Table):
    """``[mesh]`` of a mesh preset: the deck and the node sets that say what it is."""

    mesh_file: Annotated[
        str, Field(min_length=1, description="the .inp deck, relative to the preset's folder")
    ]
    revolve_elements: Annotated[
        int | None,
        quantity("", "elements around the axle of a revolved CAX4/CAX8 section", ge=3, le=720),
    ] = None
    element: Annotated[
        Literal["upgrade27", "native"],
        Field(
            description=(
                'hexahedra: "upgrade27" computes C3D8/C3D20 (and a revolved section) on 27-node '
                'elements, "native" on the file\'s own (a revolved CAX8 as C3D20, CAX4 as C3D8); '
                "C3D27 and C3D10 have one form"
            )
        ),
    ] = "upgrade27"
    rim_set: Annotated[
        str, Field(min_length=1, description="node set clamped to the rim (all components)")
    ]
    pressure_set: Annotated[
        str, Field(description='node set of the cavity wall carrying p ("" = none)')
    ] = ""
    tread_set: Annotated[
        str, Field(description='node set of the tread faces ("" = found from the mesh)')
    ] = ""
    axis: number_list(3, "axle direction in the file's coordinates (-)") = (0.0, 0.0, 1.0)
    centre_m: number_list(3, "a point on the axle, in the file's coordinates (m)") = (0.0, 0.0, 0.0)


class MeshMaterial(Table):
    """``[materials.SETNAME]``: the isotropic material of one element set."""

    youngs_modulus_pa: Annotated[float, quantity("Pa", "Young's modulus E", gt=0)]
    poisson_ratio: Annotated[float, quantity("", "Poisson's ratio ν", ge=0, lt=0.5)]
    density_kg_m3: Annotated[float, quantity("kg/m³", "density ρ", gt=0)]


class MeshRoad(Table):
    """``[road]`` of a mesh preset: the Winkler bed per m² of footprint."""

    bed_stiffness_n_m3: Annotated[float, quantity("N/m³", "Winkler road bed", gt=0)] = 1.0e8


class MeshFile(Table):
    """A ``kind = "mesh"`` preset file (``materials``: element set name -> its material)."""

    model: ModelTable
    mesh: MeshTable
    materials: dict[str, MeshMaterial]
    inflation: Inflation = Inflation()
    road: MeshRoad = MeshRoad()


def _toml(key: str, *, default: Any = dataclasses.MISSING) -> Any:
    """A preset attribute that is the file's ``table.key`` (checked against it)."""
    return dataclasses.field(default=default, metadata={"toml": key, "scale": 1.0})


@dataclass(frozen=True, kw_only=True)
class MeshPreset:
    """An imported solid mesh with its materials, rim, pressure and tread (SI units).

    The defaults and ranges are those of the file schema (:class:`MeshFile`).

    Attributes
    ----------
    mesh_file : str
        Absolute path of the ``.inp`` deck.
    mesh_sha256 : str
        SHA-256 of the deck's bytes (part of the cache key).
    materials : tuple of (str, float, float, float)
        (element set, E (Pa), ν (-), ρ (kg/m³)) per set, in the file's order; each row is
        checked against :class:`MeshMaterial`.
    rim_set, pressure_set, tread_set : str
        Node sets: clamped; carrying the pressure ("" = none); tread faces ("" = found).
    axis, centre : tuple of float
        Axle direction and a point on it (m), in the file's coordinates.
    revolve_elements : int or None
        Elements around the axle for a revolved section; None for a 3D deck.
    element : str
        "upgrade27" (C3D8/C3D20 and revolved sections on 27-node hexahedra) or "native" (the
        file's element, :mod:`tyremodal.solver.interop.native_solid`).
    pressure : float
        Inflation pressure (Pa).
    road_stiffness : float
        Winkler road bed per m² of footprint per m of penetration (N/m³).
    nodes, nnz, lines : int
        Derived from the mesh when loaded: node count, non-zeros of K (an upper bound from the
        node adjacency), tread lines around.
    outer_radius, rim_radius, axial_width : float
        Derived: largest radius, mean radius of the rim set, axial extent (m).
    """

    name: str
    description: str = ""
    source: str = ""
    mesh_file: str
    mesh_sha256: str
    materials: tuple
    rim_set: str = _toml("mesh.rim_set")
    pressure_set: str = _toml("mesh.pressure_set", default="")
    tread_set: str = _toml("mesh.tread_set", default="")
    axis: tuple = _toml("mesh.axis", default=(0.0, 0.0, 1.0))
    centre: tuple = _toml("mesh.centre_m", default=(0.0, 0.0, 0.0))
    revolve_elements: int | None = _toml("mesh.revolve_elements", default=None)
    element: str = _toml("mesh.element", default="upgrade27")
    pressure: float = _toml("inflation.pressure_pa", default=0.0)
    road_stiffness: float = _toml("road.bed_stiffness_n_m3", default=1.0e8)
    nodes: int = 0
    nnz: int = 0
    lines: int = 0
    outer_radius: float = 0.0
    rim_radius: float = 0.0
    axial_width: float = 0.0

    kind = "mesh"

    # --- what the command-line checks and the memory estimate read -------------------------
    @property
    def section_height(self) -> float:
        """Tread (largest radius) to the rim set's mean radius (m)."""
        return self.outer_radius - self.rim_radius

    @property
    def tube_radius(self) -> float:
        """Half the axial width (m): bounds the contact patch's width in the load limit."""
        return 0.5 * self.axial_width

    @property
    def circumferential_elements(self) -> int:
        """Elements around: ``revolve_elements``, else half the tread line's nodes."""
        return self.revolve_elements or self.lines // 2

    def _slowest(self) -> tuple:
        return min(self.materials, key=lambda m: m[1] / m[3])

    @property
    def youngs_modulus(self) -> float:
        """E of the material with the lowest wave speed sqrt(E/ρ) (Pa)."""
        return float(self._slowest()[1])

    @property
    def density(self) -> float:
        """ρ of the material with the lowest wave speed sqrt(E/ρ) (kg/m³)."""
        return float(self._slowest()[3])

    @property
    def poisson_ratio(self) -> float:
        """ν of the material with the lowest wave speed (-)."""
        return float(self._slowest()[2])

    def free_dofs(self) -> int:
        """Free DOFs: all minus the rim set's."""
        return 3 * self.nodes - 3 * _deck_info(self).rim_count

    def with_options(self, **changes: Any) -> MeshPreset:
        """A copy with some fields changed (re-validated; ``circumferential_elements`` sets
        ``revolve_elements`` of a revolved section)."""
        if "circumferential_elements" in changes:
            n = changes.pop("circumferential_elements")
            if not self.revolve_elements:
                raise PresetError(
                    f"{self.source or self.name}: circumferential_elements: a 3D deck's mesh is "
                    "fixed by its file (only a revolved section has mesh.revolve_elements)"
                )
            changes["revolve_elements"] = n
        return _derive(checked_replace(self, **changes), self.source or self.name)

    def build_fe_model(self) -> FEModel:
        """The full FE model (see the module docstring)."""
        return _build(self)


# ------------------------------------------------------------------------------------ reading


@functools.lru_cache(maxsize=8)
def _deck(path: str, sha: str, revolve: int, element: str = "upgrade27") -> InpDeck:
    """The (revolved) deck on the elements computed; cached by the file's hash, so an edited
    file is read again."""
    deck = read_inp(path)
    if deck.element_type in PLANE_TYPES:
        raise InteropError(
            f"{path}: {deck.element_type} elements are a plane (2D) mesh: a ring's, loaded as "
            'model.kind = "plane-mesh", not "mesh"'
        )
    if deck.element_type.startswith("CAX"):
        if not revolve:
            raise InteropError(
                f"{path}: {deck.element_type} elements are an axisymmetric section: give "
                "mesh.revolve_elements (elements around the axle)"
            )
        solid = revolve_section(deck, elements=revolve)
        if element == "native":  # the section's own family: CAX8 -> C3D20, CAX4 -> C3D8
            return reduce_c3d27(solid, "C3D20" if deck.element_type.startswith("CAX8") else "C3D8")
        return solid
    if revolve:
        raise InteropError(
            f"{path}: mesh.revolve_elements is for CAX4/CAX8 sections, the file has "
            f"{deck.element_type} solids"
        )
    if deck.element_type in UPGRADABLE and element == "upgrade27":  # on 27-node elements
        return upgrade_to_c3d27(deck)
    return deck


@dataclass(frozen=True)
class _Info:
    nodes: int
    nnz: int
    lines: int
    outer_radius: float
    rim_radius: float
    axial_width: float
    rim_count: int


def _set_positions(deck: InpDeck, name: str, where: str) -> np.ndarray:
    """Positions (rows of the node table) of a node set's labels."""
    if name not in deck.nsets:
        have = ", ".join(sorted(deck.nsets)) or "none"
        raise PresetError(f"{where}: *NSET {name} does not exist in the mesh (it has: {have})")
    pos = deck.nodes.positions()
    idx = np.array([pos[int(k)] for k in deck.nsets[name]], dtype=np.int64)
    if idx.size == 0:
        raise PresetError(f"{where}: *NSET {name} is empty")
    return idx


def _deck_info(p: MeshPreset) -> _Info:
    where = p.source or p.name
    try:
        deck = _deck(p.mesh_file, p.mesh_sha256, p.revolve_elements, p.element)
    except InteropError as exc:
        raise PresetError(f"{where}: mesh.mesh_file: {exc}") from None
    for name, _, _, _ in p.materials:
        if name not in deck.elsets:
            have = ", ".join(sorted(deck.elsets)) or "none"
            raise PresetError(
                f"{where}: [materials.{name}]: *ELSET {name} does not exist in the mesh "
                f"(it has: {have})"
            )
    counts = np.zeros(deck.element_labels.size, dtype=np.int64)
    el_pos = {int(k): i for i, k in enumerate(deck.element_labels)}
    for name, _, _, _ in p.materials:
        counts[[el_pos[int(k)] for k in deck.elsets[name]]] += 1
    if (counts != 1).any():
        e = int(np.flatnonzero(counts != 1)[0])
        sets = ", ".join(m[0] for m in p.materials)
        raise PresetError(
            f"{where}: [materials]: element {deck.element_labels[e]} is in {counts[e]} of the "
            f"material sets ({sets}); every element must be in exactly one"
        )
    rim = _set_positions(deck, p.rim_set, f"{where}: mesh.rim_set")
    for field, name in (("pressure_set", p.pressure_set), ("tread_set", p.tread_set)):
        if name:
            _set_positions(deck, name, f"{where}: mesh.{field}")
    rot, c = axle_frame(p.axis, p.centre, 3)
    x = (deck.nodes.coords - c) @ rot.T
    r = np.hypot(x[:, 0], x[:, 1])
    pos = deck.nodes.positions()
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)
    nel, nen = conn.shape
    inc = sp.csr_matrix(
        (np.ones(conn.size), (np.repeat(np.arange(nel), nen), conn.ravel())),
        shape=(nel, x.shape[0]),
    )
    nnz = 9 * (inc.T @ inc).nnz
    line, _ = tread_line(x)
    return _Info(
        nodes=int(x.shape[0]),
        nnz=int(nnz),
        lines=int(line.size),
        outer_radius=float(r.max()),
        rim_radius=float(r[rim].mean()),
        axial_width=float(np.ptp(x[:, 2])),
        rim_count=int(np.unique(rim).size),
    )


def _derive(p: MeshPreset, where: str) -> MeshPreset:
    """Read the mesh (checking its sets) and fill the derived fields."""
    info = _deck_info(p)
    if not info.outer_radius > info.rim_radius:
        raise PresetError(
            f"{where}: mesh.rim_set lies at the tread's radius: the rim must be inside the tyre"
        )
    return dataclasses.replace(
        p,
        nodes=info.nodes,
        nnz=info.nnz,
        lines=info.lines,
        outer_radius=info.outer_radius,
        rim_radius=info.rim_radius,
        axial_width=info.axial_width,
    )


def mesh_file_path(text: str, source: str, where: str) -> tuple[str, str]:
    """Resolve ``mesh.mesh_file`` against the preset's folder; (absolute path, SHA-256).

    It must lie in the folder tree of the preset file ``source`` or in the package's assets.
    Raises :class:`tyremodal.solver.presets.PresetError` naming ``where`` otherwise.
    """
    preset_file = Path(source)
    if not preset_file.is_file():
        raise PresetError(
            f"{where}: a mesh preset must be a file next to its mesh (mesh.mesh_file is resolved "
            "against the preset's folder); one held in memory cannot name a mesh file"
        )
    folder = preset_file.resolve().parent
    rel = Path(text)
    if rel.is_absolute():
        raise PresetError(f"{where}: field mesh.mesh_file = {text!r} must be a relative path")
    path = (folder / rel).resolve()
    roots = [folder, assets_dir().resolve()]
    if not any(path.is_relative_to(root) for root in roots):
        raise PresetError(
            f"{where}: field mesh.mesh_file = {text!r} leaves the preset's folder (and the "
            "package's assets)"
        )
    if not path.is_file():
        raise PresetError(f"{where}: field mesh.mesh_file: {path} does not exist")
    return str(path), hashlib.sha256(path.read_bytes()).hexdigest()


def _check(p: MeshPreset, where: str) -> None:
    """The rules between fields (the ranges are the schema's), before the mesh is read."""
    if not p.name:
        raise PresetError(f"{where}: missing required field model.name")
    if not p.materials:
        raise PresetError(f"{where}: missing [materials.SETNAME] tables (one per element set)")
    for name, e, nu, rho in p.materials:
        try:
            MeshMaterial(youngs_modulus_pa=e, poisson_ratio=nu, density_kg_m3=rho)
        except ValidationError as exc:
            err = exc.errors()[0]
            raise PresetError(
                f"{where}: field materials.{name}.{err['loc'][0]} = {err['input']!r}: "
                f"{err['msg']} ({MeshMaterial.model_fields[err['loc'][0]].description})"
            ) from None
    if p.pressure > 0 and not p.pressure_set:
        raise PresetError(
            f"{where}: inflation.pressure_pa = {p.pressure:g} needs mesh.pressure_set (the node "
            "set of the cavity wall)"
        )


def _build_mesh(f: MeshFile, where: str) -> MeshPreset:
    """The preset of a validated file: the mesh file resolved against the preset's folder (the
    ``where`` of a loaded file is its path), its sets checked and its sizes counted."""
    m = f.mesh
    path, sha = mesh_file_path(m.mesh_file, where, where)
    p = MeshPreset(
        name=f.model.name,
        description=f.model.description,
        source=where,
        mesh_file=path,
        mesh_sha256=sha,
        materials=tuple(
            (name.upper(), t.youngs_modulus_pa, t.poisson_ratio, t.density_kg_m3)
            for name, t in f.materials.items()
        ),
        rim_set=m.rim_set.upper(),
        pressure_set=m.pressure_set.upper(),
        tread_set=m.tread_set.upper(),
        axis=m.axis,
        centre=m.centre_m,
        revolve_elements=m.revolve_elements,
        element=m.element,
        pressure=f.inflation.pressure_pa,
        road_stiffness=f.road.bed_stiffness_n_m3,
    )
    _check(p, where)
    return _derive(p, where)


register_preset_kind(
    "mesh", PresetKind(schema=MeshFile, preset=MeshPreset, build=_build_mesh, check=_check)
)

# ----------------------------------------------------------------------------------- building


def _pressure_sign(coords: np.ndarray, patches: np.ndarray, skm, facet_ids) -> np.ndarray:
    """±1 per face so that p (x,ξ × x,η) points into the face's element (cavity -> wall)."""
    from ..fe.shape1d import quad9_rule

    _, N, Nx, Ny = quad9_rule()
    x = coords[patches]
    centre = len(N) // 2
    xs = np.einsum("a,eai->ei", Nx[centre], x)
    ys = np.einsum("a,eai->ei", Ny[centre], x)
    n = np.cross(xs, ys)
    el = skm.f2t[0, facet_ids]
    # the element's centre node (MeshHex2 numbering: vertices, edges, facets, then one per
    # element), not the corners' mean: on a coarse revolved mesh that chord lies inside the arc
    nv = int(skm.t.max()) + 1
    inside = coords[nv + skm.edges.shape[1] + skm.facets.shape[1] + el]
    inward = inside - x[:, 4]
    return np.sign(np.einsum("ei,ei->e", n, inward))


def _native_surfaces(p: MeshPreset, sm, set_nodes, where: str):
    """Pressure surface and tread faces of a native C3D8/C3D20/C3D10 model (its boundary
    faces whose nodes are all in the set; the tread, if no set is given, as found)."""
    bf = sm.boundary
    nn = sm.coords.shape[0]

    def within(name: str, field: str) -> np.ndarray:
        inside = np.zeros(nn, bool)
        inside[set_nodes(name)] = True
        rows = np.flatnonzero(inside[bf.nodes].all(axis=1))
        if rows.size == 0:
            raise PresetError(
                f"{where}: mesh.{field} {name}: no boundary face has all its nodes in the set"
            )
        return rows

    surf = None
    element = ELEMENTS[sm.element]
    if p.pressure_set:
        rows = within(p.pressure_set, "pressure_set")
        sign = pressure_sign(sm.coords, bf, rows, sm.connectivity, element)
        surf = PressureSurface(nodes=bf.nodes[rows], sign=sign)
    tread_rows = within(p.tread_set, "tread_set") if p.tread_set else sm.tread_facets
    return surf, bf.nodes[tread_rows]


def _build(p: MeshPreset) -> FEModel:
    where = p.source or p.name
    deck = _deck(p.mesh_file, p.mesh_sha256, p.revolve_elements, p.element)
    mats = {name: Material(e, nu, rho) for name, e, nu, rho in p.materials}
    native = deck.element_type in NATIVE
    try:
        sm = (native_solid_model if native else solid_model)(
            deck, materials=mats, rim=p.rim_set, axis=p.axis, centre=p.centre
        )
    except InteropError as exc:
        raise PresetError(f"{where}: {exc}") from None
    ours = -np.ones(deck.nodes.labels.size, dtype=np.int64)  # node-table row -> our node
    pos = deck.nodes.positions()
    ours[[pos[int(k)] for k in sm.node_labels]] = np.arange(sm.node_labels.size)

    def set_nodes(name: str) -> np.ndarray:
        return ours[_set_positions(deck, name, where)]

    if native:
        surf, tread_surface = _native_surfaces(p, sm, set_nodes, where)
    else:
        surf, tread_surface = _hex27_surfaces(p, sm, set_nodes, where)
    if p.tread_set:
        tnodes = np.unique(tread_surface)
        line, beta = tread_line(sm.coords[tnodes])
        tread_nodes, tread_beta = tnodes[line], beta
    else:
        tread_nodes, tread_beta = sm.tread_nodes, sm.tread_beta
    order = np.argsort(tread_beta, kind="stable")
    ndof = sm.mesh.ndof
    return FEModel(
        preset=p,
        mesh=sm.mesh,
        quad=sm.quad,
        material=sm.material_set,
        pattern=sm.pattern,
        mass=sm.mass,
        stiffness=sm.stiffness,
        foundation=sp.csr_matrix((ndof, ndof)),
        pressure_surface=surf,
        fixed_dofs=sm.fixed_dofs,
        free_dofs=sm.free_dofs,
        tread_nodes=tread_nodes[order],
        tread_beta=tread_beta[order],
        centre_nodes=tread_nodes[order],
        tread_surface=tread_surface,
    )


def _hex27_surfaces(p: MeshPreset, sm, set_nodes, where: str):
    """Pressure surface and tread faces (3×3 patches) of a C3D27 model."""
    skm = sm.mesh.skfem_mesh
    surf = None
    if p.pressure_set:
        faces = boundary_facets_within(skm, set_nodes(p.pressure_set))
        if faces.size == 0:
            raise PresetError(
                f"{where}: mesh.pressure_set {p.pressure_set}: no boundary face has all its nodes "
                "in the set"
            )
        patches = facet_patches(skm, faces)
        surf = PressureSurface(nodes=patches, sign=_pressure_sign(sm.coords, patches, skm, faces))
    if p.tread_set:
        tread_faces = boundary_facets_within(skm, set_nodes(p.tread_set))
        if tread_faces.size == 0:
            raise PresetError(
                f"{where}: mesh.tread_set {p.tread_set}: no boundary face has all its nodes in "
                "the set"
            )
    else:
        tread_faces = sm.tread_facets
    return surf, facet_patches(skm, tread_faces)
