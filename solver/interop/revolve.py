"""An axisymmetric cross-section (CAX4 / CAX8) revolved into a 3D solid of C3D27 elements.

Tyre engineers usually mesh the cross-section (Abaqus axisymmetric elements: coordinate 1 is
the radius r, coordinate 2 the axial position z) and revolve it. :func:`revolve_section` does
that in memory and returns an :class:`~tyremodal.solver.interop.inp_mesh.InpDeck` of 27-node
hexahedra, ready for :func:`tyremodal.solver.interop.inp_mesh.solid_model` (axle +z through the
origin):

* each section element becomes a 9-node quadrilateral: CAX8 keeps its corner and midside
  nodes and gets the centre node of its serendipity map, x(0, 0) = ½ Σ midsides − ¼ Σ corners
  (exact for straight-sided and parabolic elements; a circular arc is matched to O(h³));
  CAX4 gets midsides and centre on its bilinear map;
* the section's nodes are swept to 2·``elements`` angles β_k = 2πk / (2·elements) (quadratic
  nodes in between the element boundaries), x = (r cos β, r sin β, z);
* section node sets become the 3D node sets of all their copies, section element sets the 3D
  element sets of all their swept elements (labels: node = section point · 2·elements + k + 1,
  element = section element · elements + j + 1, in section order).

A section node on the axis (r ≤ 0) is refused: the revolved solid would be degenerate there.
"""

from __future__ import annotations

import numpy as np

from .inp_mesh import C3D27_NODES, InpDeck
from .matrices import InteropError, NodeTable

__all__ = ["revolve_section"]

_Q9 = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0), (0, 0)])
"""Section 9-node local positions (s, t): CAX8 order 1-8, then the centre."""
_MID_OF = {4: (0, 1), 5: (1, 2), 6: (2, 3), 7: (3, 0)}


def _section_points(deck: InpDeck) -> tuple[np.ndarray, np.ndarray]:
    """(r, z) of every section point (file nodes, then generated ones) and the 9 per element."""
    pos = deck.nodes.positions()
    xy = deck.nodes.coords
    conn = np.vectorize(pos.__getitem__, otypes=[np.int64])(deck.connectivity)
    points = [xy]
    count = xy.shape[0]
    nine = np.empty((conn.shape[0], 9), dtype=np.int64)
    nine[:, :4] = conn[:, :4]
    if conn.shape[1] == 8:
        nine[:, 4:8] = conn[:, 4:8]
        c = 0.5 * xy[conn[:, 4:8]].sum(axis=1) - 0.25 * xy[conn[:, :4]].sum(axis=1)
    else:  # CAX4: midsides shared between neighbours, keyed by their corner pair
        edges: dict[tuple[int, int], int] = {}
        extra = []
        for k, (a, b) in _MID_OF.items():
            for e in range(conn.shape[0]):
                key = tuple(sorted((int(conn[e, a]), int(conn[e, b]))))
                if key not in edges:
                    edges[key] = count + len(extra)
                    extra.append(0.5 * (xy[key[0]] + xy[key[1]]))
                nine[e, k] = edges[key]
        points.append(np.asarray(extra).reshape(-1, 2))
        count += len(extra)
        c = xy[conn[:, :4]].mean(axis=1)
    nine[:, 8] = count + np.arange(conn.shape[0])
    points.append(c)
    return np.concatenate(points), nine


def revolve_section(section: InpDeck, *, elements: int) -> InpDeck:
    """Revolve an axisymmetric section deck about the z axis into C3D27 elements.

    Parameters
    ----------
    section : InpDeck
        From :func:`tyremodal.solver.interop.inp_mesh.read_inp` of a deck of CAX4/CAX4R/CAX8/CAX8R
        elements with 2 coordinates (r, z) per node (m).
    elements : int
        Elements around the circumference (≥ 3).

    Returns
    -------
    InpDeck
        The 3D deck (``element_lines`` are the section elements' lines).
    """
    src = section.source
    if section.element_type not in ("CAX4", "CAX4R", "CAX8", "CAX8R"):
        raise InteropError(
            f"{src}: revolving needs axisymmetric CAX4/CAX8 elements, not {section.element_type}"
        )
    if section.nodes.dim != 2:
        raise InteropError(f"{src}: an axisymmetric section needs 2 coordinates (r, z) per node")
    if not 3 <= elements <= 2000:
        raise ValueError(f"elements {elements} is out of range [3, 2000]")
    on_axis = section.nodes.coords[:, 0] <= 0
    if on_axis.any():
        lab = int(section.nodes.labels[np.flatnonzero(on_axis)[0]])
        raise InteropError(
            f"{src}: node {lab} lies at r = {section.nodes.coords[on_axis][0, 0]:g} m: a tyre "
            "section must lie at r > 0 (coordinate 1 is the radius)"
        )
    rz, nine = _section_points(section)
    npts = rz.shape[0]
    nk = 2 * elements
    beta = 2 * np.pi * np.arange(nk) / nk
    r, z = rz[:, 0], rz[:, 1]
    coords = np.stack(
        [np.outer(r, np.cos(beta)), np.outer(r, np.sin(beta)), np.repeat(z[:, None], nk, axis=1)],
        axis=-1,
    ).reshape(-1, 3)  # node index = point · nk + k
    labels = np.arange(1, npts * nk + 1)
    # C3D27 local (ξ, η, ζ): ξ, η on the section (s, t), ζ around (β)
    q9 = {tuple(p): i for i, p in enumerate(_Q9.tolist())}
    sec_idx = np.array([q9[(int(p[0]), int(p[1]))] for p in C3D27_NODES])
    dk = C3D27_NODES[:, 2] + 1  # 0, 1, 2 angle steps from the element's first angle
    j = np.arange(elements)
    k = (2 * j[:, None] + dk[None, :]) % nk  # (elements, 27)
    pts = nine[:, sec_idx]  # (nsec, 27)
    conn = pts[:, None, :] * nk + k[None, :, :]  # (nsec, elements, 27), 0-based node index
    conn = conn.reshape(-1, 27) + 1
    nsec = nine.shape[0]
    el_labels = np.arange(1, nsec * elements + 1)
    sec_el = {int(v): i for i, v in enumerate(section.element_labels)}
    pos = section.nodes.positions()
    nsets = {
        name: (np.array([pos[int(v)] for v in ids])[:, None] * nk + np.arange(nk)).ravel() + 1
        for name, ids in section.nsets.items()
    }
    elsets = {
        name: (np.array([sec_el[int(v)] for v in ids])[:, None] * elements + j).ravel() + 1
        for name, ids in section.elsets.items()
    }
    return InpDeck(
        nodes=NodeTable(labels=labels, coords=coords, source=src),
        element_type="C3D27",
        element_labels=el_labels,
        connectivity=conn,
        element_lines=np.repeat(section.element_lines, elements),
        nsets={k_: np.sort(v) for k_, v in nsets.items()},
        elsets={k_: np.sort(v) for k_, v in elsets.items()},
        source=f"{src} (revolved, {elements} elements around)",
    )
