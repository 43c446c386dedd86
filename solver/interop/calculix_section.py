"""CalculiX decks of a native C3D20 mesh model: at rest, or inflated on the model's own faces
(and of a native C3D10 model at rest).

:func:`tyremodal.solver.interop.calculix.solid_deck` writes one face label for every loaded
element (the torus's cavity side is always face ``P6``). An imported or revolved mesh has its
cavity on whichever face of each element lies there, so :func:`section_deck` finds, for every
face of the model's :class:`~tyremodal.solver.fe.pressure.PressureSurface`, the element it
belongs to and its Abaqus face number (``P1`` … ``P6``: 1-2-3-4, 5-8-7-6, 1-5-6-2, 2-6-7-3,
3-7-8-4, 4-8-5-1), and writes the same mesh node for node (our node index + 1), the same
materials per element and the same rim clamp. An element whose corner frame is left-handed is
written mirrored in ζ (CalculiX needs a positive Jacobian), which swaps its faces 1 and 2.

The inflated deck has the two steps of docs/validation/calculix-inflation.md: ``*STEP, NLGEOM``
``*STATIC`` under the follower ``*DLOAD`` (St Venant–Kirchhoff under NLGEOM, as ours), then
``*STEP, PERTURBATION`` ``*FREQUENCY``: K_T(u_p) φ = ω² M φ. CalculiX 2.20 puts twice the load
stiffness into that tangent on faces not normal to a coordinate axis; ``frequency_pressure =
p/2`` (the remedy found there) gives the consistent tangent, the one ours has by default.
"""

from __future__ import annotations

import numpy as np

from ..fe.model import FEModel
from ..fe.solid_elements import ELEMENTS
from .calculix import c3d20_of_c3d27, check_deck_options
from .native_solid import boundary_faces

__all__ = ["pressure_faces", "section_deck"]


def _num(v: float) -> str:
    """At most 20 characters: ccx cuts longer number fields."""
    return f"{float(v):.13g}"


def _rows(values, per_line: int = 16) -> list[str]:
    v = [str(int(x)) for x in values]
    return [", ".join(v[s : s + per_line]) for s in range(0, len(v), per_line)]


_TET_MIRROR = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]
"""C3D10 corners 2 and 3 swapped, with their edge nodes: the mirror of a left-handed tet."""


def _cells(model: FEModel) -> tuple[str, np.ndarray, np.ndarray]:
    """Element type, CalculiX connectivity (positive Jacobian) and the mirrored elements."""
    kind = model.mesh.cell_type
    if kind not in ("hexahedron20", "tetra10") or model.mesh.cells is None:
        raise ValueError(
            "section_deck writes native C3D20 and C3D10 models (a mesh preset with element = "
            f'"native" on such a deck or a CAX8 section), not {kind or "this mesh"}'
        )
    cells = np.asarray(model.mesh.cells)
    if kind == "hexahedron20":
        conn = c3d20_of_c3d27(model.coords, cells)
        return "C3D20", conn, (conn[:, 0] != cells[:, 0]) | (conn[:, 4] != cells[:, 4])
    x = model.coords[cells[:, :4]]
    det = np.linalg.det(np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 3] - x[:, 0]], 1))
    mirrored = det < 0
    conn = cells.copy()
    conn[mirrored] = cells[mirrored][:, _TET_MIRROR]
    return "C3D10", conn, mirrored


def pressure_faces(model: FEModel) -> tuple[np.ndarray, np.ndarray]:
    """The element (row of the mesh's cells) and CalculiX face number (1-6) of each face of
    the model's pressure surface, in the deck's (possibly mirrored) node order.

    Raises
    ------
    ValueError
        The model has no pressure surface, or one of its faces is not a boundary face.
    """
    if model.pressure_surface is None:
        raise ValueError(f"{model.name}: the model has no pressure surface (mesh.pressure_set)")
    etype, _, mirrored = _cells(model)
    if etype != "C3D20":
        raise ValueError(f"{model.name}: the pressure faces are written for C3D20 models only")
    bf = boundary_faces(np.asarray(model.mesh.cells), ELEMENTS["C3D20"])
    book = {tuple(sorted(f[:4].tolist())): i for i, f in enumerate(bf.nodes)}
    rows = []
    for face in model.pressure_surface.nodes:
        key = tuple(sorted(face[:4].tolist()))
        if key not in book:
            raise ValueError(f"{model.name}: a pressure face ({face[:4]}) is not a boundary face")
        rows.append(book[key])
    rows = np.asarray(rows, dtype=np.int64)
    element, local = bf.element[rows], bf.local[rows] + 1
    flip = mirrored[element] & (local <= 2)
    local[flip] = 3 - local[flip]
    return element, local


def section_deck(
    model: FEModel,
    *,
    pressure: float = 0.0,
    n_modes: int = 30,
    frequency_pressure: float | None = None,
    increments: int = 2,
    print_nodes: np.ndarray | None = None,
) -> tuple[str, np.ndarray]:
    """A CalculiX deck of a native C3D20 model, or of a C3D10 one at rest (module docstring).

    Parameters
    ----------
    model : FEModel
        A mesh preset's model with ``element = "native"`` on 20-node hexahedra (or 10-node
        tetrahedra, without pressure); its materials (per element), rim clamp and pressure
        surface are written.
    pressure : float
        Cavity pressure p (Pa), 0 ≤ p ≤ 5e6; 0 writes one linear ``*FREQUENCY`` step.
    n_modes : int
        Eigenpairs requested (1 ≤ n_modes ≤ 500).
    frequency_pressure : float, optional
        The pressure redefined in the frequency step (scales CalculiX's load stiffness only);
        None keeps p (CalculiX's default), p/2 is the remedy for its doubled term.
    increments : int
        Fixed increments of the static ramp (1 ≤ increments ≤ 100).
    print_nodes : ndarray of int, optional
        Our nodes whose displacements are printed (default: the tread line).

    Returns
    -------
    deck : str
    print_nodes : ndarray of int
        Ascending, the ``.dat`` order (for :func:`tyremodal.solver.interop.calculix.run_ccx`).
    """
    check_deck_options(pressure=pressure, n_modes=n_modes, frequency_pressure=frequency_pressure)
    if not 1 <= increments <= 100:
        raise ValueError(f"increments = {increments} is out of range [1, 100]")
    etype, conn, _ = _cells(model)
    x = model.coords
    printed = np.unique(model.tread_nodes if print_nodes is None else print_nodes)
    out = ["*HEADING", f"tyre-modal {model.name}: native {etype}", "*NODE"]
    out += [f"{n + 1}, {_num(x[n, 0])}, {_num(x[n, 1])}, {_num(x[n, 2])}" for n in range(len(x))]
    out.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    for e, row in enumerate(conn + 1):
        out.append(
            f"{e + 1}, " + ", ".join(str(v) for v in row[:15]) + ("," if row.size > 15 else "")
        )
        if row.size > 15:
            out.append(", ".join(str(v) for v in row[15:]))
    out.append("*NSET, NSET=RIM")
    out += _rows(np.unique(model.fixed_dofs // 3) + 1)
    out.append("*NSET, NSET=OUT")
    out += _rows(printed + 1)
    mset = model.material
    for m, mat in enumerate(mset.materials, 1):
        rows = np.flatnonzero(mset.of_element == m - 1)
        if rows.size == 0:
            continue
        out += [f"*ELSET, ELSET=M{m}", *_rows(rows + 1)]
        out += [
            f"*MATERIAL, NAME=M{m}",
            "*ELASTIC",
            f"{_num(mat.youngs_modulus)}, {_num(mat.poisson_ratio)}",
            "*DENSITY",
            _num(mat.density),
            f"*SOLID SECTION, ELSET=M{m}, MATERIAL=M{m}",
        ]
    out += ["*BOUNDARY", "RIM, 1, 3"]
    loads: list[str] = []
    if pressure > 0.0:
        element, face = pressure_faces(model)
        loads = [f"{e + 1}, P{f}, " for e, f in zip(element, face, strict=True)]
        out += ["*STEP, NLGEOM, INC=1000", "*STATIC, DIRECT", f"{_num(1.0 / increments)}, 1.0"]
        out += ["*DLOAD", *(s + _num(pressure) for s in loads)]
        out += ["*NODE PRINT, NSET=OUT", "U", "*END STEP", "*STEP, PERTURBATION"]
    else:
        out.append("*STEP")
    out += ["*FREQUENCY", str(n_modes)]
    if frequency_pressure is not None:
        out.append("*DLOAD, OP=NEW")
        if frequency_pressure > 0.0:
            out += [s + _num(frequency_pressure) for s in loads]
    out += ["*NODE PRINT, NSET=OUT", "U", "*END STEP"]
    return "\n".join(out) + "\n", printed
