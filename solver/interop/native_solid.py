"""An imported solid computed on its own elements: C3D8, C3D20 hexahedra and C3D10 tetrahedra.

:func:`tyremodal.solver.interop.inp_mesh.solid_model` computes with the 27-node hexahedron (an
8- or 20-node deck completed to it by :mod:`tyremodal.solver.interop.hex_upgrade`).
:func:`native_solid_model` keeps the file's element instead
(:mod:`tyremodal.solver.fe.solid_elements`: its shape functions, the Gauss rule CalculiX uses
for it), so that our results on a C3D20 deck are a peer code's on the same element:

* our nodes are the file's, in the file's order (a node in no element is refused);
* an element whose isoparametric map folds (det J changing sign, or below 1e-3 of its largest
  value, at a Gauss point or a node: the mark of a wrong node order) is refused;
* the boundary faces are the faces of one element only (keyed by their corner nodes); the
  tread faces are those whose outward normal points away from the axle (radial component
  > 0.5) with their centre outside the mesh's mid radius, as for C3D27;
* the matrices are the reference stiffness and consistent mass of the St Venant–Kirchhoff
  solid, ``K = ∫ Bᵀ D B dV₀``, ``M = ρ ∫ Nᵀ N dV₀``
  (:func:`tyremodal.solver.fe.elasticity.internal_force_and_tangent` on this quadrature), so the
  whole pipeline (pressure, road, loaded modes) runs on them unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..fe.assembly import SparsePattern, element_dofs
from ..fe.elasticity import Material, MaterialSet, internal_force_and_tangent, mass_matrices
from ..fe.mesh import StructuredMesh
from ..fe.solid_elements import (
    ELEMENTS,
    SolidElement,
    element_jacobians,
    solid_quadrature,
    surface_rule,
)
from .calculix import C3D20_LOCAL
from .inp_mesh import InpDeck, SolidModel, element_materials, read_inp
from .matrices import InteropError, axle_frame, tread_line

__all__ = [
    "NATIVE",
    "BoundaryFaces",
    "boundary_faces",
    "native_solid_model",
    "outward_faces",
    "pressure_sign",
]

NATIVE = tuple(ELEMENTS)
"""Element types computed on their own element (C3D8, C3D20, C3D10)."""

VTK_CELL = {"C3D8": "hexahedron", "C3D20": "hexahedron20", "C3D10": "tetra10"}
"""meshio/VTK cell type per element (the Abaqus node order is VTK's for these three)."""


@dataclass(frozen=True, eq=False)
class BoundaryFaces:
    """The faces of a mesh that belong to one element only.

    Attributes
    ----------
    nodes : ndarray of int, shape (nfaces, face nodes)
        Our node indices: corners (the element's outward cycle), then mid-edge nodes.
    element : ndarray of int, shape (nfaces,)
        The element each face belongs to.
    local : ndarray of int, shape (nfaces,)
        Its face number in that element (0-based, Abaqus's face order).
    """

    nodes: np.ndarray
    element: np.ndarray
    local: np.ndarray


def boundary_faces(conn: np.ndarray, element: SolidElement) -> BoundaryFaces:
    """Faces of ``conn`` (our node indices, the element's order) that no other element shares."""
    faces = np.asarray(element.faces)  # (nfaces_per_element, face nodes)
    nf = faces.shape[0]
    all_faces = conn[:, faces].reshape(-1, faces.shape[1])  # (nel * nf, face nodes)
    keys = np.sort(all_faces[:, : _corners(faces)], axis=1)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    if (counts > 2).any():
        raise InteropError("a face is shared by more than two elements: the mesh is not a solid")
    return BoundaryFaces(
        nodes=np.ascontiguousarray(all_faces[once]),
        element=np.repeat(np.arange(conn.shape[0]), nf)[once],
        local=np.tile(np.arange(nf), conn.shape[0])[once],
    )


def _corners(faces: np.ndarray) -> int:
    """Corner nodes per face: 4 for hexahedra's (4 or 8 nodes), 3 for tetrahedra's (6)."""
    return 3 if faces.shape[1] == 6 else 4


def _reference_inward(element: SolidElement) -> np.ndarray:
    """±1 per face of the reference element: the sign of (X,s × X,t) · (into the element)."""
    ref = _REFERENCE[element.name]
    out = []
    for face in element.faces:
        x = ref[list(face)]
        _, N, Ns, Nt = surface_rule(len(face))
        n = np.cross(Ns[0] @ x, Nt[0] @ x)
        out.append(np.sign(n @ (element.centre - N[0] @ x)))
    return np.array(out)


_REFERENCE = {
    "C3D8": C3D20_LOCAL[:8].astype(float),
    "C3D20": C3D20_LOCAL.astype(float),
    "C3D10": np.array(
        [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0.5, 0, 0), (0.5, 0.5, 0), (0, 0.5, 0),
         (0, 0, 0.5), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    ),
}  # fmt: skip
"""Reference node positions (ξ, η, ζ) in the Abaqus order."""


def _orientation(coords: np.ndarray, conn: np.ndarray, element: SolidElement) -> np.ndarray:
    """sign(det J) per element (one sign inside each: :func:`_check_folds`)."""
    _, _, J = element_jacobians(coords, conn, element)
    return np.sign(np.linalg.det(J[:, 0]))


def _face_normals(coords: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x,s × x,t and the position at each face's central (largest-weight) Gauss point."""
    w, N, Ns, Nt = surface_rule(faces.shape[1])
    q = int(np.argmax(w))
    x = coords[faces]
    pos = np.einsum("a,eai->ei", N[q], x)
    n = np.cross(np.einsum("a,eai->ei", Ns[q], x), np.einsum("a,eai->ei", Nt[q], x))
    return n, pos


def pressure_sign(
    coords: np.ndarray, bf: BoundaryFaces, rows: np.ndarray, conn: np.ndarray, element
) -> np.ndarray:
    """±1 per face ``bf.nodes[rows]`` so that p (x,s × x,t) points into its element.

    From the reference element, not from positions: x,s × x,t = det J J⁻ᵀ (X,s × X,t), so a
    face's inward sign is its reference one times sign(det J) (a test with the element's
    centre fails on thin curved elements, whose faces bend by more than the wall is thick).
    """
    ref = _reference_inward(element)
    return ref[bf.local[rows]] * _orientation(coords, conn[bf.element[rows]], element)


def _tread(coords: np.ndarray, bf: BoundaryFaces, conn, element) -> np.ndarray:
    """Indices into ``bf`` of the faces facing away from the axle, outside the mid radius."""
    n, pos = _face_normals(coords, bf.nodes)
    rows = np.arange(bf.nodes.shape[0])
    n *= -pressure_sign(coords, bf, rows, conn, element)[:, None]  # outward
    n /= np.linalg.norm(n, axis=1)[:, None]
    r = np.hypot(pos[:, 0], pos[:, 1])
    er = np.column_stack([pos[:, 0] / r, pos[:, 1] / r, np.zeros_like(r)])
    rr = np.hypot(coords[:, 0], coords[:, 1])
    mid = 0.5 * (rr.min() + rr.max())
    return np.flatnonzero((np.einsum("fi,fi->f", n, er) > 0.5) & (r > mid))


def _check_folds(deck: InpDeck, coords: np.ndarray, conn: np.ndarray, element) -> None:
    """det J of one sign at the Gauss points and the nodes (a 4-point rule alone misses a
    tetrahedron with two corners swapped)."""
    pts = np.vstack([element.points, _REFERENCE[element.name]])
    _, dNr = element.shape(pts)
    det = np.linalg.det(np.einsum("qak,eai->eqik", dNr, coords[conn]))
    big = np.abs(det).max(axis=1)
    ok = (det > 1e-3 * big[:, None]).all(axis=1) | (det < -1e-3 * big[:, None]).all(axis=1)
    if not ok.all():
        e = int(np.flatnonzero(~ok)[0])
        raise InteropError(
            f"{deck.source}, line {deck.element_lines[e]}: element {deck.element_labels[e]}: "
            "its isoparametric map folds (det J changes sign or nearly vanishes inside it): the "
            f"node order is not {element.name}'s, or the element is distorted"
        )


def native_solid_model(
    path_or_deck: str | InpDeck,
    *,
    materials: Mapping[str, Material],
    rim: str,
    axis=None,
    centre=None,
) -> SolidModel:
    """K and M of a C3D8, C3D20 or C3D10 solid on its own element, clamped on ``rim``.

    Parameters and errors as :func:`tyremodal.solver.interop.inp_mesh.solid_model`. The result's
    ``mesh.skfem_mesh`` is None (scikit-fem has no isoparametric 20-node mesh); ``connectivity``
    holds the elements in the file's order, ``boundary`` the boundary faces and
    ``tread_facets`` the rows of ``boundary`` on the tread.
    """
    deck = path_or_deck if isinstance(path_or_deck, InpDeck) else read_inp(path_or_deck)
    src = deck.source
    if deck.element_type not in ELEMENTS:
        raise InteropError(
            f"{src}: {deck.element_type} elements are not computed natively "
            f"(native: {', '.join(NATIVE)})"
        )
    if deck.nodes.dim != 3:
        raise InteropError(f"{src}: a solid mesh needs 3 coordinates per node")
    element = ELEMENTS[deck.element_type]
    names, mat_of = element_materials(deck, materials, rim)
    rot, c = axle_frame(axis, centre, 3)
    coords_all = (deck.nodes.coords - c) @ rot.T
    pos = deck.nodes.positions()
    rows = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)
    used = np.zeros(coords_all.shape[0], bool)
    used[rows] = True
    if not used.all():
        unused = int(deck.nodes.labels[np.flatnonzero(~used)[0]])
        raise InteropError(f"{src}: node {unused} belongs to no element")
    coords = np.ascontiguousarray(coords_all)
    conn = rows
    _check_folds(deck, coords, conn, element)
    quad = solid_quadrature(coords, conn, element)
    mesh = StructuredMesh(
        skfem_mesh=None,
        coords=coords,
        grid=np.zeros((0, 0, 0), np.int64),
        beta=np.zeros(0),
        cells=conn,
        cell_type=VTK_CELL[element.name],
    )
    ndof = mesh.ndof
    pattern = SparsePattern(element_dofs(conn, 3), ndof)
    mset = MaterialSet(materials=tuple(materials.values()), of_element=mat_of)
    K = pattern.assemble(internal_force_and_tangent(quad, mset, None)[1])
    M = pattern.assemble(mass_matrices(quad, mset))
    rim_nodes = np.array([pos[int(k)] for k in deck.nsets[rim.upper()]], dtype=np.int64)
    if rim_nodes.size == 0:
        raise InteropError(f"{src}: *NSET {rim.upper()} is empty: nothing holds the tyre")
    fixed = np.sort((3 * rim_nodes[:, None] + np.arange(3)).ravel())
    free = np.setdiff1d(np.arange(ndof), fixed)
    try:
        bf = boundary_faces(conn, element)
    except InteropError as exc:
        raise InteropError(f"{src}: {exc}") from None
    tread = _tread(coords, bf, conn, element)
    if tread.size == 0:
        raise InteropError(f"{src}: no boundary face faces away from the axle (check axis/centre)")
    tnodes = np.unique(bf.nodes[tread])
    line, beta = tread_line(coords[tnodes])
    return SolidModel(
        mesh=mesh,
        node_labels=deck.nodes.labels.copy(),
        stiffness=K,
        mass=M,
        fixed_dofs=fixed,
        free_dofs=free,
        material_of_element=mat_of,
        materials=names,
        tread_faces=bf.nodes[tread, : _corners(np.asarray(element.faces))],
        tread_nodes=tnodes[line],
        tread_beta=beta,
        source=src,
        quad=quad,
        pattern=pattern,
        material_set=mset,
        tread_facets=tread,
        connectivity=conn,
        boundary=bf,
        element=element.name,
    )


_REVERSE = {
    4: [0, 3, 2, 1],
    6: [0, 2, 1, 5, 4, 3],
    8: [0, 3, 2, 1, 7, 6, 5, 4],
}
"""Face node permutations that reverse a face's orientation (corners backwards, with their
mid-edge nodes)."""


def outward_faces(model) -> np.ndarray:
    """The boundary faces of a native model (``model.mesh.cells``), oriented outward.

    Each row lists a face's corners and mid-edge nodes (:func:`boundary_faces`) such that
    x,s × x,t points out of the solid (:func:`pressure_sign` gives the inward sign).
    """
    by_cell = {v: k for k, v in VTK_CELL.items()}
    element = ELEMENTS[by_cell[model.mesh.cell_type]]
    conn = np.asarray(model.mesh.cells)
    bf = boundary_faces(conn, element)
    faces = bf.nodes.copy()
    inward = pressure_sign(model.coords, bf, np.arange(faces.shape[0]), conn, element) > 0
    faces[inward] = faces[inward][:, _REVERSE[faces.shape[1]]]
    return faces
