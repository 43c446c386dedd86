"""What a transient simulation returns: :class:`TransientResult` (time histories, SI units),
the saved stepped state its η and η̇ are built from (:class:`ModalHistory`), and the spectrum
of a sampled output (:func:`spectrum`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..results_io import SavedResult
from ..rolling.speed import kmh_from_omega
from ..rolling.stability import StabilityReport
from ..threads import one_blas_thread

__all__ = ["ModalHistory", "TransientResult", "spectrum"]


@dataclass(frozen=True, eq=False)
class TransientResult(SavedResult):
    """Time histories of a transient simulation (SI units).

    Attributes
    ----------
    time : ndarray, (nt,)
        s.
    modal : ndarray, (nmodes, nt)
        Modal coordinates η (√kg·m); a property, built on first access from ``history``.
    modal_velocity : ndarray, (nmodes, nt)
        η̇ (likewise).
    history : ModalHistory
        The saved stepped state, from which η and η̇ are built in one product when asked for.
    displacement : ndarray, (nout, dim, nt)
        Dynamic displacement of the requested nodes from the static state (m).
    output_nodes : ndarray of int
    contact_nodes : ndarray of int
        Candidate contact nodes.
    contact_force : ndarray, (ncand, nt)
        Total (static + dynamic) contact force per candidate node (N).
    total_contact_force : ndarray, (nt,)
        N.
    patch_length : ndarray, (nt,)
        Contact length along the tread centre line (m).
    hub_force : ndarray, (dim, nt)
        Force of the tyre on the hub, static load included (N).
    speed : float
        Ω (rad/s).
    belt_speed : float
        v = Ω R (m/s), with R the rolling radius.
    rolling_radius : float
        R_e = R − δ/3 (m), :func:`tyremodal.solver.rolling.speed.rolling_radius_of`.
    dt : float
        Time step (s).
    steps : int
    wall_time : float
        s.
    road : str
        Road description.
    info : dict
    stability : StabilityReport or None
        Stability of the stepped linear system at Ω (:mod:`tyremodal.solver.rolling.stability`).
    context : dict
        Where the result comes from, JSON-ready (:meth:`with_context`), printed after
        :meth:`to_dict`'s own fields.

    Notes
    -----
    :meth:`to_dict` is the ``tyremodal simulate --json`` summary; :meth:`save` / :meth:`load`
    write and read every field as npz, the saved stepped state of ``history`` included, so
    η and η̇ are rebuilt exactly (:mod:`tyremodal.solver.results_io`); :meth:`to_csv` writes the
    time series (``time_s``, ``contact_force_n``, ``patch_length_m``, ``hub_force_{x,y,z}_n``, and
    ``centre_u{x,y,z}_m`` / ``node{N}_u{x,y,z}_m`` per output node). Plots:
    ``tyremodal.explorer.plots.plot_transient``.
    """

    time: np.ndarray
    history: ModalHistory = field(repr=False)
    displacement: np.ndarray
    output_nodes: np.ndarray
    contact_nodes: np.ndarray
    contact_force: np.ndarray
    total_contact_force: np.ndarray
    patch_length: np.ndarray
    hub_force: np.ndarray
    speed: float
    belt_speed: float
    rolling_radius: float
    dt: float
    steps: int
    wall_time: float
    road: str
    info: dict = field(default_factory=dict)
    stability: StabilityReport | None = None
    context: dict = field(default_factory=dict)

    @property
    def modal(self) -> np.ndarray:
        """η (nmodes, nt), built from the saved state on first access."""
        return self.history.part(0)

    @property
    def modal_velocity(self) -> np.ndarray:
        """η̇ (nmodes, nt), built with :attr:`modal`."""
        return self.history.part(1)

    def summary(self) -> dict:
        """The CLI's ``--json`` summary: speed as Ω (rad/s) and v = 3.6 Ω R_e (km/h), the
        stability fields of :meth:`tyremodal.solver.rolling.stability.StabilityReport.to_dict`, and
        the outputs."""
        hub = self.hub_force[1] - self.hub_force[1].mean()
        out = {
            "speed_rad_s": float(self.speed),
            "speed_kmh": float(kmh_from_omega(self.speed, radius_m=self.rolling_radius)),
            "rolling_radius_m": float(self.rolling_radius),
        }
        if self.stability is not None:
            out.update(self.stability.to_dict())
        return out | {
            "duration_s": float(self.time[-1] - self.time[0]),
            "steps": int(self.steps),
            "modes": int(self.history.nmodes),
            "max_contact_force_n": float(self.total_contact_force.max()),
            "mean_contact_force_n": float(self.total_contact_force.mean()),
            "rms_hub_force_n": float(np.sqrt(np.mean(hub**2))),
            "wall_time_s": float(self.wall_time),
        }

    def to_dict(self) -> dict:
        """The CLI's ``--json`` object: :meth:`summary`, then the context."""
        own = self.summary()
        return own | {k: v for k, v in self.context.items() if k not in own}

    def csv_columns(self) -> list[tuple[str, np.ndarray]]:
        """The time series: total contact force (N), patch length (m), hub force (N) and the
        displacement of every output node (m)."""
        axes = "xyz"[: self.hub_force.shape[0]]
        cols = [
            ("time_s", self.time),
            ("contact_force_n", self.total_contact_force),
            ("patch_length_m", self.patch_length),
        ]
        cols += [(f"hub_force_{c}_n", self.hub_force[i]) for i, c in enumerate(axes)]
        centre = self.info.get("centre_node")
        for k, node in enumerate(np.asarray(self.output_nodes).tolist()):
            name = "centre" if node == centre else f"node{node}"
            dims = "xyz"[: self.displacement.shape[1]]
            cols += [(f"{name}_u{c}_m", self.displacement[k, i]) for i, c in enumerate(dims)]
        return cols


class ModalHistory:
    """η and η̇ of all modes at the saved steps, each built on first use from the saved stepped
    state, [η; η̇] = v_ri z*_ri + v_g1p r (one product each, BLAS at one thread)."""

    def __init__(self, zs_ri, r, v_ri, v_g1p):
        self._parts = (zs_ri, r, v_ri, v_g1p)
        self._built: dict[int, np.ndarray] = {}
        self.nmodes = v_ri.shape[0] // 2

    def part(self, which: int) -> np.ndarray:
        """η (``which`` = 0) or η̇ (1), shape (nmodes, nsave)."""
        out = self._built.get(which)
        if out is None:
            zs_ri, r, v_ri, v_g1p = self._parts
            rows = slice(which * self.nmodes, (which + 1) * self.nmodes)
            with one_blas_thread():
                out = v_ri[rows] @ zs_ri.T
                if r.shape[1]:
                    out += v_g1p[rows] @ r.T
            self._built[which] = out
        return out

    @property
    def built(self) -> bool:
        """Whether η or η̇ has been built."""
        return bool(self._built)


def spectrum(signal: np.ndarray, dt: float, *, method: str = "welch", nperseg: int | None = None):
    """One-sided spectrum of a sampled output: Welch PSD (units²/Hz) or FFT amplitude.

    Returns (frequencies in Hz, values).
    """
    from scipy.signal import welch

    x = np.asarray(signal, dtype=float)
    if method == "welch":
        return welch(x, fs=1.0 / dt, nperseg=nperseg or min(x.size, 4096))
    if method == "fft":
        amp = np.abs(np.fft.rfft(x)) * 2.0 / x.size
        return np.fft.rfftfreq(x.size, dt), amp
    raise ValueError(f"spectrum method {method!r} must be 'welch' or 'fft'")
