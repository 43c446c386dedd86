"""A parametric reduced model of a preset over hub load and inflation pressure.

OFFLINE (:func:`build_reduced`, cached on disk): full loaded solutions at a few sample
(load, pressure) pairs — the static state
(:func:`tyremodal.solver.static.equilibrium.solve_loaded`), its modes
(:func:`tyremodal.solver.eigen.modes.compute_modes`) and the static response to the centrifugal load
— and, from them, every projected matrix the online stage needs.

ONLINE (:func:`reduced_basis`), for a new (F, p):

1. the static state by a Galerkin-projected Newton method in the span V of the sampled static
   displacements, ``Vᵀ r(V a, δ) = 0`` and ``Σ f_c = F``, where ``r = f_int(u) − f_p(u) − f_c(u, δ)
   + K_f (u − u_inf)`` is evaluated on the FULL mesh (internal and follower-pressure forces, the
   road contact on every candidate node) and the Newton matrix is the reduced tangent
   interpolated between the samples plus the exact reduced road springs;
2. the FULL tangent K_T at that state (one assembly);
3. the modes by Rayleigh–Ritz on the union of the sample modal bases at the corners of the
   parameter cell that holds (F, p): ``(Tᵀ Qᵀ K_T Q T) z = ω² z`` with ``T`` an orthonormalisation
   of ``Qᵀ M Q`` (its near-null directions dropped), lifted to all DOFs, ``φ = Q T z``;
4. the rotating operators (B, W̃, M e_z×, hub rows, the steady rolling load) from matrices
   projected offline on the sample bases, and the centrifugal geometric stiffness interpolated
   linearly between the cell corners.

Every answer carries error indicators from the FULL operators: the relative static residual
``‖r_free‖ / max(‖f_p‖, ‖f_c‖, ‖f_f‖)`` and each mode's relative eigen-residual
``‖K_T φ − ω² M φ‖ / max(‖K_T φ‖, ω² ‖M φ‖)`` (free DOFs). Above the stated thresholds, or for a
load outside the sampled range, the answer is flagged ``trusted=False`` with the reason. The
design and its references are in ``docs/design-reduced.md``.
"""

from __future__ import annotations

import hashlib
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.interpolate import CubicSpline

from ..cache import cache_key, cached_arrays
from ..fe.model import FEModel, build_model
from ..presets import RingPreset, TorusPreset, load_preset
from ..rolling.convection import convective_matrices, spin_operator
from ..static.equilibrium import Equilibrium, hub_force, pressure_state, solve_loaded
from ..static.road_contact import ContactState, patch_length, road_for
from ..threads import one_blas_thread
from .eigensolvers import mass_operator
from .mirror import factor_mirror, split_for_solves
from .modes import (
    RIGID_BODY_HZ,
    ModalBasis,
    RoadLinearisation,
    RotatingOperators,
    centrifugal_geometric,
    component_sum,
    compute_modes,
    modal_basis,
)

__all__ = [
    "EIGEN_RESIDUAL_LIMIT",
    "STATIC_RESIDUAL_LIMIT",
    "ReducedAnswer",
    "ReducedModel",
    "build_reduced",
    "default_sample_loads",
    "reduced_basis",
]

log = logging.getLogger(__name__)

STATIC_RESIDUAL_LIMIT = 0.2
"""Largest trusted relative static residual ‖r‖/‖f_ext‖ of the reduced equilibrium (full DOFs).

Calibrated (tests/test_reduced.py, docs/design-reduced.md): between the samples 0.002–0.07 with
δ within 2e-5 and frequencies within 4e-5 of the full solve (tyre-ring, seed-torus 16 × 12); at
twice the largest sample load 0.44 (torus) and 3.1 (ring)."""

EIGEN_RESIDUAL_LIMIT = 0.5
"""Largest trusted relative eigen-residual ‖K_T φ − ω² M φ‖ / ‖K_T φ‖ (Euclidean, free DOFs) of an
elastic mode. A Ritz vector's residual is dominated by stiff local components near the patch that
move its frequency only at second order: between the samples it reached 0.19 with frequencies
within 4e-5 of the full solve; at twice the largest sample load modes reach 0.96 (a saturated
residual: K_T φ and ω² M φ unrelated)."""

LOAD_EXPONENT = 1.3
"""Samples and the static predictor use t = F^(1/1.3) (δ grows about like it: F ∝ δ^1.3)."""

_GRAM_CUTOFF = 1e-10
"""Re-orthogonalisation: directions with Gram eigenvalue below this fraction are dropped."""

_DIFFERENCE_FLOOR = 1e-11
"""M-norm below which a difference between sample bases (each M-normalised) is round-off."""

_SNAPSHOT_CUTOFF = 1e-12
"""Static basis: singular values of the unit snapshots below this fraction are dropped."""

_NEWTON_TOL = 1e-6
_NEWTON_MAX = 25


def default_sample_loads(max_load: float, samples: int = 4) -> np.ndarray:
    """Sample loads 0 … F_max uniform in t = (F/F_max)^(1/1.3) (N).

    >>> default_sample_loads(4500.0, 4).round()
    array([   0., 1079., 2657., 4500.])
    """
    if not (np.isfinite(max_load) and max_load > 0):
        raise ValueError(f"max_load = {max_load!r} N must be > 0")
    if samples < 2:
        raise ValueError(f"samples = {samples} must be >= 2")
    t = np.linspace(0.0, 1.0, samples)
    return max_load * t**LOAD_EXPONENT


def _source_hash() -> str:
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16]


# ------------------------------------------------------------------------------------------------
# the stored reduced model


@dataclass(frozen=True, eq=False)
class ReducedModel:
    """The offline stage of a preset: samples and projected matrices, with the FE model.

    Attributes
    ----------
    model : FEModel
        The full FE model (internal force and tangent are evaluated on it online).
    loads : ndarray, shape (nl,)
        Sample hub loads F (N), ascending, the first 0.
    pressures : ndarray, shape (np,)
        Sample inflation pressures (Pa), ascending.
    arrays : dict of ndarray
        Everything else (see :func:`build_reduced`); sample s = ip * nl + il.
    """

    model: FEModel
    loads: np.ndarray
    pressures: np.ndarray
    arrays: dict
    info: dict = field(default_factory=dict)

    @property
    def n_sample_modes(self) -> int:
        return int(self.arrays["omega"].shape[1])

    def sample_index(self, il: int, ip: int) -> int:
        return ip * self.loads.size + il

    def sample_omega(self, il: int, ip: int = 0) -> np.ndarray:
        """ω (rad/s) of the stored full solution at sample (loads[il], pressures[ip])."""
        return self.arrays["omega"][self.sample_index(il, ip)]

    def sample_shapes(self, il: int, ip: int = 0) -> np.ndarray:
        return self.arrays["shapes"][self.sample_index(il, ip)]

    def sample_deflection(self, il: int, ip: int = 0) -> float:
        return float(self.arrays["deflection"][self.sample_index(il, ip)])

    def sample_displacement(self, il: int, ip: int = 0) -> np.ndarray:
        return self.arrays["displacement"][self.sample_index(il, ip)]


@dataclass(frozen=True, eq=False)
class ReducedAnswer:
    """The online answer at one (load, pressure), with its error indicators.

    Attributes
    ----------
    basis : ModalBasis
        Modes about the reduced equilibrium with the road linearisation and rotating operators
        (usable by ``rotating_model``, ``campbell``, ``frf``, ``simulate`` unchanged).
    load, pressure : float
        Requested hub load F (N) and pressure p (Pa).
    deflection : float
        Road rise δ above first touch (m).
    contact : ContactState
        Road contact of the reduced equilibrium (force, patch, footprint).
    hub_force : ndarray, shape (dim,)
        Force of the tyre on the hub (N).
    displacement : ndarray, shape (nnodes, dim)
        Static displacement of the reduced equilibrium (m).
    static_residual : float
        ‖r_free‖ / max(‖f_p‖, ‖f_c‖, ‖f_f‖) of the FULL residual at the reduced equilibrium.
    eigen_residuals : ndarray, shape (nmodes,)
        ‖K_T φ − ω² M φ‖ / max(‖K_T φ‖, ω²‖M φ‖) per mode, K_T the full tangent at the state.
    trusted : bool
        False when an indicator exceeds its limit or the load lies outside the samples.
    reasons : tuple of str
        Why the answer is not trusted (empty when trusted).
    newton_iterations : int
        Galerkin Newton iterations of the static state.
    seconds : float
        Wall time of the online answer (s).
    """

    basis: ModalBasis
    load: float
    pressure: float
    deflection: float
    contact: ContactState
    hub_force: np.ndarray
    displacement: np.ndarray
    static_residual: float
    eigen_residuals: np.ndarray
    trusted: bool
    reasons: tuple
    newton_iterations: int
    seconds: float

    @property
    def contact_force(self) -> float:
        """Total contact force Σ f_c (N)."""
        return self.contact.total_force

    @property
    def patch_length(self) -> float:
        """Contact length along the tread-centre line (m)."""
        return self.contact.patch_length

    def indicators(self) -> dict:
        """JSON-ready error indicators, limits and trust."""
        el = ~self.basis.rigid
        eig = self.eigen_residuals[el]
        return {
            "reduced": True,
            "trusted": self.trusted,
            "reasons": list(self.reasons),
            "static_residual": self.static_residual,
            "static_residual_limit": STATIC_RESIDUAL_LIMIT,
            "eigen_residual_max": float(eig.max()) if eig.size else 0.0,
            "eigen_residuals": [float(x) for x in eig],
            "eigen_residual_limit": EIGEN_RESIDUAL_LIMIT,
            "sampled_loads_n": [float(x) for x in self.basis.info["reduced_loads"]],
            "sampled_pressures_pa": [float(x) for x in self.basis.info["reduced_pressures"]],
            "newton_iterations": self.newton_iterations,
            "online_seconds": self.seconds,
        }

    def static_dict(self) -> dict:
        """JSON-ready loaded equilibrium."""
        c = self.contact
        return {
            "load_n": self.load,
            "pressure_pa": self.pressure,
            "deflection_m": self.deflection,
            "contact_force_n": c.total_force,
            "patch_length_m": c.patch_length,
            "footprint_area_m2": c.footprint_area,
            "max_pressure_pa": c.max_pressure,
            "contact_nodes": int(c.active.sum()),
            "hub_force_n": [float(x) for x in self.hub_force],
            "max_displacement_m": float(np.linalg.norm(self.displacement, axis=1).max()),
        }


# ------------------------------------------------------------------------------------------------
# offline


def _cells(nl: int, np_: int) -> list[tuple[int, ...]]:
    """Sample indices at the corners of each parameter cell (load interval × pressure interval)."""
    pcells = [(0,)] if np_ == 1 else [(j, j + 1) for j in range(np_ - 1)]
    out = []
    for pc in pcells:
        for i in range(nl - 1):
            out.append(tuple(jp * nl + il for jp in pc for il in (i, i + 1)))
    return out


def _centrifugal_load(model: FEModel) -> np.ndarray:
    x = model.coords.copy()
    if model.dim == 3:
        x[:, 2] = 0.0
    return model.mass @ x.ravel()


def _complement(M: sp.spmatrix, base: np.ndarray, others: list[np.ndarray]) -> np.ndarray:
    """M-orthonormal basis W of span(others) minus span(base) (base M-orthonormal).

    The differences between neighbouring sample bases are small in the M-norm but not in the
    K-norm (the patch stiffens the tangent locally), so they are formed explicitly and
    normalised (two passes of projection and Gram eigen-orthonormalisation) instead of being
    dropped as near-dependent directions of one Gram matrix.
    """
    if not others:
        return base[:, :0]
    X = np.concatenate(others, axis=1)
    for cutoff in (_DIFFERENCE_FLOOR**2, _GRAM_CUTOFF):  # drop round-off; then re-orthogonalise
        X = X - base @ (base.T @ (M @ X))
        G = X.T @ (M @ X)
        lam, vec = np.linalg.eigh(0.5 * (G + G.T))
        keep = lam > cutoff * (1.0 if cutoff == _DIFFERENCE_FLOOR**2 else lam.max())
        X = X @ (vec[:, keep] / np.sqrt(lam[keep]))
    return X


def _contact_corrections(model: FEModel, state: Equilibrium, lu) -> np.ndarray:
    """Static correction vectors of the patch (taken at every loaded sample): K_T⁻¹ e_j for a
    unit road force at each node in contact at the state (its mirror-even part when ``lu`` is an
    even-half factor), rows of shape (nact, ndof). They let the Galerkin static state carry the
    patch's local deformation, which the sampled displacements alone do not span (thesis §5.7:
    the same vectors make the modal contact scheme exact)."""
    c = state.contact
    dofs = c.road.dofs()[c.active]
    free = model.free_dofs
    pos = np.searchsorted(free, dofs)
    ok = (pos < free.size) & (free[np.minimum(pos, free.size - 1)] == dofs)
    pos = pos[ok]
    rhs = np.zeros((free.size, pos.size))
    rhs[pos, np.arange(pos.size)] = 1.0
    out = np.zeros((pos.size, model.ndof))
    if pos.size:
        out[:, free] = np.asarray(lu.solve(rhs)).T
    return out


def _offline(
    model: FEModel,
    loads: np.ndarray,
    pressures: np.ndarray,
    n_modes: int,
    progress,
    corrections: bool = True,
    warm_start: bool = True,
) -> dict:
    """All arrays of the reduced model (see :func:`build_reduced`)."""
    free = model.free_dofs
    nl = loads.size
    states: list[Equilibrium] = []
    bases: list[ModalBasis] = []
    centrifugal_u: list[np.ndarray] = []
    corrections_u: list[np.ndarray] = []
    f_cent = _centrifugal_load(model)[free]
    split = split_for_solves(model)
    timings = []
    newton_iterations = []
    for p in pressures:
        prev = None  # the previous sample at this pressure: Newton's start (warm_start)
        for F in loads:
            t0 = time.perf_counter()
            if progress is not None:
                progress(f"sample F = {F:g} N, p = {p:g} Pa")
            if F == 0.0:
                st = solve_loaded(model, deflection=0.0, pressure=float(p))
            else:
                st = solve_loaded(model, load=float(F), pressure=float(p), initial=prev)
            if warm_start:
                prev = st
            newton_iterations.append(st.iterations)
            b = compute_modes(model, st, n_modes=n_modes)
            uc = np.zeros(model.ndof)
            # the patch's correction vectors are ~100 right-hand sides: a block factor
            lu = factor_mirror(sp.csc_matrix(model.restrict(st.tangent)), split, blocks=True)
            uc[free] = lu.solve(f_cent)
            if F > 0 and corrections:
                corrections_u.append(_contact_corrections(model, st, lu))
            del lu
            states.append(st)
            bases.append(b)
            centrifugal_u.append(uc)
            timings.append(time.perf_counter() - t0)
    disp = np.stack([s.displacement.ravel() for s in states])
    inflated = np.stack([s.reference_displacement.ravel() for s in states[::nl]])
    # static basis: orthonormal span of the sampled displacements (the inflated states included)
    snap = np.concatenate([disp, inflated, *corrections_u]).T
    norms = np.linalg.norm(snap, axis=0)
    snap = snap[:, norms > 0] / norms[norms > 0]  # unit columns: metres and metres per newton
    U, sv, _ = np.linalg.svd(snap, full_matrices=False)
    V = U[:, sv > _SNAPSHOT_CUTOFF * sv[0]] if sv.size else U[:, :0]
    s_tangent = np.stack([V.T @ (s.tangent @ V) for s in states])
    shapes = np.stack([b.shapes for b in bases])  # (ns, ndof, nm)
    B, Wt = convective_matrices(model)
    E = spin_operator(model.ndof, model.dim)
    M = model.mass
    Mop = mass_operator(M, model.dim)
    out: dict[str, np.ndarray] = {
        "loads": loads,
        "pressures": pressures,
        "displacement": disp,
        "inflated": inflated,
        "deflection": np.array([s.contact.deflection for s in states]),
        "omega": np.stack([b.omega for b in bases]),
        "shapes": shapes,
        "static_basis": V,
        "static_tangent": s_tangent,
        "sample_seconds": np.array(timings),
        "sample_newton_iterations": np.array(newton_iterations),
    }
    if model.fixed_dofs.size:
        S = component_sum(model.dim, model.ndof, model.fixed_dofs)
    else:
        S = component_sum(model.dim, model.ndof, np.arange(model.ndof))
    for c, cell in enumerate(_cells(nl, pressures.size)):
        W = _complement(M, shapes[cell[0]], [shapes[i] for i in cell[1:]])
        Q = np.concatenate([shapes[cell[0]], W], axis=1)  # M-orthonormal
        out[f"cell{c}_complement"] = W
        out[f"cell{c}_convective"] = Q.T @ (B @ Q)
        out[f"cell{c}_convective2"] = Q.T @ (Wt @ Q)
        out[f"cell{c}_spin"] = Q.T @ (Mop @ (E @ Q))
        if model.fixed_dofs.size:
            out[f"cell{c}_hub"] = np.stack([-(S @ A) @ Q for A in (M, B, Wt)])
        else:
            out[f"cell{c}_hub"] = ((S @ model.foundation) @ Q)[None]
        out[f"cell{c}_rolling"] = np.stack([Q.T @ (Wt @ V), Q.T @ (B @ V), Q.T @ (M @ (E @ V))])
        # K_σ of each sample state, projected: on Q for the prestress stiffness, and on (Q, V)
        # for the prestress row of the steady rolling load (ΦᵀK_σu_d, see
        # tyremodal.solver.rolling.steady_load)
        kgs = [
            centrifugal_geometric(
                model, states[m], static_solve=lambda rhs, m=m: centrifugal_u[m][free]
            )
            for m in cell
        ]
        cents = [Q.T @ (kg @ Q) for kg in kgs]
        out[f"cell{c}_centrifugal"] = np.stack([0.5 * (r + r.T) for r in cents])
        out[f"cell{c}_centrifugal_static"] = np.stack([Q.T @ (kg @ V) for kg in kgs])
    return out


def build_reduced(
    model: str | RingPreset | TorusPreset,
    *,
    max_load: float = 4500.0,
    loads: np.ndarray | None = None,
    samples: int = 4,
    pressures: tuple[float, ...] | None = None,
    n_modes: int = 60,
    use_cache: bool = True,
    progress=None,
    warm_start: bool = True,
) -> ReducedModel:
    """The offline stage: full solutions at the sample (load, pressure) grid, cached on disk.

    Parameters
    ----------
    model : str or preset
        Preset name, path or preset.
    max_load : float
        Largest sample load F_max (N); the default samples are
        :func:`default_sample_loads` ``(max_load, samples)``.
    loads : array, optional
        Explicit sample loads (N), ascending, starting at 0.
    samples : int
        Number of default sample loads (>= 2).
    pressures : tuple of float, optional
        Sample pressures (Pa); default the preset's only (then the online pressure is fixed).
    n_modes : int
        Modes per sample basis; the online answer offers up to as many (ask a margin of ~20 over
        the modes you need: the top of a Ritz spectrum is its least accurate part).
    use_cache : bool
        Read and write the disk cache (:mod:`tyremodal.solver.cache`).
    progress : callable, optional
        ``progress(message)`` before each sample solve.
    warm_start : bool
        Start each loaded sample's Newton from the previous sample's equilibrium at the same
        pressure (``solve_loaded(initial=...)``: no trial step, δ predicted from the previous
        sample); False: every sample from the inflated state (the previous path). Same
        equilibria to Newton's tolerance (1e-9).

    Raises
    ------
    ValueError
        Sample loads not ascending from 0, negative pressures, too few modes.
    """
    preset = load_preset(model) if isinstance(model, str) else model
    F = default_sample_loads(max_load, samples) if loads is None else np.asarray(loads, float)
    if F.ndim != 1 or F.size < 2 or F[0] != 0.0 or np.any(np.diff(F) <= 0):
        raise ValueError(f"loads = {F.tolist()} must be ascending from 0 N, at least two")
    P = np.array([preset.pressure] if pressures is None else sorted(pressures), dtype=float)
    if P.size < 1 or np.any(P < 0) or np.any(np.diff(P) <= 0):
        raise ValueError(f"pressures = {P.tolist()} Pa must be distinct and >= 0")
    if n_modes < 1:
        raise ValueError(f"n_modes = {n_modes} must be >= 1")
    from ..pipeline import preset_inputs

    fe = build_model(preset)
    key = cache_key(
        what="reduced_model",
        preset=preset_inputs(preset),
        loads=F.tolist(),
        pressures=P.tolist(),
        n_modes=n_modes,
        warm_start=bool(warm_start),
        reduced_source=_source_hash(),
    )
    t0 = time.perf_counter()
    arrays, hit = cached_arrays(
        key,
        lambda: _offline(fe, F, P, n_modes, progress, warm_start=warm_start),
        use_cache=use_cache,
    )
    return ReducedModel(
        model=fe,
        loads=np.asarray(arrays["loads"]),
        pressures=np.asarray(arrays["pressures"]),
        arrays=arrays,
        info={"cache_hit": hit, "offline_seconds": time.perf_counter() - t0, "key": key},
    )


# ------------------------------------------------------------------------------------------------
# online


def _locate(x: float, grid: np.ndarray) -> tuple[int, float]:
    """Interval i of a sorted grid holding x (clamped) and the linear weight of grid[i + 1]."""
    if grid.size == 1:
        return 0, 0.0
    i = int(np.clip(np.searchsorted(grid, x) - 1, 0, grid.size - 2))
    return i, float((x - grid[i]) / (grid[i + 1] - grid[i]))


def _predictor_weights(rm: ReducedModel, load: float, jp: int, wp: float) -> np.ndarray:
    """Weights of the sampled displacements for the static predictor (cubic spline in
    t = F^(1/1.3), linear in p; linear in t beyond the samples)."""
    nl = rm.loads.size
    t = rm.loads ** (1 / LOAD_EXPONENT)
    tq = load ** (1 / LOAD_EXPONENT)
    if nl >= 3:
        wl = CubicSpline(t, np.eye(nl), bc_type="natural", extrapolate=False)(tq)
    else:
        wl = None
    if wl is None or not np.all(np.isfinite(wl)):
        i, a = _locate(tq, t)
        wl = np.zeros(nl)
        wl[i], wl[i + 1] = 1 - a, a
    w = np.zeros(rm.loads.size * rm.pressures.size)
    w[jp * nl : (jp + 1) * nl] += (1 - wp) * wl
    if rm.pressures.size > 1:
        w[(jp + 1) * nl : (jp + 2) * nl] += wp * wl
    return w


def _galerkin_static(rm: ReducedModel, load: float, p: float, w_cell: np.ndarray, cell, w_pred):
    """Galerkin Newton in the span of the sampled displacements (see module docstring)."""
    model = rm.model
    a_ = rm.arrays
    V = a_["static_basis"]
    free = model.free_dofs
    ndof = model.ndof
    coords = model.coords
    road = road_for(model)
    jp, wp = _locate(p, rm.pressures)
    infl = a_["inflated"]
    u_inf = infl[jp] if rm.pressures.size == 1 else (1 - wp) * infl[jp] + wp * infl[jp + 1]
    # road height of first touch of the inflated tyre at this pressure
    y_touch = float(np.min(coords[road.nodes, 1] + u_inf.reshape(-1, model.dim)[road.nodes, 1]))
    a = V.T @ (w_pred @ a_["displacement"])
    delta = float(w_pred @ a_["deflection"]) if load > 0 else 0.0
    At = np.tensordot(w_cell, a_["static_tangent"][list(cell)], axes=1)
    Vy = V[road.dofs()]
    history = []
    it = 0
    last = None  # (a, δ, residual) of the last accepted iterate, for backtracking
    halvings = 0
    with_tangent = False  # evaluate the tangent too where convergence is expected (it is needed
    K_T = None  # at the converged state anyway, and comes with the residual at little extra)
    for it in range(_NEWTON_MAX + 1):
        u = V @ a
        with np.errstate(all="ignore"):
            r_int, K_T, _, f_p = pressure_state(model, u, p, tangent=with_tangent)
        with_tangent = False
        g = road.penetration(coords, u, y_touch + delta)
        f_c, _ = road.assemble(g, ndof)
        f_f = model.foundation @ (u - u_inf)
        r = r_int - f_c + f_f
        scale = max(
            np.linalg.norm(f_p[free]), np.linalg.norm(f_c[free]), np.linalg.norm(f_f), 1e-300
        )
        rr = V.T @ r
        active = g > 0
        r_d = float(road.force(g).sum() - load) if load > 0 else 0.0
        res = max(np.linalg.norm(rr) / scale, abs(r_d) / load if load > 0 else 0.0)
        if last is not None and not (np.isfinite(res) and res < 4.0 * last[2]):
            # the step overshot (far outside the samples the snapshot span is stiff in the
            # wrong places): halve it, up to eight times, then accept the best iterate
            if halvings < 8:
                halvings += 1
                a = last[0] + 0.5 * (a - last[0])
                delta = last[1] + 0.5 * (delta - last[1])
                continue
            a, delta = last[0].copy(), last[1]
            K_T = None  # evaluated at the rejected step
            break
        halvings = 0
        history.append(res)
        last = (a.copy(), delta, res)
        if res < _NEWTON_TOL or it == _NEWTON_MAX:
            break
        # linear convergence (interpolated Newton matrix): the next residual ≈ res²/res_prev
        with_tangent = len(history) > 1 and res * res / history[-2] < _NEWTON_TOL
        k = np.where(active, road.stiffness, 0.0)
        A = At + Vy.T @ (k[:, None] * Vy)
        if load > 0 and k.sum() > 0:
            c = Vy.T @ k
            J = np.block([[A, -c[:, None]], [-c[None, :], np.array([[k.sum()]])]])
            sol = np.linalg.solve(J, -np.concatenate([rr, [r_d]]))
            a = a + sol[:-1]
            delta += float(np.clip(sol[-1], -0.25 * abs(delta) - 1e-6, 0.25 * abs(delta) + 1e-6))
        elif load > 0:  # not touching: lift the road to the lowest node
            delta += max(-float(g.max()), 0.0) + 1e-6 * float(np.ptp(coords[:, 1]))
        else:
            a = a + np.linalg.solve(A, -rr)
    return {
        "u": V @ a,
        "a": a,
        "delta": delta,
        "u_inf": u_inf,
        "y_touch": y_touch,
        "road": road,
        "iterations": it,
        "history": history,
        # residual terms and tangent at the returned state, when the tangent was evaluated there
        "evaluated": None if K_T is None else (r_int, K_T, f_p),
    }


def _reduced_hub_force(model: FEModel, u: np.ndarray, u_inf: np.ndarray, r: np.ndarray):
    """Force of the tyre on the hub (N). A clamped rim: the global balance ``-Σ r`` over ALL
    DOFs (internal forces sum to zero, so this is the external load the rim must carry; the
    reactions at the clamped DOFs alone would also carry the reduced state's residual at the
    free DOFs). A foundation: its spring forces, as for the full state."""
    if model.fixed_dofs.size:
        return -r.reshape(-1, model.dim).sum(axis=0)
    return hub_force(model, u, u_inf, r)


def _cell_of(rm: ReducedModel, load: float, p: float) -> tuple[int, tuple, np.ndarray]:
    """Cell index, its corner samples and the linear weights of the corners (t = F^(1/1.3))."""
    nl, npr = rm.loads.size, rm.pressures.size
    t = rm.loads ** (1 / LOAD_EXPONENT)
    il, wl = _locate(load ** (1 / LOAD_EXPONENT), t)
    wl = float(np.clip(wl, 0.0, 1.0))
    jp, wp = _locate(p, rm.pressures)
    wp = float(np.clip(wp, 0.0, 1.0))
    c = jp * (nl - 1) + il
    cell = _cells(nl, npr)[c]
    wload = [1 - wl, wl]
    w = np.array(wload if npr == 1 else [(1 - wp) * x for x in wload] + [wp * x for x in wload])
    return c, cell, w


def reduced_basis(
    rm: ReducedModel,
    *,
    load: float,
    pressure: float | None = None,
    n_modes: int = 40,
) -> ReducedAnswer:
    """The online answer: reduced loaded equilibrium and modes about it, with error indicators.

    Parameters
    ----------
    rm : ReducedModel
        From :func:`build_reduced`.
    load : float
        Hub load F >= 0 (N). Outside the sampled loads the answer is computed but flagged.
    pressure : float, optional
        Inflation pressure (Pa), default the preset's; must lie within the sampled pressures.
    n_modes : int
        Number of modes, 1 … ``rm.n_sample_modes``.

    Raises
    ------
    ValueError
        Negative or non-finite load, a pressure outside the sampled pressures, too many modes.
    """
    with one_blas_thread():  # small dense products: BLAS threads only thrash on shared cores
        return _reduced_basis(rm, load=load, pressure=pressure, n_modes=n_modes)


def _reduced_basis(rm: ReducedModel, *, load: float, pressure: float | None, n_modes: int):
    t_start = time.perf_counter()
    model = rm.model
    p = float(model.preset.pressure if pressure is None else pressure)
    if not (np.isfinite(load) and load >= 0):
        raise ValueError(f"load = {load!r} N must be >= 0")
    P = rm.pressures
    tol_p = 1e-9 * max(float(P.max()), 1.0)
    if not (P.min() - tol_p <= p <= P.max() + tol_p):
        raise ValueError(
            f"pressure = {p:g} Pa is outside the sampled pressures [{P.min():g}, {P.max():g}] Pa "
            "of this reduced model (build it with pressures=...)"
        )
    n_max = rm.n_sample_modes
    if not 1 <= n_modes <= n_max:
        raise ValueError(f"n_modes = {n_modes} is out of range [1, {n_max}] for this reduced model")
    reasons = []
    F_lo, F_hi = float(rm.loads[0]), float(rm.loads[-1])
    if load > F_hi * (1 + 1e-9):
        reasons.append(
            f"load {load:g} N is outside the sampled loads [{F_lo:g}, {F_hi:g}] N (extrapolated)"
        )
    a_ = rm.arrays
    c, cell, w_cell = _cell_of(rm, load, p)
    jp, wp = _locate(p, P)
    w_pred = _predictor_weights(rm, min(load, F_hi), jp, float(np.clip(wp, 0, 1)))
    st = _galerkin_static(rm, load, p, w_cell, cell, w_pred)
    u, road = st["u"], st["road"]
    free = model.free_dofs
    # the full residual and tangent at the reduced equilibrium
    if st["evaluated"] is not None:
        r_int, K_T, f_p = st["evaluated"]
    else:
        r_int, K_T, _, f_p = pressure_state(model, u, p)
    height = st["y_touch"] + st["delta"]
    g = road.penetration(model.coords, u, height)
    f_c, _ = road.assemble(g, model.ndof)
    f_f = model.foundation @ (u - st["u_inf"])
    r = r_int - f_c + f_f
    scale = max(np.linalg.norm(f_p[free]), np.linalg.norm(f_c[free]), np.linalg.norm(f_f), 1e-300)
    static_residual = float(np.linalg.norm(r[free]) / scale)
    if st["history"][-1] > 10 * _NEWTON_TOL:
        reasons.append(
            f"the Galerkin Newton stopped at reduced residual {st['history'][-1]:.2e} "
            f"after {st['iterations']} iterations"
        )
    if static_residual > STATIC_RESIDUAL_LIMIT:
        reasons.append(
            f"static residual {static_residual:.2e} exceeds {STATIC_RESIDUAL_LIMIT:g} "
            "(the sampled displacements do not span this state)"
        )
    # Rayleigh–Ritz on the corner bases of the cell: Q = [Φ_corner0, W] is M-orthonormal
    Q = np.concatenate([a_["shapes"][cell[0]], a_[f"cell{c}_complement"]], axis=1)
    # K Q with K the symmetric part of the tangent plus the foundation (as Equilibrium.tangent);
    # without pressure the tangent is symmetric and forming K_T + K_Tᵀ (8 M non-zeros on the
    # torus) is skipped
    # Qᵀ K_T Q is enough for the Ritz matrix (its symmetric part is that of the symmetrised
    # tangent); the transpose is applied only to the n_modes Ritz vectors, for their residuals
    KQ = K_T @ Q
    if model.foundation.nnz:
        KQ = KQ + model.foundation @ Q
    Kr = Q.T @ KQ
    lam, Y = sla.eigh(0.5 * (Kr + Kr.T), subset_by_index=[0, n_modes - 1])
    shapes = Q @ Y
    KPhi = KQ @ Y
    if p != 0.0:  # (K_T Φ + K_Tᵀ Φ)/2 + K_f Φ, K_f Φ being in both halves already
        KPhi = 0.5 * (KPhi + K_T.T @ shapes)
        if model.foundation.nnz:
            KPhi = KPhi + 0.5 * (model.foundation @ shapes)
    MPhi = model.mass @ shapes
    res_vec = (KPhi - MPhi * lam)[free]
    denom = np.maximum(
        np.linalg.norm(KPhi[free], axis=0), np.abs(lam) * np.linalg.norm(MPhi[free], axis=0)
    )
    eig_res = np.linalg.norm(res_vec, axis=0) / np.maximum(denom, 1e-300)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    rigid = omega / (2 * np.pi) < RIGID_BODY_HZ
    bad = (eig_res > EIGEN_RESIDUAL_LIMIT) & ~rigid
    if bad.any():
        reasons.append(
            f"{int(bad.sum())} of {n_modes} modes have eigen-residual above "
            f"{EIGEN_RESIDUAL_LIMIT:g} (largest {eig_res[~rigid].max():.2e})"
        )

    def sub(name):
        return Y.T @ a_[f"cell{c}_{name}"] @ Y

    conv = sub("convective")
    conv2 = sub("convective2")
    spin = sub("spin")
    cent = Y.T @ np.tensordot(w_cell, a_[f"cell{c}_centrifugal"], axes=1) @ Y
    hub_q = a_[f"cell{c}_hub"] @ Y  # (3 or 1, dim, n)
    if model.fixed_dofs.size:
        S = component_sum(model.dim, model.ndof, model.fixed_dofs)
        hub = np.concatenate([-(S @ KPhi)[None], hub_q])
    else:
        zero = np.zeros((model.dim, n_modes))
        hub = np.stack([hub_q[0], zero, zero, zero])
    a_d = st["a"] - a_["static_basis"].T @ st["u_inf"]
    rolling = (a_[f"cell{c}_rolling"] @ a_d) @ Y  # (3, n): W̃, B, ME on u_d
    k_s = np.tensordot(w_cell, a_[f"cell{c}_centrifugal_static"], axes=1)  # Σ w_m QᵀK_σ,m V
    rolling = np.vstack([rolling, ((k_s @ a_d) @ Y)[None]])  # (4, n): + K_σ u_d
    # road linearisation and contact summary
    fc = road.force(g)
    width = model.preset.width if model.dim == 2 else 1.0
    x_cur = model.coords + u.reshape(-1, model.dim)
    pressures = fc / (road.area * width)
    contact = ContactState(
        deflection=st["delta"],
        road_height=height,
        road=road,
        penetration=g,
        force=fc,
        total_force=float(fc.sum()),
        patch_length=patch_length(model, x_cur, height),
        footprint_area=float((road.area * width)[g > 0].sum()),
        max_pressure=float(pressures.max()) if pressures.size else 0.0,
    )
    trusted = not reasons
    basis = modal_basis(
        model,
        omega,
        shapes,
        pressure=p,
        rotating=RotatingOperators(
            spin=spin,
            convective=0.5 * (conv - conv.T),
            convective2=0.5 * (conv2 + conv2.T),
            centrifugal=0.5 * (cent + cent.T),
            hub_stiffness=hub[0],
            hub_mass=hub[1],
            hub_convective=hub[2],
            hub_w=hub[3],
        ),
        road=RoadLinearisation(
            nodes=road.nodes,
            springs=np.where(g > 0, road.stiffness, 0.0),
            penetration=g,
            bed=road.stiffness,
            area=road.area,
            rolling_load=rolling,
        ),
        static_displacement=u.reshape(-1, model.dim).copy(),
        road_height=height,
        deflection=st["delta"],
        load=contact.total_force,
        includes_road=False,
        info={
            "dof": int(free.size),
            "method": "reduced",
            "reduced": True,
            "trusted": trusted,
            "reasons": list(reasons),
            "static_residual": static_residual,
            "eigen_residual_max": float(eig_res[~rigid].max()) if (~rigid).any() else 0.0,
            "reduced_loads": rm.loads.tolist(),
            "reduced_pressures": rm.pressures.tolist(),
            "ritz_dimension": int(Q.shape[1]),
        },
    )
    seconds = time.perf_counter() - t_start
    basis.info["online_seconds"] = seconds
    return ReducedAnswer(
        basis=basis,
        load=float(load),
        pressure=p,
        deflection=st["delta"],
        contact=contact,
        hub_force=_reduced_hub_force(model, u, st["u_inf"], r),
        displacement=u.reshape(-1, model.dim),
        static_residual=static_residual,
        eigen_residuals=eig_res,
        trusted=trusted,
        reasons=tuple(reasons),
        newton_iterations=int(st["iterations"]),
        seconds=seconds,
    )
