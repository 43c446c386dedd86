"""Solid elasticity: St Venant–Kirchhoff in total Lagrangian form, plane stress (2D) or 3D.

Green–Lagrange strain ``E = (FᵀF − I)/2 = (H + Hᵀ + HᵀH)/2`` with ``H = ∇₀u``, ``F = I + H``
(evaluated in the second form, free of cancellation at small strain), second Piola–Kirchhoff stress
``S = λ tr(E) I + 2 μ E`` (plane stress: λ* = 2λμ/(λ + 2μ)), internal force and consistent tangent

    f_int = ∫ Bᵀ S dV₀,      K_T = ∫ Bᵀ D B dV₀ + ∫ ∇₀Nᵀ S ∇₀N dV₀ ⊗ I,

with ``B`` the variation of E (Voigt, engineering shear) at the current F. Adequate for the large
rotations and small strains of a loaded tyre. With u = 0 the tangent is the linear stiffness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..threads import map_chunks
from .assembly import Quadrature

__all__ = [
    "Material",
    "MaterialSet",
    "geometric_matrices",
    "internal_force_and_tangent",
    "lame_matrix",
    "mass_matrices",
]

# Voigt pairs: 3D [11, 22, 33, 23, 13, 12]; 2D [11, 22, 12]
_VOIGT = {3: [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)], 2: [(0, 0), (1, 1), (0, 1)]}


@dataclass(frozen=True)
class Material:
    """Isotropic linear material (Pa, -, kg/m³); ``thickness`` (m): out-of-plane size in 2D."""

    youngs_modulus: float
    poisson_ratio: float
    density: float
    thickness: float = 1.0


@dataclass(frozen=True, eq=False)
class MaterialSet:
    """One isotropic :class:`Material` per element (an imported mesh's element sets), 3D only.

    Every function of this module taking a ``mat`` accepts a ``MaterialSet`` and evaluates each
    material on its own elements. ``density`` is the per-element column (nel, 1) (kg/m³), so
    that ``quad.weight * mat.density`` is the element-wise mass weight.

    Attributes
    ----------
    materials : tuple of Material
    of_element : ndarray of int, shape (nel,)
        Index into ``materials`` per element.
    """

    materials: tuple
    of_element: np.ndarray
    thickness: float = 1.0

    @property
    def density(self) -> np.ndarray:
        """Per-element density column, shape (nel, 1) (kg/m³)."""
        rho = np.array([m.density for m in self.materials])
        return rho[self.of_element][:, None]

    def groups(self) -> list[tuple[Material, np.ndarray]]:
        """(material, its element indices) for each material that has elements."""
        out = []
        for m, mat in enumerate(self.materials):
            sel = np.flatnonzero(self.of_element == m)
            if sel.size:
                out.append((mat, sel))
        return out


def _sub_quadrature(quad: Quadrature, sel) -> Quadrature:
    return Quadrature(
        N=quad.N[sel],
        dN=quad.dN[sel],
        weight=quad.weight[sel],
        X=quad.X[sel],
        nodes=quad.nodes[sel],
    )


def lame_matrix(mat: Material, dim: int) -> np.ndarray:
    """The Voigt elasticity matrix D (3D, or plane stress in 2D), engineering shear strains."""
    e, nu = mat.youngs_modulus, mat.poisson_ratio
    mu = e / (2 * (1 + nu))
    if dim == 3:
        lam = e * nu / ((1 + nu) * (1 - 2 * nu))
        d = np.zeros((6, 6))
        d[:3, :3] = lam
        d[np.arange(3), np.arange(3)] += 2 * mu
        d[np.arange(3, 6), np.arange(3, 6)] = mu
        return d
    lam = e * nu / (1 - nu**2)  # plane stress λ*
    return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


CHUNK = 32
"""Elements per chunk of :func:`internal_force_and_tangent` (cache-sized work, in parallel)."""


def internal_force_and_tangent(
    quad: Quadrature, mat: Material, u_nodes: np.ndarray | None, *, tangent: bool = True
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Element internal forces and tangents of the SVK solid.

    Evaluated in chunks of :data:`CHUNK` elements over the worker threads of
    :mod:`tyremodal.solver.threads` (the chunks' temporaries stay in cache: about 3x faster than one
    pass over all elements on two cores).

    Parameters
    ----------
    quad : Quadrature
        Reference quadrature data.
    mat : Material
        Material; in 2D ``mat.thickness`` scales the integrals (plane stress).
    u_nodes : ndarray, shape (nnodes, dim), or None
        Nodal displacements (m); None means the reference state (linear stiffness).
    tangent : bool
        False: forces and stresses only (``ke`` is None), a third of the cost.

    Returns
    -------
    fe : ndarray, shape (nel, nen*dim)
        Element internal forces (N).
    ke : ndarray, shape (nel, nen*dim, nen*dim)
        Element tangent stiffness, material + geometric (N/m).
    stress : ndarray, shape (nel, nqp, nvoigt)
        Second Piola–Kirchhoff stress at the quadrature points (Pa).
    strain : ndarray, shape (nel, nqp, nvoigt)
        Green–Lagrange strain (Voigt, engineering shear).
    """
    nel = quad.dN.shape[0]
    if isinstance(mat, MaterialSet):
        outs = [
            (
                sel,
                internal_force_and_tangent(_sub_quadrature(quad, sel), m, u_nodes, tangent=tangent),
            )
            for m, sel in mat.groups()
        ]
        full = []
        for k in range(4):
            if outs[0][1][k] is None:
                full.append(None)
                continue
            a = np.empty((nel, *outs[0][1][k].shape[1:]))
            for sel, o in outs:
                a[sel] = o[k]
            full.append(a)
        return tuple(full)
    parts = [slice(a, min(a + CHUNK, nel)) for a in range(0, nel, CHUNK)]

    def run(part: slice):
        return _svk_elements(_sub_quadrature(quad, part), mat, u_nodes, tangent=tangent)

    out = map_chunks(run, parts)
    fe, ke, stress, strain = (
        None if out[0][k] is None else np.concatenate([o[k] for o in out]) for k in range(4)
    )
    return fe, ke, stress, strain


def _svk_elements(
    quad: Quadrature, mat: Material, u_nodes: np.ndarray | None, *, tangent: bool
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """:func:`internal_force_and_tangent` on one set of elements."""
    dim = quad.dim
    nel, nqp, nen, _ = quad.dN.shape
    w = quad.weight * (mat.thickness if dim == 2 else 1.0)
    D = lame_matrix(mat, dim)
    eye = np.eye(dim)
    if u_nodes is None:
        H = np.zeros((nel, nqp, dim, dim))
    else:
        ue = u_nodes[quad.nodes]  # (nel, nen, dim)
        H = np.matmul(np.swapaxes(ue, 1, 2)[:, None], quad.dN)  # H_ij = Σ_a u_ai N_a,j
    F = H + eye
    # E = (H + Hᵀ + HᵀH)/2, not (FᵀF − I)/2: the latter cancels to an absolute round-off of ε,
    # a relative error ε/|E| that stalls Newton at low strain (inflation below ~5 kPa)
    Egl = 0.5 * (H + np.swapaxes(H, 2, 3) + np.einsum("eqki,eqkj->eqij", H, H))
    pairs = _VOIGT[dim]
    strain = np.stack([Egl[:, :, p, q] * (1.0 if p == q else 2.0) for (p, q) in pairs], axis=-1)
    stress = strain @ D  # D symmetric
    S = np.empty((nel, nqp, dim, dim))
    for v, (p, q) in enumerate(pairs):
        S[:, :, p, q] = stress[:, :, v]
        S[:, :, q, p] = stress[:, :, v]
    # f_a,i = ∫ (F S)_ij N_a,j dV₀ (the first Piola stress on the shape gradients): the same
    # as ∫ Bᵀ S dV₀ without forming B, a fraction of the cost of a residual evaluation
    P = np.matmul(F, S) * w[:, :, None, None]
    fe = np.einsum("eqaj,eqij->eai", quad.dN, P, optimize=True).reshape(nel, nen * dim)
    if not tangent:
        return fe, None, stress, strain
    # material part without the strain operator B: for the isotropic D (C_pqrs = λ δpq δrs +
    # μ (δpr δqs + δps δqr)) and G_ai = F_ip N_a,p,
    #   ∫ Bᵀ D B = ∫ λ G_ai G_bk + μ G_ak G_bi + μ (F Fᵀ)_ik (∇N_a · ∇N_b) dV₀,
    # two batched products over the quadrature points (a third of the flops of ∫ Bᵀ D B, and
    # no B to build)
    lam, mu = D[0, 1], D[-1, -1]  # λ (plane stress: λ*) and μ of lame_matrix
    nl = nen * dim
    G = np.matmul(quad.dN, np.swapaxes(F, 2, 3)).reshape(nel, nqp, nl)  # G[e,q,(a,i)]
    GG = np.matmul(np.swapaxes(G * w[:, :, None], 1, 2), G)  # Σ_q w G_ai G_bk, (nel, nl, nl)
    GG = GG.reshape(nel, nen, dim, nen, dim)
    ke = lam * GG + mu * GG.transpose(0, 1, 4, 3, 2)
    # μ (F Fᵀ)_ik (∇N_a · ∇N_b) and the geometric part ∫ N_a,j S_jl N_b,l δ_ik in one batched
    # product per element: Rᵀ [R ⊙ μFFᵀ | S R] with R[(q, j), a] = √w N_a,j
    R = (quad.dN * np.sqrt(w)[:, :, None, None]).transpose(0, 1, 3, 2)  # (nel, nqp, dim, nen)
    C = mu * np.matmul(F, np.swapaxes(F, 2, 3)).reshape(nel, nqp, 1, 1, dim * dim)
    RC = (R[..., None] * C).reshape(nel, nqp * dim, nen * dim * dim)
    parts = [RC]
    geometric = u_nodes is not None and bool(np.any(stress))
    if geometric:
        parts.append(np.matmul(S, R).reshape(nel, nqp * dim, nen))
    Rt = np.swapaxes(R.reshape(nel, nqp * dim, nen), 1, 2)
    T = np.matmul(Rt, np.concatenate(parts, axis=2) if geometric else RC)
    T3 = T[:, :, : nen * dim * dim].reshape(nel, nen, nen, dim, dim)
    if geometric:
        kg = T[:, :, nen * dim * dim :]
        for i in range(dim):
            T3[:, :, :, i, i] += kg
    ke += T3.transpose(0, 1, 3, 2, 4)
    ke = ke.reshape(nel, nl, nl)
    return fe, ke, stress, strain


def mass_matrices(quad: Quadrature, mat: Material) -> np.ndarray:
    """Consistent element mass matrices ρ ∫ NᵀN dV ⊗ I, shape (nel, nen*dim, nen*dim) (kg)."""
    dim = quad.dim
    w = quad.weight * (mat.thickness if dim == 2 else 1.0) * mat.density  # MaterialSet: (nel, 1)
    me = np.einsum("eq,eqa,eqb->eab", w, quad.N, quad.N)
    nel, nen, _ = me.shape
    out = me[:, :, None, :, None] * np.eye(dim)[None, None, :, None, :]
    return out.reshape(nel, nen * dim, nen * dim)


def geometric_matrices(quad: Quadrature, mat: Material, stress: np.ndarray) -> np.ndarray:
    """Element geometric (stress) stiffness ∫ ∇N S ∇Nᵀ dV ⊗ I of a given stress field.

    ``stress`` is (nel, nqp, nvoigt) in Pa (second Piola–Kirchhoff, Voigt order of this module).
    The matrix depends on the material only through the 2D thickness (1 for a MaterialSet).
    """
    dim = quad.dim
    nel, nqp, nen, _ = quad.dN.shape
    w = quad.weight * (mat.thickness if dim == 2 else 1.0)
    S = np.zeros((nel, nqp, dim, dim))
    for v, (p, q) in enumerate(_VOIGT[dim]):
        S[:, :, p, q] = stress[:, :, v]
        S[:, :, q, p] = stress[:, :, v]
    SdN = np.einsum("eqjl,eqbl->eqbj", S, quad.dN, optimize=True)
    kg = np.einsum("eqaj,eqbj->eab", quad.dN * w[..., None, None], SdN, optimize=True)
    out = kg[:, :, None, :, None] * np.eye(dim)[None, None, :, None, :]
    return out.reshape(nel, nen * dim, nen * dim)
