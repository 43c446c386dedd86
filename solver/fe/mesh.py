"""Structured meshes of the ring (2D, 9-node quadrilaterals) and the torus (3D, 27-node hexahedra).

Nodes sit at their exact places on the curved geometry (isoparametric quadratic elements), built on
scikit-fem's ``MeshQuad2`` / ``MeshHex2`` so that its bases give shape functions and quadrature.
Every mesh also keeps a *grid*: the node index of each point of the structured lattice, so that
layers (tread line, centre line, inner surface, rim) are plain slices.

Axes (docs/design.md): axle along +z, angle β from +x counter-clockwise, contact patch at β = -π/2.
The circumferential spacing may be graded, finer about the contact patch:
``β(s) = s - a sin(s - β_c)`` with ``β_c = -π/2`` and uniform ``s``; the element length ratio
between β_c and the opposite side is (1 - a)/(1 + a).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshHex, MeshHex2, MeshQuad, MeshQuad2

from ..presets import RingPreset, TorusPreset

__all__ = ["StructuredMesh", "graded_angles", "ring_mesh", "torus_mesh"]

CONTACT_ANGLE = -np.pi / 2


def graded_angles(count: int, refinement: float, *, centre: float = CONTACT_ANGLE) -> np.ndarray:
    """``count`` angles in [β_c - π, β_c + π), graded finer about ``centre`` (rad).

    Uses β(s) = s - a sin(s - β_c) on uniform s; a = 0 gives uniform spacing. The returned array
    is sorted and lies in [0, 2π) after wrapping.
    """
    s = centre - np.pi + 2.0 * np.pi * np.arange(count) / count
    beta = s - refinement * np.sin(s - centre)
    return np.sort(np.mod(beta, 2.0 * np.pi))


@dataclass(frozen=True, eq=False)
class StructuredMesh:
    """A quadratic FE mesh with its structured node lattice.

    Attributes
    ----------
    skfem_mesh : skfem.MeshQuad2 | skfem.MeshHex2
        The scikit-fem mesh (node ``i`` is ``skfem_mesh.doflocs[:, i]``).
    coords : ndarray, shape (nnodes, dim)
        Reference node coordinates (m).
    grid : ndarray of int
        Node index per lattice point: ring ``grid[J, K]`` (J around, K through the thickness);
        torus ``grid[J, I, K]`` (J around, I along the section arc, K through the wall).
    beta : ndarray, shape (nJ,)
        Angle of each circumferential lattice line (rad).
    cells : ndarray of int, shape (nel, nen), or None
        An imported mesh of elements scikit-fem has no isoparametric mesh for (C3D8, C3D20,
        C3D10; ``skfem_mesh`` is then None): node indices per element in the Abaqus order.
    cell_type : str
        The meshio/VTK cell type of ``cells`` ("hexahedron", "hexahedron20", "tetra10").
    """

    skfem_mesh: object
    coords: np.ndarray
    grid: np.ndarray
    beta: np.ndarray
    cells: np.ndarray | None = None
    cell_type: str = ""

    @property
    def dim(self) -> int:
        return self.coords.shape[1]

    @property
    def nnodes(self) -> int:
        return self.coords.shape[0]

    @property
    def ndof(self) -> int:
        return self.nnodes * self.dim


def _periodic_mean(values: np.ndarray, period: int) -> np.ndarray:
    """Mean over axis 0 of integer lattice indices on a periodic axis (exact for small spans)."""
    ref = values[0]
    d = np.mod(values - ref + period // 2, period) - period // 2
    return np.mod(ref + d.mean(axis=0), period)


def _lattice_of_dofs(mesh1, vert_lattice: np.ndarray, periodic_axis0: int) -> np.ndarray:
    """Lattice coordinates (fine indices) of every quadratic node, in scikit-fem's dof order.

    ``vert_lattice[:, v]`` is the fine-lattice index of vertex v; quadratic nodes lie at the mean of
    the vertices of their entity (edges, then facets in 3D, then elements).
    """
    entities = [mesh1.edges, mesh1.facets, mesh1.t] if mesh1.dim() == 3 else [mesh1.facets, mesh1.t]
    parts = [vert_lattice.astype(float)]
    for ent in entities:
        lat = vert_lattice[:, ent]  # (ndim, nverts_per_entity, nentities)
        mean = np.empty((lat.shape[0], lat.shape[2]))
        mean[0] = _periodic_mean(lat[0], periodic_axis0)
        mean[1:] = lat[1:].mean(axis=1)
        parts.append(mean)
    return np.rint(np.concatenate(parts, axis=1)).astype(int)


def _build(mesh_cls1, mesh_cls2, vert_lattice, t, fine_shape, to_xyz):
    nJ = fine_shape[0]
    lat0 = vert_lattice
    pts = to_xyz(lat0)
    mesh1 = mesh_cls1(pts, t, validate=False)
    lat = _lattice_of_dofs(mesh1, lat0, nJ)
    coords = to_xyz(lat)
    mesh2 = mesh_cls2(coords, t, validate=False)
    grid = -np.ones(fine_shape, dtype=np.int64)
    grid[tuple(lat)] = np.arange(lat.shape[1])
    if (grid < 0).any():
        raise RuntimeError("internal error: structured lattice not covered by the quadratic mesh")
    return mesh2, coords.T.copy(), grid


def ring_mesh(preset: RingPreset) -> StructuredMesh:
    """Plane mesh of the ring's equivalent rectangle: 9-node quads, ``radial_elements`` thick."""
    n_c, n_r = preset.circumferential_elements, preset.radial_elements
    nJ, nK = 2 * n_c, 2 * n_r + 1
    beta = graded_angles(nJ, preset.contact_refinement)
    # grade on element boundaries only: midside nodes sit at the mean parameter of their ends
    s_beta = _midside_consistent(beta)
    radii = preset.radius - preset.thickness / 2 + preset.thickness * np.arange(nK) / (nK - 1)

    def to_xyz(lat):
        b, r = s_beta[lat[0]], radii[lat[1]]
        return np.vstack([r * np.cos(b), r * np.sin(b)])

    jj, kk = np.meshgrid(np.arange(0, nJ, 2), np.arange(0, nK, 2), indexing="ij")
    vert_lattice = np.vstack([jj.ravel(), kk.ravel()])
    vid = np.arange(vert_lattice.shape[1]).reshape(jj.shape)  # vid[j, k]
    j = np.arange(n_c)[:, None]
    k = np.arange(n_r)[None, :]
    jp = (j + 1) % n_c
    # counter-clockwise in (x, y): r first, then β (det > 0)
    t = np.stack([vid[j, k], vid[j, k + 1], vid[jp, k + 1], vid[jp, k]], axis=0).reshape(4, -1)
    mesh2, coords, grid = _build(MeshQuad, MeshQuad2, vert_lattice, t, (nJ, nK), to_xyz)
    return StructuredMesh(skfem_mesh=mesh2, coords=coords, grid=grid, beta=s_beta)


def _midside_consistent(beta: np.ndarray) -> np.ndarray:
    """Place odd (midside) lattice angles at the middle of their element (keeps elements straight
    in the parameter)."""
    out = beta.copy()
    even = beta[0::2]
    nxt = np.roll(even, -1)
    nxt[-1] += 2 * np.pi
    out[1::2] = 0.5 * (even + nxt)
    return np.mod(out, 2 * np.pi)


def torus_mesh(preset: TorusPreset) -> StructuredMesh:
    """Solid mesh of the torus wall over the free arc of the section: 27-node hexahedra.

    The section angle ψ is measured from the outermost (tread) point, positive towards +z; the free
    arc is |ψ| ≤ π - rim_half_angle, and the two faces at its ends are clamped to the rim.
    """
    n_c, n_s, n_w = preset.circumferential_elements, preset.section_elements, preset.wall_elements
    nJ, nI, nK = 2 * n_c, 2 * n_s + 1, 2 * n_w + 1
    beta = _midside_consistent(graded_angles(nJ, preset.contact_refinement))
    psi_max = np.pi - preset.rim_half_angle
    psi = np.linspace(-psi_max, psi_max, nI)
    rho = preset.tube_radius - preset.wall_thickness + preset.wall_thickness * np.linspace(0, 1, nK)
    r_c = preset.tube_centre_radius

    def to_xyz(lat):
        b, p, q = beta[lat[0]], psi[lat[1]], rho[lat[2]]
        r = r_c + q * np.cos(p)
        return np.vstack([r * np.cos(b), r * np.sin(b), q * np.sin(p)])

    jj, ii, kk = np.meshgrid(
        np.arange(0, nJ, 2), np.arange(0, nI, 2), np.arange(0, nK, 2), indexing="ij"
    )
    vert_lattice = np.vstack([jj.ravel(), ii.ravel(), kk.ravel()])
    vid = np.arange(vert_lattice.shape[1]).reshape(jj.shape)
    j = np.arange(n_c)[:, None, None]
    i = np.arange(n_s)[None, :, None]
    k = np.arange(n_w)[None, None, :]
    jp = (j + 1) % n_c
    # scikit-fem's reference hexahedron: vertices (x,y,z) = 000, 001, 010, 100, 011, 101, 110, 111.
    # Map reference x -> wall (K), y -> arc (I), z -> around (J); this orientation has det J > 0.
    corner = {
        (0, 0, 0): vid[j, i, k],
        (0, 0, 1): vid[jp, i, k],
        (0, 1, 0): vid[j, i + 1, k],
        (1, 0, 0): vid[j, i, k + 1],
        (0, 1, 1): vid[jp, i + 1, k],
        (1, 0, 1): vid[jp, i, k + 1],
        (1, 1, 0): vid[j, i + 1, k + 1],
        (1, 1, 1): vid[jp, i + 1, k + 1],
    }
    order = [(0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 0), (1, 1, 1)]
    t = np.stack([np.broadcast_to(corner[c], (n_c, n_s, n_w)) for c in order]).reshape(8, -1)
    mesh2, coords, grid = _build(MeshHex, MeshHex2, vert_lattice, t, (nJ, nI, nK), to_xyz)
    return StructuredMesh(skfem_mesh=mesh2, coords=coords, grid=grid, beta=beta)
