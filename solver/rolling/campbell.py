"""Campbell diagrams and mode tracking: complex eigenvalues followed by continuation.

At each speed the complex modes of the reduced model are matched to the previous speed's by the
Hungarian assignment on ``1 − MAC`` (modal coordinates of a mass-normalised basis, so the MAC is
mass-weighted) plus a small eigenvalue-distance term, which keeps branches apart where their
frequencies cross: crossing branches of different n, or forward and backward waves of one n, are
orthogonal in shape. Where an assignment is ambiguous (a matched MAC below
:data:`MATCH_MAC`, typically a veering of modes that the road couples), the step is halved up to
:data:`MAX_SUBSTEPS` times at intermediate speeds that are not reported.

:func:`track_pair` follows one pair of modes, the unloaded, non-rotating n-wave pair, by
continuation on the same basis: first in load (the road springs scaled from 0 to 1 at Ω = 0),
then in speed (0 to Ω); it is what the explorer's "n = 2 split" headline shows. The pair is
followed as a two-dimensional subspace (a degenerate pair has no preferred vectors), with
adaptive steps that are halved where the continuation MAC is ambiguous; when even the smallest
step is ambiguous the pair is reported as not tracked (:class:`TrackingError`).
"""

from __future__ import annotations

import dataclasses
import weakref
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment

from ..eigen.modes import ModalBasis, mac
from ..results_io import SavedResult, ordered_dict
from ..threads import one_blas_thread
from .damping import Damping
from .rotating import (
    ComplexModes,
    basis_projector,
    check_spin_range,
    damping_ratio,
    harmonic_energies,
    is_stable,
    labels_from_coefficients,
    rotating_model,
)
from .speed import kmh_from_omega

__all__ = [
    "MATCH_MAC",
    "MAX_SUBSTEPS",
    "PAIR_MAC",
    "CampbellResult",
    "PairTrack",
    "TrackingError",
    "campbell",
    "track_pair",
]

MATCH_MAC = 0.7
"""A Campbell step whose matched MAC is below this for some branch is sub-stepped."""

MAX_SUBSTEPS = 2
"""At most this many halvings of a Campbell step (4 sub-steps); past it, the Hungarian assignment
of the last sub-step is kept (a degenerate pair, e.g. at Ω = 0, has no better answer)."""

PAIR_MAC = 0.8
"""Continuation of a pair (:func:`track_pair`): each tracked mode must keep at least this share of
its norm in the previous step's pair subspace, and every other mode less than 1 − PAIR_MAC."""

PAIR_MIN_STEP = 2.0**-14
"""Smallest continuation step of :func:`track_pair`, as a fraction of the load or speed span."""


@dataclass(frozen=True, eq=False)
class CampbellResult(SavedResult):
    """Tracked complex eigenvalues over speed.

    Attributes
    ----------
    speeds : ndarray, shape (ns,)
        Ω (rad/s).
    eigenvalues : ndarray, complex, shape (ns, nb)
        λ of each branch at each speed (rad/s).
    n : ndarray of int, shape (nb,)
        Wave number of each branch (most frequent label along it).
    direction : tuple of str
        "forward" / "backward" / "standing" per branch (most frequent label, speeds Ω ≠ 0).
    critical_speed : float or None
        Lowest speed at which some branch is unstable (Re λ > 0), None if stable throughout.
    harmonic : ndarray of int, shape (ns, nb)
        Signed harmonic of each branch's dominant wave part at each speed (+n forward, −n
        backward; :func:`tyremodal.solver.rolling.rotating.travelling_wave_labels`).
    purity : ndarray, shape (ns, nb)
        Energy share of that part (0..1); "mixed" below
        :data:`tyremodal.solver.rolling.rotating.PURITY_THRESHOLD`.
    labels : tuple of tuple of str, (ns, nb)
        "forward" / "backward" / "standing" / "mixed" per speed and branch.
    directions : tuple of tuple of str, (ns, nb)
        Kind of the dominant part ("forward" / "backward" / "standing") per speed and branch,
        also where the label is "mixed".
    prestress : tuple of str
        The prestress model of each speed ("linear" or "none", see
        :func:`tyremodal.solver.rolling.rotating.rotating_model`).
    context : dict
        Where the result comes from, JSON-ready (:meth:`with_context`): e.g. ``model``,
        ``tread_radius_m``, ``rolling_radius_m`` (R_e, m: adds the speeds in km/h to
        :meth:`to_dict`), ``centrifugal``, ``n2_pair``.

    Notes
    -----
    :meth:`to_dict` is the ``tyremodal campbell --json`` object; :meth:`save` / :meth:`load`
    write and read every field as npz (:mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes
    the table speed × branch (``speed_rad_s``, ``speed_kmh`` with a rolling radius in the context,
    then ``b{j}_n{n}{F|B|S}_hz`` per branch). Plots: ``tyremodal.explorer.plots.plot_campbell`` (the
    solver does not draw).
    """

    speeds: np.ndarray
    eigenvalues: np.ndarray
    n: np.ndarray
    direction: tuple
    critical_speed: float | None
    harmonic: np.ndarray
    purity: np.ndarray
    labels: tuple
    directions: tuple
    prestress: tuple = ()
    context: dict = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Im λ / 2π, shape (ns, nb)."""
        return self.eigenvalues.imag / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return damping_ratio(self.eigenvalues)

    @property
    def stable(self) -> np.ndarray:
        return is_stable(self.eigenvalues)

    @property
    def speeds_kmh(self) -> np.ndarray | None:
        """v = 3.6 Ω R_e (km/h) with the context's ``rolling_radius_m``, else None."""
        radius = self.context.get("rolling_radius_m")
        return None if radius is None else kmh_from_omega(self.speeds, radius_m=radius)

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object: the context's model fields, the speeds (rad/s), the
        critical speed, one entry per branch, then (with a rolling radius in the context) the
        speeds and the first unstable speed in km/h, and the rest of the context."""
        own = {
            "speeds_rad_s": [float(s) for s in self.speeds],
            "critical_speed_rad_s": self.critical_speed,
            "prestress_model": list(self.prestress),
            "branches": [
                {
                    "n": int(self.n[b]),
                    "direction": self.direction[b],
                    "frequencies_hz": [float(f) for f in self.frequencies_hz[:, b]],
                    "damping_ratio": [float(z) for z in self.damping_ratio[:, b]],
                    "stable": [bool(s) for s in self.stable[:, b]],
                    "harmonic": [int(h) for h in self.harmonic[:, b]],
                    "purity": [float(p) for p in self.purity[:, b]],
                    "label": [row[b] for row in self.labels],
                    "wave_direction": [row[b] for row in self.directions],
                }
                for b in range(self.eigenvalues.shape[1])
            ],
        }
        context = dict(self.context)
        radius = context.get("rolling_radius_m")
        if radius is not None:
            crit = self.critical_speed
            context["speeds_kmh"] = [float(v) for v in self.speeds_kmh]
            context["first_unstable_speed_rad_s"] = crit
            context["first_unstable_speed_kmh"] = (
                None if crit is None else float(kmh_from_omega(crit, radius_m=radius))
            )
        return ordered_dict(
            own,
            context,
            leading=(
                "model",
                "tread_radius_m",
                "rolling_radius_m",
                "centrifugal",
                "prestress_state_speed_rad_s",
                "prestress_range_rad_s",
            ),
            trailing=(
                "speeds_kmh",
                "first_unstable_speed_rad_s",
                "first_unstable_speed_kmh",
                "n2_pair",
            ),
        )

    def branch_names(self) -> list[str]:
        """``b{j}_n{n}{F|B|S}`` per branch (j from 1): order and travel direction."""
        return [
            f"b{b + 1}_n{int(self.n[b])}{self.direction[b][0].upper()}"
            for b in range(self.eigenvalues.shape[1])
        ]

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """Speed (rad/s, and km/h with a rolling radius) and each branch's frequency (Hz)."""
        cols = [("speed_rad_s", np.asarray(self.speeds, dtype=float))]
        if self.speeds_kmh is not None:
            cols.append(("speed_kmh", np.asarray(self.speeds_kmh, dtype=float)))
        f = self.frequencies_hz
        cols += [(f"{name}_hz", f[:, b]) for b, name in enumerate(self.branch_names())]
        return cols


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`tyremodal.solver.eigen.modes.mac` (unweighted), with sparse products for
    block-structured vectors.

    With an axisymmetric basis the complex modes have non-zeros only in their own block of
    modal coordinates (:func:`tyremodal.solver.rolling.rotating.coupling_blocks`); the products are
    the same.
    """
    sparse = 0.25 * a.size
    if a.size and np.count_nonzero(a) < sparse and np.count_nonzero(b) < sparse:
        sa = sp.csr_matrix(a.conj().T)
        cross = (sa @ sp.csc_matrix(b)).toarray()
        na = np.real(np.einsum("ij,ij->j", a.conj(), a))
        nb = np.real(np.einsum("ij,ij->j", b.conj(), b))
        return np.abs(cross) ** 2 / np.outer(na, nb)
    return mac(a, b)


def _match(prev: ComplexModes, new: ComplexModes) -> tuple[np.ndarray, float]:
    """Permutation p such that new[p[j]] continues prev branch j, and the lowest matched MAC
    over the branches that are not (nearly) degenerate in ``prev`` (a degenerate pair's vectors
    are arbitrary, so its MAC says nothing about the step: relative gap below 1e-6)."""
    m = _mac(prev.vectors, new.vectors)
    lam = prev.eigenvalues
    scale = max(np.abs(lam).max(), 1.0)
    dist = np.abs(lam[:, None] - new.eigenvalues[None, :]) / scale
    row, col = linear_sum_assignment((1.0 - m) + 0.1 * dist)
    gap = np.abs(lam[:, None] - lam[None, :])
    np.fill_diagonal(gap, np.inf)
    distinct = gap.min(axis=1, initial=np.inf) > 1e-6 * np.maximum(np.abs(lam), 1.0)
    matched = m[row, col]
    return col, float(matched[distinct].min(initial=1.0))


def _advance(prev: ComplexModes, modes_at, speed: float, depth: int = 0) -> ComplexModes:
    """The modes at ``speed`` ordered as the branches of ``prev``, sub-stepping where the
    matched MAC is below :data:`MATCH_MAC` (at most :data:`MAX_SUBSTEPS` halvings)."""
    new = modes_at(speed)
    p, worst = _match(prev, new)
    if worst >= MATCH_MAC or depth >= MAX_SUBSTEPS:
        return new.take(p)
    mid = _advance(prev, modes_at, 0.5 * (prev.speed + speed), depth + 1)
    return _advance(mid, modes_at, speed, depth + 1)


def campbell(
    basis: ModalBasis,
    speeds,
    *,
    damping: Damping | None = None,
    extra_stiffness: np.ndarray | None = None,
    centrifugal: bool = True,
    prestress: str = "linear",
    states=None,
    progress=None,
) -> CampbellResult:
    """Complex eigenvalues of the rotating reduced model over ``speeds`` (rad/s), tracked.

    Parameters
    ----------
    basis : ModalBasis
        Basis (rigid-body modes removed).
    speeds : array_like
        Speed grid Ω (rad/s), in the order to track along (usually ascending).
    damping : Damping, optional
    centrifugal : bool
        Include the centrifugal prestress stiffness Ω² ΦᵀK_σΦ at each speed (default True;
        False: the thesis's model, see :func:`tyremodal.solver.rolling.rotating.rotating_model`).
    prestress : {"linear", "auto", "none"}
        The prestress model (see :func:`tyremodal.solver.rolling.rotating.rotating_model`): "linear"
        (default) Λ + (Ω² − Ω_s²) ΦᵀK_σΦ at every speed, unchecked; "auto" the same, but every speed
        is first checked against ``basis.rotating.spin_range`` (where that model is within 0.5 % of
        the consistent spinning state) and the sweep is refused, before it starts, when one is
        outside it or the range was not measured; "consistent" the model of the consistent
        spinning state serving each speed (``states``), also refused before the sweep when a
        speed is above the states' range. Where the sweep changes state (another basis), the
        branches are continued by the MAC of the physical shapes Φη instead of the modal
        coordinates (``CampbellResult.prestress`` names the state of each speed).

        Why the bare-basis default stays "linear" (the CLI and the explorer default to the
        consistent model): a :class:`ModalBasis` does not know its model well enough to build
        the states. It carries the preset's name, pressure and load, not the preset itself
        (mesh options, an uploaded or imported model, the ``n_modes`` it was cut from), so
        states rebuilt from it could belong to another mesh; and the states cost minutes per
        state for a torus, which a sweep must not start unasked. The consistent sweep is one
        call more: ``states = spinning_states(preset, top_speed=max(speeds), n_modes=...)``
        (:func:`tyremodal.solver.pipeline.spinning_states`, disk-cached), then
        ``campbell(basis, speeds, prestress="consistent", states=states)``. The linear model
        is within 0.5 % up to about 94 km/h on seed-torus (40 modes), 101 km/h on seed-ring and
        156 km/h on tyre-ring (docs/design.md, "Spinning prestress").
    states : SpinningStates, optional
        The states of ``prestress="consistent"``
        (:func:`tyremodal.solver.pipeline.spinning_states`).
    extra_stiffness : ndarray, optional
        Added reduced stiffness (road springs; with "consistent" each state brings its own).
    progress : callable, optional
        ``progress(i, ns)`` after each speed.
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds)):
        raise ValueError("speeds must be a non-empty 1-D array of finite values (rad/s)")
    if centrifugal and prestress == "auto":  # refuse before the sweep, naming the range
        for om in speeds:
            check_spin_range(basis, float(om))
    physical = False
    if centrifugal and prestress == "consistent":
        if states is None:
            raise ValueError(
                "prestress = 'consistent' needs states (tyremodal.solver.pipeline.spinning_states)"
            )
        physical = len({states.index(float(om)) for om in speeds}) > 1  # refuses out of range
    models: dict[float, str] = {}

    def modes_at(om: float) -> ComplexModes:
        rot = rotating_model(
            basis,
            om,
            damping=damping,
            extra_stiffness=extra_stiffness,
            centrifugal=centrifugal,
            prestress=prestress,
            states=states,
        )
        models[float(om)] = rot.prestress
        cm = rot.modes()
        if physical:  # continue across bases: MAC of the shapes Φη on the common mesh
            return dataclasses.replace(cm, vectors=rot.basis.shapes @ cm.vectors)
        return cm

    prev = None
    lam_all, n_all, dir_all, harm_all, pur_all, lab_all = [], [], [], [], [], []
    with one_blas_thread():  # small dense eigenproblems: BLAS threads only contend
        for i, om in enumerate(speeds):
            cm = modes_at(om) if prev is None else _advance(prev, modes_at, float(om))
            lam_all.append(cm.eigenvalues)
            n_all.append(cm.n)
            dir_all.append(cm.direction)
            harm_all.append(cm.harmonic)
            pur_all.append(cm.purity)
            lab_all.append(cm.labels)
            prev = cm
            if progress is not None:
                progress(i + 1, speeds.size)
    lam = np.array(lam_all)
    n_arr = np.array(n_all)
    nb = lam.shape[1]
    n_branch = np.array([np.bincount(n_arr[:, b]).argmax() for b in range(nb)])
    moving = [i for i, s in enumerate(speeds) if s != 0.0] or list(range(speeds.size))
    direction = []
    for b in range(nb):
        labels = [dir_all[i][b] for i in moving]
        direction.append(max(set(labels), key=labels.count))
    unstable = np.any(~is_stable(lam), axis=1)
    crit = float(speeds[np.argmax(unstable)]) if unstable.any() else None
    return CampbellResult(
        speeds=speeds,
        eigenvalues=lam,
        n=n_branch,
        direction=tuple(direction),
        critical_speed=crit,
        harmonic=np.array(harm_all),
        purity=np.array(pur_all),
        labels=tuple(lab_all),
        directions=tuple(dir_all),
        prestress=tuple(models[float(om)] for om in speeds),
    )


# --------------------------------------------------------------------------- pair tracking


class TrackingError(ValueError):
    """A mode pair could not be followed by continuation (the message names where and why)."""


@dataclass(frozen=True, eq=False)
class PairTrack:
    """The n-wave pair of the unloaded tyre at rest, continued to a loaded, rolling state.

    Attributes
    ----------
    n : int
        Wave number of the starting pair.
    speed : float
        Ω of the end state (rad/s).
    index : ndarray of int, shape (2,)
        The pair's positions in ``rotating_model(...).modes()`` of the end state, ordered
        (backward, forward): by net travel direction when Ω ≠ 0 (the member whose tread energy
        travels more against the rotation first), by frequency at Ω = 0.
    modes : ComplexModes
        The two modes, in that order (labels, purity, eigenvalues).
    travel : ndarray, shape (2,)
        Net travel share (Σ_{k>0} Eₖ − Σ_{k<0} Eₖ) / Σ Eₖ of each (+1: all forward).
    load_steps, speed_steps : int
        Accepted continuation steps in load (Ω = 0) and in speed, counted over the cached path
        of this basis and options (which may reach beyond ``speed``).
    min_mac : float
        Smallest continuation MAC of an accepted step on that path (≥ :data:`PAIR_MAC`).
    """

    n: int
    speed: float
    index: np.ndarray
    modes: ComplexModes
    travel: np.ndarray
    load_steps: int
    speed_steps: int
    min_mac: float

    @property
    def frequencies_hz(self) -> np.ndarray:
        """(backward, forward) frequencies (Hz)."""
        return self.modes.frequencies_hz

    @property
    def split_hz(self) -> float:
        """f_forward − f_backward (Hz)."""
        f = self.modes.frequencies_hz
        return float(f[1] - f[0])

    def problem(self) -> str | None:
        """Why the continued pair is no longer an n-wave pair, or None when it still is.

        It still is while the backward member's dominant wave part is −n (or a standing n wave)
        and the forward member's +n (or standing n), whatever their purity: a continued member
        whose dominant part has become another harmonic has veered into another wave.
        """
        m = self.modes
        for j, (role, want) in enumerate((("backward", -self.n), ("forward", self.n))):
            h = int(m.harmonic[j])
            if h == want or (m.direction[j] == "standing" and h == self.n):
                continue
            return (
                f"n = {self.n} pair not tracked: followed from rest, its {role} member "
                f"({m.frequencies_hz[j]:.2f} Hz) is now mostly {h:+d} {m.direction[j]} "
                f"({100 * m.purity[j]:.0f} % of its energy), not {want:+d}: the road couples "
                f"the n = {self.n} waves with others"
            )
        return None


PAIR_GRID = 32
"""The speed path of :func:`track_pair` has nodes at multiples of ω₀ / PAIR_GRID (ω₀: the pair's
mean frequency at rest, rad/s), and the load path PAIR_GRID // 4 equal steps: fixed nodes, so
that the answer at a speed does not depend on the speeds asked for before (the cache)."""


@dataclass
class _Point:
    """One accepted continuation point: the pair's orthonormal span and its two modes."""

    t: float
    space: np.ndarray
    lam: np.ndarray
    vec: np.ndarray
    index: np.ndarray


@dataclass
class _Path:
    """Cached continuation of one pair: the rest point after the load path, then speed nodes."""

    nodes: list
    load_steps: int
    min_mac: float
    speed_steps: int = 0


_PATHS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _pair_modes(basis, om, scale, damping, extra, centrifugal, prestress="linear"):
    """Eigenvalues (Im ≥ 0 half, ascending, as :meth:`RotatingModel.modes`) and unit
    displacement vectors of one continuation step."""
    road = None if extra is None else scale * extra
    rot = rotating_model(
        basis,
        om,
        damping=damping,
        extra_stiffness=road,
        centrifugal=centrifugal,
        prestress=prestress,
    )
    lam, v = rot._eig()
    m = basis.nmodes
    order = np.lexsort((-lam.real, -lam.imag))[:m]
    order = order[np.argsort(lam[order].imag, kind="stable")]
    vec = v[:m, order]
    return lam[order], vec / np.linalg.norm(vec, axis=0)


def _subspace_share(space: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """||Qᴴ v||² of unit vectors v in the span of the orthonormal columns Q (the pair MAC)."""
    return np.sum(np.abs(space.conj().T @ vec) ** 2, axis=0)


def _step(point: _Point, step_modes, t: float, span: float, what: str, n: int, stats: dict):
    """The pair at parameter ``t`` continued from ``point``: one step, bisected (recursively)
    while the choice of the two modes is ambiguous (see :data:`PAIR_MAC`), down to
    :data:`PAIR_MIN_STEP` of ``span``."""
    lam, vec = step_modes(t)
    share = _subspace_share(point.space, vec)
    order = np.argsort(share)[::-1]
    second = float(share[order[1]])
    third = float(share[order[2]]) if share.size > 2 else 0.0
    if second >= PAIR_MAC and third < 1 - PAIR_MAC:
        chosen = np.sort(order[:2])
        stats["steps"] += 1
        stats["mac"] = min(stats["mac"], float(share[chosen].min()))
        q, _ = np.linalg.qr(vec[:, chosen])
        return _Point(t=t, space=q, lam=lam[chosen], vec=vec[:, chosen], index=chosen)
    if abs(t - point.t) <= PAIR_MIN_STEP * abs(span):
        why = (
            "a third mode lies in the pair's span (modes coalesce: a critical speed, unstable "
            "beyond)"
            if third >= PAIR_MAC
            else f"the continuation MAC is {second:.2f} and {third:.2f} for the 2nd and 3rd "
            f"best modes (needs ≥ {PAIR_MAC} and < {1 - PAIR_MAC:.1f})"
        )
        raise TrackingError(
            f"n = {n} pair not tracked: at {what} = {t:.4g}, {why}, even at a step of "
            f"{abs(t - point.t):.3g}"
        )
    mid = _step(point, step_modes, 0.5 * (point.t + t), span, what, n, stats)
    return _step(mid, step_modes, t, span, what, n, stats)


def _net_travel(basis: ModalBasis, vec: np.ndarray, speed: float) -> np.ndarray:
    """(Σ_{k>0} Eₖ − Σ_{k<0} Eₖ) / Σ Eₖ, signed so that + is with the rotation."""
    power = harmonic_energies(basis_projector(basis), vec)
    nmax = (power.shape[0] - 1) // 2
    net = (power[nmax + 1 :].sum(axis=0) - power[:nmax].sum(axis=0)) / np.maximum(
        power.sum(axis=0), 1e-300
    )
    return -net if speed < 0 else net


def track_pair(
    basis: ModalBasis,
    speed: float,
    *,
    n: int = 2,
    damping: Damping | None = None,
    extra_stiffness: np.ndarray | None = None,
    centrifugal: bool = True,
    prestress: str = "linear",
    states=None,
) -> PairTrack:
    """Continue the unloaded, non-rotating n-wave pair of ``basis`` to the state at ``speed``.

    The start is the two lowest basis modes labelled n (at Ω = 0 without road springs the
    reduced model η̈ + D η̇ + Λ η = 0 is diagonal: its modes are the basis modes). The pair is then
    followed, as a two-dimensional subspace of modal coordinates, along

    1. the load: K̃ = Λ + s ΦᵀK_roadΦ at Ω = 0, s = 0 → 1 (skipped without ``extra_stiffness``);
    2. the speed: the rotating model of :func:`tyremodal.solver.rolling.rotating.rotating_model`
       (with the same damping, road and centrifugal options) from Ω = 0 to ``speed``.

    Each step solves the full reduced eigenproblem and keeps the two modes with the largest share
    ||Qᴴv||² of their (unit) vector in the previous pair's span Q; the step is bisected where that
    choice is ambiguous (see :data:`PAIR_MAC`). The path runs through fixed nodes (the load in
    :data:`PAIR_GRID` // 4 steps, the speed at multiples of ω₀ / :data:`PAIR_GRID`), cached per
    basis and options: a later call continues from the node just below its speed, and the answer
    does not depend on the speeds asked for before.

    Parameters
    ----------
    basis : ModalBasis
        Basis with its convective operators (rigid-body modes removed).
    speed : float
        Ω (rad/s) of the end state.
    n : int
        Wave number of the pair.
    damping, extra_stiffness, centrifugal, prestress
        As for :func:`tyremodal.solver.rolling.rotating.rotating_model`; "auto": the whole path 0 …
        ``speed`` must lie in ``basis.rotating.spin_range`` (checked first), and is then followed
        with the linear model. "consistent" (with ``states``): the pair is continued with the
        linear model on ``basis`` (the rest state) as above, which only identifies it; where
        another state serves ``speed``, the pair is then the two modes of that state's model at
        ``speed`` whose physical shapes Φη lie in the span of the continued pair's (the same
        :data:`PAIR_MAC` test), and their numbers are the consistent model's.
    states : SpinningStates, optional
        For ``prestress="consistent"``.

    Raises
    ------
    TrackingError
        The basis has fewer than two n-wave modes, or a continuation step stays ambiguous at
        the smallest step (:data:`PAIR_MIN_STEP` of the span).
    """
    if not np.isfinite(speed):
        raise ValueError(f"speed = {speed!r} rad/s must be finite")
    if centrifugal and prestress == "consistent":
        return _consistent_pair(basis, speed, n, damping, extra_stiffness, states)
    if basis.includes_road:
        raise TrackingError(
            f"n = {n} pair not tracked: the basis has the road springs inside its eigenproblem "
            "(with_road), so the unloaded pair at rest is not available on it"
        )
    start = np.flatnonzero(basis.n == n)[:2]
    if start.size < 2:
        raise TrackingError(
            f"n = {n} pair not tracked: the basis has {start.size} mode(s) labelled n = {n} "
            "(raise the number of modes)"
        )
    if centrifugal and prestress == "auto":  # the path runs from rest: both ends in range
        check_spin_range(basis, 0.0)
        check_spin_range(basis, float(speed))
        prestress = "linear"
    damping = damping or Damping()
    road = None
    if extra_stiffness is not None and np.any(extra_stiffness):
        road = np.asarray(extra_stiffness, dtype=float)
    key = (
        int(n),
        bool(speed < 0),
        damping.modal_coefficients(basis.omega).tobytes(),
        None if road is None else road.tobytes(),
        bool(centrifugal),
        prestress,
    )
    store = _PATHS.setdefault(basis, {})
    stats = {"steps": 0, "mac": 1.0}
    with one_blas_thread():
        path = store.get(key)
        if path is None:
            d = damping.modal_coefficients(basis.omega)[start]
            w = basis.omega[start]
            lam0 = -0.5 * d + 1j * np.sqrt(np.maximum(w**2 - 0.25 * d**2, 0.0))
            space = np.zeros((basis.nmodes, 2), dtype=complex)
            space[start, [0, 1]] = 1.0
            point = _Point(t=0.0, space=space, lam=lam0, vec=space.copy(), index=start)
            if road is not None:
                nload = PAIR_GRID // 4
                for i in range(1, nload + 1):
                    point = _step(
                        point,
                        lambda s: _pair_modes(basis, 0.0, s, damping, road, centrifugal, prestress),
                        i / nload,
                        1.0,
                        "road-spring scale",
                        n,
                        stats,
                    )
            point = dataclasses.replace(point, t=0.0)
            path = _Path(nodes=[point], load_steps=stats["steps"], min_mac=stats["mac"])
            store[key] = path
            stats = {"steps": 0, "mac": 1.0}
        grid = float(np.mean(basis.omega[start])) / PAIR_GRID
        target = abs(float(speed))
        sign = -1.0 if speed < 0 else 1.0

        def at_speed(om):
            return _pair_modes(basis, om, 1.0, damping, road, centrifugal, prestress)

        point = path.nodes[min(int(target // grid), len(path.nodes) - 1)]
        while len(path.nodes) * grid <= target:  # extend the cached nodes up to the target
            om = sign * len(path.nodes) * grid
            point = _step(point, at_speed, om, grid, "Ω (rad/s)", n, stats)
            path.nodes.append(point)
        if abs(point.t) != target:
            point = _step(point, at_speed, float(speed), grid, "Ω (rad/s)", n, stats)
        path.speed_steps += stats["steps"]
        path.min_mac = min(path.min_mac, stats["mac"])
    lab = labels_from_coefficients(basis_projector(basis), point.vec, speed=speed)
    cm = ComplexModes(
        speed=float(speed),
        eigenvalues=point.lam,
        vectors=point.vec,
        n=lab.n,
        direction=lab.direction,
        forward_share=lab.forward_share,
        harmonic=lab.harmonic,
        purity=lab.purity,
    )
    idx = np.arange(2)
    travel = _net_travel(basis, cm.vectors, speed)
    if speed != 0 and travel[0] > travel[1]:
        idx, travel = idx[::-1], travel[::-1]
    return PairTrack(
        n=int(n),
        speed=float(speed),
        index=point.index[idx],
        modes=cm.take(idx),
        travel=travel,
        load_steps=path.load_steps,
        speed_steps=path.speed_steps,
        min_mac=path.min_mac,
    )


def _consistent_pair(basis, speed, n, damping, extra_stiffness, states) -> PairTrack:
    """:func:`track_pair` with ``prestress="consistent"`` (see there)."""
    if states is None:
        raise ValueError(
            "prestress = 'consistent' needs states (tyremodal.solver.pipeline.spinning_states)"
        )
    path = track_pair(
        basis, speed, n=n, damping=damping, extra_stiffness=extra_stiffness, prestress="linear"
    )
    if states.index(speed) == 0:  # the rest state serves: the linear model is the consistent one
        return path
    rot = rotating_model(basis, speed, damping=damping, prestress="consistent", states=states)
    cm = rot.modes()
    q, _ = np.linalg.qr(basis.shapes @ path.modes.vectors)
    phys = rot.basis.shapes @ cm.vectors
    share = _subspace_share(q, phys / np.linalg.norm(phys, axis=0))
    order = np.argsort(share)[::-1]
    second, third = float(share[order[1]]), float(share[order[2]]) if share.size > 2 else 0.0
    if second < PAIR_MAC or third >= 1 - PAIR_MAC:
        raise TrackingError(
            f"n = {n} pair not tracked: at Ω = {speed:.4g} rad/s the {rot.prestress} holds no "
            f"pair of modes in the continued pair's span (shares {second:.2f} and {third:.2f} of "
            f"the 2nd and 3rd best; needs ≥ {PAIR_MAC} and < {1 - PAIR_MAC:.1f})"
        )
    chosen = np.sort(order[:2])
    travel = _net_travel(rot.basis, cm.vectors[:, chosen], speed)
    if speed != 0 and travel[0] > travel[1]:
        chosen, travel = chosen[::-1], travel[::-1]
    return dataclasses.replace(
        path,
        index=chosen,
        modes=cm.take(chosen),
        travel=travel,
        min_mac=min(path.min_mac, float(share[chosen].min())),
    )
