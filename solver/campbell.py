"""Campbell diagrams: complex eigenvalues over a speed grid, tracked into branches by MAC.

At each speed the complex modes of the reduced model are matched to the previous speed's by the
Hungarian assignment on ``1 − MAC`` (modal coordinates of a mass-normalised basis, so the MAC is
mass-weighted) plus a small eigenvalue-distance term, which keeps branches apart where their
frequencies cross: crossing branches of different n, or forward and backward waves of one n, are
orthogonal in shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment

from .damping import Damping
from .modes import ModalBasis, mac
from .rotating import ComplexModes, damping_ratio, is_stable, rotating_model

__all__ = ["CampbellResult", "campbell"]


@dataclass(frozen=True, eq=False)
class CampbellResult:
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
    prestress : tuple of str
        The prestress model of each speed ("linear", "consistent" or "none", see
        :func:`solver.rotating.rotating_model`).
    """

    speeds: np.ndarray
    eigenvalues: np.ndarray
    n: np.ndarray
    direction: tuple
    critical_speed: float | None
    prestress: tuple = ()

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

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object."""
        return {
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
                }
                for b in range(self.eigenvalues.shape[1])
            ],
        }


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`solver.modes.mac` (unweighted), with sparse products for block-structured vectors.

    With an axisymmetric basis the complex modes have non-zeros only in their own block of
    modal coordinates (:func:`solver.rotating.coupling_blocks`); the products are the same.
    """
    sparse = 0.25 * a.size
    if a.size and np.count_nonzero(a) < sparse and np.count_nonzero(b) < sparse:
        sa = sp.csr_matrix(a.conj().T)
        cross = (sa @ sp.csc_matrix(b)).toarray()
        na = np.real(np.einsum("ij,ij->j", a.conj(), a))
        nb = np.real(np.einsum("ij,ij->j", b.conj(), b))
        return np.abs(cross) ** 2 / np.outer(na, nb)
    return mac(a, b)


def _match(prev: ComplexModes, new: ComplexModes) -> np.ndarray:
    """Permutation p such that new[p[j]] continues prev branch j."""
    m = _mac(prev.vectors, new.vectors)
    scale = max(np.abs(prev.eigenvalues).max(), 1.0)
    dist = np.abs(prev.eigenvalues[:, None] - new.eigenvalues[None, :]) / scale
    _, col = linear_sum_assignment((1.0 - m) + 0.1 * dist)
    return col


def campbell(
    basis: ModalBasis,
    speeds,
    *,
    damping: Damping | None = None,
    extra_stiffness: np.ndarray | None = None,
    centrifugal: bool = True,
    prestress: str = "auto",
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
        False: the thesis's model, see :func:`solver.rotating.rotating_model`).
    prestress : str
        The prestress model (default "auto": linear where it is within 0.5 % of the consistent
        spinning state, the consistent state above; see :func:`solver.rotating.rotating_model`).
    extra_stiffness : ndarray, optional
        Added reduced stiffness (road springs).
    progress : callable, optional
        ``progress(i, ns)`` after each speed.
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds)):
        raise ValueError("speeds must be a non-empty 1-D array of finite values (rad/s)")
    prev = None
    lam_all, n_all, dir_all, models = [], [], [], []
    for i, om in enumerate(speeds):
        rot = rotating_model(
            basis,
            om,
            damping=damping,
            extra_stiffness=extra_stiffness,
            centrifugal=centrifugal,
            prestress=prestress,
        )
        models.append(rot.prestress)
        cm = rot.modes()
        if prev is not None:
            p = _match(prev, cm)
            cm = ComplexModes(
                speed=cm.speed,
                eigenvalues=cm.eigenvalues[p],
                vectors=cm.vectors[:, p],
                n=cm.n[p],
                direction=tuple(cm.direction[j] for j in p),
                forward_share=cm.forward_share[p],
            )
        lam_all.append(cm.eigenvalues)
        n_all.append(cm.n)
        dir_all.append(cm.direction)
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
        prestress=tuple(models),
    )
