"""The spinning torus in CalculiX: a centrifugal ``*STATIC, NLGEOM`` step and its frequencies.

A spinning deck (:func:`spin_deck`) has the model definition of
:func:`tyremodal.solver.interop.calculix.torus_deck` (C3D20 on our Hex27 node positions, the rim
clamp, the inner-face pressure) and two steps::

    *STEP, NLGEOM            *STATIC: *DLOAD P6 = p and EALL, CENTRIF, Ω², axis z (ramped)
    *STEP, PERTURBATION      *FREQUENCY about the spun state

CalculiX works in the co-rotating frame. Its perturbation step solves the real eigenproblem
``(K_T(u_s) − Ω² M_c) φ = ω² M φ`` when the centrifugal load stays defined there: K_T is the
tangent at the end of the static step (material, stress stiffness of the nonlinear stress, and
the pressure's load stiffness while the pressure is defined, assembled twice over by CalculiX
2.20 on oblique faces, hence ``frequency_pressure = p / 2`` by default; see
docs/validation/calculix-inflation.md) and −Ω² M_c the centrifugal ("spin softening") stiffness,
M_c = ∫ ρ Nᵀ (I − e_z e_zᵀ) N dV. Coriolis is not in it. ``centrifugal_in_frequency=False``
redefines the frequency step's loads without CENTRIF, which removes −Ω² M_c and leaves the state
and its stress stiffness (docs/validation/calculix-spin.md shows the difference).

:func:`rotating_frame_frequencies` solves the same eigenproblem with our matrices about one of our
states, so the two codes can be compared on one mesh.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.model import FEModel
from ..static.equilibrium import Equilibrium
from .calculix import INNER_FACE, c3d20_elements, torus_deck

__all__ = ["centrifugal_mass", "rotating_frame_frequencies", "spin_deck"]


def _num(v: float) -> str:
    """A number in at most 20 characters (ccx cuts longer fields), as the inflation deck's."""
    return f"{float(v):.13g}"


def spin_deck(
    model: FEModel,
    *,
    speed: float,
    pressure: float,
    frequency_pressure: float | None = None,
    centrifugal_in_frequency: bool = True,
    n_modes: int = 20,
    increments: int = 4,
    print_nodes: np.ndarray | None = None,
    residual: float = 1e-9,
) -> tuple[str, np.ndarray]:
    """A CalculiX deck of a torus spinning at Ω about the z axis, inflated to ``pressure``.

    Parameters
    ----------
    model : FEModel
        A torus model (``dim == 3``); the spin axis is its z axis through the origin.
    speed : float
        Ω (rad/s), 0 < Ω ≤ 2000.
    pressure : float
        Inflation p (Pa), 0 ≤ p ≤ 5e6, applied with the centrifugal load in the static step.
    frequency_pressure : float, optional
        Pressure defined in the frequency step (scales only CalculiX's load stiffness there);
        default p / 2, CalculiX 2.20's consistent load stiffness on oblique faces.
    centrifugal_in_frequency : bool
        Keep ``CENTRIF`` defined in the frequency step (default), i.e. its −Ω² M_c stiffness.
    n_modes : int
        Eigenpairs requested (1 … 500).
    increments : int
        Fixed increments of the static ramp of p and Ω² (1 … 100).
    print_nodes : ndarray of int, optional
        Our node indices printed to the ``.dat`` (default: the inner-surface nodes).
    residual : float
        CalculiX's Newton tolerances R_n and C_n (``*CONTROLS, PARAMETERS=FIELD``): the residual
        force relative to the mean force, and the correction relative to the increment; its
        default 0.005 leaves a spun state visibly off (1e-9 here, 1e-12 … 1e-2).

    Returns
    -------
    deck : str
    print_nodes : ndarray of int
        In CalculiX's printing order (ascending).
    """
    om = float(speed)
    if not (np.isfinite(om) and 0.0 < om <= 2000.0):
        raise ValueError(f"speed = {speed!r} rad/s is out of range (0, 2000]")
    if not (np.isfinite(pressure) and 0.0 <= pressure <= 5e6):
        raise ValueError(f"pressure = {pressure!r} Pa is out of range [0, 5e6]")
    q = 0.5 * pressure if frequency_pressure is None else float(frequency_pressure)
    if not (np.isfinite(q) and 0.0 <= q <= 5e6):
        raise ValueError(f"frequency_pressure = {frequency_pressure!r} Pa is out of range")
    if not 1 <= increments <= 100:
        raise ValueError(f"increments = {increments} is out of range [1, 100]")
    if not 1e-12 <= residual <= 1e-2:
        raise ValueError(f"residual = {residual!r} is out of range [1e-12, 1e-2]")
    # the model definition (nodes, elements, sets, material, clamp) of the inflation deck
    base, printed = torus_deck(model, n_modes=n_modes, print_nodes=print_nodes)
    head = base[: base.index("*STEP")]
    _, inner = c3d20_elements(model.mesh)
    loaded = np.asarray(inner, dtype=np.int64) + 1
    centrif = f"EALL, CENTRIF, {_num(om**2)}, 0., 0., 0., 0., 0., 1."
    out = [
        "*STEP, NLGEOM, INC=1000",
        "*STATIC, DIRECT",
        f"{_num(1.0 / increments)}, 1.0",
        # Newton to a residual of 1e-9 of the mean force (CalculiX's default stops at 0.5 %)
        "*CONTROLS, PARAMETERS=FIELD",
        f"{_num(residual)}, {_num(residual)}, , , 0.02, 1.e-5, 1.e-3, 1.e-8",
        "*DLOAD",
    ]
    if pressure > 0.0:
        out += [f"{e}, {INNER_FACE}, {_num(pressure)}" for e in loaded]
    out += [centrif, "*NODE PRINT, NSET=OUT", "U", "*END STEP", "*STEP, PERTURBATION"]
    out += ["*FREQUENCY", f"{n_modes}", "*DLOAD, OP=NEW"]
    if q > 0.0:
        out += [f"{e}, {INNER_FACE}, {_num(q)}" for e in loaded]
    if centrifugal_in_frequency:
        out.append(centrif)
    out += ["*NODE PRINT, NSET=OUT", "U", "*END STEP"]
    return head + "\n".join(out) + "\n", printed


def centrifugal_mass(model: FEModel) -> sp.csr_matrix:
    """M_c = ∫ ρ Nᵀ (I − e_z e_zᵀ) N dV (kg), full DOFs: the mass of the in-plane components.

    The consistent mass couples no two components of one node pair, so M_c is M with the rows
    and columns of the z components removed. −Ω² M_c is the centrifugal stiffness of the
    co-rotating frame (the centrifugal force Ω² ρ x_⊥ on the displaced position).
    """
    if model.dim != 3:
        raise ValueError("centrifugal_mass is for 3D models (spin axis z)")
    keep = np.ones(model.ndof)
    keep[2::3] = 0.0
    p = sp.diags(keep)
    return sp.csr_matrix(p @ model.mass @ p)


def rotating_frame_frequencies(
    model: FEModel,
    state: Equilibrium,
    *,
    speed: float,
    n_modes: int = 20,
    spin_softening: bool = True,
    extra: sp.spmatrix | None = None,
) -> np.ndarray:
    """Lowest frequencies (Hz) of ``(K_T(u_s) + extra − Ω² M_c) φ = ω² M φ``: CalculiX's problem.

    Parameters
    ----------
    model : FEModel
    state : Equilibrium
        Its ``tangent`` (full DOFs, symmetric) is K_T(u_s).
    speed : float
        Ω (rad/s) of the spin-softening term.
    n_modes : int
    spin_softening : bool
        Include −Ω² M_c (False: the tangent alone).
    extra : sparse matrix, optional
        Added to the tangent (full DOFs), e.g. Ω² K_σ of the linear prestress model.

    Returns
    -------
    ndarray, (n_modes,)
        Ascending; a negative eigenvalue (a divergent mode) gives a negative frequency −√|λ|/2π.
    """
    K = state.tangent if extra is None else state.tangent + extra
    if spin_softening:
        K = K - float(speed) ** 2 * centrifugal_mass(model)
    K = model.restrict(K).tocsc()
    K = 0.5 * (K + K.T)
    M = model.restrict(model.mass).tocsc()
    lam = spla.eigsh(K, k=n_modes, M=M, sigma=-1.0, which="LM", return_eigenvectors=False)
    lam = np.sort(lam)
    return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi)
