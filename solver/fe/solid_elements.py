"""Isoparametric solids other than the 27-node hexahedron: 8- and 20-node hexahedra, 10-node tets.

The torus and imported C3D27 meshes compute with scikit-fem's 27-node hexahedron
(:func:`tyremodal.solver.fe.assembly.quadrature`). An imported deck of other elements keeps its
own element here, in the Abaqus/CalculiX node order and with the Gauss rule CalculiX uses for
it, so that a comparison with that code on the same nodes differs only at solver level:

* ``C3D8``: trilinear, corners at (ξ, η, ζ) ∈ {-1, 1}³, 2 × 2 × 2 Gauss points;
* ``C3D20``: serendipity, corners N = ⅛ (1 + ξξᵢ)(1 + ηηᵢ)(1 + ζζᵢ)(ξξᵢ + ηηᵢ + ζζᵢ − 2),
  mid-edge nodes (here ξᵢ = 0) N = ¼ (1 − ξ²)(1 + ηηᵢ)(1 + ζζᵢ), 3 × 3 × 3 Gauss points;
* ``C3D10``: quadratic tetrahedron on the barycentric L₁ = 1 − ξ − η − ζ, L₂ = ξ, L₃ = η,
  L₄ = ζ: corners N = L(2L − 1), edge nodes 5-10 on edges 1-2, 2-3, 3-1, 1-4, 2-4, 3-4,
  N = 4 LᵢLⱼ, and the 4-point rule (Lᵢ = 0.5854…, the others 0.1382…, w = 1/24) that
  CalculiX (``e_c3d.f``) and Abaqus use for stiffness and mass alike: exact for the stiffness
  of a straight-sided element, not for its mass (degree 4), whose total ρV it keeps. On the
  coarse, curved tetrahedra of a thin wall it is also the more accurate one: the seed-torus's
  lowest mode lies 6 % above the 27-node hexahedra's with it, 17 % with a 14-point degree-5
  rule (tests/test_interop_elements.py).

Their faces (Abaqus face numbering, nodes listed with the outward normal by the right-hand
rule for an element of positive Jacobian) are the pressure and road surfaces; a face's nodes
are its corners (cyclic) and then its mid-edge nodes, the order of :func:`surface_rule`. The
9-node faces of the 27-node hexahedron keep the tensor order of
:func:`tyremodal.solver.fe.shape1d.quad9_rule`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .assembly import Quadrature
from .shape1d import gauss, quad9_rule

__all__ = [
    "ELEMENTS",
    "SolidElement",
    "element_jacobians",
    "lumped_surface_weights",
    "solid_quadrature",
    "surface_rule",
]

_CORNERS = np.array(
    [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
     (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)], dtype=float,
)  # fmt: skip
_HEX_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4)]
_HEX_EDGES += [(0, 4), (1, 5), (2, 6), (3, 7)]
_HEX_FACES = [(0, 1, 2, 3), (4, 7, 6, 5), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0)]
_TET_EDGES = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
_TET_FACES = [(0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0)]


def _faces_with_midsides(corner_faces, edges, base: int) -> tuple:
    """Face node lists: corners, then the mid-edge node of each corner pair (cyclic)."""
    index = {frozenset(e): base + i for i, e in enumerate(edges)}
    out = []
    for f in corner_faces:
        mids = [index[frozenset((f[i], f[(i + 1) % len(f)]))] for i in range(len(f))]
        out.append((*f, *mids))
    return tuple(out)


def _hex8(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = _CORNERS
    a = 1 + p[:, None, :] * c[None]  # (npts, 8, 3)
    N = a.prod(axis=2) / 8
    dN = np.stack(
        [c[None, :, k] * np.prod(np.delete(a, k, axis=2), axis=2) / 8 for k in range(3)], axis=-1
    )
    return N, dN


def _hex20(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    npts = p.shape[0]
    N = np.empty((npts, 20))
    dN = np.empty((npts, 20, 3))
    c = _CORNERS
    a = 1 + p[:, None, :] * c[None]  # (npts, 8, 3)
    s = (p[:, None, :] * c[None]).sum(axis=2) - 2  # ξξᵢ + ηηᵢ + ζζᵢ − 2
    prod = a.prod(axis=2)
    N[:, :8] = prod * s / 8
    for k in range(3):
        dprod = c[None, :, k] * np.prod(np.delete(a, k, axis=2), axis=2)
        dN[:, :8, k] = (dprod * s + prod * c[None, :, k]) / 8
    for m, (i, j) in enumerate(_HEX_EDGES):
        loc = 0.5 * (c[i] + c[j])  # one coordinate 0
        k0 = int(np.flatnonzero(loc == 0)[0])
        others = [k for k in range(3) if k != k0]
        f = [1 + p[:, k] * loc[k] for k in others]
        q = 1 - p[:, k0] ** 2
        N[:, 8 + m] = 0.25 * q * f[0] * f[1]
        dN[:, 8 + m, k0] = -0.5 * p[:, k0] * f[0] * f[1]
        dN[:, 8 + m, others[0]] = 0.25 * q * loc[others[0]] * f[1]
        dN[:, 8 + m, others[1]] = 0.25 * q * f[0] * loc[others[1]]
    return N, dN


def _tet10(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    L = np.column_stack([1 - p.sum(axis=1), p[:, 0], p[:, 1], p[:, 2]])
    dL = np.array([[-1.0, -1.0, -1.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])  # ∂Lᵢ/∂(ξ, η, ζ)
    N = np.empty((p.shape[0], 10))
    dN = np.empty((p.shape[0], 10, 3))
    N[:, :4] = L * (2 * L - 1)
    dN[:, :4] = (4 * L - 1)[:, :, None] * dL[None]
    for m, (i, j) in enumerate(_TET_EDGES):
        N[:, 4 + m] = 4 * L[:, i] * L[:, j]
        dN[:, 4 + m] = 4 * (L[:, i, None] * dL[j] + L[:, j, None] * dL[i])
    return N, dN


def _gauss_cube(n: int) -> tuple[np.ndarray, np.ndarray]:
    g, w = gauss(n)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    return pts, np.einsum("i,j,k->ijk", w, w, w).ravel()


def _tet_rule() -> tuple[np.ndarray, np.ndarray]:
    """CalculiX's ``gauss3d5`` on the unit tetrahedron (Σw = 1/6)."""
    a = (5.0 + 3.0 * np.sqrt(5.0)) / 20.0
    b = (5.0 - np.sqrt(5.0)) / 20.0
    pts = np.array([[b, b, b], [a, b, b], [b, a, b], [b, b, a]])
    return pts, np.full(4, 1.0 / 24.0)


@dataclass(frozen=True, eq=False)
class SolidElement:
    """One isoparametric solid: shape functions, Gauss rule and faces (module docstring).

    Attributes
    ----------
    name : str
        Abaqus element type.
    nodes : int
        Nodes per element.
    corners : int
        Vertex nodes (the first ``corners`` of the element's list).
    faces : tuple of tuple of int
        Local node indices of each face: corners (outward normal by the right-hand rule), then
        mid-edge nodes.
    points, weights : ndarray
        Gauss points (npts, 3) in the reference element and their weights.
    """

    name: str
    nodes: int
    corners: int
    faces: tuple
    points: np.ndarray
    weights: np.ndarray

    def shape(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Shape functions N (npts, nodes) and ∂N/∂(ξ, η, ζ) (npts, nodes, 3) at ``pts``."""
        return {"C3D8": _hex8, "C3D20": _hex20, "C3D10": _tet10}[self.name](
            np.atleast_2d(np.asarray(pts, dtype=float))
        )

    @property
    def centre(self) -> np.ndarray:
        """The reference point of the element's centre (ξ, η, ζ)."""
        return np.full(3, 0.25) if self.name == "C3D10" else np.zeros(3)


ELEMENTS = {
    "C3D8": SolidElement(
        "C3D8", 8, 8, tuple(_HEX_FACES), *_gauss_cube(2)
    ),
    "C3D20": SolidElement(
        "C3D20", 20, 8, _faces_with_midsides(_HEX_FACES, _HEX_EDGES, 8), *_gauss_cube(3)
    ),
    "C3D10": SolidElement(
        "C3D10", 10, 4, _faces_with_midsides(_TET_FACES, _TET_EDGES, 4), *_tet_rule()
    ),
}  # fmt: skip
"""The elements computed natively here, by Abaqus type."""


def element_jacobians(
    coords: np.ndarray, conn: np.ndarray, element: SolidElement
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N, ∂N/∂ξ at the Gauss points and the Jacobians ∂x/∂ξ, shape (nel, npts, 3, 3)."""
    N, dNr = element.shape(element.points)
    x = coords[conn]  # (nel, nen, 3)
    J = np.einsum("qak,eai->eqik", dNr, x)
    return N, dNr, J


def solid_quadrature(coords: np.ndarray, conn: np.ndarray, element: SolidElement) -> Quadrature:
    """Quadrature data (:class:`~tyremodal.solver.fe.assembly.Quadrature`) of a mesh of one
    element type: ∂N/∂X = ∂N/∂ξ J⁻¹, weight = w |det J| (an element of negative Jacobian, a
    mirrored node order, integrates like its mirror image).

    Parameters
    ----------
    coords : ndarray, shape (nnodes, 3)
        Reference node coordinates (m).
    conn : ndarray of int, shape (nel, element.nodes)
        Node indices in the element's (Abaqus) order.
    element : SolidElement
    """
    conn = np.ascontiguousarray(conn, dtype=np.int64)
    N, dNr, J = element_jacobians(coords, conn, element)
    nel, nqp = conn.shape[0], N.shape[0]
    Jinv = np.linalg.inv(J)
    dN = np.einsum("qak,eqkj->eqaj", dNr, Jinv)
    det = np.linalg.det(J)
    X = np.einsum("qa,eai->eqi", N, coords[conn])
    return Quadrature(
        N=np.ascontiguousarray(np.broadcast_to(N, (nel, nqp, N.shape[1]))),
        dN=np.ascontiguousarray(dN),
        weight=np.ascontiguousarray(np.abs(det) * element.weights[None, :]),
        X=np.ascontiguousarray(X),
        nodes=conn,
    )


def _quad4_rule():
    g, wg = gauss(2)
    s, t = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    cs = np.array([-1.0, 1, 1, -1])
    ct = np.array([-1.0, -1, 1, 1])
    N = 0.25 * (1 + s[:, None] * cs) * (1 + t[:, None] * ct)
    Ns = 0.25 * cs * (1 + t[:, None] * ct)
    Nt = 0.25 * (1 + s[:, None] * cs) * ct
    return np.outer(wg, wg).ravel(), N, Ns, Nt


def _quad8_rule():
    g, wg = gauss(3)
    s, t = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    cs = np.array([-1.0, 1, 1, -1])
    ct = np.array([-1.0, -1, 1, 1])
    S, T = s[:, None], t[:, None]
    N = np.empty((9, 8))
    Ns = np.empty((9, 8))
    Nt = np.empty((9, 8))
    N[:, :4] = 0.25 * (1 + S * cs) * (1 + T * ct) * (S * cs + T * ct - 1)
    Ns[:, :4] = 0.25 * cs * (1 + T * ct) * (2 * S * cs + T * ct)
    Nt[:, :4] = 0.25 * ct * (1 + S * cs) * (S * cs + 2 * T * ct)
    # mid-edge nodes: (0, -1), (1, 0), (0, 1), (-1, 0)
    N[:, 4] = 0.5 * (1 - s**2) * (1 - t)
    Ns[:, 4], Nt[:, 4] = -s * (1 - t), -0.5 * (1 - s**2)
    N[:, 5] = 0.5 * (1 + s) * (1 - t**2)
    Ns[:, 5], Nt[:, 5] = 0.5 * (1 - t**2), -(1 + s) * t
    N[:, 6] = 0.5 * (1 - s**2) * (1 + t)
    Ns[:, 6], Nt[:, 6] = -s * (1 + t), 0.5 * (1 - s**2)
    N[:, 7] = 0.5 * (1 - s) * (1 - t**2)
    Ns[:, 7], Nt[:, 7] = -0.5 * (1 - t**2), -(1 - s) * t
    return np.outer(wg, wg).ravel(), N, Ns, Nt


def _tri6_rule():
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTri

    x, w = get_quadrature(RefTri, 4)  # degree 4: N_a (x,s × x,t) is of degree 4
    s, t = x
    L = np.column_stack([1 - s - t, s, t])
    dLs = np.array([-1.0, 1, 0])
    dLt = np.array([-1.0, 0, 1])
    N = np.empty((s.size, 6))
    Ns = np.empty((s.size, 6))
    Nt = np.empty((s.size, 6))
    N[:, :3] = L * (2 * L - 1)
    Ns[:, :3] = (4 * L - 1) * dLs
    Nt[:, :3] = (4 * L - 1) * dLt
    for m, (i, j) in enumerate([(0, 1), (1, 2), (2, 0)]):
        N[:, 3 + m] = 4 * L[:, i] * L[:, j]
        Ns[:, 3 + m] = 4 * (L[:, i] * dLs[j] + L[:, j] * dLs[i])
        Nt[:, 3 + m] = 4 * (L[:, i] * dLt[j] + L[:, j] * dLt[i])
    return np.asarray(w), N, Ns, Nt


_RULES = {9: quad9_rule, 8: _quad8_rule, 6: _tri6_rule, 4: _quad4_rule}


def surface_rule(nodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(w, N, N_s, N_t) of a face of ``nodes`` nodes at its Gauss points.

    9: the 27-node hexahedron's face (:func:`~tyremodal.solver.fe.shape1d.quad9_rule`);
    8: serendipity quadrilateral, 3 × 3 points; 4: bilinear, 2 × 2; 6: quadratic triangle,
    degree-4 rule on the unit triangle. Face nodes as in the module docstring.
    """
    if nodes not in _RULES:
        raise ValueError(f"no surface rule for faces of {nodes} nodes (4, 6, 8 or 9)")
    return _RULES[nodes]()


def lumped_surface_weights(coords: np.ndarray, faces: np.ndarray, nnodes: int) -> np.ndarray:
    """Tributary area of each node of a surface of 4-, 6- or 8-node faces (m²).

    The consistent ∫ N_a dA of a serendipity face is negative at its corners (−A/12 on a flat
    square) and zero at a quadratic triangle's: no use for road springs. Each face's area is
    therefore shared in proportion to ∫ N_a² dA (the diagonal scaling of Hinton, Rock and
    Zienkiewicz), positive at every node, and summed over faces.
    """
    w, N, Ns, Nt = surface_rule(faces.shape[1])
    x = coords[faces]
    da = np.linalg.norm(
        np.cross(np.einsum("qa,eai->eqi", Ns, x), np.einsum("qa,eai->eqi", Nt, x)), axis=-1
    )
    area = np.einsum("q,eq->e", w, da)
    diag = np.einsum("q,eq,qa->ea", w, da, N**2)
    we = area[:, None] * diag / diag.sum(axis=1, keepdims=True)
    out = np.zeros(nnodes)
    np.add.at(out, faces.ravel(), we.ravel())
    return out
