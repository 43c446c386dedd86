"""8- and 20-node hexahedral decks (C3D8, C3D20) on 27-node elements: the nodes they lack added.

:func:`tyremodal.solver.interop.inp_mesh.solid_model` computes with scikit-fem's 27-node Lagrange
hexahedron (the element of our torus, with its pressure surfaces and road faces). A C3D20 or C3D8
deck is therefore completed into C3D27 on the element's own geometry:

* C3D20 (serendipity): each face centre at the face's 8-node serendipity map,
  x(0, 0) = ½ Σ edge nodes − ¼ Σ corners, and the element centre at the 20-node map,
  x(0, 0, 0) = ¼ Σ edge nodes − ¼ Σ corners (exact for straight-sided and parabolic elements);
* C3D8 (trilinear): edge nodes at the mid-edges, face centres at the face's mean, the element
  centre at the mean of its corners (the trilinear map, exactly).

Shared edges and faces get one node (keyed by their corner labels). The geometry is the file's;
the element is not: the displacement field is the 27-node element's, richer than C3D8's and
C3D20's (an analysis of the same mesh in a code using those elements gives somewhat stiffer
results). The added nodes are labelled after the file's largest label.
"""

from __future__ import annotations

import numpy as np

from .inp_mesh import C3D27_NODES, InpDeck
from .matrices import NodeTable

__all__ = ["REDUCED", "UPGRADABLE", "reduce_c3d27", "upgrade_to_c3d27"]

UPGRADABLE = {"C3D8": 8, "C3D20": 20}
"""Element types completed to C3D27 (name -> nodes per element). The reduced-integration
variants (C3D8R, C3D20R) are refused: computed with full integration they would be another
element."""

_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4)]
_EDGES += [(0, 4), (1, 5), (2, 6), (3, 7)]
"""Abaqus edge nodes 9-20 as corner pairs (C3D20 order)."""


def _local_corners(a: int) -> list[int]:
    p = C3D27_NODES[a]
    return [c for c in range(8) if all(p[k] == 0 or p[k] == C3D27_NODES[c][k] for k in range(3))]


_FACES = [_local_corners(a) for a in range(20, 26)]
"""Corners of the C3D27 face nodes 21-26."""
_FACE_EDGES = [[8 + i for i, e in enumerate(_EDGES) if set(e) <= set(f)] for f in _FACES]


def upgrade_to_c3d27(deck: InpDeck) -> InpDeck:
    """The deck as C3D27 elements on the same geometry (see the module docstring).

    Sets are kept (node sets hold the file's nodes only; a set that must cover a face, e.g.
    the pressure set, gets the face centres added when all the face's corners are in it).
    """
    if deck.element_type not in UPGRADABLE:
        raise ValueError(f"not a C3D8/C3D20 deck: {deck.element_type}")
    pos = deck.nodes.positions()
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)  # rows
    x = deck.nodes.coords
    nel = conn.shape[0]
    serendipity = conn.shape[1] == 20
    pts = np.empty((x.shape[0] + 19 * nel, 3))  # the file's nodes, then the added ones
    pts[: x.shape[0]] = x
    keys: dict[tuple, int] = {}
    count = x.shape[0]

    def node_for(key: tuple, where: np.ndarray) -> int:
        nonlocal count
        if key not in keys:
            keys[key] = count
            pts[count] = where
            count += 1
        return keys[key]

    full = np.empty((nel, 27), dtype=np.int64)
    full[:, :8] = conn[:, :8]
    for e in range(nel):
        c = conn[e, :8]
        if serendipity:
            full[e, 8:20] = conn[e, 8:20]
        else:
            for i, (a, b) in enumerate(_EDGES):
                mid = 0.5 * (pts[c[a]] + pts[c[b]])
                full[e, 8 + i] = node_for(("e", *sorted((int(c[a]), int(c[b])))), mid)
        for f, (corners, edges) in enumerate(zip(_FACES, _FACE_EDGES, strict=True)):
            xc, xe = pts[full[e, corners]], pts[full[e, edges]]
            where = 0.5 * xe.sum(axis=0) - 0.25 * xc.sum(axis=0) if serendipity else xc.mean(0)
            full[e, 20 + f] = node_for(("f", *sorted(int(v) for v in c[corners])), where)
        if serendipity:
            centre = 0.25 * pts[full[e, 8:20]].sum(axis=0) - 0.25 * pts[c].sum(axis=0)
        else:
            centre = pts[c].mean(axis=0)
        full[e, 26] = node_for(("c", e), centre)
    top = int(deck.nodes.labels.max())
    labels = np.concatenate([deck.nodes.labels, top + 1 + np.arange(count - x.shape[0])])
    coords = pts[:count].copy()
    nsets = {}
    for name, lab in deck.nsets.items():
        inset = np.zeros(count, bool)
        inset[[pos[int(k)] for k in lab]] = True
        extra = [
            i for key, i in keys.items() if key[0] in ("e", "f") and all(inset[k] for k in key[1:])
        ]
        inset[extra] = True
        nsets[name] = np.sort(labels[inset])
    return InpDeck(
        nodes=NodeTable(labels=labels, coords=coords, source=deck.nodes.source),
        element_type="C3D27",
        element_labels=deck.element_labels,
        connectivity=labels[full],
        element_lines=deck.element_lines,
        nsets=nsets,
        elsets=dict(deck.elsets),
        source=f"{deck.source} ({deck.element_type} completed to C3D27)",
    )


REDUCED = {"C3D20": 20, "C3D8": 8}
"""Lower orders a C3D27 deck can be reduced to (its first 20 or 8 nodes, Abaqus order)."""


def reduce_c3d27(deck: InpDeck, element: str) -> InpDeck:
    """A C3D27 deck as C3D20 or C3D8 elements on the same nodes (the inverse of the completion).

    Abaqus's C3D27 lists the C3D20 nodes first (corners 1-8, edges 9-20): C3D20 keeps those
    and drops the face and centre nodes, C3D8 keeps the corners. The nodes no element uses any
    more leave the node table and the node sets (a revolved CAX8 section becomes C3D20: the
    serendipity element of the section's own family).
    """
    if deck.element_type != "C3D27":
        raise ValueError(f"not a C3D27 deck: {deck.element_type}")
    if element not in REDUCED:
        raise ValueError(f"element {element!r} is not one of {', '.join(REDUCED)}")
    conn = deck.connectivity[:, : REDUCED[element]]
    keep = np.isin(deck.nodes.labels, conn)
    nodes = NodeTable(
        labels=deck.nodes.labels[keep], coords=deck.nodes.coords[keep], source=deck.nodes.source
    )
    kept = set(int(v) for v in nodes.labels)
    nsets = {
        name: np.array([v for v in lab if int(v) in kept], dtype=np.int64)
        for name, lab in deck.nsets.items()
    }
    return InpDeck(
        nodes=nodes,
        element_type=element,
        element_labels=deck.element_labels,
        connectivity=np.ascontiguousarray(conn),
        element_lines=deck.element_lines,
        nsets=nsets,
        elsets=dict(deck.elsets),
        source=f"{deck.source} (as {element})",
    )
