"""Quadratic Lagrange shape functions on [-1, 1] and Gauss points, for lines and tensor surfaces."""

from __future__ import annotations

import numpy as np

__all__ = ["gauss", "lagrange2", "quad9_rule"]


def gauss(n: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights on [-1, 1]."""
    return np.polynomial.legendre.leggauss(n)


def lagrange2(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives of the quadratic Lagrange functions with nodes -1, 0, 1.

    Returns arrays of shape (len(xi), 3).
    """
    xi = np.asarray(xi, dtype=float)
    n = np.stack([0.5 * xi * (xi - 1), 1 - xi**2, 0.5 * xi * (xi + 1)], axis=-1)
    dn = np.stack([xi - 0.5, -2 * xi, xi + 0.5], axis=-1)
    return n, dn


def quad9_rule() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """9-node tensor-product quadrilateral at its 3×3 Gauss points.

    Returns (w, N, N_ξ, N_η): weights (9,) and shape functions / derivatives (9 points, 9 nodes),
    points ordered (g1, g2) -> 3 g1 + g2 and local nodes (a, b) -> 3a + b.
    """
    g, wg = gauss(3)
    n1, d1 = lagrange2(g)
    N = np.einsum("ga,hb->ghab", n1, n1).reshape(9, 9)
    Nx = np.einsum("ga,hb->ghab", d1, n1).reshape(9, 9)
    Ny = np.einsum("ga,hb->ghab", n1, d1).reshape(9, 9)
    return np.outer(wg, wg).ravel(), N, Nx, Ny
