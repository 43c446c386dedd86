"""The outer boundary of an imported solid mesh: its faces, split into triangles, normals outward.

A face of the volume mesh that belongs to one element only is on the boundary. For the 27-node
hexahedra of a mesh preset (:mod:`tyremodal.solver.interop.mesh_preset`; scikit-fem ``MeshHex2``)
each boundary face carries 9 nodes (corners, edge midpoints, face centre), stored as a 3×3
patch ``p[3 a + b]`` (:func:`tyremodal.solver.interop.inp_mesh.facet_patches`). The patch is
split into its four sub-quadrilaterals and each of those into two triangles, so that a drawn
deformed shape follows every node the FE solution has (a corner-only quad would hide the
quadratic field's mid-face bulge).

Orientation: the patch's normal at its centre, n = x,a × x,b (central differences over the
patch's rows), must point out of the element that owns the face, i.e. along c_f − c_e with c_f
the face-centre node and c_e the element's interior node (``MeshHex2`` numbering: vertices,
edges, facets, then one node per element; on a coarse revolved mesh the corners' mean lies
inside the arc, the centre node does not). A patch pointing inward is transposed
(p[3 a + b] -> p[3 b + a]), which reverses its orientation. Every triangle of an outward patch
then has its right-hand normal outward, so that for the closed boundary of the solid the
divergence theorem gives its volume, V = (1/3) Σ_t (x_t · n_t) A_t (tested).

10-node tetrahedra (scikit-fem ``MeshTet2``: vertices, then one node per edge) have 6-node
triangular faces, split into their 4 sub-triangles; a face is outward when (x1 − x0) × (x2 − x0)
points away from its element's vertex centroid (straight-sided tetrahedra: the centroid is
inside), else two of its corners (and their edge nodes) are swapped.

Geometry only (numpy); the explorer draws it (:mod:`tyremodal.explorer.gui.scene`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rolling.speed import tread_radius
from .inp_mesh import facet_patches
from .matrices import InteropError
from .native_solid import outward_faces

__all__ = ["MeshSurface", "boundary_patches", "model_surface", "patch_triangles"]

# the two triangles of each of the four sub-quadrilaterals of a 3×3 patch (index 3 a + b):
# (a, b) -> (a+1, b) -> (a+1, b+1) and (a, b) -> (a+1, b+1) -> (a, b+1), normal along x,a × x,b
_SUB = np.array(
    [
        [[3 * a + b, 3 * a + b + 3, 3 * a + b + 4], [3 * a + b, 3 * a + b + 4, 3 * a + b + 1]]
        for a in (0, 1)
        for b in (0, 1)
    ],
    dtype=np.int64,
).reshape(8, 3)
_TRANSPOSE = np.array([3 * b + a for a in range(3) for b in range(3)], dtype=np.int64)


def _check_nodes(coords: np.ndarray, n: int) -> np.ndarray:
    coords = np.asarray(coords, dtype=float)
    if coords.shape != (n, 3):
        raise InteropError(f"coordinates of shape {coords.shape} do not match the mesh's {n} nodes")
    return coords


def boundary_patches(skm, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The boundary faces of a quadratic solid mesh as outward node patches.

    Parameters
    ----------
    skm : skfem.MeshHex2 or skfem.MeshTet2
        The mesh (global node i sits at ``coords[i]``): 27-node hexahedra, or 10-node
        tetrahedra (nodes: vertices, then one per edge, scikit-fem's P2 numbering).
    coords : ndarray, (nnodes, 3)
        Node coordinates (m), in the mesh's node numbering.

    Returns
    -------
    patches : ndarray of int, (nf, 9) or (nf, 6)
        Node indices per boundary face: a hexahedron's 9, ``3 a + b`` ordered, x,a × x,b
        pointing out of the solid; a tetrahedron's 6 (corners c0 c1 c2, then the edge nodes
        c0c1, c1c2, c2c0), (x1 − x0) × (x2 − x0) pointing out.
    facets : ndarray of int, (nf,)
        The scikit-fem facet index of each row (each boundary facet once).

    Raises
    ------
    InteropError
        Another kind of mesh, or coordinates that do not cover its nodes.
    """
    from skfem import MeshHex2, MeshTet2

    if isinstance(skm, MeshTet2):
        return _tet10_patches(skm, coords)
    if not isinstance(skm, MeshHex2):
        raise InteropError(
            "the boundary surface needs a 27-node hexahedral or 10-node tetrahedral mesh "
            f"(scikit-fem MeshHex2 / MeshTet2), got {type(skm).__name__}"
        )
    nv, ne, nf = int(skm.t.max()) + 1, skm.edges.shape[1], skm.facets.shape[1]
    coords = _check_nodes(coords, nv + ne + nf + skm.t.shape[1])
    facets = np.asarray(skm.boundary_facets(), dtype=np.int64)
    patches = facet_patches(skm, facets)
    x = coords[patches]  # (nf, 9, 3)
    xa = x[:, 7] - x[:, 1]  # (a = 2, b = 1) − (a = 0, b = 1)
    xb = x[:, 5] - x[:, 3]  # (a = 1, b = 2) − (a = 1, b = 0)
    normal = np.cross(xa, xb)
    owner = skm.f2t[0, facets]
    outward = x[:, 4] - coords[nv + ne + nf + owner]
    inward = np.einsum("fi,fi->f", normal, outward) < 0
    patches[inward] = patches[inward][:, _TRANSPOSE]
    return patches, facets


# the 4 triangles of a 6-node triangle (c0 c1 c2 e01 e12 e20), oriented like c0 -> c1 -> c2
_SUB6 = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]], dtype=np.int64)
_FLIP6 = np.array([0, 2, 1, 5, 4, 3], dtype=np.int64)  # c0 c2 c1 e20 e12 e01
# a native model's 8-node (c0..c3, e01 e12 e23 e30) and 4-node faces
# (:func:`tyremodal.solver.interop.native_solid.outward_faces`), oriented like c0 -> c1 -> c2
_SUB8 = np.array([[0, 4, 7], [4, 1, 5], [5, 2, 6], [6, 3, 7], [4, 5, 6], [4, 6, 7]], dtype=np.int64)
_SUB4 = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)


def _tet10_patches(skm, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`boundary_patches` of a ``MeshTet2``: the faces' 6 nodes, outward."""
    nv = int(skm.t.max()) + 1
    coords = _check_nodes(coords, nv + skm.edges.shape[1])
    facets = np.asarray(skm.boundary_facets(), dtype=np.int64)
    c = skm.facets[:, facets].T  # (nf, 3) vertices
    edge_of = {tuple(e): i for i, e in enumerate(np.sort(skm.edges, axis=0).T.tolist())}

    def edge(a: int, b: int) -> np.ndarray:
        pairs = np.sort(c[:, [a, b]], axis=1).tolist()
        return nv + np.array([edge_of[tuple(p)] for p in pairs], dtype=np.int64)

    patches = np.column_stack([c, edge(0, 1), edge(1, 2), edge(2, 0)])
    x = coords[c]
    normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    owner = skm.f2t[0, facets]
    outward = x.mean(axis=1) - coords[skm.t[:, owner].T].mean(axis=1)
    inward = np.einsum("fi,fi->f", normal, outward) < 0
    patches[inward] = patches[inward][:, _FLIP6]
    return patches, facets


def patch_triangles(patches: np.ndarray) -> np.ndarray:
    """The triangles (node indices) of face patches, oriented like the patches: 8 per 9-node
    quadrilateral, 4 per 6-node triangle (and 6 per 8-node, 2 per 4-node quadrilateral of a
    native model)."""
    patches = np.asarray(patches, dtype=np.int64)
    sub = {9: _SUB, 6: _SUB6, 8: _SUB8, 4: _SUB4}[patches.shape[1]]
    return patches[:, sub].reshape(-1, 3)


@dataclass(frozen=True, eq=False)
class MeshSurface:
    """The outer boundary of an FE model's solid mesh, what the explorer draws of it.

    Attributes
    ----------
    coords : ndarray, (nnodes, 3)
        Reference coordinates of all the model's nodes (m), axle frame (axle +z).
    patches : ndarray of int, (nf, 9) or (nf, 6)
        Outward boundary faces (:func:`boundary_patches`).
    triangles : ndarray of int, (8 nf, 3) or (4 nf, 3)
        Their triangles (node indices), normals outward.
    rim_nodes : ndarray of int
        The clamped nodes (the rim set).
    tread_patches : ndarray of int, (nt, 9) or (nt, 6)
        The tread faces the model offers the road (``FEModel.tread_surface``).
    tread_nodes : ndarray of int
        The tread line (nodes at the largest radius nearest the mid-plane, by angle).
    """

    coords: np.ndarray
    patches: np.ndarray
    triangles: np.ndarray
    rim_nodes: np.ndarray
    tread_patches: np.ndarray
    tread_nodes: np.ndarray

    @property
    def nodes(self) -> np.ndarray:
        """The nodes on the boundary (sorted, unique)."""
        return np.unique(self.patches)

    @property
    def radius(self) -> float:
        """Mean tread radius R (m) (:func:`tyremodal.solver.rolling.speed.tread_radius`)."""
        return tread_radius(self.coords, self.tread_nodes)

    @property
    def width(self) -> float:
        """Axial extent of the solid (m)."""
        return float(np.ptp(self.coords[:, 2]))

    def volume(self) -> float:
        """Volume enclosed by the triangles (m³): V = (1/3) Σ_t (x_t · n_t) A_t (divergence
        theorem; positive when the normals point outward)."""
        t = self.coords[self.triangles]
        n2a = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])  # 2 A n
        return float(np.einsum("ti,ti->", t.mean(axis=1), n2a) / 6.0)


def model_surface(model) -> MeshSurface:
    """The :class:`MeshSurface` of an FE model on a quadratic solid mesh (a mesh preset's
    :meth:`~tyremodal.solver.interop.mesh_preset.MeshPreset.build_fe_model`).

    Raises
    ------
    InteropError
        The model's mesh is neither 27-node hexahedra nor 10-node tetrahedra.
    """
    skm = model.mesh.skfem_mesh
    coords = np.asarray(model.coords, dtype=float)
    if getattr(model.mesh, "cells", None) is not None:  # native C3D8/C3D20/C3D10 elements
        patches = outward_faces(model)
    else:
        patches, _ = boundary_patches(skm, coords)
    dim = coords.shape[1]
    tread = model.tread_surface
    return MeshSurface(
        coords=coords,
        patches=patches,
        triangles=patch_triangles(patches),
        rim_nodes=np.unique(np.asarray(model.fixed_dofs, dtype=np.int64) // dim),
        tread_patches=(
            np.zeros((0, patches.shape[1]), np.int64) if tread is None else np.asarray(tread)
        ),
        tread_nodes=np.asarray(model.tread_nodes, dtype=np.int64),
    )
