"""Stiffness and mass matrices from other FE codes, and the modal basis computed from them.

Readers
-------
* Abaqus ``*MATRIX GENERATE`` / ``*MATRIX OUTPUT`` text files (``.mtx``) in both formats:

  - ``FORMAT=MATRIX INPUT`` (Abaqus's default): one entry per line,
    ``node_i, dof_i, node_j, dof_j, value``, node labels as in the model's node table;
  - ``FORMAT=COORDINATE``: ``row, column, value`` on 1-based equation numbers. Here equation
    ``dim·p + d`` (p the 0-based position of a node in the node table, d = 1..dim) is assumed:
    the numbering Abaqus uses when every node carries the same ``dim`` displacement DOFs.

  A symmetric matrix may be stored as one triangle (it is mirrored; the diagonal is not
  doubled) or as both (they must agree to ``rtol`` of the largest entry, else the file is
  refused as asymmetric).
* Matrix Market files (``scipy.io.mmread``; ``symmetric`` storage is mirrored by scipy,
  ``general`` storage is checked for symmetry like the above).
* Node tables: the ``*NODE`` blocks of an Abaqus/CalculiX ``.inp`` deck, or a CSV of
  ``label, x, y[, z]`` (m).

Every malformed file is refused with one :class:`InteropError` naming the file, the line and
what is wrong; nothing is half-loaded.

The modal basis
---------------
:func:`basis_from_matrices` solves ``K φ = ω² M φ`` on the free DOFs by shift-invert Lanczos
(SuperLU, the project's ``splu`` path of :mod:`tyremodal.solver.eigen.eigensolvers`),
mass-normalises the shapes (ΦᵀMΦ = I) and labels them (wave number n along the tread line, dominant
direction) in the axle frame given by ``axis`` and ``centre``. Node positions and the axle also give
the spin operator ΦᵀM(e_z×)Φ exactly; the convective operators ΦᵀBΦ and ΦᵀW̃Φ need the element shape
functions, which a matrix file does not carry, so such a basis is for the standing tyre
(``rotating_model`` refuses it, naming the missing operators).
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..eigen.eigensolvers import mass_operator, shift_invert_operator
from ..eigen.modes import RIGID_BODY_HZ, ModalBasis, RotatingOperators, label_modes
from ..rolling.convection import spin_operator

__all__ = [
    "InteropError",
    "NodeTable",
    "basis_from_matrices",
    "read_abaqus_mtx",
    "read_inp_nodes",
    "read_matrix_market",
    "read_node_csv",
    "tread_line",
    "write_abaqus_mtx",
]

SYMMETRY_RTOL = 1e-10
"""Both stored triangles must agree to this fraction of the largest |entry|."""


class InteropError(ValueError):
    """A file from another code that cannot be read as it stands (the message says where)."""


@dataclass(frozen=True, eq=False)
class NodeTable:
    """Node labels and coordinates of an imported model.

    Attributes
    ----------
    labels : ndarray of int, shape (nnodes,)
        The file's node labels (any positive integers), in file order.
    coords : ndarray, shape (nnodes, dim)
        Coordinates (m).
    source : str
        The file read.
    """

    labels: np.ndarray
    coords: np.ndarray
    source: str = ""

    @property
    def dim(self) -> int:
        return self.coords.shape[1]

    def positions(self) -> dict[int, int]:
        """Label -> 0-based position."""
        return {int(k): i for i, k in enumerate(self.labels)}


def _make_table(labels: list[int], rows: list[list[float]], where: list[str], path) -> NodeTable:
    if not labels:
        raise InteropError(f"{path}: no nodes found")
    dims = {len(r) for r in rows}
    if len(dims) != 1:
        raise InteropError(f"{path}: nodes have different numbers of coordinates {sorted(dims)}")
    lab = np.asarray(labels, dtype=np.int64)
    uniq, counts = np.unique(lab, return_counts=True)
    if (counts > 1).any():
        dup = int(uniq[counts > 1][0])
        hits = [w for w, k in zip(where, labels, strict=True) if k == dup]
        raise InteropError(f"{path}: node {dup} is defined twice ({hits[0]} and {hits[1]})")
    x = np.asarray(rows, dtype=float)
    if x.shape[1] not in (2, 3):
        raise InteropError(f"{path}: nodes need 2 or 3 coordinates, got {x.shape[1]}")
    return NodeTable(labels=lab, coords=x, source=str(path))


def _numbers(fields: list[str], path, lineno: int, what: str) -> list[float]:
    try:
        vals = [float(f) for f in fields]
    except ValueError:
        raise InteropError(f"{path}, line {lineno}: {what}: not a number in {fields!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise InteropError(f"{path}, line {lineno}: {what}: NaN or inf in {fields!r}")
    return vals


def _label(text: str, path, lineno: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise InteropError(
            f"{path}, line {lineno}: node label {text!r} is not an integer"
        ) from None
    if v < 1:
        raise InteropError(f"{path}, line {lineno}: node label {v} must be a positive integer")
    return v


def inp_lines(path: Path) -> Iterator[tuple[int, str]]:
    """The lines of a CalculiX/Abaqus text file that carry something, with their numbers.

    Yields ``(lineno, line)``: 1-based line number and the stripped line, blank lines and
    ``**`` comment lines left out (keyword lines ``*...`` are kept). Undecodable bytes are
    replaced, so a stray byte is reported by the parser on its line, not by the decoder.
    """
    for lineno, raw in enumerate(
        path.read_text(encoding="utf-8", errors="replace").splitlines(), 1
    ):
        line = raw.strip()
        if line and not line.startswith("**"):
            yield lineno, line


def read_inp_nodes(path: str | Path) -> NodeTable:
    """The nodes of every ``*NODE`` block of an Abaqus/CalculiX input deck.

    Lines are ``label, x, y[, z]``; ``**`` lines are comments; keywords are case-insensitive.
    ``*NODE`` blocks with a ``SYSTEM`` other than rectangular are refused.
    """
    path = Path(path)
    labels, rows, where = [], [], []
    in_nodes = False
    for lineno, line in inp_lines(path):
        if line.startswith("*"):
            key = line.upper().replace(" ", "")
            in_nodes = key == "*NODE" or key.startswith("*NODE,")
            if in_nodes and "SYSTEM=" in key and "SYSTEM=R" not in key:
                raise InteropError(
                    f"{path}, line {lineno}: *NODE with a non-rectangular SYSTEM is not supported"
                )
            continue
        if not in_nodes:
            continue
        fields = [f for f in (s.strip() for s in line.split(",")) if f]
        if len(fields) < 3:
            raise InteropError(
                f"{path}, line {lineno}: a node needs a label and 2 or 3 coordinates"
            )
        labels.append(_label(fields[0], path, lineno))
        rows.append(_numbers(fields[1:], path, lineno, f"node {fields[0]}"))
        where.append(f"line {lineno}")
    return _make_table(labels, rows, where, path)


def read_node_csv(path: str | Path) -> NodeTable:
    """A node table from a CSV of ``label, x, y[, z]`` (m); a first line that is not numeric
    is taken as a header; ``#`` starts a comment line."""
    path = Path(path)
    labels, rows, where = [], [], []
    with path.open(newline="", encoding="utf-8", errors="replace") as fh:
        for lineno, rec in enumerate(csv.reader(fh), 1):
            fields = [f.strip() for f in rec if f.strip()]
            if not fields or fields[0].startswith("#"):
                continue
            if lineno == 1 and not re.fullmatch(r"[+-]?\d+", fields[0]):
                continue  # header
            if len(fields) not in (3, 4):
                raise InteropError(
                    f"{path}, line {lineno}: expected label, x, y[, z], got {len(fields)} fields"
                )
            labels.append(_label(fields[0], path, lineno))
            rows.append(_numbers(fields[1:], path, lineno, f"node {fields[0]}"))
            where.append(f"line {lineno}")
    return _make_table(labels, rows, where, path)


def _symmetric_from_entries(rows, cols, vals, lines, n: int, path, *, rtol: float) -> sp.csr_matrix:
    """Assemble a symmetric n×n matrix from one stored triangle or both (checked)."""
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    vals = np.asarray(vals, dtype=float)
    lines = np.zeros(rows.size, np.int64) if lines is None else np.asarray(lines, dtype=np.int64)
    if rows.size == 0:
        raise InteropError(f"{path}: no matrix entries found")
    key = rows * n + cols
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(np.diff(key[order]) == 0)
    if dup.size:
        a, b = lines[order[dup[0]]], lines[order[dup[0] + 1]]
        raise InteropError(
            f"{path}, line {b}: entry ({rows[order[dup[0]]] + 1}, {cols[order[dup[0]]] + 1}) "
            f"is stored twice (first on line {a})"
        )
    lower = rows > cols
    upper = rows < cols
    a = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    if lower.any() and upper.any():  # both triangles stored: they must agree
        diff = abs(a - a.T).tocoo()
        scale = float(np.abs(vals).max())
        if diff.nnz and diff.data.max() > rtol * scale:
            k = int(np.argmax(diff.data))
            i, j = int(diff.row[k]), int(diff.col[k])
            hit = np.flatnonzero((rows == i) & (cols == j))
            where = (
                f"line {lines[hit[0]]}"
                if hit.size and lines[hit[0]]
                else f"entry ({i + 1}, {j + 1})"
            )
            raise InteropError(
                f"{path}, {where}: the matrix is not symmetric: entries ({i + 1}, {j + 1}) and "
                f"({j + 1}, {i + 1}) differ by {diff.data[k]:.3g} (> {rtol:g} of the largest "
                f"entry {scale:.3g})"
            )
        return ((a + a.T) * 0.5).tocsr()
    diag = sp.diags(a.diagonal())
    return (a + a.T - diag).tocsr()  # one triangle: mirror, diagonal once


def read_abaqus_mtx(
    path: str | Path, *, nodes: NodeTable, rtol: float = SYMMETRY_RTOL
) -> sp.csr_matrix:
    """A symmetric matrix from an Abaqus ``*MATRIX OUTPUT`` text file (see module docstring).

    Parameters
    ----------
    path : str or Path
    nodes : NodeTable
        The model's nodes: DOF ``dim·p + (d - 1)`` is component d of the node at position p.
    rtol : float
        Symmetry tolerance when both triangles are stored.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (dim·nnodes, dim·nnodes)
    """
    path = Path(path)
    dim = nodes.dim
    n = dim * nodes.labels.size
    pos = nodes.positions()
    rows, cols, vals, lines = [], [], [], []
    fmt = None
    for lineno, line in inp_lines(path):
        if line.startswith("*"):
            continue  # keyword lines
        fields = [f.strip() for f in line.split(",") if f.strip()]
        this = {5: "matrix input", 3: "coordinate"}.get(len(fields))
        if this is None:
            raise InteropError(
                f"{path}, line {lineno}: expected 5 fields (node, dof, node, dof, value) or 3 "
                f"(row, column, value), got {len(fields)}"
            )
        if fmt is None:
            fmt = this
        elif this != fmt:
            raise InteropError(f"{path}, line {lineno}: a {this} line in a {fmt} file")
        value = _numbers(fields[-1:], path, lineno, "matrix entry")[0]
        if fmt == "matrix input":
            ij = []
            for lab_text, dof_text in ((fields[0], fields[1]), (fields[2], fields[3])):
                lab = _label(lab_text, path, lineno)
                if lab not in pos:
                    raise InteropError(
                        f"{path}, line {lineno}: node {lab} is not in the node table "
                        f"({nodes.source or 'given'})"
                    )
                try:
                    d = int(dof_text)
                except ValueError:
                    raise InteropError(
                        f"{path}, line {lineno}: DOF {dof_text!r} is not an integer"
                    ) from None
                if not 1 <= d <= dim:
                    raise InteropError(
                        f"{path}, line {lineno}: DOF {d} of node {lab} is out of range [1, {dim}] "
                        "(displacement DOFs of the node table's dimension)"
                    )
                ij.append(dim * pos[lab] + d - 1)
            i, j = ij
        else:
            try:
                i, j = int(fields[0]) - 1, int(fields[1]) - 1
            except ValueError:
                raise InteropError(f"{path}, line {lineno}: row/column must be integers") from None
            if not (0 <= i < n and 0 <= j < n):
                raise InteropError(
                    f"{path}, line {lineno}: equation ({i + 1}, {j + 1}) is out of range [1, {n}] "
                    f"({nodes.labels.size} nodes × {dim} DOFs)"
                )
        rows.append(i)
        cols.append(j)
        vals.append(value)
        lines.append(lineno)
    return _symmetric_from_entries(rows, cols, vals, lines, n, path, rtol=rtol)


def read_matrix_market(path: str | Path, *, rtol: float = SYMMETRY_RTOL) -> sp.csr_matrix:
    """A symmetric real matrix from a Matrix Market file (``scipy.io.mmread``)."""
    import scipy.io

    path = Path(path)
    try:
        a = scipy.io.mmread(str(path))
    except (ValueError, OSError, IndexError) as exc:
        raise InteropError(f"{path}: not a readable Matrix Market file ({exc})") from None
    a = sp.csr_matrix(a)
    if a.shape[0] != a.shape[1]:
        raise InteropError(f"{path}: the matrix is {a.shape[0]}×{a.shape[1]}, not square")
    if np.iscomplexobj(a.data):
        raise InteropError(f"{path}: complex entries; K and M must be real")
    if not np.all(np.isfinite(a.data)):
        raise InteropError(f"{path}: NaN or inf entries")
    coo = a.tocoo()
    return _symmetric_from_entries(coo.row, coo.col, coo.data, None, a.shape[0], path, rtol=rtol)


def write_abaqus_mtx(
    path: str | Path, a: sp.spmatrix, *, nodes: NodeTable, fmt: str = "matrix input"
) -> Path:
    """Write the lower triangle of a symmetric matrix as Abaqus writes it (17 significant
    digits, so a round trip is exact to double precision).

    Parameters
    ----------
    fmt : {"matrix input", "coordinate"}
    """
    if fmt not in ("matrix input", "coordinate"):
        raise ValueError(f"fmt {fmt!r} must be 'matrix input' or 'coordinate'")
    low = sp.tril(sp.csr_matrix(a)).tocoo()
    order = np.lexsort((low.col, low.row))
    r, c, v = low.row[order], low.col[order], low.data[order]
    dim = nodes.dim
    with Path(path).open("w", encoding="utf-8") as fh:
        fh.write("** written by tyre-modal (lower triangle)\n")
        if fmt == "coordinate":
            for i, j, x in zip(r, c, v, strict=True):
                fh.write(f"{i + 1},{j + 1}, {x:.17e}\n")
        else:
            lab = nodes.labels
            for i, j, x in zip(r, c, v, strict=True):
                fh.write(
                    f"{lab[i // dim]},{i % dim + 1}, {lab[j // dim]},{j % dim + 1}, {x:.17e}\n"
                )
    return Path(path)


def axle_frame(axis, centre, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R (rows: e_x', e_y', e_z' = axle) and the centre, in the model's dimension."""
    c = np.zeros(dim) if centre is None else np.asarray(centre, dtype=float)
    if dim == 2:
        if axis is not None:
            raise ValueError("axis: a 2D model's axle is normal to its plane; leave axis out")
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ValueError(f"centre must be 2 finite numbers (m), got {centre!r}")
        return np.eye(2), c
    z = np.array([0.0, 0.0, 1.0]) if axis is None else np.asarray(axis, dtype=float)
    if z.shape != (3,) or not np.all(np.isfinite(z)) or not np.linalg.norm(z) > 0:
        raise ValueError(f"axis must be a non-zero vector of 3 finite numbers, got {axis!r}")
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be 3 finite numbers (m), got {centre!r}")
    z = z / np.linalg.norm(z)
    # e_x' is the model's x (else y) made normal to the axle: +z gives the identity
    x = next(v - (v @ z) * z for v in np.eye(3)[:2] if np.linalg.norm(v - (v @ z) * z) > 0.5)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z]), c


def tread_line(coords: np.ndarray, *, rtol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """The outermost nodes (largest radius, nearest the mid-plane z = 0) sorted by angle β.

    ``coords`` are in the axle frame (axle along z through the origin). One node per distinct
    angle: of the nodes at the largest radius (within ``rtol``), per angle the one nearest z = 0.
    """
    r = np.hypot(coords[:, 0], coords[:, 1])
    outer = np.flatnonzero(r >= r.max() * (1 - rtol))
    beta = np.mod(np.arctan2(coords[outer, 1], coords[outer, 0]), 2 * np.pi)
    z = np.abs(coords[outer, 2]) if coords.shape[1] == 3 else np.zeros(outer.size)
    key = np.round(beta / (2 * np.pi) * 1e9).astype(np.int64)
    order = np.lexsort((z, key))
    keep = order[np.r_[True, np.diff(key[order]) != 0]]
    return outer[keep], beta[keep]


def basis_from_matrices(
    stiffness: sp.spmatrix,
    mass: sp.spmatrix,
    *,
    nodes: NodeTable,
    n_modes: int,
    fixed_dofs: np.ndarray | None = None,
    axis=None,
    centre=None,
    name: str = "imported",
    tol: float = 1e-10,
) -> ModalBasis:
    """The modal basis of imported K and M: ``K φ = ω² M φ`` on the free DOFs.

    Parameters
    ----------
    stiffness, mass : sparse matrices, shape (ndof, ndof)
        Symmetric K (N/m) and M (kg) on DOF ``dim·p + d`` of the node table.
    nodes : NodeTable
        Node positions (m).
    n_modes : int
        Number of modes (rigid-body modes included), 1 ≤ n_modes < free DOFs - 1.
    fixed_dofs : ndarray of int, optional
        Clamped DOFs (e.g. the rim), removed before the solve.
    axis, centre : array_like, optional
        The axle direction and a point on it (3D; default +z through the origin; a 2D model
        turns about the normal of its plane through ``centre``). Coordinates and shapes of the
        basis are expressed in the axle frame (axle along +z through the origin).
    name : str
        The basis's model name.
    tol : float
        ARPACK relative tolerance.

    Returns
    -------
    ModalBasis
        Mass-normalised shapes (ΦᵀMΦ = I), labels, the spin operator ΦᵀM(e_z×)Φ; no convective
        operators (see module docstring).
    """
    coords0 = nodes.coords
    nnodes, dim = coords0.shape
    ndof = nnodes * dim
    K = sp.csr_matrix(stiffness, dtype=float)
    M = sp.csr_matrix(mass, dtype=float)
    for label, a in (("stiffness", K), ("mass", M)):
        if a.shape != (ndof, ndof):
            raise ValueError(
                f"{label} is {a.shape[0]}×{a.shape[1]}; {nnodes} nodes × {dim} DOFs need "
                f"{ndof}×{ndof}"
            )
        if not np.all(np.isfinite(a.data)):
            raise ValueError(f"{label} has NaN or inf entries")
    fixed = np.zeros(0, np.int64) if fixed_dofs is None else np.unique(np.asarray(fixed_dofs))
    if fixed.size and (fixed.min() < 0 or fixed.max() >= ndof):
        raise ValueError(f"fixed_dofs must lie in [0, {ndof - 1}]")
    free = np.setdiff1d(np.arange(ndof), fixed)
    if not 1 <= n_modes < free.size - 1:
        raise ValueError(f"n_modes {n_modes} is out of range [1, {free.size - 2}] (free DOFs)")
    rot, c = axle_frame(axis, centre, dim)
    coords = (coords0 - c) @ rot.T
    T = sp.kron(sp.identity(nnodes), sp.csr_matrix(rot), format="csr")
    K = (T @ K @ T.T).tocsr()
    M = (T @ M @ T.T).tocsr()
    Kf = K[free][:, free].tocsc()
    Mf = M[free][:, free].tocsc()
    if (Mf.diagonal() <= 0).any():
        raise ValueError("mass has a zero or negative diagonal entry on a free DOF")
    sigma = -1e-6 * float(np.median(Kf.diagonal() / Mf.diagonal()))
    op, _lu = shift_invert_operator((Kf - sigma * Mf).tocsc(), "splu")
    vals, vecs = spla.eigsh(
        Kf, k=n_modes, M=mass_operator(Mf, dim), sigma=sigma, which="LM", OPinv=op, tol=tol
    )
    order = np.argsort(vals, kind="stable")
    vals, vecs = vals[order], vecs[:, order]
    vecs = vecs / np.sqrt(np.einsum("ij,ij->j", vecs, Mf @ vecs))
    omega = np.sqrt(np.clip(vals, 0.0, None))
    shapes = np.zeros((ndof, n_modes))
    shapes[free] = vecs
    tread, beta = tread_line(coords)
    node_mass = np.asarray(M.sum(axis=1)).ravel().reshape(-1, dim)[:, 0]
    n, direction = label_modes(coords, shapes, tread, beta, node_mass)
    spin = shapes.T @ (M @ (spin_operator(ndof, dim) @ shapes))
    return ModalBasis(
        model=name,
        omega=omega,
        shapes=shapes,
        coords=coords,
        free_dofs=free,
        n=n,
        direction=direction,
        rigid=omega / (2 * np.pi) < RIGID_BODY_HZ,
        tread_nodes=tread,
        tread_beta=beta,
        rotating=RotatingOperators(spin=spin),
        info={
            "dof": int(free.size),
            "method": "splu",
            "sigma": sigma,
            "min_eigenvalue": float(vals[0]),
            "source": "matrices",
        },
    )
