"""A ring's plane mesh from an Abaqus/CalculiX deck of 8-node plane-stress quadrilaterals (CPS8).

The ring model (:func:`tyremodal.solver.fe.model.ring_model`) needs its structured lattice: the
centre line carries the foundation and the pressure, the outer layer is the tread. So a deck is
accepted only if it *is* a ring lattice, which :func:`ring_lattice_mesh` recognises and checks:

* every node lies on one of ``2 n_r + 1`` concentric circles about the axle (the plane's
  origin shifted by ``centre``) and on one of ``2 n_c`` radial lines (both within
  ``1e-6`` of the outer radius, resp. rad);
* every element is one lattice cell: corners on lines j, j + 2 and circles k, k + 2 (j, k even),
  its midside nodes 5-8 (edges 1-2, 2-3, 3-4, 4-1, the Abaqus order) on the cell's edge midpoints;
  either orientation; the cells cover the annulus once (``n_c × n_r``, ``n_c >= 8``).

The element is the seed-ring's 9-node quadrilateral (scikit-fem ``MeshQuad2``): the CPS8's
missing centre node is placed by the CPS8's own map, x(0, 0) = -1/4 Σ corners + 1/2 Σ midsides.
On a cell with arc edges at r_1, r_2 and radial sides at β_0, β_1 this is exactly r_m (cos β_m,
sin β_m) (r_m, β_m the means): where the native ring puts it, so our own seed-ring written by
:func:`write_inp_cps8` and read back is the same mesh, node for node. The element computed is
thus the 9-node Lagrange quadrilateral with 3×3 Gauss points, not Abaqus's serendipity CPS8: the
same geometry, a richer displacement field (a CalculiX CPS8 model agrees only as the mesh is
refined). A deck with straight-sided elements or nodes off the circles is refused, not silently
moved. Plane strain (CPE8) is refused: the ring is plane stress over its width b.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from skfem import MeshQuad, MeshQuad2

from ..fe.mesh import StructuredMesh
from .inp_mesh import InpDeck
from .matrices import InteropError

__all__ = ["LATTICE_TOL", "ring_lattice_mesh", "write_inp_cps8"]

LATTICE_TOL = 1e-6
"""Tolerance of the lattice: radii relative to the outer radius (-), angles (rad)."""

MIN_ELEMENTS_AROUND = 8


def _levels(values: np.ndarray, tol: float, *, period: float | None = None):
    """Cluster values into sorted levels: (level of each value, mean value per level).

    A periodic axis merges a last level that lies within ``tol`` of the first across the period.
    """
    order = np.argsort(values)
    v = values[order]
    starts = np.concatenate([[0], np.flatnonzero(np.diff(v) > tol) + 1])
    level = np.empty(v.size, dtype=np.int64)
    level[order] = np.cumsum(np.isin(np.arange(v.size), starts)) - 1
    n = starts.size
    if period is not None and n > 1 and v[0] + period - v[-1] <= tol:
        level[level == n - 1] = 0
        n -= 1
    mean = np.empty(n)
    for i in range(n):
        vals = values[level == i]
        if period is not None:
            vals = vals[0] + np.mod(vals - vals[0] + period / 2, period) - period / 2
        mean[i] = vals.mean()
    return level, np.mod(mean, period) if period is not None else mean


def ring_lattice_mesh(deck: InpDeck, *, centre=(0.0, 0.0)) -> tuple[StructuredMesh, np.ndarray]:
    """The ring's 9-node mesh of a CPS8 deck (see the module docstring).

    Parameters
    ----------
    deck : InpDeck
        A deck of CPS8 elements with 2 coordinates per node (m).
    centre : (float, float)
        The axle's point in the file's plane (m); the model's origin.

    Returns
    -------
    mesh : StructuredMesh
        ``grid[J, K]`` (J around by increasing angle from the first corner line in [0, 2π), K
        outwards), ``beta`` the angle of each line (rad), coordinates relative to ``centre``.
    labels : ndarray of int
        File label of each of our nodes; -1 for the added centre nodes.

    Raises
    ------
    InteropError
        Naming the file (and the element or node) when the deck is not a ring lattice of
        plane-stress quadrilaterals.
    """
    src = deck.source
    if deck.element_type == "CPE8":
        raise InteropError(
            f"{src}: CPE8 elements are plane strain: the ring model is plane stress over its "
            "width b (use CPS8)"
        )
    if deck.element_type != "CPS8":
        raise InteropError(
            f"{src}: {deck.element_type} elements: a ring's plane mesh is CPS8 (8-node plane "
            "stress quadrilaterals)"
        )
    if deck.nodes.dim != 2:
        raise InteropError(f"{src}: a plane mesh needs 2 coordinates per node (x, y in m)")
    pos = deck.nodes.positions()
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)  # table rows
    used = np.zeros(deck.nodes.labels.size, bool)
    used[conn.ravel()] = True
    if not used.all():
        label = int(deck.nodes.labels[np.flatnonzero(~used)[0]])
        raise InteropError(f"{src}: node {label} belongs to no element")
    x = deck.nodes.coords - np.asarray(centre, dtype=float)
    r = np.hypot(x[:, 0], x[:, 1])
    if r.min() <= 0.0:
        raise InteropError(f"{src}: a node lies on the axle (mesh.centre_m): not a ring")
    b = np.mod(np.arctan2(x[:, 1], x[:, 0]), 2 * np.pi)
    k_of, radii = _levels(r, LATTICE_TOL * r.max())  # radii: the circles
    j_of, angles = _levels(b, LATTICE_TOL, period=2 * np.pi)
    nJ, nK = angles.size, radii.size
    ring_hint = (
        f"not a ring lattice: its {r.size} nodes lie on {nK} circles and {nJ} radial lines "
        "about mesh.centre_m"
    )
    n_c, n_r = nJ // 2, (nK - 1) // 2
    if nJ % 2 or nK % 2 == 0 or n_c < MIN_ELEMENTS_AROUND or n_r < 1:
        raise InteropError(
            f"{src}: {ring_hint} (a ring of n_c × n_r 8-node elements has 2 n_c lines, "
            f"n_c >= {MIN_ELEMENTS_AROUND}, and 2 n_r + 1 circles)"
        )
    if deck.connectivity.shape[0] != n_c * n_r or r.size != 3 * n_c * n_r + 2 * n_c:
        raise InteropError(
            f"{src}: {ring_hint}, which hold {n_c * n_r} cells and {3 * n_c * n_r + 2 * n_c} "
            f"nodes; the deck has {deck.connectivity.shape[0]} elements and {r.size} nodes"
        )
    # the first corner line (corners: nodes 1-4 of an element) is J = 0
    shift = int(j_of[conn[0, 0]]) % 2
    j_of = np.mod(j_of - shift, nJ)
    angles = np.roll(angles, -shift)
    grid = -np.ones((nJ, nK), dtype=np.int64)
    angles = np.where(angles > 2 * np.pi - LATTICE_TOL, angles - 2 * np.pi, angles)
    lat = np.stack([j_of, k_of])
    grid[j_of, k_of] = np.arange(r.size)
    if (np.bincount(j_of * nK + k_of, minlength=nJ * nK) > 1).any():
        raise InteropError(f"{src}: {ring_hint}; two nodes share a lattice point")
    cells = np.zeros((n_c, n_r), dtype=np.int64)
    for e in range(conn.shape[0]):
        cj, ck = lat[0, conn[e, :4]], lat[1, conn[e, :4]]
        j0 = int(cj.min()) if np.ptp(cj) == 2 else int(cj.max())  # the wrapping cell: (nJ-2, 0)
        k0 = int(ck.min())
        corners = {(j0, k0), ((j0 + 2) % nJ, k0), (j0, k0 + 2), ((j0 + 2) % nJ, k0 + 2)}
        ok = (
            j0 % 2 == 0
            and k0 % 2 == 0
            and set(zip(cj.tolist(), ck.tolist(), strict=True)) == corners
        )
        for a in range(4):  # midside a + 4 lies between corners a and a + 1
            p, q = conn[e, a], conn[e, (a + 1) % 4]
            dj = (lat[0, q] - lat[0, p] + nJ // 2) % nJ - nJ // 2
            want = ((lat[0, p] + dj // 2) % nJ, (lat[1, p] + lat[1, q]) // 2)
            ok = (
                ok
                and abs(dj) + abs(lat[1, q] - lat[1, p]) == 2
                and ((lat[0, conn[e, a + 4]], lat[1, conn[e, a + 4]]) == want)
            )
        if not ok:
            raise InteropError(
                f"{src}, line {deck.element_lines[e]}: element {deck.element_labels[e]} is not "
                f"one cell of the ring lattice with its midside nodes 5-8 on edges 1-2, 2-3, "
                "3-4, 4-1 (a non-ring mesh, or a wrong node order)"
            )
        cells[j0 // 2, k0 // 2] += 1
    if (cells != 1).any():
        raise InteropError(f"{src}: {ring_hint}; its elements do not cover each cell once")
    mesh, rows = _quad9_mesh(x, grid, angles)
    return mesh, np.where(rows >= 0, deck.nodes.labels[np.maximum(rows, 0)], -1)


def _quad9_mesh(x, grid, angles) -> tuple[StructuredMesh, np.ndarray]:
    """scikit-fem MeshQuad2 on the lattice (native layout: vertices, edges, cell centres) and the
    table row of each of its nodes (-1: a cell centre).

    ``grid`` holds the table row of each file node (-1 at the cell centres); ``angles`` the
    angle of each line (rad).
    """
    nJ, nK = grid.shape
    n_c, n_r = nJ // 2, (nK - 1) // 2
    jj, kk = np.meshgrid(np.arange(0, nJ, 2), np.arange(0, nK, 2), indexing="ij")
    vid = np.arange(jj.size).reshape(jj.shape)
    j = np.arange(n_c)[:, None]
    k = np.arange(n_r)[None, :]
    jp = (j + 1) % n_c
    t = np.stack([vid[j, k], vid[j, k + 1], vid[jp, k + 1], vid[jp, k]], axis=0).reshape(4, -1)
    corner_rows = grid[jj.ravel(), kk.ravel()]
    mesh1 = MeshQuad(np.ascontiguousarray(x[corner_rows].T), t, validate=False)
    vlat = np.vstack([jj.ravel(), kk.ravel()])
    parts = [vlat]
    for ent in (mesh1.facets, mesh1.t):  # quadratic nodes: edges, then cells
        lj, lk = vlat[0][ent], vlat[1][ent]
        d = np.mod(lj - lj[0] + nJ // 2, nJ) - nJ // 2
        parts.append(np.vstack([np.mod(lj[0] + np.rint(d.mean(axis=0)), nJ), lk.mean(axis=0)]))
    lat = np.rint(np.concatenate(parts, axis=1)).astype(np.int64)
    rows = grid[lat[0], lat[1]]
    coords = np.empty((lat.shape[1], 2))
    coords[rows >= 0] = x[rows[rows >= 0]]
    c = rows < 0
    # the CPS8's own map at its centre: x(0, 0) = -1/4 Σ corners + 1/2 Σ midsides; on the ring
    # lattice (arc edges, radial sides) this is r_m (cos β_m, sin β_m), the native centre node
    nv = mesh1.p.shape[1]
    centres = np.flatnonzero(c)
    el = centres - nv - mesh1.facets.shape[1]
    corners = coords[mesh1.t[:, el]].sum(axis=0)
    midsides = coords[nv + mesh1.t2f[:, el]].sum(axis=0)
    coords[centres] = -0.25 * corners + 0.5 * midsides
    mesh2 = MeshQuad2(np.ascontiguousarray(coords.T), t, validate=False)
    out = -np.ones((nJ, nK), dtype=np.int64)
    out[lat[0], lat[1]] = np.arange(lat.shape[1])
    if (out < 0).any():
        raise RuntimeError("internal error: ring lattice not covered by the quadratic mesh")
    return StructuredMesh(skfem_mesh=mesh2, coords=coords, grid=out, beta=angles), rows


def write_inp_cps8(path: str | Path, *, mesh: StructuredMesh) -> Path:
    """Write a ring's 9-node mesh as an Abaqus deck of CPS8 elements (its cell centres dropped).

    Node labels are our index + 1; element ``(j, k)`` of the lattice has corners
    ``grid[j, k], grid[j, k+2], grid[j+2, k+2], grid[j+2, k]`` (counter-clockwise) and its
    midside nodes in the Abaqus order. All elements are in ``*ELSET, ELSET=RING``.
    """
    g = mesh.grid
    nJ, nK = g.shape
    rows = []
    for j in range(0, nJ, 2):
        jp = (j + 2) % nJ
        for k in range(0, nK - 1, 2):
            rows.append(
                [g[j, k], g[j, k + 2], g[jp, k + 2], g[jp, k],
                 g[j, k + 1], g[j + 1, k + 2], g[jp, k + 1], g[j + 1, k]]
            )  # fmt: skip
    conn = np.asarray(rows, dtype=np.int64)
    kept = np.unique(conn)
    with Path(path).open("w", encoding="utf-8") as fh:
        fh.write("*HEADING\nwritten by tyre-modal (ring, CPS8)\n*NODE, NSET=NALL\n")
        for i in kept:
            p = mesh.coords[i]
            fh.write(f"{i + 1}, {p[0]:.17e}, {p[1]:.17e}\n")
        fh.write("*ELEMENT, TYPE=CPS8, ELSET=RING\n")
        for e, row in enumerate(conn, 1):
            fh.write(f"{e}, " + ", ".join(str(v + 1) for v in row) + "\n")
    return Path(path)
