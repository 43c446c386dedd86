"""Reference solutions for the rotating-model tests, written independently of
``tyremodal.solver.rolling.rotating``.

Two things live here:

* :func:`full_order_eigenvalues` — the complex eigenvalues of the *full-order* Eulerian FE equations
  (no modal reduction), as a sparse first-order pencil solved by shift-invert Arnoldi;
* :class:`BodyFixedRing` — the *Lagrangian* (body-fixed frame) full-order FE model of a spinning 2D
  ring, integrated in time with the Newmark average-acceleration rule, with a point load that is
  fixed in space and therefore travels round the ring in the body frame.

Only the FE matrices of :mod:`solver` are used (mass, stiffness, ``convective_matrices``,
``spin_operator``), never the reduced model, so that the tests compare two independent routes.

Body-fixed equations (used by :class:`BodyFixedRing`)
-----------------------------------------------------
Let R(t) be the rotation by Ωt about +z and q(X, t) the displacement of material point X in
body-fixed Cartesian components. Its inertial position is x = R (X + q), so

    ẍ = R [ q̈ + 2Ω e_z × q̇ + Ω² e_z × (e_z × (X + q)) ].

The term Ω² e_z × (e_z × X) is the steady centrifugal load; it is dropped (the Eulerian model omits
the steady centrifugal load and its prestress as well). With E the nodal ``e_z ×`` and M E = E M
(M is block-diagonal in the components), Galerkin's method gives

    M q̈ + (C + 2Ω M E) q̇ + (K + Ω² M E E) q = f_body(t),       (2D: E E = -I, so K - Ω² M),

C the (optional) Rayleigh damping γ1 M + γ2 K on the body-frame rate q̇.

A force F(t) fixed in space at the reference point of angle β_F acts, in the body frame, on the
material point at body angle α(t) = β_F - Ωt, with body components Rᵀ(t) F. It is distributed on
the nodes of the outer-surface edge by that edge's quadratic shape functions at the parametric
position ξ of α (the isoparametric edge, solved for its polar angle), not lumped on a node.
The fixed-frame displacement at the fixed point of angle β is that of the material point there,
u(β, t) = R(t) q(α = β - Ωt, t), again interpolated by the edge's shape functions.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tyremodal.solver.fe.shape1d import lagrange2
from tyremodal.solver.rolling.convection import convective_matrices, spin_operator


def full_order_eigenvalues(
    model, tangent, speed: float, *, g1: float = 0.0, g2: float = 0.0, sigma: complex, k: int
) -> np.ndarray:
    """The k eigenvalues nearest to ``sigma`` of the full-order Eulerian FE equations.

        M ü + (C + 2Ω B) u̇ + (K − Ω² W̃ + Ω C (M⁻¹B − E)) u = 0,   C = g1 M + g2 K,

    on the free DOFs. M⁻¹B (the mass-weighted ∂β of a nodal field) is dense, so it is carried by an
    auxiliary field s with M s = B u; the pencil in x = [u, v = u̇, s] is

        [ 0    I    0      ]       [ I  0  0 ]
        [ −K₀  −Ĉ   −Ω g2 K ] x = λ [ 0  M  0 ] x ,
        [ B    0    −M     ]       [ 0  0  0 ]

    with K₀ = K − Ω²W̃ + Ω g1 (B − M E) − Ω g2 K E and Ĉ = C + 2ΩB; the singular right-hand side
    only adds infinite eigenvalues, which shift-invert maps to 0.
    """
    K = model.restrict(tangent)
    M = model.restrict(model.mass)
    B, Wt = convective_matrices(model)
    B, Wt = model.restrict(B), model.restrict(Wt)
    E = model.restrict(spin_operator(model.ndof, model.dim))
    n = M.shape[0]
    eye = sp.identity(n, format="csr")
    om = float(speed)
    K0 = K - om**2 * Wt + om * g1 * (B - M @ E) - om * g2 * (K @ E)
    Ch = g1 * M + g2 * K + 2.0 * om * B
    A = sp.bmat([[None, eye, None], [-K0, -Ch, -om * g2 * K], [B, None, -M]], format="csc")
    Bm = sp.bmat([[eye, None, None], [None, M, None], [None, None, sp.csr_matrix((n, n))]])
    Bm = Bm.tocsc()
    lu = spla.splu((A - sigma * Bm).astype(complex).tocsc())
    op = spla.LinearOperator(A.shape, matvec=lambda x: lu.solve(Bm @ x), dtype=complex)
    v0 = np.ones(A.shape[0], dtype=complex)  # fixed start vector: reproducible runs
    nu = spla.eigs(op, k=k, which="LM", v0=v0, tol=1e-13, return_eigenvectors=False)
    return sigma + 1.0 / nu


class OuterEdge:
    """The outer-surface line of a ring mesh as 3-node quadratic edges, counter-clockwise."""

    def __init__(self, model):
        grid = model.mesh.grid
        nJ = grid.shape[0]
        j = np.arange(0, nJ, 2)
        self.nodes = np.stack(
            [grid[j, -1], grid[(j + 1) % nJ, -1], grid[(j + 2) % nJ, -1]], axis=1
        )  # (nel, 3)
        self.coords = model.coords
        x = model.coords[self.nodes[:, 0]]
        self.start = np.mod(np.arctan2(x[:, 1], x[:, 0]), 2 * np.pi)  # angle of each first node
        order = np.argsort(self.start)
        self.nodes, self.start = self.nodes[order], self.start[order]
        self.dim = model.dim
        self.ndof = model.ndof

    def locate(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Nodes (..., 3) and shape-function values (..., 3) of the edge points at polar angles
        ``alpha`` (rad, array): the isoparametric edge x(ξ) = Σ N_a(ξ) x_a solved for its angle."""
        a = np.mod(np.asarray(alpha, dtype=float), 2 * np.pi)
        e = (np.searchsorted(self.start, a, side="right") - 1) % self.start.size
        x = self.coords[self.nodes[e]]  # (..., 3, 2)
        th0 = np.arctan2(x[..., 0, 1], x[..., 0, 0])
        th2 = np.arctan2(x[..., 2, 1], x[..., 2, 0])
        span = np.mod(th2 - th0, 2 * np.pi)
        xi = -1.0 + 2.0 * np.mod(a - th0, 2 * np.pi) / span  # start: angle linear in ξ
        for _ in range(30):  # Newton on the polar angle of x(ξ)
            n, dn = lagrange2(xi)
            p = np.einsum("...a,...ai->...i", n, x)
            dp = np.einsum("...a,...ai->...i", dn, x)
            g = np.angle(np.exp(1j * (np.arctan2(p[..., 1], p[..., 0]) - a)))
            dg = (p[..., 0] * dp[..., 1] - p[..., 1] * dp[..., 0]) / np.einsum("...i,...i", p, p)
            step = g / dg
            xi = xi - step
            if np.max(np.abs(step)) < 1e-14:
                break
        n, _ = lagrange2(xi)
        return self.nodes[e], n


class BodyFixedRing:
    """Full-order body-fixed FE model of a free 2D ring spinning at Ω, Newmark in time.

    Parameters
    ----------
    model : FEModel
        2D ring model (its linear stiffness plus foundation is the stiffness).
    speed : float
        Ω (rad/s).
    mass_coefficient, stiffness_coefficient : float
        Rayleigh damping C = γ1 M + γ2 K (K = stiffness + foundation), acting on the body-frame
        rate q̇: in the body frame that *is* the material (co-rotational) rate, no modelling choice.
    """

    def __init__(
        self,
        model,
        speed: float,
        *,
        mass_coefficient: float = 0.0,
        stiffness_coefficient: float = 0.0,
    ):
        self.model = model
        self.speed = float(speed)
        self.M = model.mass.tocsc()
        E = spin_operator(model.ndof, model.dim)
        K = model.stiffness + model.foundation
        damping = mass_coefficient * self.M + stiffness_coefficient * K
        self.C = (2.0 * self.speed * (self.M @ E) + damping).tocsc()
        self.K = (K + self.speed**2 * (self.M @ E @ E)).tocsc()
        self.edge = OuterEdge(model)

    def _edge_dofs(self, alpha):
        """DOFs (..., 6) and weights (..., 6) of the body-frame radial unit vector e_r(α) spread by
        the edge shape functions at α: f = Σ_a N_a(ξ) e_r(α) on node a."""
        nodes, n = self.edge.locate(alpha)
        d = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)  # body components of e_r(α)
        dofs = (2 * nodes[..., :, None] + np.arange(2)).reshape(*nodes.shape[:-1], 6)
        w = (n[..., :, None] * d[..., None, :]).reshape(*nodes.shape[:-1], 6)
        return dofs, w

    def respond(
        self, *, amplitude: float, omega: float, dt: float, steps: int, beta: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """From rest, a radial point force F cos(ωt) fixed in space at β; the fixed-frame
        displacement of the ring at that same fixed point.

        Newmark average acceleration (trapezoidal rule: unconditionally stable, second order, no
        numerical damping), fixed step ``dt``.

        Returns
        -------
        time : ndarray, (steps + 1,)
        u : ndarray, (steps + 1, 2)
            Fixed-frame Cartesian displacement (x, y) at the fixed point (m).
        """
        M, C, K = self.M, self.C, self.K
        lu = spla.splu((M + 0.5 * dt * C + 0.25 * dt**2 * K).tocsc())
        n = self.model.ndof
        time = dt * np.arange(steps + 1)
        alpha = beta - self.speed * time
        dofs, w = self._edge_dofs(alpha)  # the same point carries the load and is observed
        nodes, nval = self.edge.locate(alpha)
        load = amplitude * np.cos(omega * time)
        CK = sp.hstack([C, K]).tocsr()
        q = np.zeros(n)
        v = np.zeros(n)
        f = np.zeros(n)
        np.add.at(f, dofs[0], load[0] * w[0])
        a = spla.splu(M).solve(f)
        qbody = np.zeros((steps + 1, 2))
        for k in range(1, steps + 1):
            qp = q + dt * v + (0.25 * dt**2) * a
            vp = v + (0.5 * dt) * a
            rhs = -(CK @ np.concatenate([vp, qp]))
            np.add.at(rhs, dofs[k], load[k] * w[k])
            a = lu.solve(rhs)
            q = qp + (0.25 * dt**2) * a
            v = vp + (0.5 * dt) * a
            qbody[k] = nval[k] @ q.reshape(-1, 2)[nodes[k]]
        c, s = np.cos(self.speed * time), np.sin(self.speed * time)
        u = np.column_stack([c * qbody[:, 0] - s * qbody[:, 1], s * qbody[:, 0] + c * qbody[:, 1]])
        return time, u
