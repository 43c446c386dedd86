"""CalculiX (``ccx``) input decks of the torus model, and readers of its ``.dat`` results.

The deck reproduces our torus model node for node: the 20-node serendipity hexahedra (C3D20,
27-point Gauss rule) use the vertex and edge nodes of our 27-node hexahedra at the same
positions (CalculiX has no 27-node brick, so the face and centre nodes are dropped), the rim
clamp fixes the same nodes (both end faces of the free arc), and the inflation pressure acts as
``*DLOAD`` ``P6`` on the inner face (K = 0) of the innermost wall layer over the whole free arc,
the faces our :class:`tyremodal.solver.fe.pressure.PressureSurface` loads.

An inflated deck has two steps::

    *STEP, NLGEOM            *STATIC with *DLOAD P6 = p (follower pressure, ramped)
    *STEP, PERTURBATION      *FREQUENCY about the deformed, stressed state

In the perturbation step CalculiX's stiffness is the tangent at the end of the static step:
material + stress stiffness, and -- while the pressure stays defined -- the symmetrised load
stiffness of the follower pressure (``e_c3d.f``, "stiffness contribution of the distributed
load", evaluated only when the mass matrix is assembled in a perturbation step).
``frequency_pressure`` redefines the pressure of the frequency step and so scales that term
alone: 0 leaves material + stress stiffness. CalculiX 2.20 assembles that term twice over on
faces whose normal is not along a coordinate axis (docs/validation/calculix-inflation.md), so
half the pressure in the frequency step gives the consistent load stiffness.

Only the solver input/output lives here; running ``ccx`` is :func:`run_ccx`.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..fe.mesh import StructuredMesh

__all__ = [
    "C3D20_LOCAL",
    "CalculixError",
    "CalculixResult",
    "c3d20_elements",
    "c3d20_of_c3d27",
    "ccx_available",
    "check_deck_options",
    "parse_dat",
    "run_ccx",
    "solid_deck",
    "torus_deck",
]

C3D20_LOCAL = np.array(
    [
        (-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
        (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1),
        (0, -1, -1), (1, 0, -1), (0, 1, -1), (-1, 0, -1),
        (0, -1, 1), (1, 0, 1), (0, 1, 1), (-1, 0, 1),
        (-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0),
    ]
)  # fmt: skip
"""C3D20 node order: the local (ξ, η, ζ) ∈ {-1, 0, 1}³ of nodes 1-20 (CalculiX/Abaqus)."""
INNER_FACE = "P6"
"""C3D20 face ξ = -1 (nodes 1-4-8-5): with ξ along the wall it is the cavity side."""


class CalculixError(RuntimeError):
    """``ccx`` is missing, failed, or wrote results that cannot be read."""


@dataclass(frozen=True, eq=False)
class CalculixResult:
    """What a ``ccx`` run gives back.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (nmodes,)
        Eigenfrequencies of the last ``*FREQUENCY`` step (Hz), ascending.
    static_displacement : ndarray, shape (nprint, 3) or None
        Displacements (m) of the printed nodes at the end of the static step.
    mode_shapes : ndarray, shape (nprint, 3, nmodes) or None
        Eigenvectors at the printed nodes (CalculiX's mass normalisation).
    print_nodes : ndarray of int
        Our node indices of the printed nodes, in the order of the arrays above.
    dat : str
        The full ``.dat`` text.
    seconds : float
        Wall time of the ``ccx`` run (s).
    """

    frequencies_hz: np.ndarray
    static_displacement: np.ndarray | None
    mode_shapes: np.ndarray | None
    print_nodes: np.ndarray
    dat: str = field(repr=False)
    seconds: float = 0.0


def c3d20_elements(mesh: StructuredMesh) -> tuple[np.ndarray, np.ndarray]:
    """C3D20 connectivity on a torus mesh's lattice, and the elements that carry the pressure.

    Local ξ runs through the wall (lattice K, outwards), η around the axle (J) and ζ along the
    section arc (I): a positive Jacobian.

    Returns
    -------
    conn : ndarray of int, shape (nel, 20)
        Our node indices in CalculiX's C3D20 order; element order j (around), i (arc), k (wall).
    inner : ndarray of int
        Row indices into ``conn`` of the elements whose face ``P6`` is the inner wall surface.
    """
    if mesh.dim != 3:
        raise ValueError("c3d20_elements needs a torus mesh (3D)")
    nJ, nI, nK = mesh.grid.shape
    n_c, n_s, n_w = nJ // 2, (nI - 1) // 2, (nK - 1) // 2
    j, i, k = np.meshgrid(np.arange(n_c), np.arange(n_s), np.arange(n_w), indexing="ij")
    j, i, k = j.ravel(), i.ravel(), k.ravel()
    lk, lj, li = (C3D20_LOCAL + 1).T  # (20,) lattice offsets along K, J, I
    conn = mesh.grid[
        (2 * j[:, None] + lj[None, :]) % nJ, 2 * i[:, None] + li[None, :], 2 * k[:, None] + lk
    ]
    return conn, np.flatnonzero(k == 0)


def c3d20_of_c3d27(coords: np.ndarray, conn27: np.ndarray) -> np.ndarray:
    """C3D20 connectivity of C3D27 elements on the same nodes (an imported solid's deck).

    Abaqus's C3D27 lists the C3D20 nodes first (corners 1-8, edges 9-20); its face and centre
    nodes are dropped. Elements whose corner frame (1→2, 1→4, 1→5) is left-handed are mirrored
    in ζ (faces 1-2-3-4 and 5-6-7-8 swapped), since CalculiX needs a positive Jacobian.

    Parameters
    ----------
    coords : ndarray, shape (nnodes, 3)
    conn27 : ndarray of int, shape (nel, 27)
        Node indices in Abaqus's C3D27 order.
    """
    conn = np.asarray(conn27, dtype=np.int64)[:, :20].copy()
    x = coords[conn[:, [0, 1, 3, 4]]]
    det = np.linalg.det(np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 3] - x[:, 0]], 1))
    flip = det < 0
    mirror = [4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11, 16, 17, 18, 19]
    conn[flip] = conn[flip][:, mirror]
    return conn


def _lines(values, per_line: int) -> list[str]:
    return [
        ", ".join(str(v) for v in values[s : s + per_line]) for s in range(0, len(values), per_line)
    ]


def _num(v: float) -> str:
    """A number in at most 20 characters: ccx reads no more per field (longer ones are cut)."""
    return f"{float(v):.13g}"


def torus_deck(
    model,
    *,
    pressure: float = 0.0,
    n_modes: int = 30,
    frequency_pressure: float | None = None,
    print_nodes: np.ndarray | None = None,
    increments: int = 2,
) -> tuple[str, np.ndarray]:
    """A CalculiX deck of a torus :class:`tyremodal.solver.fe.model.FEModel`.

    Parameters
    ----------
    model : FEModel
        A torus model (its mesh, material and rim clamp are written).
    pressure, n_modes, frequency_pressure, increments
        As for :func:`solid_deck`.
    print_nodes : ndarray of int, optional
        Our node indices whose displacements are printed; default: the inner-surface nodes of
        the C3D20 mesh.

    Returns
    -------
    deck, print_nodes
        As for :func:`solid_deck`.
    """
    if model.dim != 3:
        raise ValueError("torus_deck writes torus models only (kind = 'torus')")
    conn, inner = c3d20_elements(model.mesh)
    if print_nodes is None:
        print_nodes = np.intersect1d(model.mesh.grid[:, :, 0].ravel(), np.unique(conn))
    mat = model.material
    return solid_deck(
        model.coords,
        conn,
        clamped=np.unique(model.fixed_dofs // 3),
        pressure_elements=inner,
        youngs_modulus=mat.youngs_modulus,
        poisson_ratio=mat.poisson_ratio,
        density=mat.density,
        pressure=pressure,
        n_modes=n_modes,
        frequency_pressure=frequency_pressure,
        print_nodes=print_nodes,
        increments=increments,
        heading=f"tyre-modal {model.name}: C3D20 on the Hex27 node positions",
    )


def check_deck_options(
    *, pressure: float, n_modes: int, frequency_pressure: float | None = None
) -> None:
    """Refuse a deck's pressure (Pa, [0, 5e6]), mode count ([1, 500]) or frequency-step pressure
    (needs ``pressure`` > 0; [0, 5e6]) out of range, naming the option (ValueError)."""
    if not (np.isfinite(pressure) and 0.0 <= pressure <= 5e6):
        raise ValueError(f"pressure = {pressure!r} Pa is out of range [0, 5e6]")
    if not 1 <= n_modes <= 500:
        raise ValueError(f"n_modes = {n_modes} is out of range [1, 500]")
    if frequency_pressure is not None and not (
        pressure > 0.0 and np.isfinite(frequency_pressure) and 0.0 <= frequency_pressure <= 5e6
    ):
        raise ValueError(
            f"frequency_pressure = {frequency_pressure!r} Pa needs pressure > 0 and is out of "
            "range [0, 5e6]"
        )


def solid_deck(
    coords: np.ndarray,
    conn: np.ndarray,
    *,
    clamped: np.ndarray,
    pressure_elements: np.ndarray,
    youngs_modulus: float | None = None,
    poisson_ratio: float | None = None,
    density: float | None = None,
    materials: list | None = None,
    pressure: float = 0.0,
    n_modes: int = 30,
    frequency_pressure: float | None = None,
    print_nodes: np.ndarray,
    increments: int = 2,
    face: str = INNER_FACE,
    heading: str = "tyre-modal",
) -> tuple[str, np.ndarray]:
    """A CalculiX deck of a C3D20 mesh: clamp, follower pressure on element faces, frequencies.

    Without pressure: one linear ``*FREQUENCY`` step, K φ = ω² M φ. With p > 0: an NLGEOM
    ``*STATIC`` step under ``*DLOAD face = p`` (St Venant–Kirchhoff, ``*ELASTIC`` under NLGEOM),
    then a ``*STEP, PERTURBATION`` ``*FREQUENCY`` step, K_T(u_p) φ = ω² M φ.

    Parameters
    ----------
    coords : ndarray, shape (nnodes, 3)
        Node coordinates (m); only the nodes used by ``conn`` are written.
    conn : ndarray of int, shape (nel, 20)
        C3D20 connectivity (indices into ``coords``), CalculiX's node order, positive Jacobian.
    clamped : ndarray of int
        Nodes fixed in x, y and z (those outside ``conn`` are ignored).
    pressure_elements : ndarray of int
        Rows of ``conn`` whose face ``face`` carries the pressure (it pushes into the element).
    youngs_modulus, poisson_ratio, density : float
        Isotropic material (Pa, -, kg/m³) of all elements; or give ``materials``.
    materials : list of (ndarray of int, float, float, float), optional
        (rows of ``conn``, E, ν, ρ) per material, every element in exactly one (an imported
        mesh's element sets).
    pressure : float
        Pressure p (Pa), 0 ≤ p ≤ 5e6.
    n_modes : int
        Eigenpairs requested (1 ≤ n_modes ≤ 500).
    frequency_pressure : float, optional
        The pressure defined during the frequency step, which only scales CalculiX's load
        stiffness there (state and stresses come from the static step). None (default) keeps
        the static step's pressure, CalculiX's usual set-up; 0 removes it (``*DLOAD, OP=NEW``
        with no load: stress stiffness only); a value q redefines it as q (0 ≤ q ≤ 5e6).
    print_nodes : ndarray of int
        Nodes whose displacements are printed to the ``.dat`` (static and modal).
    increments : int
        Fixed increments of the static pressure ramp (1 ≤ increments ≤ 100).
    face : str
        The loaded face label (``P1`` ... ``P6``).
    heading : str
        One line for ``*HEADING``.

    Returns
    -------
    deck : str
        The ``.inp`` text (CalculiX node and element numbers are our indices + 1).
    print_nodes : ndarray of int
        The printed nodes, in CalculiX's printing order (ascending).
    """
    check_deck_options(pressure=pressure, n_modes=n_modes, frequency_pressure=frequency_pressure)
    if not 1 <= increments <= 100:
        raise ValueError(f"increments = {increments} is out of range [1, 100]")
    if face not in {f"P{k}" for k in range(1, 7)}:
        raise ValueError(f"face = {face!r} must be one of P1 ... P6")
    conn = np.asarray(conn, dtype=np.int64)
    if conn.ndim != 2 or conn.shape[1] != 20:
        raise ValueError(f"conn must have shape (nel, 20), not {conn.shape}")
    used = np.unique(conn)
    print_nodes = np.unique(np.asarray(print_nodes, dtype=np.int64))
    if not np.isin(print_nodes, used).all():
        raise ValueError("print_nodes must be nodes of the C3D20 mesh")
    clamped = np.intersect1d(np.asarray(clamped, dtype=np.int64), used)
    x = np.asarray(coords, dtype=float)
    out = ["*HEADING", heading, "*NODE"]
    out += [f"{n + 1}, {_num(x[n, 0])}, {_num(x[n, 1])}, {_num(x[n, 2])}" for n in used]
    out.append("*ELEMENT, TYPE=C3D20, ELSET=EALL")
    for e, row in enumerate(conn + 1):
        out.append(f"{e + 1}, " + ", ".join(str(v) for v in row[:15]) + ",")
        out.append(", ".join(str(v) for v in row[15:]))
    out.append("*NSET, NSET=RIM")
    out += _lines(clamped + 1, 16)
    out.append("*NSET, NSET=OUT")
    out += _lines(print_nodes + 1, 16)
    if materials is None:
        if None in (youngs_modulus, poisson_ratio, density):
            raise ValueError("give youngs_modulus, poisson_ratio and density, or materials")
        materials = [(np.arange(conn.shape[0]), youngs_modulus, poisson_ratio, density)]
    count = np.zeros(conn.shape[0], dtype=np.int64)
    for rows, *_ in materials:
        np.add.at(count, np.asarray(rows, dtype=np.int64), 1)
    if (count != 1).any():
        raise ValueError(
            f"element {int(np.flatnonzero(count != 1)[0])} is in {count[count != 1][0]} "
            "materials, not 1"
        )
    for m, (rows, e_m, nu_m, rho_m) in enumerate(materials, 1):
        name = "WALL" if len(materials) == 1 else f"M{m}"
        if len(materials) > 1:
            out.append(f"*ELSET, ELSET={name}")
            out += _lines(np.sort(np.asarray(rows, dtype=np.int64)) + 1, 16)
        out += [
            f"*MATERIAL, NAME={name}",
            "*ELASTIC",
            f"{_num(e_m)}, {_num(nu_m)}",
            "*DENSITY",
            f"{_num(rho_m)}",
            f"*SOLID SECTION, ELSET={'EALL' if len(materials) == 1 else name}, MATERIAL={name}",
        ]
    out += ["*BOUNDARY", "RIM, 1, 3"]
    loaded = np.asarray(pressure_elements, dtype=np.int64) + 1
    if pressure > 0.0:
        out += [
            "*STEP, NLGEOM, INC=1000",
            "*STATIC, DIRECT",
            f"{_num(1.0 / increments)}, 1.0",
            "*DLOAD",
        ]
        out += [f"{e}, {face}, {_num(pressure)}" for e in loaded]
        out += ["*NODE PRINT, NSET=OUT", "U", "*END STEP", "*STEP, PERTURBATION"]
    else:
        out.append("*STEP")
    out += ["*FREQUENCY", f"{n_modes}"]
    if frequency_pressure is not None:
        out.append("*DLOAD, OP=NEW")
        if frequency_pressure > 0.0:
            out += [f"{e}, {face}, {_num(frequency_pressure)}" for e in loaded]
    out += ["*NODE PRINT, NSET=OUT", "U", "*END STEP"]
    return "\n".join(out) + "\n", print_nodes


_FLOAT = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[EeDd][-+]?\d+|[-+]\d{3})?"
"""A Fortran number: with an exponent letter, or without one for three-digit exponents
(``-1.714694-105``, how ccx prints |x| < 1e-99)."""


def _float(text: str) -> float:
    """A :data:`_FLOAT` match as a float."""
    return float(re.sub(r"(?<=\d)([-+]\d{3})$", r"E\1", text.replace("D", "E")))


def parse_dat(text: str, nprint: int) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Eigenfrequencies, static displacements and mode shapes from a ``ccx`` ``.dat`` file.

    Parameters
    ----------
    text : str
        The ``.dat`` text.
    nprint : int
        Nodes in each ``*NODE PRINT`` block.

    Returns
    -------
    frequencies_hz : ndarray
        The eigenvalue table's "FREQUENCY, REAL PART (CYCLES/TIME)" column of the last
        frequency step (Hz).
    static : ndarray, shape (nprint, 3) or None
        The displacement block printed before the eigenvalue table (static step), if any.
    modes : ndarray, shape (nprint, 3, nmodes) or None
        The displacement blocks printed after it, one per mode.

    Raises
    ------
    CalculixError
        No eigenvalue table, a negative eigenvalue, or a displacement block of the wrong size.
    """
    head = text.rfind("E I G E N V A L U E   O U T P U T")
    if head < 0:
        raise CalculixError("no eigenvalue table in the .dat file (did the frequency step run?)")
    row = re.compile(rf"^\s*(\d+)\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})\s*$")
    freqs = []
    body = text[head:].splitlines()
    started = False
    for line in body[1:]:
        m = row.match(line)
        if m:
            eigenvalue = _float(m.group(2))
            if eigenvalue < 0.0:
                raise CalculixError(
                    f"CalculiX reports eigenvalue {eigenvalue:.6g} (mode {m.group(1)}) < 0: the "
                    "state is unstable, it has no real frequency"
                )
            freqs.append(_float(m.group(4)))
            started = True
        elif started and line.strip() and not line.strip().startswith("MODE"):
            break
    if not freqs:
        raise CalculixError("the eigenvalue table of the .dat file has no rows")
    blocks = _displacement_blocks(text, nprint)
    before = [b for pos, b in blocks if pos < head]
    after = [b for pos, b in blocks if pos > head]
    static = before[-1] if before else None
    modes = np.stack(after, axis=-1) if after else None
    return np.array(freqs), static, modes


def _displacement_blocks(text: str, nprint: int) -> list[tuple[int, np.ndarray]]:
    vec = re.compile(rf"^\s*(\d+)\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})\s*$")
    out = []
    for m in re.finditer(r"displacements \(vx,vy,vz\)[^\n]*\n", text):
        values = []
        for line in text[m.end() :].splitlines():
            if not line.strip():
                if values:
                    break
                continue
            v = vec.match(line)
            if not v:
                break
            values.append([_float(g) for g in v.groups()[1:]])
        if len(values) != nprint:
            raise CalculixError(
                f"a displacement block of the .dat file has {len(values)} rows, not {nprint}"
            )
        out.append((m.start(), np.array(values)))
    return out


def ccx_available() -> str | None:
    """Path of the ``ccx`` executable, or None."""
    return shutil.which("ccx")


def run_ccx(
    deck: str,
    print_nodes: np.ndarray,
    *,
    workdir: str | os.PathLike | None = None,
    jobname: str = "tyremodal",
    threads: int = 1,
    timeout: float = 900.0,
) -> CalculixResult:
    """Run ``ccx`` on a deck and read its ``.dat`` results.

    Parameters
    ----------
    deck, print_nodes
        From :func:`torus_deck`.
    workdir : path, optional
        Folder for the job files (kept); default a temporary folder (removed).
    jobname : str
        Job name (file stem).
    threads : int
        ``OMP_NUM_THREADS`` for ``ccx`` (1 ≤ threads ≤ 64).
    timeout : float
        Seconds before the run is abandoned.

    Raises
    ------
    CalculixError
        ``ccx`` missing, a non-zero exit, a timeout, or an unreadable ``.dat``.
    """
    import time

    exe = ccx_available()
    if exe is None:
        raise CalculixError("ccx (CalculiX) is not on PATH")
    if not 1 <= threads <= 64:
        raise ValueError(f"threads = {threads} is out of range [1, 64]")
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="tyremodal-ccx-")
        workdir = tmp.name
    try:
        wd = Path(workdir)
        wd.mkdir(parents=True, exist_ok=True)
        (wd / f"{jobname}.inp").write_text(deck)
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                [exe, "-i", jobname],
                cwd=wd,
                env=env,
                capture_output=True,
                text=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired as exc:
            raise CalculixError(f"ccx did not finish within {timeout:g} s") from exc
        seconds = time.perf_counter() - t0
        dat_path = wd / f"{jobname}.dat"
        if proc.returncode != 0 or "*ERROR" in proc.stdout or not dat_path.exists():
            tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-8:])
            raise CalculixError(f"ccx failed (exit status {proc.returncode}):\n{tail}")
        dat = dat_path.read_text()
        freqs, static, modes = parse_dat(dat, len(print_nodes))
        return CalculixResult(
            frequencies_hz=freqs,
            static_displacement=static,
            mode_shapes=modes,
            print_nodes=np.asarray(print_nodes),
            dat=dat,
            seconds=seconds,
        )
    finally:
        if tmp is not None:
            tmp.cleanup()
