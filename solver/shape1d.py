"""Quadratic Lagrange shape functions on [-1, 1] and Gauss points, for lines and tensor surfaces."""

from __future__ import annotations

import numpy as np

__all__ = ["gauss", "lagrange2"]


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
