"""Elastic foundation of the ring: distributed radial and tangential springs to the fixed rim.

Along the ring's centre line (reference geometry), per metre of circumference:

    K_f = ∫ Nᵀ (k_r e_r e_rᵀ + k_t e_θ e_θᵀ) N ds

The springs are linear in the inertial Cartesian DOFs with directions frozen at the reference
(small hub-relative motion). Their natural length is the inflated state: the ring alone carries the
inflation load (tension T0 = p b a, as in Böhm / Huang–Soedel ring models).
"""

from __future__ import annotations

import numpy as np

from .shape1d import gauss, lagrange2

__all__ = ["foundation_matrices"]


def foundation_matrices(
    coords: np.ndarray, line_nodes: np.ndarray, *, radial: float, tangential: float
) -> np.ndarray:
    """Element matrices of the foundation on 3-node line elements, shape (nel, 6, 6) (N/m).

    Parameters
    ----------
    coords : ndarray, shape (nnodes, 2)
        Reference coordinates (m).
    line_nodes : ndarray, shape (nel, 3)
        Nodes of each line element along the centre line, counter-clockwise.
    radial, tangential : float
        Foundation stiffness k_r, k_t per metre of circumference (N/m²).
    """
    g, wg = gauss(3)
    n, dn = lagrange2(g)
    x = coords[line_nodes]  # (nel, 3, 2)
    xq = np.einsum("ga,eai->egi", n, x)
    t = np.einsum("ga,eai->egi", dn, x)
    jac = np.linalg.norm(t, axis=-1)  # ds/dξ
    er = xq / np.linalg.norm(xq, axis=-1, keepdims=True)
    et = np.stack([-er[..., 1], er[..., 0]], axis=-1)
    kdir = radial * np.einsum("egi,egk->egik", er, er) + tangential * np.einsum(
        "egi,egk->egik", et, et
    )
    ke = np.einsum("g,eg,ga,gb,egik->eaibk", wg, jac, n, n, kdir)
    nel = ke.shape[0]
    return ke.reshape(nel, 6, 6)
