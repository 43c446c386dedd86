"""Inflation pressure as a follower load, with its load stiffness.

The pressure p acts normal to the *current* surface. On a surface element with parameters (ξ, η)
the nodal force is ``f_a = p ∫ N_a (x,ξ × x,η) dξ dη`` (3D) or, on a curve in the plane with the
out-of-plane width b, ``f_a = p b ∫ N_a R x,ξ dξ`` with R the quarter turn to the outward normal.
Its derivative with respect to the nodal positions is the load stiffness; the tangent used in
Newton's method and for the modes is ``K_p = -∂f/∂x``. Forgetting it turns the ring's net tension
term T0(n²-1)/a² into T0·n²/a² (wrong).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shape1d import gauss, lagrange2
from .solid_elements import surface_rule

__all__ = ["PressureSurface", "pressure_force_and_stiffness"]


@dataclass(frozen=True, eq=False)
class PressureSurface:
    """Surface elements loaded by pressure.

    Attributes
    ----------
    nodes : ndarray, shape (nel, 3) for curves or (nel, 9) for surfaces
        Node indices; surfaces are 3×3 tensor-ordered ``nodes[:, 3*a + b]`` (a along the first
        parameter, b along the second). An imported mesh of other elements has faces of 8, 6
        or 4 nodes (:func:`tyremodal.solver.fe.solid_elements.surface_rule`).
    sign : ndarray, shape (nel,)
        ±1 so that the force points from the cavity into the wall.
    width : float
        Out-of-plane width for 2D curves (m); 1 for 3D.
    """

    nodes: np.ndarray
    sign: np.ndarray
    width: float = 1.0


def _curve(x: np.ndarray, surf: PressureSurface, p: float):
    g, wg = gauss(3)
    n, dn = lagrange2(g)  # (ng, 3)
    t = np.einsum("ga,eai->egi", dn, x)  # tangent
    rot = np.array([[0.0, 1.0], [-1.0, 0.0]])  # (t_y, -t_x): outward for counter-clockwise curves
    normal = t @ rot.T
    scale = p * surf.width * surf.sign[:, None]
    f = np.einsum("g,ga,egi,e->eai", wg, n, normal, scale[:, 0])
    # ∂f_ai/∂x_bk = p b Σ_g w N_a N'_b R_ik
    dfdx = np.einsum("g,ga,gb,ik,e->eaibk", wg, n, dn, rot, scale[:, 0])
    return f, dfdx


def _cross_matrix(v: np.ndarray) -> np.ndarray:
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def _surface(x: np.ndarray, surf: PressureSurface, p: float):
    w, N, Nx, Ny = surface_rule(x.shape[1])  # 9-node faces: quad9_rule
    xs = np.einsum("qa,eai->eqi", Nx, x)
    ys = np.einsum("qa,eai->eqi", Ny, x)
    normal = np.cross(xs, ys)
    scale = p * surf.sign
    f = np.einsum("q,qa,eqi,e->eai", w, N, normal, scale)
    # ∂(x,ξ × x,η)/∂x_b = -N_b,ξ [x,η]× + N_b,η [x,ξ]×
    cx_ys = _cross_matrix(ys)
    cx_xs = _cross_matrix(xs)
    dn = -np.einsum("qb,eqik->eqbik", Nx, cx_ys) + np.einsum("qb,eqik->eqbik", Ny, cx_xs)
    dfdx = np.einsum("q,qa,eqbik,e->eaibk", w, N, dn, scale)
    return f, dfdx


def pressure_force_and_stiffness(
    coords: np.ndarray, u_nodes: np.ndarray, surf: PressureSurface, pressure: float
) -> tuple[np.ndarray, np.ndarray]:
    """Element pressure forces and load stiffness on the current geometry.

    Parameters
    ----------
    coords, u_nodes : ndarray, shape (nnodes, dim)
        Reference coordinates and displacements (m).
    surf : PressureSurface
        The loaded elements.
    pressure : float
        Pressure p (Pa).

    Returns
    -------
    fe : ndarray, shape (nel, nloc)
        Element nodal forces (N), components interleaved per node.
    ke : ndarray, shape (nel, nloc, nloc)
        Load stiffness ``-∂f/∂x`` (N/m), generally non-symmetric element by element.
    """
    x = (coords + u_nodes)[surf.nodes]
    f, dfdx = (_curve if coords.shape[1] == 2 else _surface)(x, surf, pressure)
    nel, nen, dim = f.shape
    return f.reshape(nel, nen * dim), -dfdx.reshape(nel, nen * dim, nen * dim)
