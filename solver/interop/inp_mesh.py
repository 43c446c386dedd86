"""A 3D solid tyre from an Abaqus/CalculiX ``.inp`` deck: 27-node hexahedra, sets, rim, tread.

:func:`read_inp` parses the mesh part of a deck (``*NODE``, ``*ELEMENT``, ``*NSET``, ``*ELSET``,
``GENERATE`` included; other keywords are skipped). meshio 5.3's Abaqus reader is not used: it
has no C3D27 and its errors name neither line nor set, which this module must.

:func:`solid_model` turns the deck into matrices on scikit-fem's ``MeshHex2`` (the element our
seed-torus uses, so the same quadrature and element code of :mod:`tyremodal.solver.fe.elasticity`):

* element type C3D27 (Abaqus node order: corners 1-8, edges 9-20 as C3D20, face nodes 21-26
  on faces 1-2-3-4, 5-6-7-8, 1-2-6-5, 2-3-7-6, 3-4-8-7, 4-1-5-8, centre 27); an element whose
  isoparametric map folds (det J changing sign inside it, the mark of a wrong node order) is
  refused, and neighbouring elements must share their edge and face nodes;
* ``materials``: element set name -> :class:`tyremodal.solver.fe.elasticity.Material`; every element
  in exactly one of them;
* ``rim``: the node set clamped (all three components);
* ``axis``, ``centre``: the axle; coordinates are turned into our frame (axle +z through the
  origin);
* the tread: boundary faces whose outward normal points away from the axle (radial component
  > 0.5) and whose centre lies outside the mid radius of the mesh (so that the cavity's wall
  near the rim, which also faces outwards, is not taken), and on it the tread line (the nodes
  at the largest radius nearest the mid-plane, by angle).

The matrices are the reference (stress-free) stiffness and mass: the modes of the unpressurised
tyre. Pressure, contact and the convective operators of an imported mesh are not built here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..eigen.modes import ModalBasis
from ..fe.assembly import Quadrature, SparsePattern, element_dofs, quadrature
from ..fe.elasticity import Material, MaterialSet, internal_force_and_tangent, mass_matrices
from ..fe.mesh import StructuredMesh
from .matrices import (
    InteropError,
    NodeTable,
    axle_frame,
    basis_from_matrices,
    inp_lines,
    tread_line,
)

__all__ = [
    "PLANE_TYPES",
    "InpDeck",
    "SolidModel",
    "element_materials",
    "read_inp",
    "solid_basis",
    "solid_model",
    "write_inp_hex27",
]

NODES_PER_TYPE = {
    "C3D27": 27, "CAX8": 8, "CAX8R": 8, "CAX4": 4, "CAX4R": 4, "C3D20": 20, "C3D8": 8,
    "C3D10": 10, "CPS8": 8, "CPE8": 8,
}  # fmt: skip
"""Element types read (name -> nodes per element): the 3D solids, and axisymmetric sections
(:mod:`tyremodal.solver.interop.revolve` turns those into C3D27 solids, as
:mod:`tyremodal.solver.interop.hex_upgrade` does the 8- and 20-node hexahedra; those and the
10-node tetrahedra are also computed natively, :mod:`tyremodal.solver.interop.native_solid`), and
plane quadrilaterals, the mesh of a ring (:mod:`tyremodal.solver.interop.plane_mesh`)."""

PLANE_TYPES = ("CPS8", "CPE8")
"""Plane (2D) element types: a ring's mesh, never a solid's."""

# Abaqus C3D27 local node -> (ξ, η, ζ)
C3D27_NODES = np.array(
    [
        (-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
        (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1),
        (0, -1, -1), (1, 0, -1), (0, 1, -1), (-1, 0, -1),
        (0, -1, 1), (1, 0, 1), (0, 1, 1), (-1, 0, 1),
        (-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0),
        (0, 0, -1), (0, 0, 1), (0, -1, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0),
        (0, 0, 0),
    ]
)  # fmt: skip
_SKFEM_CORNERS = [0, 4, 3, 1, 7, 5, 2, 6]
"""skfem's hexahedron vertices (x,y,z) = 000, 001, 010, 100, 011, 101, 110, 111 as Abaqus
corners with (x, y, z) = (ξ, η, ζ)."""


def _corners_of(local: np.ndarray) -> list[int]:
    """Abaqus corner indices spanned by an edge/face/centre node at local position ``local``."""
    return [
        c for c in range(8) if all(local[k] == 0 or local[k] == C3D27_NODES[c][k] for k in range(3))
    ]


_ENTITY = [_corners_of(C3D27_NODES[a]) for a in range(27)]


@dataclass(frozen=True, eq=False)
class InpDeck:
    """The mesh part of an input deck (labels as in the file).

    Attributes
    ----------
    nodes : NodeTable
    element_type : str
    element_labels : ndarray of int, shape (nel,)
    connectivity : ndarray of int, shape (nel, nen)
        Node labels per element, in the file's order.
    element_lines : ndarray of int
        Line of each element's definition.
    nsets, elsets : dict of str -> ndarray of int
        Node / element labels per set (names upper-case, as Abaqus treats them).
    source : str
    """

    nodes: NodeTable
    element_type: str
    element_labels: np.ndarray
    connectivity: np.ndarray
    element_lines: np.ndarray
    nsets: dict
    elsets: dict
    source: str


def _params(line: str, path, lineno: int) -> tuple[str, dict]:
    parts = [p.strip() for p in line[1:].split(",")]
    key = parts[0].upper()
    params = {}
    for p in parts[1:]:
        if not p:
            continue
        k, _, v = p.partition("=")
        params[k.strip().upper()] = v.strip()
    return key, params


def _ints(fields: list[str], path, lineno: int, what: str) -> list[int]:
    try:
        return [int(f) for f in fields]
    except ValueError:
        raise InteropError(f"{path}, line {lineno}: {what}: not an integer in {fields}") from None


def read_inp(path: str | Path) -> InpDeck:
    """Nodes, elements and sets of an Abaqus/CalculiX deck (see module docstring).

    Raises
    ------
    InteropError
        Naming the file and line (or set): an unknown element type, an element referring to a
        node that is not defined, a wrong node count, NaN coordinates, a set of unknown labels.
    """
    from .matrices import read_inp_nodes

    path = Path(path)
    if not path.is_file():
        raise InteropError(f"{path}: no such file")
    nodes = read_inp_nodes(path)
    known_nodes = set(int(k) for k in nodes.labels)
    etype = None
    elabels, conn, elines = [], [], []
    nsets: dict[str, list[int]] = {}
    elsets: dict[str, list[int]] = {}
    mode, target, generate, nen = None, None, False, 0
    pending: list[int] = []
    pending_line = 0
    for lineno, line in inp_lines(path):
        if line.startswith("*"):
            if pending:
                raise InteropError(
                    f"{path}, line {pending_line}: element {pending[0]} has {len(pending) - 1} "
                    f"nodes, {etype} needs {nen}"
                )
            key, params = _params(line, path, lineno)
            mode, target, generate = None, None, "GENERATE" in params
            if key == "ELEMENT":
                t = params.get("TYPE", "").upper()
                if t not in NODES_PER_TYPE:
                    raise InteropError(
                        f"{path}, line {lineno}: element type {t or '(none)'} is not supported "
                        f"(supported: {', '.join(NODES_PER_TYPE)})"
                    )
                if etype is not None and t != etype:
                    raise InteropError(
                        f"{path}, line {lineno}: element type {t} after {etype}: one type per mesh"
                    )
                etype, nen, mode = t, NODES_PER_TYPE[t], "element"
                target = params.get("ELSET", "").upper() or None
                if target:
                    elsets.setdefault(target, [])
            elif key == "NODE" and params.get("NSET"):
                mode, target = "node", params["NSET"].upper()
                nsets.setdefault(target, [])
            elif key in ("NSET", "ELSET"):
                name = params.get(key, "").upper()
                if not name:
                    raise InteropError(f"{path}, line {lineno}: *{key} without a {key}= name")
                mode, target = key.lower(), name
                (nsets if key == "NSET" else elsets).setdefault(name, [])
            continue
        fields = [f.strip() for f in line.split(",") if f.strip()]
        if mode == "element":
            if not pending:
                pending_line = lineno
            pending += _ints(fields, path, lineno, "element")
            if len(pending) > nen + 1:
                raise InteropError(
                    f"{path}, line {pending_line}: element {pending[0]} has {len(pending) - 1} "
                    f"nodes, {etype} needs {nen}"
                )
            if len(pending) == nen + 1:
                missing = [k for k in pending[1:] if k not in known_nodes]
                if missing:
                    raise InteropError(
                        f"{path}, line {pending_line}: element {pending[0]} refers to node "
                        f"{missing[0]}, which no *NODE defines"
                    )
                elabels.append(pending[0])
                conn.append(pending[1:])
                elines.append(pending_line)
                if target:
                    elsets[target].append(pending[0])
                pending = []
        elif mode == "node":  # *NODE, NSET=name: the labels join the set (read_inp_nodes
            nsets[target].append(int(fields[0]))  # has checked the lines)
        elif mode in ("nset", "elset"):
            book = nsets if mode == "nset" else elsets
            if generate:
                a = _ints(fields, path, lineno, f"*{mode.upper()} {target}, GENERATE")
                if len(a) not in (2, 3) or (len(a) == 3 and a[2] < 1):
                    raise InteropError(
                        f"{path}, line {lineno}: GENERATE needs first, last[, step >= 1]"
                    )
                book[target] += list(range(a[0], a[1] + 1, a[2] if len(a) == 3 else 1))
            else:
                for f in fields:
                    if f.lstrip("-").isdigit():
                        book[target].append(int(f))
                    elif f.upper() in book:
                        book[target] += book[f.upper()]
                    else:
                        raise InteropError(
                            f"{path}, line {lineno}: *{mode.upper()} {target} refers to set "
                            f"{f!r}, which is not defined before it"
                        )
    if pending:
        raise InteropError(
            f"{path}, line {pending_line}: element {pending[0]} has {len(pending) - 1} nodes, "
            f"{etype} needs {nen}"
        )
    if not elabels:
        raise InteropError(f"{path}: no elements (*ELEMENT, TYPE={'|'.join(NODES_PER_TYPE)}) found")
    lab = np.asarray(elabels)
    uniq, counts = np.unique(lab, return_counts=True)
    if (counts > 1).any():
        raise InteropError(f"{path}: element {int(uniq[counts > 1][0])} is defined twice")
    known_el = set(elabels)
    for name, labels in nsets.items():
        bad = [k for k in labels if k not in known_nodes]
        if bad:
            raise InteropError(f"{path}: *NSET {name} contains node {bad[0]}, which is not defined")
    for name, labels in elsets.items():
        bad = [k for k in labels if k not in known_el]
        if bad:
            raise InteropError(
                f"{path}: *ELSET {name} contains element {bad[0]}, which is not defined"
            )
    return InpDeck(
        nodes=nodes,
        element_type=etype,
        element_labels=lab,
        connectivity=np.asarray(conn, dtype=np.int64),
        element_lines=np.asarray(elines),
        nsets={k: np.unique(np.asarray(v, dtype=np.int64)) for k, v in nsets.items()},
        elsets={k: np.unique(np.asarray(v, dtype=np.int64)) for k, v in elsets.items()},
        source=str(path),
    )


@dataclass(frozen=True, eq=False)
class SolidModel:
    """Reference stiffness and mass of an imported solid, in the axle frame.

    Attributes
    ----------
    mesh : StructuredMesh
        scikit-fem ``MeshHex2`` and node coordinates (no structured lattice: ``grid`` is empty).
    node_labels : ndarray of int
        File label of each of our nodes.
    stiffness, mass : scipy.sparse.csr_matrix
        Linear stiffness K (N/m) and consistent mass M (kg), all DOFs.
    fixed_dofs, free_dofs : ndarray of int
        The rim set's DOFs and the rest.
    material_of_element : ndarray of int
        Index into ``materials`` (the names, in the given order) per element.
    materials : tuple of str
    tread_faces : ndarray of int, shape (nfaces, 4)
        Corner nodes of the tread's boundary faces.
    tread_nodes, tread_beta : ndarray
        The tread line (nodes at the largest radius nearest the mid-plane) by angle (rad).
    source : str
    quad, pattern : Quadrature, SparsePattern
        Quadrature data and sparse pattern of the mesh (for the nonlinear operators).
    material_set : MaterialSet
        The material of each element.
    tread_facets : ndarray of int
        scikit-fem facet index of each tread face (``tread_faces`` rows).
    connectivity : ndarray of int, shape (nel, 27)
        Our node indices per element in the file's (Abaqus C3D27) order; (nel, nen) for a
        native C3D8/C3D20/C3D10 model.
    boundary : BoundaryFaces or None
        A native model's boundary faces
        (:class:`tyremodal.solver.interop.native_solid.BoundaryFaces`); None for C3D27, whose
        faces are scikit-fem's facets.
    element : str
        The element computed: "C3D27", or the native type.
    """

    mesh: StructuredMesh
    node_labels: np.ndarray
    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    fixed_dofs: np.ndarray
    free_dofs: np.ndarray
    material_of_element: np.ndarray
    materials: tuple
    tread_faces: np.ndarray
    tread_nodes: np.ndarray
    tread_beta: np.ndarray
    source: str
    quad: Quadrature | None = None
    pattern: SparsePattern | None = None
    material_set: MaterialSet | None = None
    tread_facets: np.ndarray | None = None
    connectivity: np.ndarray | None = None
    boundary: object | None = None
    element: str = "C3D27"

    @property
    def coords(self) -> np.ndarray:
        return self.mesh.coords


def _skfem_mesh(deck: InpDeck, coords: np.ndarray):
    """MeshHex2 whose global DOF i sits at file node ``node_of_dof[i]`` (positions index)."""
    from skfem import MeshHex, MeshHex2

    pos = deck.nodes.positions()
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)  # positions
    corner_pos = np.unique(conn[:, :8])
    vid = -np.ones(coords.shape[0], dtype=np.int64)
    vid[corner_pos] = np.arange(corner_pos.size)
    t = vid[conn[:, _SKFEM_CORNERS]].T  # (8, nel), skfem vertex order
    m1 = MeshHex(
        np.ascontiguousarray(coords[corner_pos].T), np.ascontiguousarray(t), validate=False
    )
    nv = corner_pos.size
    edges = {tuple(sorted(e)): i for i, e in enumerate(m1.edges.T.tolist())}
    facets = {tuple(sorted(f)): i for i, f in enumerate(m1.facets.T.tolist())}
    nedges, nfacets = len(edges), len(facets)
    ndof = nv + nedges + nfacets + conn.shape[0]
    node_of_dof = -np.ones(ndof, dtype=np.int64)
    node_of_dof[:nv] = corner_pos
    v_of_el = vid[conn[:, :8]]  # Abaqus corner order, vertex ids
    dofs = {}
    for a in range(8, 27):
        corners = _ENTITY[a]
        if len(corners) == 8:
            dofs[a] = nv + nedges + nfacets + np.arange(conn.shape[0])
        else:
            book, base = (edges, nv) if len(corners) == 2 else (facets, nv + nedges)
            keys = np.sort(v_of_el[:, corners], axis=1)
            dofs[a] = base + np.array([book[tuple(k)] for k in keys.tolist()])
        node_of_dof[dofs[a]] = conn[:, a]
    for a, dof in dofs.items():  # every element must agree with the node its neighbours gave
        clash = node_of_dof[dof] != conn[:, a]
        if clash.any():
            e = int(np.flatnonzero(clash)[0])
            what = "edge" if len(_ENTITY[a]) == 2 else "face"
            raise InteropError(
                f"{deck.source}, line {deck.element_lines[e]}: element "
                f"{deck.element_labels[e]} does not share its {what} node "
                f"{deck.connectivity[e, a]} (local {a + 1}) with its neighbour, which uses node "
                f"{deck.nodes.labels[node_of_dof[dof[e]]]}: the mesh is not conforming"
            )
    used = np.zeros(coords.shape[0], bool)
    used[node_of_dof] = True
    m2 = MeshHex2(
        np.ascontiguousarray(coords[node_of_dof].T), np.ascontiguousarray(t), validate=False
    )
    return m2, node_of_dof, used


def _check_node_order(deck: InpDeck, skm) -> None:
    """Refuse elements whose isoparametric map folds: det J of one sign, and no smaller than
    1e-3 of its largest value, at the 27 Gauss points (a wrong node order folds the map)."""
    from skfem import Basis, ElementHex2

    pts = Basis(skm, ElementHex2(), intorder=4).X
    det = skm._mapping().detDF(pts)  # (nel, nqp), signed
    big = np.abs(det).max(axis=1)
    bad = ~((det > 1e-3 * big[:, None]).all(axis=1) | (det < -1e-3 * big[:, None]).all(axis=1))
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        raise InteropError(
            f"{deck.source}, line {deck.element_lines[e]}: element {deck.element_labels[e]}: its "
            "isoparametric map folds (det J changes sign or nearly vanishes inside it): the node "
            "order is not C3D27's, or the element is distorted"
        )


def element_materials(
    deck: InpDeck, materials: Mapping[str, Material], rim: str
) -> tuple[tuple, np.ndarray]:
    """The material sets' names (upper-case) and the index of each element's material.

    Raises
    ------
    InteropError
        No materials, a material or rim set that does not exist, an element in two or in none
        of the material sets.
    """
    src = deck.source
    if not materials:
        raise InteropError(f"{src}: materials: give at least one element set -> Material")
    names = tuple(k.upper() for k in materials)
    for name in (*names, rim.upper()):
        book = deck.nsets if name == rim.upper() else deck.elsets
        kind = "*NSET" if name == rim.upper() else "*ELSET"
        if name not in book:
            have = ", ".join(sorted(book)) or "none"
            raise InteropError(f"{src}: {kind} {name} does not exist (the file has: {have})")
    el_pos = {int(k): i for i, k in enumerate(deck.element_labels)}
    mat_of = -np.ones(deck.element_labels.size, dtype=np.int64)
    for m, name in enumerate(names):
        idx = np.array([el_pos[int(k)] for k in deck.elsets[name]], dtype=np.int64)
        twice = idx[mat_of[idx] >= 0]
        if twice.size:
            raise InteropError(
                f"{src}: element {deck.element_labels[twice[0]]} is in material sets "
                f"{names[mat_of[twice[0]]]} and {name}"
            )
        mat_of[idx] = m
    if (mat_of < 0).any():
        e = int(np.flatnonzero(mat_of < 0)[0])
        raise InteropError(
            f"{src}, line {deck.element_lines[e]}: element {deck.element_labels[e]} is in none "
            f"of the material sets {', '.join(names)}"
        )
    return names, mat_of


def solid_model(
    path_or_deck: str | Path | InpDeck,
    *,
    materials: Mapping[str, Material],
    rim: str,
    axis=None,
    centre=None,
) -> SolidModel:
    """K and M of a C3D27 solid from a deck, clamped on the node set ``rim``.

    Parameters
    ----------
    path_or_deck : path or InpDeck
    materials : mapping of element-set name -> Material
        Every element must belong to exactly one of these sets.
    rim : str
        Node set clamped in all three components.
    axis, centre : array_like, optional
        Axle direction and a point on it (default +z through the origin).

    Raises
    ------
    InteropError
        A set that does not exist, elements in no or two material sets, a wrong node order,
        a non-conforming mesh (each naming the file and the set or line).
    """
    deck = path_or_deck if isinstance(path_or_deck, InpDeck) else read_inp(path_or_deck)
    src = deck.source
    if deck.element_type in PLANE_TYPES:
        raise InteropError(
            f"{src}: {deck.element_type} elements are a plane (2D) mesh: a ring's, loaded as a "
            'preset of kind = "plane-mesh" (tyremodal.solver.interop.plane_mesh)'
        )
    if deck.element_type.startswith("C3D") and deck.element_type != "C3D27":
        hint = "" if deck.element_type == "C3D10" else (
            "complete them to C3D27 first (tyremodal.solver.interop.hex_upgrade."
            "upgrade_to_c3d27), or "
        )  # fmt: skip
        raise InteropError(
            f"{src}: {deck.element_type} elements: {hint}compute them natively "
            "(tyremodal.solver.interop.native_solid.native_solid_model)"
        )
    if deck.element_type != "C3D27":
        raise InteropError(
            f"{src}: {deck.element_type} elements are an axisymmetric section: revolve it into "
            "a solid first (tyremodal.solver.interop.revolve.revolve_section)"
        )
    if deck.nodes.dim != 3:
        raise InteropError(f"{src}: a solid mesh needs 3 coordinates per node")
    names, mat_of = element_materials(deck, materials, rim)
    rot, c = axle_frame(axis, centre, 3)
    coords_all = (deck.nodes.coords - c) @ rot.T
    skm, node_of_dof, used = _skfem_mesh(deck, coords_all)
    _check_node_order(deck, skm)
    if not used.all():
        unused = int(deck.nodes.labels[np.flatnonzero(~used)[0]])
        raise InteropError(f"{src}: node {unused} belongs to no element")
    coords = coords_all[node_of_dof]
    mesh = StructuredMesh(
        skfem_mesh=skm, coords=coords, grid=np.zeros((0, 0, 0), np.int64), beta=np.zeros(0)
    )
    quad = quadrature(mesh)
    ndof = mesh.ndof
    pattern = SparsePattern(element_dofs(quad.nodes, 3), ndof)
    mset = MaterialSet(materials=tuple(materials.values()), of_element=mat_of)
    ke = internal_force_and_tangent(quad, mset, None)[1]
    me = mass_matrices(quad, mset)
    K = pattern.assemble(ke)
    M = pattern.assemble(me)
    ours = {int(p): i for i, p in enumerate(node_of_dof)}
    label_pos = deck.nodes.positions()
    rim_nodes = np.array([ours[label_pos[int(k)]] for k in deck.nsets[rim.upper()]])
    if rim_nodes.size == 0:
        raise InteropError(f"{src}: *NSET {rim.upper()} is empty: nothing holds the tyre")
    fixed = (3 * rim_nodes[:, None] + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(ndof), fixed)
    faces, facet_ids = _tread_faces(skm, coords)
    if faces.size == 0:
        raise InteropError(f"{src}: no boundary face faces away from the axle (check axis/centre)")
    tnodes = _face_nodes(skm, faces, facet_ids)
    line, beta = tread_line(coords[tnodes])
    return SolidModel(
        mesh=mesh,
        node_labels=deck.nodes.labels[node_of_dof],
        stiffness=K,
        mass=M,
        fixed_dofs=np.sort(fixed),
        free_dofs=free,
        material_of_element=mat_of,
        materials=names,
        tread_faces=faces,
        tread_nodes=tnodes[line],
        tread_beta=beta,
        source=src,
        quad=quad,
        pattern=pattern,
        material_set=mset,
        tread_facets=facet_ids,
        connectivity=_our_connectivity(deck, node_of_dof),
    )


def _our_connectivity(deck: InpDeck, node_of_dof: np.ndarray) -> np.ndarray:
    """The deck's connectivity in our node indices (``node_of_dof``: our node -> table row)."""
    ours = np.empty(node_of_dof.size, dtype=np.int64)
    ours[node_of_dof] = np.arange(node_of_dof.size)
    pos = deck.nodes.positions()
    rows = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)
    return ours[rows]


def _tread_faces(skm, coords: np.ndarray) -> np.ndarray:
    """Corner nodes (4) of boundary faces facing away from the axle, outside the mid radius."""
    bf = skm.boundary_facets()
    corners = skm.facets[:, bf].T  # vertex ids == node ids for the first nv DOFs
    x = coords[corners]  # (nf, 4, 3)
    centre = x.mean(axis=1)
    normal = np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    el = skm.f2t[0, bf]
    inward = coords[skm.t[:, el].T].mean(axis=1) - centre
    normal *= -np.sign(np.einsum("fi,fi->f", normal, inward))[:, None]  # outward
    r = np.hypot(centre[:, 0], centre[:, 1])
    er = np.column_stack([centre[:, 0] / r, centre[:, 1] / r, np.zeros_like(r)])
    rr = np.hypot(coords[:, 0], coords[:, 1])
    mid = 0.5 * (rr.min() + rr.max())
    keep = (np.einsum("fi,fi->f", normal, er) > 0.5) & (r > mid)
    return corners[keep], bf[keep]


def _face_nodes(skm, corners: np.ndarray, facet_ids: np.ndarray) -> np.ndarray:
    """All nodes (corner, edge, face-centre) of the given facets of a MeshHex2.

    Global DOFs are vertices, then edges (``skm.edges`` order), then facets (``skm.facets``).
    """
    nv = int(skm.t.max()) + 1
    edges = {tuple(sorted(e)): i for i, e in enumerate(skm.edges.T.tolist())}
    out = [corners.ravel(), nv + skm.edges.shape[1] + facet_ids]
    for a in range(4):
        for b in range(a + 1, 4):  # face diagonals are never edges of a hexahedral mesh
            ids = [edges.get(tuple(sorted(k))) for k in corners[:, [a, b]].tolist()]
            out.append(nv + np.array([i for i in ids if i is not None], dtype=np.int64))
    return np.unique(np.concatenate(out))


def facet_patches(skm, facet_ids: np.ndarray) -> np.ndarray:
    """The 9 nodes of each given facet of a MeshHex2, 3×3 tensor-ordered (``3 a + b``).

    Corners c0..c3 (cyclic, as scikit-fem stores quadrilateral facets) sit at (a, b) = (0, 0),
    (2, 0), (2, 2), (0, 2); edge nodes between them, the facet-centre node at (1, 1): the
    layout of :class:`tyremodal.solver.fe.pressure.PressureSurface` and the road's surface weights.
    """
    facet_ids = np.asarray(facet_ids, dtype=np.int64)
    nv = int(skm.t.max()) + 1
    nedges = skm.edges.shape[1]
    edges = {tuple(sorted(e)): i for i, e in enumerate(skm.edges.T.tolist())}
    c = skm.facets[:, facet_ids].T  # (nf, 4), cyclic

    def edge(a: int, b: int) -> np.ndarray:
        return nv + np.array([edges[tuple(sorted(k))] for k in c[:, [a, b]].tolist()], np.int64)

    out = np.empty((facet_ids.size, 9), dtype=np.int64)
    out[:, 0], out[:, 6], out[:, 8], out[:, 2] = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    out[:, 3], out[:, 7], out[:, 5], out[:, 1] = edge(0, 1), edge(1, 2), edge(2, 3), edge(3, 0)
    out[:, 4] = nv + nedges + facet_ids
    return out


def boundary_facets_within(skm, nodes: np.ndarray) -> np.ndarray:
    """Boundary facets of a MeshHex2 all of whose 9 nodes are in ``nodes`` (facet indices)."""
    bf = skm.boundary_facets()
    inside = np.zeros(int(skm.t.max()) + 1 + skm.edges.shape[1] + skm.facets.shape[1], bool)
    nodes = np.asarray(nodes, dtype=np.int64)
    inside[nodes[nodes < inside.size]] = True
    return bf[inside[facet_patches(skm, bf)].all(axis=1)]


def solid_basis(model: SolidModel, *, n_modes: int, name: str = "imported-solid") -> ModalBasis:
    """Modes of an imported solid about its reference state (mass-normalised, labelled)."""
    nodes = NodeTable(labels=model.node_labels, coords=model.coords, source=model.source)
    basis = basis_from_matrices(
        model.stiffness, model.mass, nodes=nodes, n_modes=n_modes, fixed_dofs=model.fixed_dofs,
        name=name,
    )  # fmt: skip
    return basis


def write_inp_hex27(
    path: str | Path,
    *,
    mesh: StructuredMesh,
    elsets: Mapping[str, np.ndarray],
    nsets: Mapping[str, np.ndarray],
) -> Path:
    """Write a MeshHex2 mesh as an Abaqus deck of C3D27 elements (labels = index + 1).

    ``elsets`` maps names to element indices, ``nsets`` to node indices (0-based).
    """
    from skfem import MeshHex2

    sk = mesh.skfem_mesh
    if not isinstance(sk, MeshHex2):
        raise ValueError("write_inp_hex27 writes 27-node hexahedral meshes (MeshHex2)")
    x = mesh.coords
    t = sk.dofs.element_dofs.T  # (nel, 27), skfem local order
    # skfem local node positions on its reference cube [0,1]³ -> Abaqus (ξ,η,ζ) = 2X - 1
    from skfem import ElementHex2

    ref = np.rint(2 * ElementHex2().doflocs - 1).astype(int)  # (27, 3)
    lookup = {tuple(p): i for i, p in enumerate(ref.tolist())}
    order = [lookup[tuple(p)] for p in C3D27_NODES.tolist()]
    conn = t[:, order]
    with Path(path).open("w", encoding="utf-8") as fh:
        fh.write("*HEADING\nwritten by tyre-modal (C3D27)\n*NODE, NSET=NALL\n")
        for i, p in enumerate(x, 1):
            fh.write(f"{i}, {p[0]:.17e}, {p[1]:.17e}, {p[2]:.17e}\n")
        fh.write("*ELEMENT, TYPE=C3D27, ELSET=EALL\n")
        for e, row in enumerate(conn, 1):
            labels = [str(v + 1) for v in row]
            fh.write(f"{e}, " + ", ".join(labels[:15]) + ",\n" + ", ".join(labels[15:]) + "\n")
        for kind, book in (("ELSET", elsets), ("NSET", nsets)):
            for name, idx in book.items():
                fh.write(f"*{kind}, {kind}={name}\n")
                vals = [str(int(v) + 1) for v in np.asarray(idx)]
                for i in range(0, len(vals), 16):
                    fh.write(", ".join(vals[i : i + 16]) + "\n")
    return Path(path)
