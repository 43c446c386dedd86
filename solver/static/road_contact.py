"""Road contact: a flat rigid road below the tyre with a Winkler bed, compression only.

The road is the plane y = h (normal +y); each candidate tread node j carries a bed spring of
stiffness ``k_j = k · A_j`` (k the preset's bed stiffness, A_j the node's tributary length (ring,
N/m² · m) or area (torus, N/m³ · m²) from the row sums of ∫N on the tread surface). With the
penetration ``g_j = h − (Y_j + u_yj)`` the contact force is ``f_yj = k_j max(g_j, 0)``:
compression only, no adhesion, frictionless. Its stiffness at the active nodes is ``k_j`` on the
y-DOF (the road springs). These springs are *not* part of the structural modal basis; the
frequency-domain and transient models add them explicitly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..fe.model import FEModel
from ..fe.shape1d import gauss, lagrange2, quad9_rule
from ..fe.solid_elements import lumped_surface_weights

__all__ = ["ContactState", "Road", "patch_points", "road_for"]


@dataclass(frozen=True, eq=False)
class Road:
    """Candidate contact nodes and their bed springs.

    Attributes
    ----------
    nodes : ndarray of int
        Candidate tread nodes (preselected near the contact patch, thesis recommendation).
    stiffness : ndarray
        Bed spring per node k_j (N/m).
    area : ndarray
        Tributary length (ring, m, times the width for pressures) or area (torus, m²) per node.
    dim : int
    """

    nodes: np.ndarray
    stiffness: np.ndarray
    area: np.ndarray
    dim: int

    def dofs(self) -> np.ndarray:
        """The y-DOFs of the candidate nodes."""
        return self.dim * self.nodes + 1

    def penetration(self, coords: np.ndarray, u: np.ndarray, height: float) -> np.ndarray:
        """g_j = h − y_j (m); positive where the node is below the road surface."""
        u_nodes = u.reshape(-1, self.dim)
        return height - (coords[self.nodes, 1] + u_nodes[self.nodes, 1])

    def force(self, g: np.ndarray) -> np.ndarray:
        """Contact force per node, +y (N)."""
        return self.stiffness * np.maximum(g, 0.0)

    def assemble(self, g: np.ndarray, ndof: int) -> tuple[np.ndarray, sp.csr_matrix]:
        """Global contact force vector and road-spring stiffness at the active nodes."""
        active = g > 0
        f = np.zeros(ndof)
        np.add.at(f, self.dofs(), self.force(g))
        d = self.dofs()[active]
        K = sp.csr_matrix((self.stiffness[active], (d, d)), shape=(ndof, ndof))
        return f, K


def _line_weights(coords: np.ndarray, nodes_line: np.ndarray, ndof_nodes: int) -> np.ndarray:
    g, wg = gauss(3)
    n, dn = lagrange2(g)
    x = coords[nodes_line]
    jac = np.linalg.norm(np.einsum("ga,eai->egi", dn, x), axis=-1)
    we = np.einsum("g,eg,ga->ea", wg, jac, n)
    out = np.zeros(ndof_nodes)
    np.add.at(out, nodes_line.ravel(), we.ravel())
    return out


def _surface_weights(coords: np.ndarray, patches: np.ndarray, nnodes: int) -> np.ndarray:
    w, N, Nx, Ny = quad9_rule()
    x = coords[patches]
    da = np.linalg.norm(
        np.cross(np.einsum("qa,eai->eqi", Nx, x), np.einsum("qa,eai->eqi", Ny, x)), axis=-1
    )
    we = np.einsum("q,eq,qa->ea", w, da, N)
    out = np.zeros(nnodes)
    np.add.at(out, patches.ravel(), we.ravel())
    return out


def road_for(model: FEModel, *, stiffness: float | None = None) -> Road:
    """The road's candidate nodes and bed springs for a model (lower half of the tread).

    Parameters
    ----------
    stiffness : float, optional
        Bed stiffness (ring: N/m², torus: N/m³); default the preset's ``road_stiffness``.
    """
    k = model.preset.road_stiffness if stiffness is None else float(stiffness)
    if not k > 0:
        raise ValueError(f"road bed stiffness = {k!r} must be > 0")
    grid = model.mesh.grid
    nn = model.mesh.nnodes
    if model.tread_surface is not None:  # an imported mesh: its tread faces
        nine = model.tread_surface.shape[1] == 9  # else 8-, 6- or 4-node faces
        area = (_surface_weights if nine else lumped_surface_weights)(
            model.coords, model.tread_surface, nn
        )
        cand = np.unique(model.tread_surface)
    elif model.dim == 2:
        nJ = grid.shape[0]
        j = np.arange(0, nJ, 2)
        line = np.stack([grid[j, -1], grid[(j + 1) % nJ, -1], grid[(j + 2) % nJ, -1]], axis=1)
        area = _line_weights(model.coords, line, nn)
        cand = grid[:, -1]
    else:
        nJ, nI, _ = grid.shape
        j = np.arange(0, nJ, 2)
        i = np.arange(0, nI - 1, 2)
        jj = np.stack([j, (j + 1) % nJ, (j + 2) % nJ], axis=1)
        ii = np.stack([i, i + 1, i + 2], axis=1)
        patches = grid[jj[:, None, None, :], ii[None, :, :, None], -1].reshape(-1, 9)
        area = _surface_weights(model.coords, patches, nn)
        # outer surface, tread side of the section (|ψ| < 90°)
        psi_ok = np.abs(np.linspace(-1, 1, nI) * (np.pi - model.preset.rim_half_angle)) < np.pi / 2
        cand = grid[:, psi_ok, -1].ravel()
    cand = cand[model.coords[cand, 1] < 0.0]
    cand = np.unique(cand)
    return Road(nodes=cand, stiffness=k * area[cand], area=area[cand], dim=model.dim)


@dataclass(frozen=True, eq=False)
class ContactState:
    """The road contact of a static state.

    Attributes
    ----------
    deflection : float
        Road rise δ above first touch of the inflated, unloaded tyre (m).
    road_height : float
        Road plane y = h (m).
    road : Road
        Candidate nodes and springs.
    penetration : ndarray
        g_j at the candidates (m), positive in contact.
    force : ndarray
        Contact force per candidate node (N).
    total_force : float
        Σ force (N): the vertical load on the tyre.
    patch_length : float
        Contact length along the tread-centre line (m), edges interpolated.
    footprint_area : float
        Σ tributary area of the active nodes (torus, m²; ring: length × width).
    max_pressure : float
        Largest nodal contact pressure (Pa).
    """

    deflection: float
    road_height: float
    road: Road
    penetration: np.ndarray
    force: np.ndarray
    total_force: float
    patch_length: float
    footprint_area: float
    max_pressure: float

    @property
    def active(self) -> np.ndarray:
        return self.penetration > 0


def patch_length(model: FEModel, coords_u: np.ndarray, height: float) -> float:
    """Length of the contact along the tread-centre line, edges interpolated linearly (m)."""
    nodes = model.tread_nodes
    g = height - coords_u[nodes, 1]
    if not np.any(g > 0):
        return 0.0
    beta = model.tread_beta
    radius = float(np.mean(np.hypot(*model.coords[nodes, :2].T)))
    # unwrap around the contact centre (β = -π/2) so the patch is one interval
    rel = np.angle(np.exp(1j * (beta + np.pi / 2)))
    order = np.argsort(rel)
    rel, g = rel[order], g[order]
    act = np.flatnonzero(g > 0)
    lo, hi = act[0], act[-1]
    left = (
        rel[lo]
        if lo == 0
        else rel[lo - 1] + (rel[lo] - rel[lo - 1]) * (-g[lo - 1]) / (g[lo] - g[lo - 1])
    )
    right = (
        rel[hi]
        if hi == rel.size - 1
        else rel[hi] + (rel[hi + 1] - rel[hi]) * g[hi] / (g[hi] - g[hi + 1])
    )
    return float(radius * (right - left))


def patch_points(
    positions: np.ndarray,
    *,
    road_height: float | np.ndarray,
    width: float,
    dim: int,
    lines_across: int = 7,
    lift: float = 1e-4,
) -> np.ndarray:
    """Points on the contact patch of contact nodes, for drawing it: on or above the road.

    Parameters
    ----------
    positions : (k, 3) array
        Deformed positions of the nodes in contact (m; z = 0 for a 2D ring).
    road_height : float or (k,) array
        Road level y under each node (m; an array for an uneven road).
    width : float
        Axial width of the tread (m). A 2D ring's line contact is spread across it.
    dim : int
        2 (ring: the points are repeated on ``lines_across`` lines at z from −0.45 to 0.45 times
        ``width``, one block of k points per line) or 3 (torus: the points themselves).
    lines_across : int
        Lines across the width for a ring.
    lift : float
        Height above the road (m) so that the points are drawn on top of it.

    Returns
    -------
    (k, 3) or (lines_across · k, 3) array
        The points (m): y = max(y, road height) + ``lift``.
    """
    p = np.array(positions, dtype=float).reshape(-1, 3)
    p[:, 1] = np.maximum(p[:, 1], road_height) + lift
    if dim != 2:
        return p
    zs = np.linspace(-0.45, 0.45, int(lines_across)) * float(width)
    return np.concatenate([p + np.array([0.0, 0.0, z]) for z in zs])
