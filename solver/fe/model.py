"""The FE model of a tyre preset: mesh, quadrature, matrices, boundary conditions and node sets.

``build_model(preset)`` is the single entry point; the result is a frozen :class:`FEModel` holding
the reference mass matrix, the linear stiffness, the foundation, the pressure surface, the
constrained DOFs and the named node lines used downstream (tread-centre line for dispersion and
contact). Geometrically nonlinear states are computed from it by
:mod:`tyremodal.solver.static.equilibrium`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..presets import RingPreset, TorusPreset
from .assembly import Quadrature, SparsePattern, element_dofs, quadrature
from .elasticity import Material, internal_force_and_tangent, mass_matrices
from .foundation import foundation_matrices
from .mesh import StructuredMesh, ring_mesh, torus_mesh
from .pressure import PressureSurface
from .shape1d import lagrange2

__all__ = ["FEModel", "build_model", "ring_model"]


@dataclass(frozen=True, eq=False)
class FEModel:
    """A tyre FE model in its reference (unloaded) configuration.

    Attributes
    ----------
    preset : RingPreset | TorusPreset
        The validated preset it was built from.
    mesh : StructuredMesh
        Mesh and node lattice; ``mesh.coords`` are the reference coordinates (m).
    quad : Quadrature
        Shape functions at the quadrature points.
    material : Material
        Material (2D: thickness = ring width b).
    mass : scipy.sparse.csr_matrix
        Consistent mass matrix M (kg), full DOF set.
    stiffness : scipy.sparse.csr_matrix
        Linear (small-strain) stiffness of the solid, without foundation (N/m).
    foundation : scipy.sparse.csr_matrix
        Foundation stiffness K_f (zero matrix when the model has none) (N/m).
    pressure_surface : PressureSurface | None
        Elements carrying the inflation pressure.
    fixed_dofs, free_dofs : ndarray of int
        Clamped DOFs (torus rim) and the rest.
    tread_nodes : ndarray of int
        The tread-centre line, ordered by angle β (``tread_beta``).
    centre_nodes : ndarray of int
        The ring's centre line (ring) or the wall mid-surface line at the tread (torus), by β;
        an imported mesh: the tread line.
    extra : dict
        Caches of derived operators (filled by the solvers).
    tread_surface : ndarray of int, shape (nfaces, 9), or None
        An imported mesh's tread faces, 3×3 tensor-ordered like the pressure surface: the road's
        candidate nodes and their areas (:func:`tyremodal.solver.static.road_contact.road_for`).
        None for the structured meshes, whose lattice gives them.
    """

    preset: RingPreset | TorusPreset
    mesh: StructuredMesh
    quad: Quadrature
    material: Material
    pattern: SparsePattern
    mass: sp.csr_matrix
    stiffness: sp.csr_matrix
    foundation: sp.csr_matrix
    pressure_surface: PressureSurface | None
    fixed_dofs: np.ndarray
    free_dofs: np.ndarray
    tread_nodes: np.ndarray
    tread_beta: np.ndarray
    centre_nodes: np.ndarray
    extra: dict = field(default_factory=dict)
    tread_surface: np.ndarray | None = None

    @property
    def dim(self) -> int:
        return self.mesh.dim

    @property
    def ndof(self) -> int:
        return self.mesh.ndof

    @property
    def coords(self) -> np.ndarray:
        return self.mesh.coords

    @property
    def name(self) -> str:
        return self.preset.name

    def restrict(self, a: sp.spmatrix) -> sp.csr_matrix:
        """The free-DOF block of a full matrix."""
        f = self.free_dofs
        return sp.csr_matrix(a)[f][:, f]

    def expand(self, v: np.ndarray) -> np.ndarray:
        """Full-DOF array from a free-DOF array (zeros at constrained DOFs), along axis 0."""
        out = np.zeros((self.ndof, *v.shape[1:]), dtype=v.dtype)
        out[self.free_dofs] = v
        return out

    def rigid_body_vectors(self) -> np.ndarray:
        """Rigid-body fields of the reference mesh, shape (ndof, 3) in 2D, (ndof, 6) in 3D."""
        x = self.coords
        d = self.dim
        cols = []
        for i in range(d):
            v = np.zeros_like(x)
            v[:, i] = 1.0
            cols.append(v.ravel())
        if d == 2:
            cols.append(np.column_stack([-x[:, 1], x[:, 0]]).ravel())
        else:
            for axis in range(3):
                e = np.zeros(3)
                e[axis] = 1.0
                cols.append(np.cross(e, x).ravel())
        return np.column_stack(cols)

    def total_mass(self) -> float:
        """Σ M over one translation direction (kg)."""
        e = np.zeros(self.ndof)
        e[0 :: self.dim] = 1.0
        return float(e @ (self.mass @ e))


def ring_model(preset: RingPreset, *, mesh: StructuredMesh | None = None) -> FEModel:
    """The ring's FE model (plane stress over the width b) on ``mesh``.

    ``mesh`` defaults to the preset's structured mesh (:func:`tyremodal.solver.fe.mesh.ring_mesh`);
    an imported ring lattice (:mod:`tyremodal.solver.interop.plane_mesh`) gives its own, with the
    same ``grid[J, K]`` layout (J around by angle, K outwards), so that the centre line
    (foundation, pressure) and the tread line are the same slices.
    """
    mesh = ring_mesh(preset) if mesh is None else mesh
    quad = quadrature(mesh)
    mat = Material(preset.youngs_modulus, preset.poisson_ratio, preset.density, preset.width)
    pattern = SparsePattern(element_dofs(quad.nodes, 2), mesh.ndof)
    _, ke, _, _ = internal_force_and_tangent(quad, mat, None)
    K = pattern.assemble(ke)
    M = pattern.assemble(mass_matrices(quad, mat))
    nJ, nK = mesh.grid.shape
    k_mid = nK // 2
    j = np.arange(0, nJ, 2)
    line = np.stack(
        [mesh.grid[j, k_mid], mesh.grid[(j + 1) % nJ, k_mid], mesh.grid[(j + 2) % nJ, k_mid]],
        axis=1,
    )
    if preset.foundation_radial > 0 or preset.foundation_tangential > 0:
        fe = foundation_matrices(
            mesh.coords,
            line,
            radial=preset.foundation_radial,
            tangential=preset.foundation_tangential,
        )
        Kf = SparsePattern(element_dofs(line, 2), mesh.ndof).assemble(fe)
    else:
        Kf = sp.csr_matrix((mesh.ndof, mesh.ndof))
    surf = PressureSurface(nodes=line, sign=np.ones(line.shape[0]), width=preset.width)
    order = np.argsort(mesh.beta)
    return FEModel(
        preset=preset,
        mesh=mesh,
        quad=quad,
        material=mat,
        pattern=pattern,
        mass=M,
        stiffness=K,
        foundation=Kf,
        pressure_surface=surf,
        fixed_dofs=np.zeros(0, dtype=np.int64),
        free_dofs=np.arange(mesh.ndof),
        tread_nodes=mesh.grid[order, -1],
        tread_beta=mesh.beta[order],
        centre_nodes=mesh.grid[order, k_mid],
    )


def _torus(preset: TorusPreset) -> FEModel:
    mesh = torus_mesh(preset)
    quad = quadrature(mesh)
    mat = Material(preset.youngs_modulus, preset.poisson_ratio, preset.density)
    pattern = SparsePattern(element_dofs(quad.nodes, 3), mesh.ndof)
    _, ke, _, _ = internal_force_and_tangent(quad, mat, None)
    K = pattern.assemble(ke)
    M = pattern.assemble(mass_matrices(quad, mat))
    nJ, nI, nK = mesh.grid.shape
    clamped = np.unique(np.concatenate([mesh.grid[:, 0, :].ravel(), mesh.grid[:, -1, :].ravel()]))
    fixed = (3 * clamped[:, None] + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(mesh.ndof), fixed)
    # inner wall surface (K = 0) as 3x3 patches: first parameter along the arc (I),
    # second around (J)
    j = np.arange(0, nJ, 2)
    i = np.arange(0, nI - 1, 2)
    jj = np.stack([j, (j + 1) % nJ, (j + 2) % nJ], axis=1)  # (nj, 3)
    ii = np.stack([i, i + 1, i + 2], axis=1)  # (ni, 3)
    nodes = mesh.grid[jj[:, None, None, :], ii[None, :, :, None], 0]  # (nj, ni, 3a(I), 3b(J))
    nodes = nodes.reshape(-1, 9)
    # orientation: force must point from the cavity into the wall (away from the tube centre)
    n1, d1 = lagrange2(np.zeros(1))
    x = mesh.coords[nodes]
    xs = np.einsum("a,b,eabi->ei", d1[0], n1[0], x.reshape(-1, 3, 3, 3))
    ys = np.einsum("a,b,eabi->ei", n1[0], d1[0], x.reshape(-1, 3, 3, 3))
    centre = x[:, 4]
    r = np.hypot(centre[:, 0], centre[:, 1])
    tube_c = np.column_stack(
        [
            centre[:, 0] / r * preset.tube_centre_radius,
            centre[:, 1] / r * preset.tube_centre_radius,
            np.zeros(len(r)),
        ]
    )
    sign = np.sign(np.einsum("ei,ei->e", np.cross(xs, ys), centre - tube_c))
    surf = PressureSurface(nodes=nodes, sign=sign)
    order = np.argsort(mesh.beta)
    i_mid = nI // 2
    return FEModel(
        preset=preset,
        mesh=mesh,
        quad=quad,
        material=mat,
        pattern=pattern,
        mass=M,
        stiffness=K,
        foundation=sp.csr_matrix((mesh.ndof, mesh.ndof)),
        pressure_surface=surf,
        fixed_dofs=fixed,
        free_dofs=free,
        tread_nodes=mesh.grid[order, i_mid, -1],
        tread_beta=mesh.beta[order],
        centre_nodes=mesh.grid[order, i_mid, nK // 2],
    )


def fe_mesh(preset) -> StructuredMesh:
    """The FE mesh of a preset without assembling its model: the ring or torus lattice, an
    imported plane ring's lattice (``lattice()``), or an imported solid's mesh (which comes
    with its FE model, built here)."""
    own = getattr(preset, "lattice", None)
    if own is not None:
        return own()
    if isinstance(preset, RingPreset):
        return ring_mesh(preset)
    if isinstance(preset, TorusPreset):
        return torus_mesh(preset)
    return build_model(preset).mesh


def build_model(preset: RingPreset | TorusPreset) -> FEModel:
    """Build the FE model of a preset (reference configuration, no prestress).

    A preset of another kind (an imported mesh, :mod:`tyremodal.solver.interop.mesh_preset`) builds
    its own through its ``build_fe_model()`` method.
    """
    own = getattr(preset, "build_fe_model", None)
    if own is not None:
        return own()
    if isinstance(preset, RingPreset):
        return ring_model(preset)
    if isinstance(preset, TorusPreset):
        return _torus(preset)
    raise TypeError(f"not a preset: {type(preset).__name__}")
